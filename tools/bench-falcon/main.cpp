// bench-falcon: CPU cost of the Falcon driver's 1 kHz tick (decode, forward kinematics,
// Jacobian, force → commands, encode) against a replay device that hands back prepared replies
// of a moving grip, so only the driver's own work is timed. Prints key: value lines; each figure
// is the median of several runs; the baseline is the bare codec (encode + decode) in the same run.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <vector>

#include "drivers/falcon/falcon_driver.hpp"
#include "drivers/falcon_emu/falcon_emulator.hpp"
#include "drivers/usb/emulated_device.hpp"
#include "rt/version.hpp"

using namespace teleop;
using namespace teleop::falcon;

namespace {

double cpu_ns() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) * 1e9 + static_cast<double>(ts.tv_nsec);
}

// Replies of a grip moving on a 30 mm circle at 1 Hz with a 20 mm z swing (≈0.2 m/s).
std::vector<Frame> trajectory(int n, double speed_scale) {
    const Geometry g;
    std::vector<Frame> out;
    for (int k = 0; k < n; ++k) {
        const double t = k * 1e-3 * speed_scale;
        const Vec3 p(0.03 * std::cos(2 * kPi * t), 0.03 * std::sin(2 * kPi * t), 0.12 + 0.02 * std::sin(2 * kPi * 0.5 * t));
        Vec3 th;
        arm_angles(g, p, th);
        Reply r;
        for (int i = 0; i < 3; ++i) r.encoder[static_cast<std::size_t>(i)] = static_cast<std::int16_t>(std::lround(theta_to_counts(th[i])));
        r.homed = kAllHomed;
        Frame f;
        encode_reply(r, f);
        out.push_back(f);
    }
    return out;
}

class ReplayDevice final : public usb::Device {
public:
    explicit ReplayDevice(const std::vector<Frame>& frames) : frames_(frames) {}
    rt::Nanos now() const noexcept override { return t_; }
    usb::Status control_out(std::uint8_t, std::uint8_t, std::uint16_t, std::uint16_t, rt::Nanos) noexcept override {
        return usb::Status::ok;
    }
    usb::Status bulk_out(std::uint8_t, const std::uint8_t*, std::size_t n, std::size_t& sent, rt::Nanos) noexcept override {
        sent = n;
        pending_ = true;
        return usb::Status::ok;
    }
    usb::Status bulk_in(std::uint8_t, std::uint8_t* d, std::size_t cap, std::size_t& got, rt::Nanos) noexcept override {
        got = 0;
        if (cap < 18) return usb::Status::invalid_argument;
        d[0] = 0x01;
        d[1] = 0x60;
        got = 2;
        if (pending_) {
            std::memcpy(d + 2, frames_[next_ % frames_.size()].data(), kFrameSize);
            ++next_;
            got += kFrameSize;
            pending_ = false;
        }
        t_ += 1000;
        return usb::Status::ok;
    }
    bool connected() const noexcept override { return true; }
    const char* last_error() const noexcept override { return ""; }

private:
    const std::vector<Frame>& frames_;
    std::size_t next_ = 0;
    bool pending_ = false;
    rt::Nanos t_ = 0;
};

class ReplayOpener final : public usb::Opener {
public:
    explicit ReplayOpener(const std::vector<Frame>& f) : frames_(f) {}
    std::unique_ptr<usb::Device> open(std::string&) override { return std::make_unique<ReplayDevice>(frames_); }

private:
    const std::vector<Frame>& frames_;
};

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

