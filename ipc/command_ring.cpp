#include "ipc/command_ring.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include "ipc/telemetry_layout.hpp"
#include "ipc/telemetry_schema.hpp"

namespace teleop::ipc {

using namespace command;
using layout::load_acquire;
using layout::store_release;

std::string command_segment_path(std::string_view name) { return "/dev/shm/teleopcmd-" + std::string(name); }
std::string command_shm_name(std::string_view name) { return "/teleopcmd-" + std::string(name); }

const char* kind_name(Kind k) noexcept {
    switch (k) {
        case Kind::precontact: return "precontact";
        case Kind::mapping: return "mapping";
        case Kind::kp: return "kp";
        case Kind::object: return "object";
        case Kind::stop: return "stop";
        case Kind::status: return "status";
        case Kind::none: break;
    }
    return "?";
}

const char* reason_text(Reason r) noexcept {
    switch (r) {
        case Reason::accepted: return "accepted";
        case Reason::malformed: return "refused: malformed record (torn or garbage)";
        case Reason::unknown_kind: return "refused: unknown command";
        case Reason::out_of_range: return "refused: out of range";
        case Reason::wrong_state: return "refused: wrong state";
        case Reason::not_this_box: return "refused: not this box";
        case Reason::no_world: return "refused: no emulated world";
        case Reason::unknown_object: return "refused: unknown object";
    }
    return "refused: unknown reason";
}

std::uint32_t record_check(const CommandRecord& r) noexcept {
    CommandRecord c = r;
    c.check = 0;
    unsigned char bytes[sizeof c];
    std::memcpy(bytes, &c, sizeof c);
    std::uint32_t h = 2166136261u;
    for (unsigned char b : bytes) h = (h ^ b) * 16777619u;
    return h;
}

namespace {

std::uint64_t* head_word(std::byte* base) { return reinterpret_cast<std::uint64_t*>(base + kHeadOffset); }
std::uint64_t* tail_word(std::byte* base) { return reinterpret_cast<std::uint64_t*>(base + kTailOffset); }
CommandRecord* slot(std::byte* base, std::uint64_t n) {
    return reinterpret_cast<CommandRecord*>(base + kRecordsOffset) + (n & (kCapacity - 1));
}
CommandHeader* header(std::byte* base) { return reinterpret_cast<CommandHeader*>(base); }
std::int32_t load_pid(const std::int32_t* p) { return __atomic_load_n(p, __ATOMIC_ACQUIRE); }

bool pid_alive(pid_t pid) { return pid > 0 && (kill(pid, 0) == 0 || errno == EPERM); }

pid_t existing_owner(const std::string& shm) {
    const int fd = shm_open(shm.c_str(), O_RDONLY, 0);
    if (fd < 0) return 0;
    CommandHeader h{};
    const bool ok = pread(fd, &h, sizeof h, 0) == static_cast<ssize_t>(sizeof h) && h.magic == kMagic;
    close(fd);
    return ok ? h.owner_pid : 0;
}

}  // namespace

Result<std::unique_ptr<CommandRing>> CommandRing::create(std::string_view name) {
    using R = Result<std::unique_ptr<CommandRing>>;
    if (!valid_name(name)) {
        return R::fail("command segment name '" + std::string(name) + "' is invalid: use 1..31 characters of [A-Za-z0-9_.-]");
    }
    const std::string shm = command_shm_name(name), path = command_segment_path(name);
    int fd = shm_open(shm.c_str(), O_RDWR | O_CREAT | O_EXCL, kCommandSegmentMode);
    if (fd < 0 && errno == EEXIST) {
        const pid_t owner = existing_owner(shm);
        if (pid_alive(owner)) {
            return R::fail("command segment " + path + " is in use by running teleopd pid " + std::to_string(owner) +
                           ": stop it or choose another telemetry name");
        }
        shm_unlink(shm.c_str());  // stale: its teleopd crashed
        fd = shm_open(shm.c_str(), O_RDWR | O_CREAT | O_EXCL, kCommandSegmentMode);
    }
    if (fd < 0) return R::fail("cannot create command segment " + path + ": " + std::strerror(errno));
    const auto fail_unlink = [&](const char* what) {
        const int e = errno;
        close(fd);
        shm_unlink(shm.c_str());
        return R::fail(std::string("cannot ") + what + " command segment " + path + ": " + std::strerror(e));
    };
    if (fchmod(fd, kCommandSegmentMode) != 0) return fail_unlink("set mode 0660 on");  // umask masks shm_open's
    if (ftruncate(fd, static_cast<off_t>(kSegmentBytes)) != 0) return fail_unlink("size");
    void* map = mmap(nullptr, kSegmentBytes, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_POPULATE, fd, 0);
    if (map == MAP_FAILED) return fail_unlink("map");
    struct stat st {};
    fstat(fd, &st);
    close(fd);  // writers lock their own open file description, never ours

    std::unique_ptr<CommandRing> ring(new CommandRing());
    ring->name_ = std::string(name);
    ring->path_ = path;
    ring->base_ = static_cast<std::byte*>(map);
    ring->dev_ = st.st_dev;
    ring->ino_ = st.st_ino;
    std::memset(map, 0, kSegmentBytes);  // prefault: the loop's polls never page-fault
    CommandHeader* h = header(ring->base_);
    h->version = kVersion;
    h->record_bytes = sizeof(CommandRecord);
    h->capacity = kCapacity;
    h->owner_pid = getpid();
    timespec now{};
    clock_gettime(CLOCK_REALTIME, &now);
    h->created_unix_ns = static_cast<std::uint64_t>(now.tv_sec) * 1'000'000'000ull + static_cast<std::uint64_t>(now.tv_nsec);
    std::memcpy(h->name, name.data(), name.size());
    __atomic_store_n(&h->magic, kMagic, __ATOMIC_RELEASE);
    return R::ok(std::move(ring));
}

CommandRing::~CommandRing() {
    if (base_ == nullptr) return;
    const std::string shm = command_shm_name(name_);
    const int fd = shm_open(shm.c_str(), O_RDONLY, 0);
    if (fd >= 0) {
        struct stat st {};
        const bool ours = fstat(fd, &st) == 0 && st.st_dev == dev_ && st.st_ino == ino_;
        close(fd);
        if (ours) shm_unlink(shm.c_str());
    }
    munmap(base_, kSegmentBytes);
}

// The consumer half of the SPSC protocol (ipc/spsc_ring.hpp, "Memory ordering"): head is loaded
// with acquire, so the record the writer stored before its release of head is complete here;
// tail is stored with release after the copy, so the writer reuses the slot only after it.
CommandRing::Poll CommandRing::poll(CommandRecord& out) noexcept {
    const std::uint64_t head = load_acquire(head_word(base_));
    if (head == tail_) return Poll::empty;
    const std::uint64_t expected = tail_ + 1;
    if (head - tail_ > kCapacity) {  // a head no writer following the protocol stores: drop it all
        ++malformed_;
        tail_ = head;
        store_release(tail_word(base_), tail_);
        out = CommandRecord{};
        out.seq = expected;
        return Poll::malformed;
    }
    std::memcpy(&out, slot(base_, tail_), sizeof out);
    tail_ = expected;
    store_release(tail_word(base_), tail_);
    // An object name without its NUL is refused, not cut: the writer never publishes one (submit
    // cuts at 31 bytes), and terminating it here would hand the handler a record other than the
    // one its check word covers (fuzz_command's regression_unterminated_object.bin).
    if (out.seq != expected || out.check != record_check(out) || out.object[kObjectNameBytes - 1] != '\0') {
        ++malformed_;
        out = CommandRecord{};
        out.seq = expected;
        return Poll::malformed;
    }
    return Poll::record;
}

CommandWriter& CommandWriter::operator=(CommandWriter&& other) noexcept {
    if (this == &other) return *this;
    release();
    path_ = std::move(other.path_);
    base_ = other.base_;
    fd_ = other.fd_;
    owner_pid_ = other.owner_pid_;
    other.base_ = nullptr;
    other.fd_ = -1;
    return *this;
}

CommandWriter::~CommandWriter() { release(); }

void CommandWriter::release() noexcept {
    if (base_ != nullptr) munmap(base_, kSegmentBytes);
    if (fd_ >= 0) close(fd_);  // closing the last descriptor of our open file drops the flock
    base_ = nullptr;
    fd_ = -1;
}

Result<CommandWriter> CommandWriter::open(std::string_view name, OpenError* why) {
    using R = Result<CommandWriter>;
    OpenError ignored;
    OpenError& kind = why != nullptr ? *why : ignored;
    kind = OpenError::layout;
    const std::string path = command_segment_path(name);
    if (!valid_name(name)) return R::fail("segment name '" + std::string(name) + "' is invalid: 1..31 characters of [A-Za-z0-9_.-]");
    CommandWriter w;
    w.path_ = path;
    w.fd_ = shm_open(command_shm_name(name).c_str(), O_RDWR, 0);
    if (w.fd_ < 0) {
        const int e = errno;
        kind = e == ENOENT ? OpenError::missing : OpenError::system;
        if (e == ENOENT) return R::fail("no command segment " + path + ": is a teleopd with telemetry name '" + std::string(name) + "' running?");
        if (e == EACCES) return R::fail("cannot open command segment " + path + " for writing: permission denied (mode 0660: only teleopd's user and the members of its group, teleop on the rig, may send commands)");
        return R::fail("cannot open command segment " + path + ": " + std::strerror(e));
    }
    struct stat st {};
    if (fstat(w.fd_, &st) != 0 || st.st_size < static_cast<off_t>(sizeof(CommandHeader))) {
        return R::fail("command segment " + path + " is truncated (" + std::to_string(st.st_size) + " bytes)");
    }
    CommandHeader h{};
    if (pread(w.fd_, &h, sizeof h, 0) != static_cast<ssize_t>(sizeof h) || h.magic != kMagic) {
        return R::fail("command segment " + path + " is not a teleop command segment (bad magic)");
    }
    if (h.version != kVersion) {
        return R::fail("command segment " + path + " has layout version " + std::to_string(h.version) + ", this tool speaks version " +
                       std::to_string(kVersion) + ": use the teleop-ctl built with that teleopd");
    }
    if (h.record_bytes != sizeof(CommandRecord) || h.capacity != kCapacity ||
        st.st_size != static_cast<off_t>(kSegmentBytes)) {
        return R::fail("command segment " + path + " has an inconsistent layout (record " + std::to_string(h.record_bytes) +
                       " bytes, capacity " + std::to_string(h.capacity) + ", file " + std::to_string(st.st_size) + " bytes)");
    }
    if (!pid_alive(h.owner_pid)) {
        kind = OpenError::stale;
        return R::fail("command segment " + path + " is stale: its teleopd (pid " + std::to_string(h.owner_pid) + ") is not running");
    }
    w.owner_pid_ = h.owner_pid;
    void* map = mmap(nullptr, kSegmentBytes, PROT_READ | PROT_WRITE, MAP_SHARED, w.fd_, 0);
    kind = OpenError::system;
    if (map == MAP_FAILED) return R::fail("cannot map command segment " + path + ": " + std::strerror(errno));
    w.base_ = static_cast<std::byte*>(map);
    if (flock(w.fd_, LOCK_EX | LOCK_NB) != 0) {
        const int e = errno;
        if (e == EWOULDBLOCK) {
            kind = OpenError::busy;
            const std::int32_t holder = load_pid(&header(w.base_)->client_pid);
            return R::fail("the command channel " + path + " is held by another writer (pid " + std::to_string(holder) +
                           "): one writer at a time");
        }
        return R::fail("cannot lock command segment " + path + ": " + std::strerror(e));
    }
    __atomic_store_n(&header(w.base_)->client_pid, static_cast<std::int32_t>(getpid()), __ATOMIC_RELEASE);
    kind = OpenError::none;
    return R::ok(std::move(w));
}

std::uint32_t CommandWriter::pending() const noexcept {
    const std::uint64_t t = load_acquire(tail_word(base_));
    return static_cast<std::uint32_t>(load_acquire(head_word(base_)) - t);
}

// The producer half: tail with acquire (the loop's copy of the slot is done), the record with
// plain stores, then head with release.
Result<std::uint64_t> CommandWriter::submit(Kind kind, double value, std::string_view object) {
    using R = Result<std::uint64_t>;
    std::uint64_t* head = head_word(base_);
    const std::uint64_t h = load_acquire(head);  // another writer may have written before us
    const std::uint64_t t = load_acquire(tail_word(base_));
    if (h - t >= kCapacity) {
        return R::fail("the command ring " + path_ + " is full (" + std::to_string(h - t) +
                       " commands not yet taken): is teleopd's control loop running?");
    }
    CommandRecord r{};
    r.seq = h + 1;
    r.kind = static_cast<std::uint32_t>(kind);
    r.value = value;
    if (!object.empty()) std::memcpy(r.object, object.data(), object.size() < kObjectNameBytes ? object.size() : kObjectNameBytes - 1);
    r.check = record_check(r);
    std::memcpy(slot(base_, h), &r, sizeof r);
    store_release(head, h + 1);
    return R::ok(r.seq);
}

}  // namespace teleop::ipc
