#include "ipc/telemetry_writer.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <ctime>

namespace teleop::ipc {

using namespace layout;

std::string segment_path(std::string_view name) { return "/dev/shm/teleop-" + std::string(name); }
std::string segment_shm_name(std::string_view name) { return "/teleop-" + std::string(name); }

ChannelWriter& ChannelWriter::operator=(ChannelWriter&& other) noexcept {
    control_ = other.control_;
    slots_ = other.slots_;
    mask_ = other.mask_;
    stride_ = other.stride_;
    sample_bytes_ = other.sample_bytes_;
    next_ = other.next_;
    size_mismatches_ = other.size_mismatches_;
    other.control_ = nullptr;  // a moved-from writer writes nothing
    other.slots_ = nullptr;
    return *this;
}

// The seqlock write (docs/ipc.md, "Seqlock protocol"). The odd seq is stored relaxed, but every
// payload word is stored with release, so a reader that observes any new payload word also
// observes the odd seq (and discards the copy). The even seq, stored with release after the
// payload, publishes the complete sample; `written` then tells readers how far to look.
void ChannelWriter::write(const void* sample) noexcept {
    if (control_ == nullptr) return;
    const std::uint64_t n = next_;
    std::byte* slot = slots_ + (n & mask_) * stride_;
    auto* seq = reinterpret_cast<std::uint64_t*>(slot);
    auto* words = seq + 1;
    store_relaxed(seq, seq_writing(n));
    const auto* src = static_cast<const std::byte*>(sample);
    const std::uint32_t full = sample_bytes_ / 8;
    for (std::uint32_t i = 0; i < full; ++i) {
        std::uint64_t w;
        std::memcpy(&w, src + 8 * i, 8);
        __atomic_store_n(&words[i], w, __ATOMIC_RELEASE);
    }
    if (const std::uint32_t rest = sample_bytes_ % 8; rest != 0) {
        std::uint64_t w = 0;
        std::memcpy(&w, src + 8 * full, rest);
        __atomic_store_n(&words[full], w, __ATOMIC_RELEASE);
    }
    store_release(seq, seq_done(n));
    store_release(&control_->written, n + 1);
    next_ = n + 1;
}

namespace {

std::string errno_text(int e) { return std::string(std::strerror(e)); }

bool pid_alive(pid_t pid) { return pid > 0 && (kill(pid, 0) == 0 || errno == EPERM); }

void copy_name(char* dst, std::size_t cap, const std::string& src) {
    std::memset(dst, 0, cap);
    std::memcpy(dst, src.data(), src.size() < cap - 1 ? src.size() : cap - 1);
}

// Who holds an existing segment file: its writer pid if the header is readable, else 0.
// O_NONBLOCK: a FIFO planted under the name must not hang the writer's start-up.
pid_t existing_writer(const std::string& shm_name) {
    const int fd = shm_open(shm_name.c_str(), O_RDONLY | O_NONBLOCK, 0);
    if (fd < 0) return 0;
    pid_t pid = 0;
    struct stat st {};
    if (fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size >= static_cast<off_t>(sizeof(SegmentHeader))) {
        SegmentHeader h{};
        if (pread(fd, &h, sizeof h, 0) == static_cast<ssize_t>(sizeof h) && h.magic == kMagic) pid = h.writer_pid;
    }
    close(fd);
    return pid;
}

// The SIGBUS guard's table: fixed, so the handler reads it without allocation or locks.
struct GuardSlot {
    std::atomic<std::uintptr_t> base{0};
    std::atomic<std::size_t> bytes{0};
    std::atomic<bool> hit{false};
};
constexpr int kGuardSlots = 16;
GuardSlot g_guard[kGuardSlots];
struct sigaction g_previous_sigbus {};
std::atomic<bool> g_guard_installed{false};

int guard_register(void* base, std::size_t bytes) {
    for (int i = 0; i < kGuardSlots; ++i) {
        std::uintptr_t expected = 0;
        if (g_guard[i].base.compare_exchange_strong(expected, reinterpret_cast<std::uintptr_t>(base))) {
            g_guard[i].hit.store(false, std::memory_order_relaxed);
            g_guard[i].bytes.store(bytes, std::memory_order_release);
            return i;
        }
    }
    return -1;
}

void on_sigbus(int sig, siginfo_t* info, void* context) {
    const auto at = reinterpret_cast<std::uintptr_t>(info->si_addr);
    for (GuardSlot& g : g_guard) {
        const std::uintptr_t base = g.base.load(std::memory_order_acquire);
        const std::size_t bytes = g.bytes.load(std::memory_order_acquire);
        if (base == 0 || at < base || at >= base + bytes) continue;
        // mmap is a plain system call: safe here. The store that faulted is retried on return.
        void* m = mmap(reinterpret_cast<void*>(base), bytes, PROT_READ | PROT_WRITE,
                       MAP_PRIVATE | MAP_ANONYMOUS | MAP_FIXED, -1, 0);
        if (m != MAP_FAILED) {
            g.hit.store(true, std::memory_order_release);
            return;
        }
    }
    // Not a segment of ours: what would have happened without the guard.
    const struct sigaction& p = g_previous_sigbus;
    if ((p.sa_flags & SA_SIGINFO) != 0 && p.sa_sigaction != nullptr) return p.sa_sigaction(sig, info, context);
    if ((p.sa_flags & SA_SIGINFO) == 0 && p.sa_handler != SIG_DFL && p.sa_handler != SIG_IGN) return p.sa_handler(sig);
    signal(SIGBUS, SIG_DFL);  // the fault repeats on return and ends the process with SIGBUS
}

}  // namespace

void Segment::install_truncation_guard() {
    if (g_guard_installed.exchange(true)) return;
    struct sigaction sa {};
    sa.sa_sigaction = on_sigbus;
    sa.sa_flags = SA_SIGINFO;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGBUS, &sa, &g_previous_sigbus);
}

