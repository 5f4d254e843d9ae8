// bench-falcon: CPU cost of the Falcon driver's 1 kHz tick (decode, forward kinematics,
// Jacobian, force → commands, encode) against a replay device that hands back prepared replies
// of a moving grip, so only the driver's own work is timed. Prints key: value lines; each figure
// is the median of several runs; baselines in the same runs: the bare codec (encode + decode),
// the kinematics alone done the one-shot way, and libnifalcon's Stamper kinematics (its FK from
// the previous solution + getForces) on the same replies, when build/peer/libfalcon_peer.so is
// there (tools/bench-falcon/peer/build-peer.sh).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <vector>

#include "drivers/falcon/falcon_driver.hpp"
#include "drivers/falcon/fk_tracker.hpp"
#include "drivers/falcon_emu/falcon_emulator.hpp"
#include "drivers/usb/emulated_device.hpp"
#include "tools/bench-falcon/peer.hpp"
#include "rt/version.hpp"

using namespace teleop;
using namespace teleop::falcon;

namespace {

double cpu_ns() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) * 1e9 + static_cast<double>(ts.tv_nsec);
}

// A grip moving on a 30 mm circle at 1 Hz with a 20 mm z swing (≈0.2 m/s): the true points,
// their exact arm angles and the replies (encoders rounded to counts).
struct Trajectory {
    std::vector<Vec3> points, theta;
    std::vector<Frame> frames;
};

Trajectory trajectory(int n, double speed_scale) {
    const Geometry g;
    Trajectory out;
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
        out.points.push_back(p);
        out.theta.push_back(th);
        out.frames.push_back(f);
    }
    return out;
}

Vec3 bench_force(int i) { return Vec3(0.5 * std::sin(i * 1e-3), 1.0, -0.5); }

