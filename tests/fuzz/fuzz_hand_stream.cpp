// The BarrettHand driver's 1 kHz loop fed a fuzzed stream: after a real start-up on the emulated
// bus with the emulated hand, the input is a script of ticks, frames a foreign node puts on the bus
// (replies of every form, from any node, any DLC, error/remote/extended flags), bus faults (drop,
// corrupt, delay, duplicate rules), the controller going bus-off, restarting, going down, and the
// application's calls (targets, hold, idle, resume). Frames a puck would obey are turned into
// replies: a foreign *host* commanding the pucks is not the driver's input. Asserted on every tick:
// readings finite, the true joints inside their limits (the device boundary), a fault latches.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>

#include "drivers/barrett/properties.hpp"
#include "drivers/barrett/puck.hpp"
#include "tests/drivers/barrett/bh_fixture.hpp"
#include "tests/fuzz/fuzz_check.hpp"

using namespace teleop;
using namespace teleop::barrett;

namespace {

bool reaches_a_puck(const hand_emu::HandEmu& hand, std::uint32_t id) {
    const IdFields f = split_id(id);
    if (!f.group) return f.to >= kF1 && f.to <= kSpread;
    if (f.to == kGroupAll || f.to == kGroupHand) return true;
    for (int d = 0; d < kDigits; ++d) {
        const hand_emu::PuckEmu* p = hand.puck(d);
        if (p && (f.to == p->value(Prop::GRPA) || f.to == p->value(Prop::GRPB) || f.to == p->value(Prop::GRPC)))
            return true;
    }
    return false;
}

can::Frame fuzzed_frame(FuzzedDataProvider& in, const hand_emu::HandEmu& hand) {
    can::Frame f;
    f.id = in.ConsumeIntegral<std::uint16_t>() & can::kSffMask;
    const std::uint8_t flags = in.ConsumeIntegral<std::uint8_t>();
    if (flags & 1) f.id |= can::kRtrFlag;
    if (flags & 2) f.id = (f.id << 18) | can::kEffFlag;
    if ((f.id & can::kEffFlag) == 0 && reaches_a_puck(hand, f.id))
        f.id = (f.id & ~0x1FU) | static_cast<std::uint32_t>(kGroupReply) | kGroupBit;
    f.dlc = static_cast<std::uint8_t>(in.ConsumeIntegralInRange<int>(0, 8));
    for (int i = 0; i < 8; ++i) f.data[i] = in.ConsumeIntegral<std::uint8_t>();
    return f;
}

void check(bh_test::Rig& r, bool& faulted) {
    for (int d = 0; d < kDigits; ++d) {
        const DigitReading& g = r.driver.digit(d);
        FUZZ_REQUIRE(std::isfinite(g.angle) && std::isfinite(g.torque) && std::isfinite(g.target));
        const double hi = d == kSpreadDigit ? kSpreadMax : kInnerMax;
        const double a = r.hand.truth(d).angle;
        FUZZ_REQUIRE(a > -0.05 && a < hi + 0.05);
    }
    if (faulted) FUZZ_REQUIRE(r.driver.state() == HandState::kFault);
    faulted = r.driver.state() == HandState::kFault;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    FuzzedDataProvider in(data, size);
    // Start-up's waits shortened (a start-up per input is most of the cost); the loop is unchanged.
    hand_emu::HandEmuConfig hc;
    hc.hi_silence = 20 * rt::kMillisecond;
    hc.wake_silence = 5 * rt::kMillisecond;
    HandConfig dc;
    dc.probe_timeout = rt::kMillisecond;  // replies come 75 us after the request
    dc.wake_gap = rt::kMillisecond;
    dc.wake_wait = 10 * rt::kMillisecond;
    dc.hi_silence = 25 * rt::kMillisecond;
    dc.hi_poll = 5 * rt::kMillisecond;
    dc.miss_limit = 1 + in.ConsumeIntegralInRange<int>(0, 15);
    bh_test::Rig r(hc, dc);
    can::EmuPort intruder(r.bus);
    if (!r.driver.start().empty()) std::abort();  // the clean start-up must always work
    rt::Nanos t = r.bus.now();
    bool faulted = false;
    for (int op = 0; op < 400 && in.remaining_bytes() > 0; ++op) {
        switch (in.ConsumeIntegralInRange<int>(0, 11)) {
            case 0: case 1: case 2: {  // a burst of foreign frames, then a tick
                const int n = in.ConsumeIntegralInRange<int>(1, 8);
                for (int i = 0; i < n; ++i) (void)intruder.send(fuzzed_frame(in, r.hand));
                r.tick(t += rt::kMillisecond);
                break;
            }
            case 3: {
                const int n = in.ConsumeIntegralInRange<int>(1, 30);
                for (int i = 0; i < n; ++i) { r.tick(t += rt::kMillisecond); check(r, faulted); }
                break;
            }
            case 4: {
                can::FaultRule rule;
                rule.kind = static_cast<can::FaultRule::Kind>(in.ConsumeIntegralInRange<int>(0, 3));
                rule.id = in.ConsumeIntegral<std::uint16_t>() & can::kSffMask;
                rule.mask = in.ConsumeIntegral<std::uint16_t>() & can::kSffMask;
                rule.probability = in.ConsumeProbability<double>();
                rule.max_count = in.ConsumeIntegralInRange<std::uint32_t>(0, 50);
                rule.delay = in.ConsumeIntegralInRange<rt::Nanos>(0, 3 * rt::kMillisecond);
                (void)r.bus.add_fault(rule);
                break;
            }
            case 5: r.bus.clear_faults(); break;
            case 6: r.host.set_bus_off(); break;
            case 7: r.host.restart(); break;
            case 8: r.host.set_down(in.ConsumeBool()); break;
            case 9: r.driver.set_target(in.ConsumeIntegralInRange<int>(0, 3), in.ConsumeFloatingPoint<double>()); break;
            case 10: r.driver.hold(); break;
            default: in.ConsumeBool() ? r.driver.idle() : r.driver.resume(); break;
        }
        check(r, faulted);
    }
    r.bus.clear_faults();
    r.host.set_down(false);
    for (int i = 0; i < 5; ++i) { r.tick(t += rt::kMillisecond); check(r, faulted); }
    return 0;
}
