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

// Whatever the condition (a pre-contact or none, §4.2.2): the experimenter swaps the object once
// the hand has opened after touching it, and places the first one into the open hand at start.
void SlaveWorld::experimenter() noexcept {
    if (view_ != nullptr) app::latest(*view_, seen_);
    // open: every finger clear of any object, and no pre-contact running (its approach starts open)
    bool open = !seen_.estimating;
    for (int d = 0; d < app::kFingers; ++d) {
        const hand_emu::DigitTruth t = hand_.hand().truth(d);
        open = open && t.angle < kOpenAngle;
        if (t.torque > kTouchTorque) touched_ = true;
    }
    if (open && swap_ != 0 && serial_ != 0) {
        hand_.swap_to(swap_);
        swap_ = 0;
        touched_ = false;
        placed_.store(placed_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    } else if (open && (serial_ == 0 || touched_)) {
        hand_.place(++serial_);
        touched_ = false;
        if (hand_.object() != 0) placed_.store(placed_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    }
}

bool SlaveWorld::swap_object(const char* name) noexcept {
    const hand_emu::HuntCrossley* o = hand_.objects().find(name);
    if (o == nullptr) return false;
    swap_ = hand_.objects().id_of(o);
    return true;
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