int percentile(std::vector<int> v, double q) {
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

struct TickResult {
    double ns_per_tick;
    std::vector<int> iterations;
};

TickResult run_driver(const std::vector<Frame>& frames, int ticks) {
    ReplayOpener opener(frames);
    FalconDriver drv(opener, FalconConfig{});
    if (!drv.start().empty()) {
        std::fprintf(stderr, "bench-falcon: driver start failed\n");
        std::exit(1);
    }
    TickResult r;
    r.iterations.reserve(static_cast<std::size_t>(ticks));
    rt::Nanos now = 0;
    for (int i = 0; i < 200; ++i) drv.step(now += rt::kMillisecond);  // warm FK and caches
    const double t0 = cpu_ns();
    for (int i = 0; i < ticks; ++i) {
        drv.set_force(Vec3(0.5 * std::sin(i * 1e-3), 1.0, -0.5));
        drv.step(now += rt::kMillisecond);
        r.iterations.push_back(drv.sample().fk_iterations);
    }
    r.ns_per_tick = (cpu_ns() - t0) / ticks;
    if (drv.counters().missed_replies != 0 || drv.counters().fk_failures != 0) {
        std::fprintf(stderr, "bench-falcon: replay lost replies or FK failed\n");
        std::exit(1);
    }
    return r;
}

double run_codec(const std::vector<Frame>& frames, int ticks) {
    volatile int sink = 0;
    const double t0 = cpu_ns();
    for (int i = 0; i < ticks; ++i) {
        Command c;
        c.motor = {static_cast<std::int16_t>(i), 2, 3};
        Frame f;
        encode_command(c, f);
        Reply r;
        decode_reply(frames[static_cast<std::size_t>(i) % frames.size()].data(), r);
        sink = sink + f[3] + r.encoder[0];
    }
    return (cpu_ns() - t0) / ticks;
}

double run_lockstep(int ticks) {
    falcon_emu::EmulatorConfig ec;
    ec.firmware_loaded = true;
    falcon_emu::FalconEmulator emu(ec);
    usb::EmulatedOpener opener(emu);
    FalconDriver drv(opener, FalconConfig{});
    if (!drv.start().empty()) std::exit(1);
    rt::Nanos t = (emu.now() / rt::kMillisecond + 1) * rt::kMillisecond;
    const double t0 = cpu_ns();
    for (int i = 0; i < ticks; ++i) {
        emu.set_hand_reference(Vec3(0.02 * std::sin(i * 6e-3), 0, 0.11));
        emu.step(t);
        drv.step(t);
        t += rt::kMillisecond;
    }
    return (cpu_ns() - t0) / ticks;
}

}  // namespace

int main(int argc, char** argv) {
    if (teleop::answered_help_or_version(argc, argv, "bench-falcon", "usage: bench-falcon\n  the Falcon I/O tick's cost and the kinematics' iterations, as key: value lines (docs/falcon.md)\n")) return 0;
    const int ticks = 20000, runs = 7;
    const auto normal = trajectory(4000, 1.0);
    const auto fast = trajectory(4000, 5.0);  // ≈1 m/s: a flick of the wrist
    std::vector<double> tick_ns, codec_ns, fast_ns, lock_ns;
    std::vector<int> iters, fast_iters;
    for (int r = 0; r < runs; ++r) {
        TickResult a = run_driver(normal, ticks);
        tick_ns.push_back(a.ns_per_tick);
        iters.insert(iters.end(), a.iterations.begin(), a.iterations.end());
        TickResult b = run_driver(fast, ticks);
        fast_ns.push_back(b.ns_per_tick);
        fast_iters.insert(fast_iters.end(), b.iterations.begin(), b.iterations.end());
        codec_ns.push_back(run_codec(normal, ticks));
        lock_ns.push_back(run_lockstep(5000));
    }
    const double tick = median(tick_ns), codec = median(codec_ns);
    std::printf("falcon_tick_cpu_ns: %.0f\n", tick);
    std::printf("falcon_fk_iterations_p99: %d\n", percentile(iters, 0.99));
    std::printf("falcon_fk_iterations_max: %d\n", percentile(iters, 1.0));
    std::printf("falcon_codec_cpu_ns: %.0f\n", codec);
    std::printf("falcon_tick_over_codec: %.1f\n", tick / codec);
    std::printf("falcon_tick_fast_cpu_ns: %.0f\n", median(fast_ns));
    std::printf("falcon_fk_iterations_fast_p99: %d\n", percentile(fast_iters, 0.99));
    std::printf("falcon_lockstep_tick_cpu_ns: %.0f\n", median(lock_ns));
    return 0;
}