bool Segment::truncated() const noexcept {
    return guard_slot_ >= 0 && g_guard[guard_slot_].hit.load(std::memory_order_acquire);
}

Result<std::unique_ptr<Segment>> Segment::create(std::string_view name, const Schema& schema) {
    using R = Result<std::unique_ptr<Segment>>;
    if (!valid_name(name)) {
        return R::fail("telemetry segment name '" + std::string(name) +
                       "' is invalid: use 1..31 characters of [A-Za-z0-9_.-]");
    }
    if (auto err = schema.validate()) return R::fail(*err);

    // Plan the layout: header, descriptor tables, then one 64-aligned ring per channel.
    const auto& chans = schema.channels();
    std::size_t nfields = 0;
    for (const auto& c : chans) nfields += c.fields.size();
    const std::uint64_t cdo = sizeof(SegmentHeader);
    const std::uint64_t fdo = cdo + sizeof(ChannelDesc) * chans.size();
    const std::uint64_t header_bytes = round_up(fdo + sizeof(FieldDesc) * nfields, kLine);
    std::vector<std::uint64_t> ring_offset(chans.size());
    std::uint64_t total = header_bytes;
    for (std::size_t i = 0; i < chans.size(); ++i) {
        ring_offset[i] = total;
        total += round_up(sizeof(RingControl) + std::uint64_t{chans[i].capacity} *
                                                   slot_stride(chans[i].effective_sample_bytes()),
                          kLine);
    }

    const std::string shm = segment_shm_name(name), path = segment_path(name);
    int fd = shm_open(shm.c_str(), O_RDWR | O_CREAT | O_EXCL, 0640);
    if (fd < 0 && errno == EEXIST) {
        const pid_t owner = existing_writer(shm);
        if (pid_alive(owner)) {
            return R::fail("telemetry segment " + path + " is in use by running writer pid " +
                           std::to_string(owner) + ": stop it or choose another segment name");
        }
        shm_unlink(shm.c_str());  // stale: its writer crashed (or it is not a valid segment at all)
        fd = shm_open(shm.c_str(), O_RDWR | O_CREAT | O_EXCL, 0640);
    }
    if (fd < 0) {
        const int e = errno;
        return R::fail("cannot create telemetry segment " + path + ": " + errno_text(e) +
                       (e == EACCES ? " (check permissions of /dev/shm)" : ""));
    }
    const auto fail_unlink = [&](const std::string& what) {
        const int e = errno;
        close(fd);
        shm_unlink(shm.c_str());
        return R::fail("cannot " + what + " telemetry segment " + path + " (" + std::to_string(total) +
                       " bytes): " + errno_text(e) + (e == ENOSPC || e == ENOMEM ? " (is /dev/shm full?)" : ""));
    };
    if (fchmod(fd, 0640) != 0) return fail_unlink("set mode 0640 on");  // shm_open's mode is masked by umask
    if (ftruncate(fd, static_cast<off_t>(total)) != 0) return fail_unlink("size");
    void* map = mmap(nullptr, total, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_POPULATE, fd, 0);
    if (map == MAP_FAILED) return fail_unlink("map");
    struct stat st {};
    fstat(fd, &st);
    close(fd);

    std::unique_ptr<Segment> seg(new Segment());
    seg->name_ = std::string(name);
    seg->path_ = path;
    seg->schema_ = schema;
    seg->base_ = static_cast<std::byte*>(map);
    seg->bytes_ = total;
    seg->dev_ = st.st_dev;
    seg->ino_ = st.st_ino;
    seg->taken_.assign(chans.size(), false);
    seg->guard_slot_ = guard_register(map, total);
    // Touch every page now (tmpfs allocates on first write) so the hot path never page-faults.
    std::memset(map, 0, total);

    auto* h = reinterpret_cast<SegmentHeader*>(seg->base_);
    h->version = kVersion;
    h->header_bytes = static_cast<std::uint32_t>(header_bytes);
    h->total_bytes = total;
    h->channel_count = static_cast<std::uint32_t>(chans.size());
    h->field_count = static_cast<std::uint32_t>(nfields);
    h->channel_desc_offset = static_cast<std::uint32_t>(cdo);
    h->channel_desc_bytes = sizeof(ChannelDesc);
    h->field_desc_offset = static_cast<std::uint32_t>(fdo);
    h->field_desc_bytes = sizeof(FieldDesc);
    h->writer_pid = getpid();
    h->state = static_cast<std::uint32_t>(State::live);
    timespec now{};
    clock_gettime(CLOCK_REALTIME, &now);
    h->created_unix_ns = static_cast<std::uint64_t>(now.tv_sec) * 1'000'000'000ull + static_cast<std::uint64_t>(now.tv_nsec);
    copy_name(h->name, sizeof h->name, seg->name_);

    auto* cd = reinterpret_cast<ChannelDesc*>(seg->base_ + cdo);
    auto* fd_table = reinterpret_cast<FieldDesc*>(seg->base_ + fdo);
    std::uint32_t field_index = 0;
    for (std::size_t i = 0; i < chans.size(); ++i) {
        const ChannelSpec& c = chans[i];
        copy_name(cd[i].name, sizeof cd[i].name, c.name);
        cd[i].sample_bytes = c.effective_sample_bytes();
        cd[i].slot_stride = slot_stride(cd[i].sample_bytes);
        cd[i].capacity = c.capacity;
        cd[i].first_field = field_index;
        cd[i].field_count = static_cast<std::uint32_t>(c.fields.size());
        cd[i].rate_hz = c.rate_hz;
        cd[i].ring_offset = ring_offset[i];
        cd[i].ring_bytes = sizeof(RingControl) + std::uint64_t{c.capacity} * cd[i].slot_stride;
        for (const FieldSpec& f : c.fields) {
            FieldDesc& d = fd_table[field_index++];
            copy_name(d.name, sizeof d.name, f.name);
            copy_name(d.unit, sizeof d.unit, f.unit);
            d.offset = f.offset;
            d.type = static_cast<std::uint8_t>(f.type);
        }
    }
    // Last: a reader that sees the magic (acquire) sees everything above.
    __atomic_store_n(&h->magic, kMagic, __ATOMIC_RELEASE);
    return R::ok(std::move(seg));
}

