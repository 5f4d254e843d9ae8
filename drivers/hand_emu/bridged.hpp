// The emulated hand behind a real-time bridge (FdBridge over a socketpair or a vcan interface):
// emulator and driver settings for suites and benches that run the hand's start-up in real time.
// The real pucks' silences (100 ms wake, 600 ms after HI) would cost seconds per start, so both
// sides use short ones; the fingers start nearly open (0.05 rad) so nothing is touched at start-up.
// One home for these numbers: test_bh_socketcan_mt, test_rt_vcan and bench-can use them.
#pragma once

#include "drivers/barrett/hand.hpp"
#include "drivers/hand_emu/hand_emu.hpp"

namespace teleop::hand_emu {

inline HandEmuConfig bridged_hand_config() {
    HandEmuConfig c;
    c.q0 = {0.05, 0.05, 0.05, 0.05};
    c.wake_silence = 5 * rt::kMillisecond;
    c.hi_silence = 20 * rt::kMillisecond;
    return c;
}

inline barrett::HandConfig bridged_driver_config() {
    barrett::HandConfig c;
    c.probe_timeout = 20 * rt::kMillisecond;
    c.wake_wait = 50 * rt::kMillisecond;
    c.get_timeout = 200 * rt::kMillisecond;
    c.hi_silence = 50 * rt::kMillisecond;
    c.hi_poll = 20 * rt::kMillisecond;
    return c;
}

}  // namespace teleop::hand_emu
