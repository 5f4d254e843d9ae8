// The world runs on its device loop's thread, just before the device's I/O step, every tick: it
// moves the emulated device to the tick's time (the person's hand, the objects), then the
// product's I/O step talks to it as to the real one. One thread, because the emulated bus and
// mechanism are not shared between threads; the same order in the real-time and lockstep runners.
#pragma once

#include <vector>

#include "rt/loop_config.hpp"
#include "rt/step.hpp"

namespace teleop::world {

class Chain final : public rt::Step {
public:
    void step(rt::Nanos now) noexcept override {
        first_->step(now);
        second_->step(now);
    }
    // Start-up: `world` goes first in the box's device loop (loops[0], the I/O loop); its name,
    // period and priority stay the I/O loop's.
    std::vector<rt::StepLoop> wrap(rt::Step& world, std::vector<rt::StepLoop> loops) {
        first_ = &world;
        second_ = loops.at(0).step;
        loops.at(0).step = this;
        return loops;
    }
    rt::Step* device_loop() noexcept { return this; }

private:
    rt::Step* first_ = nullptr;
    rt::Step* second_ = nullptr;
};

}  // namespace teleop::world
