// The product's real control steps (the master's link loop, the slave's link loop, the slave's
// estimator loop) in the lockstep rig, each wrapped to be timed and to count the heap allocations
// made inside it. For bench-control's control_tick_ns and test_sys_noalloc: what they measure is
// exactly what teleopd runs, with its rings and the in-memory link, not a copy of the wiring.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <string>

#include "rt/lockstep_runner.hpp"
#include "rt/world/lockstep_rig.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/objects_file.hpp"

namespace sys_test {

using namespace teleop;

class ControlSteps {
public:
    // The loops timed, by the names the apps give them (rt/app/master_app.cpp, slave_app.cpp).
    static constexpr std::array<const char*, 3> kNames{"master-link", "slave-link", "estimator"};

    struct Timed final : rt::Step {
        rt::Step* inner = nullptr;
        double ns = 0.0;              // summed over calls
        std::uint64_t calls = 0, allocations = 0;
        void step(rt::Nanos now) noexcept override {
            const std::uint64_t a0 = test::alloc_counts().allocations;
            const auto t0 = std::chrono::steady_clock::now();
            inner->step(now);
            const auto t1 = std::chrono::steady_clock::now();
            allocations += test::alloc_counts().allocations - a0;
            ns += std::chrono::duration<double, std::nano>(t1 - t0).count();
            ++calls;
        }
    };

    // Both boxes with `spec` (objects_file filled in when empty), the three control loops wrapped.
    bool build(world::RigSpec spec, std::string* error) {
        if (spec.objects_file.empty()) spec.objects_file = test::objects_file();
        if (!boxes_.build(spec, error)) return false;
        const rt::StepLoop w = boxes_.wire_loop();
        runner_.add(*w.step, w.config);
        for (auto& l : boxes_.slave_loops()) add(l);
        for (auto& l : boxes_.master_loops()) add(l);
        for (const Timed& t : timed_)
            if (t.inner == nullptr) {
                *error = "a control loop was not found by name";
                return false;
            }
        return true;
    }
    void run_for(rt::Nanos d) { runner_.run_for(d); }
    rt::Nanos now() { return runner_.clock().now(); }
    world::LockstepRig& boxes() noexcept { return boxes_; }
    const std::array<Timed, 3>& timed() const noexcept { return timed_; }
    // All three loops' time and allocations so far; ticks: the master's link loop's calls.
    double total_ns() const noexcept { return timed_[0].ns + timed_[1].ns + timed_[2].ns; }
    std::uint64_t ticks() const noexcept { return timed_[0].calls; }
    std::uint64_t allocations() const noexcept {
        return timed_[0].allocations + timed_[1].allocations + timed_[2].allocations;
    }

private:
    void add(const rt::StepLoop& l) {
        for (std::size_t i = 0; i < kNames.size(); ++i)
            if (l.config.name == kNames[i]) {
                timed_[i].inner = l.step;
                runner_.add(timed_[i], l.config);
                return;
            }
        runner_.add(*l.step, l.config);
    }
    world::LockstepRig boxes_;
    rt::LockstepRunner runner_{42};
    std::array<Timed, 3> timed_{};
};

}  // namespace sys_test