Result<ChannelWriter> Segment::writer(std::string_view channel) {
    const auto& chans = schema_.channels();
    for (std::size_t i = 0; i < chans.size(); ++i) {
        if (chans[i].name != channel) continue;
        if (taken_[i]) {
            return Result<ChannelWriter>::fail("telemetry channel '" + std::string(channel) + "' of segment " +
                                               path_ + " already has its writer (one writer per channel)");
        }
        taken_[i] = true;
        const auto* cd = reinterpret_cast<const ChannelDesc*>(base_ + sizeof(SegmentHeader)) + i;
        ChannelWriter w;
        w.control_ = reinterpret_cast<RingControl*>(base_ + cd->ring_offset);
        w.slots_ = base_ + cd->ring_offset + sizeof(RingControl);
        w.mask_ = cd->capacity - 1;
        w.stride_ = cd->slot_stride;
        w.sample_bytes_ = cd->sample_bytes;
        return Result<ChannelWriter>::ok(std::move(w));
    }
    return Result<ChannelWriter>::fail("segment " + path_ + " has no telemetry channel '" + std::string(channel) + "'");
}

Segment::~Segment() {
    if (base_ == nullptr) return;
    auto* h = reinterpret_cast<SegmentHeader*>(base_);
    store_release(&h->state, static_cast<std::uint32_t>(State::closed));
    // Unlink only if the path still names our file (a later writer may have replaced it).
    const std::string shm = segment_shm_name(name_);
    const int fd = shm_open(shm.c_str(), O_RDONLY | O_NONBLOCK, 0);
    if (fd >= 0) {
        struct stat st {};
        const bool ours = fstat(fd, &st) == 0 && st.st_dev == dev_ && st.st_ino == ino_;
        close(fd);
        if (ours) shm_unlink(shm.c_str());
    }
    if (guard_slot_ >= 0) {
        g_guard[guard_slot_].bytes.store(0, std::memory_order_release);
        g_guard[guard_slot_].base.store(0, std::memory_order_release);
    }
    munmap(base_, bytes_);
}

}  // namespace teleop::ipc
