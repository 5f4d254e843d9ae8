// The 1 kHz loop on the emulated bus: trajectory tracking, the bus budget measured by the bus's own
// bit accounting, freshness, set-point rate, strain-gauge torque against the emulator's truth.
#include <cmath>
#include <string>

#include "drivers/barrett/puck.hpp"
#include "tests/drivers/barrett/bh_fixture.hpp"
#include "tests/support/objects_file.hpp"
#include "tests/support/cmocka.hpp"

using namespace teleop;
using namespace teleop::barrett;
using bh_test::Rig;

namespace {
// Counts the host's SET P frames per puck on the wire.
struct SetpointCounter final : can::EmuNode {
    long setp[4] = {};
    void on_frame(const can::Frame& f, rt::Nanos) noexcept override {
        const IdFields id = split_id(f.id);
        if (!id.group && id.from == kHostId && id.to >= 11 && id.to <= 14 && f.dlc == 6 && f.data[0] == 0xB0)
            ++setp[id.to - 11];
    }
};
}  // namespace

static void tracks_a_trajectory(void**) {
    Rig r;
    assert_string_equal(r.driver.start().c_str(), "");
    rt::Nanos t = r.bus.now();
    double worst[4] = {};
    for (int i = 0; i < 3000; ++i) {
        t += rt::kMillisecond;
        const double s = 1e-3 * i;
        // slow closing sweeps: 0.3 rad ± 0.25 rad at 0.5 Hz on the fingers, 1.0 ± 0.5 on the spread
        for (int d = 0; d < 3; ++d) r.driver.set_target(d, 0.4 + 0.25 * std::sin(2 * kPi * 0.5 * s + d));
        r.driver.set_target(3, 1.0 + 0.5 * std::sin(2 * kPi * 0.25 * s));
        r.tick(t);
        if (i > 500)
            for (int d = 0; d < 4; ++d) {
                const double e = std::abs(r.hand.truth(d).angle - r.driver.digit(d).target);
                if (e > worst[d]) worst[d] = e;
                // the driver's reading agrees with the true angle (encoder resolution, <= 2 ms old)
                assert_true(std::abs(r.driver.digit(d).angle - r.hand.truth(d).angle) < 0.01);
            }
    }
    for (int d = 0; d < 4; ++d) {
        print_message("%s worst tracking error %.4f rad\n", digit_name(d), worst[d]);
        assert_true(worst[d] < 0.015);  // servo lag + 2 ms transport at ~0.8 rad/s
    }
    assert_int_equal(r.driver.state(), HandState::kStreaming);
    assert_int_equal(r.driver.counters().rx_unexpected, 0);
    assert_int_equal(r.driver.counters().missed[0], 0);
}

// The tick in two halves (hand-io sends the set-points after slave control, docs/performance.md
// §1): request() puts no set-point on the wire; send_setpoints() sends the tick's slots (F1 on
// the tick the positions are requested, F2, F3 and the spread on the other), once per request().
static void setpoints_leave_with_send_setpoints_only(void**) {
    Rig r;
    SetpointCounter counter;
    r.bus.attach(counter);
    assert_string_equal(r.driver.start().c_str(), "");
    rt::Nanos t = r.bus.now();
    long sent[2] = {};  // per tick parity, from the first tick
    for (int i = 0; i < 20; ++i) {
        for (int d = 0; d < 4; ++d) r.driver.set_target(d, 0.5 + 0.001 * (i % 5));
        long before = 0, after_request = 0, after_send = 0, after_second = 0;
        for (long c : counter.setp) before += c;
        r.driver.request(t);
        r.bus.advance_to(t + rt::kMillisecond / 2);
        for (long c : counter.setp) after_request += c;
        r.driver.send_setpoints();
        r.bus.advance_to(t + rt::kMillisecond * 9 / 10);
        for (long c : counter.setp) after_send += c;
        r.driver.send_setpoints();  // without a request: nothing
        r.bus.advance_to(t + rt::kMillisecond);
        for (long c : counter.setp) after_second += c;
        assert_int_equal(after_request, before);
        assert_int_equal(after_second, after_send);
        sent[i & 1] = after_send - after_request;
        t += rt::kMillisecond;
    }
    assert_true((sent[0] == 1 && sent[1] == 3) || (sent[0] == 3 && sent[1] == 1));
    assert_int_equal(r.driver.state(), HandState::kStreaming);
    assert_int_equal(r.driver.counters().rx_unexpected, 0);
}

