// Sensor faults injected on the wire between the emulated hand and the driver (issue 15's fault
// matrix): one digit's strain gauge freezes (every SG reply repeats one value), one digit's encoder
// jumps (every position reply from then on is offset by a large step). A Bus wrapper around the
// host's port rewrites that digit's replies as the driver receives them; everything else is the
// emulated hand in lockstep with the driver.
#include <cmath>
#include <cstdio>

#include "drivers/barrett/convert.hpp"
#include "drivers/barrett/puck.hpp"
#include "tests/drivers/barrett/bh_fixture.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;
using namespace teleop::barrett;

namespace {

constexpr int kVictim = 1;  // F2
constexpr int kVictimId = kFirstHandId + kVictim;

// The faulty wire: freezes the victim's strain value, or offsets its encoders.
class FaultyWire final : public can::Bus {
public:
    explicit FaultyWire(can::Bus& inner) : inner_(inner) {}
    bool freeze_strain = false;
    std::int32_t encoder_offset = 0;  // counts added to both encoders of the victim's replies

    can::TxStatus send(const can::Frame& f) noexcept override { return inner_.send(f); }
    can::RxStatus receive(can::Frame& f, rt::Nanos timeout) noexcept override {
        const can::RxStatus s = inner_.receive(f, timeout);
        if (s == can::RxStatus::kFrame) rewrite(f);
        return s;
    }
    can::BusState state() const noexcept override { return inner_.state(); }
    rt::Nanos now() const noexcept override { return inner_.now(); }
    const can::BusCounters& counters() const noexcept override { return inner_.counters(); }

private:
    void rewrite(can::Frame& f) noexcept {
        const IdFields id = split_id(f.id);
        if (f.is_extended() || !id.group || id.from != kVictimId) return;
        if (id.to == kGroupReply && f.dlc == 4 && freeze_strain) {
            PropertyReply pr{};
            if (decode_property_reply(f, pr) != DecodeStatus::kOk) return;
            if (!frozen_) frozen_value_ = pr.value, frozen_ = true;
            f = encode_property_reply(kVictimId, pr.prop, frozen_value_, 4);
        } else if (id.to == kGroupPosition && encoder_offset != 0) {
            PositionReply p{};
            if (decode_position_reply(f, p) != DecodeStatus::kOk) return;
            const std::int32_t sec = p.secondary + encoder_offset;
            f = encode_position_reply(kVictimId, p.motor + encoder_offset, p.has_secondary ? &sec : nullptr, true);
        }
    }
    can::Bus& inner_;
    bool frozen_ = false;
    std::int32_t frozen_value_ = 0;
};

struct FaultRig {
    can::EmuBus bus;
    can::EmuPort host{bus};
    hand_emu::HandEmu hand{bus, hand_emu::HandEmuConfig{}};
    FaultyWire wire{host};
    Hand driver{wire, HandConfig{}};
    can::EmuBusStep bus_step{bus};
    rt::Nanos t = 0;

    FaultRig() { host.add_filter(0x000, 0x3E0, true); }
    void start() {
        assert_string_equal(driver.start().c_str(), "");
        t = bus.now();
    }
    void tick() {
        t += rt::kMillisecond;
        rt::Step* steps[] = {&bus_step, &driver};
        for (rt::Step* s : steps) s->step(t);
    }
};

}  // namespace

// A live gauge never repeats itself 25 times in a row; a frozen one does: the driver stops calling
// its value a measurement within strain_stuck_limit replies, counts the freeze once, leaves the
// other fingers alone, and trusts the gauge again as soon as its value moves.
static void a_frozen_gauge_is_not_a_measurement(void**) {
    FaultRig r;
    r.start();
    for (int d = 0; d < 3; ++d) r.driver.set_target(d, 1.0);  // the fingers move: the gauges read
    for (int i = 0; i < 2000; ++i) {
        r.tick();
        if (i >= 10)
            for (int d = 0; d < 3; ++d) assert_true(r.driver.digit(d).torque_valid);
    }
    for (int d = 0; d < 3; ++d) assert_int_equal(r.driver.counters().strain_stuck[d], 0);  // no false alarm

    const std::uint64_t replies0 = r.driver.counters().strain_replies;
    r.wire.freeze_strain = true;
    int ticks = 0;
    while (r.driver.digit(kVictim).torque_valid && ticks < 200) r.tick(), ++ticks;
    const std::uint64_t sg_replies = (r.driver.counters().strain_replies - replies0) / 3;
    std::printf("frozen gauge: torque invalid after %d ticks (%llu SG replies per finger)\n", ticks,
                static_cast<unsigned long long>(sg_replies));
    assert_false(r.driver.digit(kVictim).torque_valid);
    assert_true(sg_replies <= 25);
    assert_int_equal(r.driver.counters().strain_stuck[kVictim], 1);
    for (int i = 0; i < 500; ++i) {
        r.tick();
        assert_false(r.driver.digit(kVictim).torque_valid);  // stays refused while frozen
        assert_true(r.driver.digit(0).torque_valid);
        assert_true(r.driver.digit(2).torque_valid);
    }
    assert_int_equal(r.driver.counters().strain_stuck[kVictim], 1);  // one freeze, counted once
    assert_int_equal(r.driver.state(), HandState::kStreaming);

    r.wire.freeze_strain = false;
    for (int i = 0; i < 10; ++i) r.tick();
    assert_true(r.driver.digit(kVictim).torque_valid);
}

// An encoder that jumps by 0.5 rad (a slipped or glitching encoder): the driver counts the jump
// once, on that digit only, and reports what the encoder says (it has no second opinion); a
// finger that moves at full speed for 2 s makes no false jump.
static void an_encoder_jump_is_counted(void**) {
    FaultRig r;
    r.start();
    for (int d = 0; d < 3; ++d) r.driver.set_target(d, 1.2);
    for (int i = 0; i < 2000; ++i) r.tick();
    for (int d = 0; d < 4; ++d) assert_int_equal(r.driver.counters().position_jumps[d], 0);

    r.wire.encoder_offset = static_cast<std::int32_t>(std::lround(0.5 * kSecondaryCountsPerRad));
    for (int i = 0; i < 200; ++i) r.tick();
    const double seen = r.driver.digit(kVictim).angle, truth = r.hand.truth(kVictim).angle;
    std::printf("encoder jump: reading %.3f rad, true %.3f rad, jumps counted F1..spread %llu %llu %llu %llu\n",
                seen, truth, static_cast<unsigned long long>(r.driver.counters().position_jumps[0]),
                static_cast<unsigned long long>(r.driver.counters().position_jumps[1]),
                static_cast<unsigned long long>(r.driver.counters().position_jumps[2]),
                static_cast<unsigned long long>(r.driver.counters().position_jumps[3]));
    assert_int_equal(r.driver.counters().position_jumps[kVictim], 1);
    for (int d : {0, 2, 3}) assert_int_equal(r.driver.counters().position_jumps[d], 0);
    assert_true(std::abs(seen - truth - 0.5) < 0.01);
    assert_int_equal(r.driver.state(), HandState::kStreaming);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(a_frozen_gauge_is_not_a_measurement),
        cmocka_unit_test(an_encoder_jump_is_counted),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
