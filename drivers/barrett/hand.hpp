// The BarrettHand BH8-280 driver on a CAN bus. start() runs the start-up sequence (enumerate, wake,
// VERS/ROLE, groups, HI, position streaming) on the bus's time line; after it, step() is the 1 kHz
// CAN loop with the fixed two-tick schedule of docs/can-schedule.md: it collects the previous tick's
// replies, then sends this tick's request and set-points. Digits: 0..2 = F1..F3, 3 = spread.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "drivers/barrett/convert.hpp"
#include "drivers/can/bus.hpp"
#include "rt/step.hpp"
#include "rt/time.hpp"

namespace teleop::barrett {

inline constexpr int kDigits = 4;
inline constexpr int kSpreadDigit = 3;
const char* digit_name(int d) noexcept;  // "F1", "F2", "F3", "spread"

struct HandConfig {
    // start-up timing (fact sheet §4; the choices are in docs/barretthand.md)
    rt::Nanos probe_timeout = 5 * rt::kMillisecond;  // per id while enumerating (LB3: 5 ms)
    rt::Nanos wake_gap = 10 * rt::kMillisecond;      // between STAT = 2 to successive pucks
    rt::Nanos wake_wait = rt::kSecond;               // after the last wake
    rt::Nanos get_timeout = 50 * rt::kMillisecond;   // set-up GETs
    rt::Nanos hi_silence = rt::kSecond;              // no frames to a puck after its HI
    rt::Nanos hi_poll = 100 * rt::kMillisecond;
    rt::Nanos hi_timeout_fingers = 6 * rt::kSecond;  // BHAPI's limits
    rt::Nanos hi_timeout_spread = 4 * rt::kSecond;
    // Fingers join this group so one GET SG reaches F1-F3 but not the spread (keeps the odd tick
    // under 70 %). 0 = do not reassign GRPB; SG then goes to the hand group and the spread's
    // meaningless reply costs 95 bit-times.
    int finger_group = 13;
    bool require_strain_gauges = true;
    bool use_secondary_encoders = true;
    StrainCalibration calibration[3];
    std::int32_t breakaway_threshold = 9500;  // counts, OWD's
    int miss_limit = 10;                      // consecutive missing replies -> fault
    // A live gauge is never still: its noise (about 40 counts sigma) makes two equal replies in a
    // row rare (< 1 %), so this many identical raw values in a row is a frozen gauge (or a frozen
    // amplifier): the torque is then not a measurement (torque_valid false) until the value moves.
    // A saturated value (0, 4095) is exempt: it repeats on a live gauge too. 0 = never.
    int strain_stuck_limit = 25;
    // An angle that moves more than this between two position replies (1 ms at 1 kHz; the finger
    // moves < 0.01 rad in that time) is an encoder jump: counted, the reading kept (no second
    // sensor says which one is right; the guard rate-limits what follows from it).
    double position_jump_rad = 0.1;
    std::string can_log_path;                 // non-empty: candump -l log of every frame
    std::string can_log_interface = "can0";   // the interface each log line names (the bus's, for canplayer)
    std::uint64_t can_log_max_bytes = 0;      // > 0: the log rotates at this size (can::LogWriter::rotate_at)
};

enum class HandState : std::uint8_t { kOff, kStreaming, kHold, kIdle, kFault };
enum class DigitFault : std::uint8_t { kNone, kMissedReplies, kBusOff, kBusDown };
const char* to_string(HandState s) noexcept;
const char* to_string(DigitFault f) noexcept;

struct DigitReading {
    double angle = 0.0;       // inner link (or spread) [rad]
    double torque = 0.0;      // joint torque from the strain gauge [N·m]
    bool torque_valid = false;
    rt::Nanos position_age = 0;  // now - time the newest position was requested
    rt::Nanos strain_age = 0;
    std::int32_t motor_counts = 0;
    std::int32_t secondary_counts = 0;
    std::int32_t strain_raw = 0;
    bool breakaway = false;
    DigitFault fault = DigitFault::kNone;
    std::uint32_t consecutive_misses = 0;
    double target = 0.0;  // the set-point being streamed [rad]
};

struct HandCounters {
    std::uint64_t ticks = 0;
    std::uint64_t position_replies = 0, strain_replies = 0;
    std::uint64_t rx_bad_dlc = 0;
    std::uint64_t rx_unknown_node = 0;      // a reply from a node that is not one of our pucks
    std::uint64_t rx_unknown_property = 0;  // a reply for a property we did not ask for
    std::uint64_t rx_garbage = 0;           // pad, set bit, group: not a puck reply form
    std::uint64_t strain_stuck[kDigits] = {};  // times a gauge's raw value froze (strain_stuck_limit)
    std::uint64_t position_jumps[kDigits] = {};  // replies whose angle jumped > position_jump_rad
    std::uint64_t rx_foreign = 0;           // frames that are not replies (other hosts' traffic)
    std::uint64_t rx_unexpected = 0;        // late or duplicate replies, dropped
    std::uint64_t tx_failed = 0;
    std::uint64_t missed[kDigits] = {};
    std::uint64_t faults = 0;
    std::uint64_t log_dropped = 0;  // frames the CAN log could not take (its buffer full: the disk is)
    int log_write_errno = 0;        // why the log's last write failed (ENOSPC ...), 0 none
    std::uint64_t log_pending_bytes = 0;  // taken, not yet written (the flush's view)
};

struct StartupReport {
    int found[32] = {};  // STAT+1 of every id that answered (0 = silent)
    int version[kDigits] = {};
    bool strain[kDigits] = {};
    rt::Nanos t_begin = 0, t_enumerated = 0, t_wake[kDigits] = {}, t_awake = 0;
    rt::Nanos t_hi_fingers = 0, t_fingers_homed = 0, t_hi_spread = 0, t_spread_homed = 0;
    rt::Nanos t_streaming = 0;
};

class Hand final : public rt::Step {
public:
    Hand(can::Bus& bus, HandConfig cfg);
    ~Hand() override;
    Hand(const Hand&) = delete;
    Hand& operator=(const Hand&) = delete;

    // Blocking start-up on the bus's time; "" on success, else what failed and how to fix it.
    std::string start();

    // One 1 kHz tick: request(now) then send_setpoints().
    void step(rt::Nanos now) noexcept override;
    // The tick in two halves (docs/performance.md §1): request() collects the previous tick's
    // replies and sends this tick's request; send_setpoints() sends this tick's set-point slots
    // (docs/can-schedule.md) later in the same ms, once slave control has produced them. Each
    // request() must be followed by one send_setpoints() before the next request().
    void request(rt::Nanos now) noexcept;
    void send_setpoints() noexcept;

    void set_target(int digit, double rad) noexcept;  // clamped to the joint range
    void hold() noexcept;  // stream the measured positions as set-points
    void idle() noexcept;  // MODE 0 on every puck (the worm drive holds mechanically)
    // Back to streaming from hold or idle (not from a fault, which latches), starting from the
    // measured positions; after idle each puck is put back in MODE 3 first.
    void resume() noexcept;

    const DigitReading& digit(int d) const noexcept;
    HandState state() const noexcept;
    const char* fault_reason() const noexcept;  // "" when none
    const HandCounters& counters() const noexcept;
    const StartupReport& startup() const noexcept;
    // Writes buffered CAN log lines to the file; call outside the 1 kHz loop.
    void flush_log() noexcept;

    struct Impl;

private:
    std::unique_ptr<Impl> impl_;
};

}  // namespace teleop::barrett