static void bus_budget_freshness_and_rate(void**) {
    Rig r;
    SetpointCounter counter;
    r.bus.attach(counter);
    assert_string_equal(r.driver.start().c_str(), "");
    rt::Nanos t = r.bus.now();
    // Align to a tick boundary and run a second, measuring each 1 ms window's wire time.
    rt::Nanos busy_prev = r.bus.busy_until(t);
    rt::Nanos worst_ns = 0;
    long setp0[4];
    for (int d = 0; d < 4; ++d) setp0[d] = counter.setp[d];
    for (int i = 0; i < 1000; ++i) {
        for (int d = 0; d < 4; ++d) r.driver.set_target(d, 0.5 + 0.001 * (i % 7));  // changing set-points
        r.driver.step(t);
        r.bus.advance_to(t + rt::kMillisecond);
        const rt::Nanos busy = r.bus.busy_until(t + rt::kMillisecond);
        if (busy - busy_prev > worst_ns) worst_ns = busy - busy_prev;
        busy_prev = busy;
        t += rt::kMillisecond;
        if (i > 2)
            for (int d = 0; d < 4; ++d) {
                assert_true(r.driver.digit(d).position_age <= 2 * rt::kMillisecond);
                if (d < 3) assert_true(r.driver.digit(d).strain_age <= 2 * rt::kMillisecond);
            }
    }
    const double load = 100.0 * static_cast<double>(worst_ns) / static_cast<double>(rt::kMillisecond);
    print_message("worst 1 ms window: %.1f %% of 1 Mbit/s (worst-case stuffing)\n", load);
    assert_true(load <= 70.0);
    assert_true(load > 60.0);  // the schedule really is on the wire
    for (int d = 0; d < 4; ++d) assert_true(counter.setp[d] - setp0[d] >= 500);
    assert_int_equal(r.driver.counters().rx_unexpected, 0);
    for (int d = 0; d < 4; ++d) assert_int_equal(r.driver.counters().missed[d], 0);
}

static void spread_sg_reply_when_no_finger_group(void**) {
    // finger_group = 0: SG goes to the hand group, the spread answers too (ignored, costs bus time)
    HandConfig dc;
    dc.finger_group = 0;
    Rig r({}, dc);
    assert_string_equal(r.driver.start().c_str(), "");
    rt::Nanos t = r.bus.now();
    for (int i = 0; i < 100; ++i) r.tick(t += rt::kMillisecond);
    assert_true(r.driver.counters().rx_unexpected >= 49);
    assert_int_equal(r.driver.counters().missed[0], 0);
    assert_int_equal(r.driver.state(), HandState::kStreaming);
}

static void strain_gauge_against_truth(void**) {
    hand_emu::HandEmuConfig hc;
    hc.object = &test::object("tennis-ball");
    Rig r(hc);
    assert_string_equal(r.driver.start().c_str(), "");
    rt::Nanos t = r.bus.now();
    // close onto the ball, past contact (0.80 rad), then hold and average
    for (int i = 0; i < 1500; ++i) {
        for (int d = 0; d < 3; ++d) r.driver.set_target(d, std::min(1.05, 0.2 + 1e-3 * i));
        r.tick(t += rt::kMillisecond);
    }
    double sum[3] = {}, truth[3] = {}, worst = 0;
    int n = 0;
    for (int i = 0; i < 400; ++i) {
        r.tick(t += rt::kMillisecond);
        if (i % 2 == 0) continue;  // SG replies are collected on even ticks after odd requests
        ++n;
        for (int d = 0; d < 3; ++d) {
            const hand_emu::PuckEmu* p = r.hand.puck(d);
            const double e = r.driver.digit(d).torque - p->last_sg_true_torque();
            if (std::abs(e) > worst) worst = std::abs(e);
            sum[d] += r.driver.digit(d).torque;
            truth[d] += r.hand.truth(d).torque;
        }
    }
    for (int d = 0; d < 3; ++d) {
        const double mean = sum[d] / n, tr = truth[d] / n;
        print_message("%s torque %.4f N·m, true %.4f N·m\n", digit_name(d), mean, tr);
        assert_true(r.hand.truth(d).in_contact);
        assert_true(tr > 0.1 && tr < 1.0);
        assert_true(std::abs(mean - tr) < 0.006);  // σ = 0.02 over 200 samples + quantisation
    }
    assert_true(worst < 0.1);  // 5σ
}

static void breakaway_detected(void**) {
    hand_emu::HandEmuConfig hc;
    hc.object = &test::object("toy-egg");
    Rig r(hc);
    assert_string_equal(r.driver.start().c_str(), "");
    rt::Nanos t = r.bus.now();
    for (int i = 0; i < 2500; ++i) {
        r.driver.set_target(0, std::min(2.3, 0.2 + 1e-3 * i));
        r.tick(t += rt::kMillisecond);
        if (!r.hand.truth(0).broken_away) assert_false(r.driver.digit(0).breakaway && r.hand.truth(0).torque < 1.0);
    }
    assert_true(r.hand.truth(0).broken_away);
    assert_true(r.driver.digit(0).breakaway);
    assert_false(r.driver.digit(1).breakaway);
    // the secondary encoder keeps reading the inner link, which the clutch has stopped
    assert_true(std::abs(r.driver.digit(0).angle - r.hand.truth(0).angle) < 0.01);
    assert_true(counts_to_rad(r.driver.digit(0).motor_counts, kInnerCountsPerRad) > r.driver.digit(0).angle + 0.3);
}

int main() {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(tracks_a_trajectory),
        cmocka_unit_test(setpoints_leave_with_send_setpoints_only),
        cmocka_unit_test(bus_budget_freshness_and_rate),
        cmocka_unit_test(spread_sg_reply_when_no_finger_group),
        cmocka_unit_test(strain_gauge_against_truth),
        cmocka_unit_test(breakaway_detected),
    };
    return cmocka_run_group_tests(tests, nullptr, nullptr);
}
