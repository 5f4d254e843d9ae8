// Internal state of barrett::Hand, shared by hand.cpp (the 1 kHz loop) and hand_startup.cpp.
#pragma once

#include <memory>

#include "drivers/barrett/hand.hpp"
#include "drivers/barrett/properties.hpp"
#include "drivers/barrett/puck.hpp"
#include "drivers/can/can_log.hpp"

namespace teleop::barrett {

struct Hand::Impl {
    Impl(can::Bus& raw, HandConfig c);

    // start-up helpers (hand_startup.cpp)
    std::string run_startup();
    std::string enumerate();
    std::string wake();
    std::string check_firmware();
    std::string set_groups();
    std::string home();
    std::string begin_streaming();
    bool send_or_note(const can::Frame& f, std::string& err);
    // Waits for a reply to a GET of `wire_prop` from puck `id`; other frames are handled as noise.
    bool get(int id, std::uint8_t wire_prop, std::int32_t& value, rt::Nanos timeout);
    void wait(rt::Nanos d);  // listen (and drop) until bus time has advanced by d
    std::string bus_problem() const;

    // loop (hand.cpp)
    void handle(const can::Frame& f, rt::Nanos now) noexcept;
    void account_misses() noexcept;
    void send_slot(int d) noexcept;
    void fault_digit(int d, DigitFault why) noexcept;
    void enter_hold() noexcept;
    void set_reason(const char* what, int d) noexcept;
    int digit_of(int puck_id) const noexcept {
        return (puck_id >= kFirstHandId && puck_id < kFirstHandId + kDigits) ? puck_id - kFirstHandId : -1;
    }
    double counts_per_rad(int d) const noexcept {
        return d == kSpreadDigit ? kSpreadCountsPerRad : kInnerCountsPerRad;
    }

    can::Bus& raw;
    HandConfig cfg;
    std::unique_ptr<can::LogWriter> log;
    std::unique_ptr<can::LoggedBus> logged;
    can::Bus* bus;  // raw, or the logging wrapper
    const PropertyTable* table = nullptr;

    HandState state = HandState::kOff;
    bool started = false;
    std::uint64_t tick = 0;
    // The set-point slots request() left for send_setpoints() (the tick's half of the schedule).
    enum class Slots { kNone, kEven, kOdd, kDown };
    Slots slots = Slots::kNone;
    int down_slot = 0;  // bus down: the one digit offered this tick
    DigitReading read[kDigits];
    std::int32_t target_counts[kDigits] = {};
    bool expect_pos[kDigits] = {}, expect_sg[kDigits] = {};
    bool got_reply[kDigits] = {};
    rt::Nanos pos_requested = 0, sg_requested = 0;
    rt::Nanos pos_time[kDigits] = {}, sg_time[kDigits] = {};
    bool need_pid[kDigits] = {};  // resume from idle: SET MODE 3 before the next SET P
    bool has_strain[kDigits] = {};
    int strain_same[kDigits] = {};    // identical raw strain values in a row
    bool have_angle[kDigits] = {};    // a position reply has been read (the jump check needs one)
    bool has_secondary[kDigits] = {};
    int sg_group = kGroupHand;
    char reason[256] = {};
    HandCounters counters;
    StartupReport report;
};

}  // namespace teleop::barrett