Vec3 encoder_theta(const Frame& f) {
    Reply r;
    decode_reply(f.data(), r);
    return Vec3(encoder_to_theta(r.encoder[0]), encoder_to_theta(r.encoder[1]), encoder_to_theta(r.encoder[2]));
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
        drv.set_force(bench_force(i));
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

// libnifalcon's kinematics per tick on the same replies and forces: getPosition + getForces.
double run_peer(bench_falcon::Peer& peer, const std::vector<Frame>& frames, int ticks) {
    peer.restart();
    int cmd[3];
    double pos[3];
    auto one = [&](int i) {
        Reply r;
        decode_reply(frames[static_cast<std::size_t>(i) % frames.size()].data(), r);
        const int enc[3] = {r.encoder[0], r.encoder[1], r.encoder[2]};
        const Vec3 F = bench_force(i);
        const double f[3] = {F.x(), F.y(), F.z()};
        peer.tick(enc, f, cmd, pos);
    };
    for (int i = 0; i < 200; ++i) one(i);
    const double t0 = cpu_ns();
    for (int i = 0; i < ticks; ++i) one(i);
    return (cpu_ns() - t0) / ticks;
}

// Kinematics alone (no I/O), on the same replies: the tracker (the free step from the kept
// solution, Newton on the legs' tori, J⁻¹ reused by the force map), the same without the force
// map (FK alone), the force map alone (on the tracker's J⁻¹ of each reply, solved beforehand),
// and one-shot (Newton from the previous position, then the force map inverting J again).
enum class Kin { tracker, fk_only, force_map_only, oneshot };

double run_kinematics(const Trajectory& tr, int ticks, Kin kind) {
    const Geometry g;
    const FkConfig cfg;
    const ForceMapConfig fm;
    std::vector<Vec3> theta;
    for (const Frame& f : tr.frames) theta.push_back(encoder_theta(f));
    FkTracker fk(g, cfg);
    fk.reset(Vec3(0, 0, 0.11));
    Vec3 p(0, 0, 0.11);
    MotorCommands m;
    volatile int sink = 0;
    std::vector<Mat3> inverses;
    if (kind == Kin::force_map_only)
        for (const Vec3& th : theta) {
            fk.update(th);
            inverses.push_back(fk.jacobian_inverse());
        }
    const double t0 = cpu_ns();
    for (int i = 0; i < ticks; ++i) {
        const std::size_t k = static_cast<std::size_t>(i) % theta.size();
        const Vec3& th = theta[k];
        if (kind == Kin::tracker) {
            fk.update(th);
            force_to_commands_from_inverse(fk.jacobian_inverse(), bench_force(i), fm, m);
        } else if (kind == Kin::fk_only) {
            sink = sink + fk.update(th).iterations;
        } else if (kind == Kin::force_map_only) {
            force_to_commands_from_inverse(inverses[k], bench_force(i), fm, m);
        } else {
            Mat3 J;
            forward_kinematics(g, th, p, p, cfg, &J);
            force_to_commands(J, bench_force(i), fm, m);
        }
        sink = sink + m.motor[0];
    }
    return (cpu_ns() - t0) / ticks;
}

// Worst ‖FK(IK(p)) − p‖ along the trajectory, the tracker following it tick by tick on the exact
// (unquantised) arm angles: the FK's own error, apart from the encoders' resolution.
double fk_roundtrip_error(const Trajectory& tr) {
    FkTracker fk(Geometry{}, FkConfig{});
    fk.reset(Vec3(0, 0, 0.11));
    double worst = 0;
    for (std::size_t k = 0; k < tr.points.size(); ++k) {
        if (!fk.update(tr.theta[k]).converged) return INFINITY;
        worst = std::max(worst, (fk.position() - tr.points[k]).norm());
    }
    return worst;
}

// Worst distance from the true point through the encoders' rounding: ours and libnifalcon's.
double encoder_error(const Trajectory& tr, bench_falcon::Peer* peer) {
    FkTracker fk(Geometry{}, FkConfig{});
    fk.reset(Vec3(0, 0, 0.11));
    if (peer != nullptr) peer->restart();
    double worst = 0;
    for (std::size_t k = 0; k < tr.points.size(); ++k) {
        Vec3 p;
        if (peer != nullptr) {
            Reply r;
            decode_reply(tr.frames[k].data(), r);
            const int enc[3] = {r.encoder[0], r.encoder[1], r.encoder[2]};
            const double f[3] = {0, 0, 0};
            int cmd[3];
            double pos[3];
            peer->tick(enc, f, cmd, pos);
            p = Vec3(pos[0], pos[1], pos[2]);
        } else {
            fk.update(encoder_theta(tr.frames[k]));
            p = fk.position();
        }
        if (k >= 200) worst = std::max(worst, (p - tr.points[k]).norm());  // after both settle
    }
    return worst;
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
    const Trajectory normal = trajectory(4000, 1.0);
    const Trajectory fast = trajectory(4000, 5.0);  // ≈1 m/s: a flick of the wrist
    bench_falcon::Peer peer;
    std::vector<double> tick_ns, codec_ns, fast_ns, lock_ns, peer_ns, over_peer, kin_ns, oneshot_ns, fk_ns, map_ns;
    std::vector<int> iters, fast_iters;
    for (int r = 0; r < runs; ++r) {
        TickResult a = run_driver(normal.frames, ticks);
        tick_ns.push_back(a.ns_per_tick);
        iters.insert(iters.end(), a.iterations.begin(), a.iterations.end());
        if (peer.available()) {
            peer_ns.push_back(run_peer(peer, normal.frames, ticks));
            over_peer.push_back(a.ns_per_tick / peer_ns.back());
        }
        kin_ns.push_back(run_kinematics(normal, ticks, Kin::tracker));
        fk_ns.push_back(run_kinematics(normal, ticks, Kin::fk_only));
        map_ns.push_back(run_kinematics(normal, ticks, Kin::force_map_only));
        oneshot_ns.push_back(run_kinematics(normal, ticks, Kin::oneshot));
        TickResult b = run_driver(fast.frames, ticks);
        fast_ns.push_back(b.ns_per_tick);
        fast_iters.insert(fast_iters.end(), b.iterations.begin(), b.iterations.end());
        codec_ns.push_back(run_codec(normal.frames, ticks));
        lock_ns.push_back(run_lockstep(5000));
    }
    const double tick = median(tick_ns), codec = median(codec_ns);
    std::printf("falcon_tick_cpu_ns: %.0f\n", tick);
    std::printf("falcon_fk_roundtrip_err_m: %.2g\n", std::max(fk_roundtrip_error(normal), fk_roundtrip_error(fast)));
    std::printf("falcon_fk_iterations_p99: %d\n", percentile(iters, 0.99));
    std::printf("falcon_fk_iterations_max: %d\n", percentile(iters, 1.0));
    std::printf("falcon_kinematics_cpu_ns: %.0f\n", median(kin_ns));
    std::printf("falcon_fk_cpu_ns: %.0f\n", median(fk_ns));
    std::printf("falcon_force_map_cpu_ns: %.0f\n", median(map_ns));
    std::printf("falcon_kinematics_oneshot_cpu_ns: %.0f\n", median(oneshot_ns));
    std::printf("falcon_fk_err_vs_truth_m: %.2g\n", encoder_error(normal, nullptr));
    if (peer.available()) {
        std::printf("falcon_peer_available: 1\n");
        std::printf("falcon_peer_kinematics_cpu_ns: %.0f\n", median(peer_ns));
        std::printf("falcon_tick_over_peer: %.3f\n", median(over_peer));
        std::printf("falcon_peer_fk_err_vs_truth_m: %.2g\n", encoder_error(normal, &peer));
    } else {
        std::printf("falcon_peer_available: 0\n");
        std::fprintf(stderr, "bench-falcon: no libnifalcon peer: %s\n", peer.why_not().c_str());
    }
    std::printf("falcon_codec_cpu_ns: %.0f\n", codec);
    std::printf("falcon_tick_over_codec: %.1f\n", tick / codec);
    std::printf("falcon_tick_fast_cpu_ns: %.0f\n", median(fast_ns));
    std::printf("falcon_fk_iterations_fast_p99: %d\n", percentile(fast_iters, 0.99));
    std::printf("falcon_lockstep_tick_cpu_ns: %.0f\n", median(lock_ns));
    return 0;
}
