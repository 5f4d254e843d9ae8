#include "rt/world/slave_world.hpp"

#include <cinttypes>

#include "rt/world/world_telemetry.hpp"

namespace teleop::world {

std::unique_ptr<SlaveWorld> SlaveWorld::create(const config::TeleopConfig& cfg, std::string* error) {
    hand_emu::HandEmuConfig ec;
    ec.seed = cfg.emulation.seed;
    hand_emu::ObjectTable objects;
    std::vector<std::uint32_t> trials;
    if (!load_world_objects(cfg, &objects, &trials, error)) return nullptr;
    return std::unique_ptr<SlaveWorld>(new SlaveWorld(ec, std::move(objects), std::move(trials)));
}

app::SlaveOptions SlaveWorld::options() noexcept {
    app::SlaveOptions o;
    o.bus = &hand_.host();
    o.clock = this;
    o.objects = &hand_;
    return o;
}

void SlaveWorld::step(rt::Nanos now) noexcept {
    hand_.advance(device_time(now));
    experimenter();
    publish(now);
}

void SlaveWorld::experimenter() noexcept {
    if (view_ != nullptr) app::latest(*view_, seen_);
    if (seen_.precontacts != precontacts_) {
        precontacts_ = seen_.precontacts;
        // The experimenter can only swap the object while the hand is open.
        if (opened_) {
            const std::uint32_t n = placed_.load(std::memory_order_relaxed) + 1;
            hand_.place(n);
            placed_.store(n, std::memory_order_relaxed);
            opened_ = false;
        }
    }
    // open between pre-contacts (not during one: the approach itself starts open)
    bool open = !seen_.estimating;
    for (int d = 0; d < app::kFingers; ++d) open = open && hand_.hand().truth(d).angle < kOpenAngle;
    if (open) opened_ = true;
}

void SlaveWorld::publish(rt::Nanos now) noexcept {
    if (tm_ == nullptr) return;
    const hand_emu::HandEmu& h = hand_.hand();
    const hand_emu::DigitTruth truth[] = {h.truth(0), h.truth(1), h.truth(2)};
    WorldSample w{};
    TELEOP_TM_FILL(w, TELEOP_WORLD_SAMPLE);
    tm_->write_as(w);
}

void SlaveWorld::print_summary(std::FILE* out) const {
    std::fprintf(out, "world: objects placed %" PRIu32 "\n", placed());
}

}  // namespace teleop::world
