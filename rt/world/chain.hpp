// The world runs on its device loop's thread, just before the device's I/O step, every tick: it
// moves the emulated device to the tick's time (the person's hand, the objects), then the
// product's I/O step talks to it as to the real one. One thread, because the emulated bus and
// mechanism are not shared between threads; the same order in the real-time and lockstep runners.
// A device loop with a second release (LoopConfig::after: hand-io's set-points) may have the world
// run up to that release's time first as well, so the emulated device sees what the second
// release sends at the time it is sent (the CAN frames' send time is the emulated bus's time).
#pragma once

#include <vector>

#include "rt/loop_config.hpp"
#include "rt/step.hpp"

namespace teleop::world {

class Chain {
public:
    // Start-up: `world` goes first in the box's device loop (loops[0], the I/O loop); its name,
    // period and priority stay the I/O loop's. `world_after`, when given, goes first in that
    // loop's second release, if it has one.
    std::vector<rt::StepLoop> wrap(rt::Step& world, std::vector<rt::StepLoop> loops, rt::Step* world_after = nullptr) {
        release_.first = &world;
        release_.second = loops.at(0).step;
        loops.at(0).step = &release_;
        if (world_after != nullptr && loops.at(0).config.after != nullptr) {
            after_.first = world_after;
            after_.second = loops.at(0).config.after;
            loops.at(0).config.after = &after_;
        }
        return loops;
    }
    rt::Step* device_loop() noexcept { return &release_; }

private:
    // One release of the device loop: the world, then the product's step.
    struct Pair final : rt::Step {
        void step(rt::Nanos now) noexcept override {
            first->step(now);
            second->step(now);
        }
        rt::Step* first = nullptr;
        rt::Step* second = nullptr;
    };
    Pair release_, after_;
};

}  // namespace teleop::world
