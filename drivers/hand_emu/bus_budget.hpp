// The hand's CAN budget (docs/can-schedule.md, issue 3) measured on what the emulated bus carried
// (can::WireLog): the device boundary, not the driver's counters. A tick is what follows one of
// the host's group requests (GET P or GET SG), up to the next; its frames are those queued in it.
#pragma once

#include <cstdint>

#include "drivers/can/wire_log.hpp"
#include "rt/time.hpp"

namespace teleop::hand_emu {

struct BusBudget {
    int ticks = 0;                     // complete ticks measured (the log's last tick is left out)
    rt::Nanos worst_window = 0;        // most wire time in any sliding 1 ms window
    double worst_window_pct = 0;       // that, in % of the window
    rt::Nanos position_tick_end = 0;   // latest end of a GET P tick's frames, after its request
    rt::Nanos strain_tick_end = 0;     // the same for the GET SG ticks
    int ticks_over_period = 0;         // ticks whose last frame ended after the next period began
    rt::Nanos setpoint_wait_max = 0;   // longest a SET P queued before it won the bus
    rt::Nanos setpoint_sent_min = 0, setpoint_sent_max = 0;  // a SET P's send time after its tick's request
    rt::Nanos position_age_max = 0;    // at each tick's request: now - the newest position reply's request
    rt::Nanos strain_age_max = 0;      // the same for the finger's strain replies
    double setpoint_hz_min = 0;        // SET P frames per digit per second, the lowest digit
    std::uint64_t setpoints[4] = {};   // SET P frames to F1, F2, F3, spread
};

// `skip` first ticks are left out of the freshness figures (no reply collected yet at start).
BusBudget measure_bus_budget(const can::WireLog& log, rt::Nanos period, int skip = 3);

}  // namespace teleop::hand_emu
