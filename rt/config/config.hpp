// teleopd's configuration: one TOML file per box (docs/config.md documents every key with its unit
// and default). Parsing is start-up code: it allocates and reports every problem it finds, each as
// "FILE:LINE: key 'a.b': what is wrong, got X", or for a number outside its range (every number key
// has one, rt/config/schema.cpp) "FILE:LINE: key 'a.b': 70 is outside [0.1, 2]". Unknown keys are
// errors, so a typo never silently leaves a default in place.
//
// Control parameters land in control::ControlConfig unchanged, in the units its fields are named
// for (k_p in deg/m, K_s in the paper's scale); control/config.hpp's accessors are the one place
// where paper units become SI. Everything else here is SI or named with its unit.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "control/config.hpp"
#include "drivers/falcon/force_limit.hpp"

namespace teleop::config {

enum class Role : std::uint8_t { kMaster, kSlave };
enum class RtPolicy : std::uint8_t {
    kEnforce,     // refuse to run without SCHED_FIFO, locked memory and the requested CPUs
    kBestEffort,  // try, warn, carry on (development machines, CI)
};
enum class Mapping : std::uint8_t { kVariable, kConstant };

struct HandDevice {
    bool emulated = true;
    std::string can_interface;  // "socketcan:IFNAME" -> IFNAME
};

struct FalconDevice {
    bool emulated = true;
    int usb_index = 0;  // "usb" = 0, "usb:N" = N-th Falcon found
};

struct LoopRt {
    int priority = 0;  // SCHED_FIFO 1..99; 0 = SCHED_OTHER
    int cpu = -1;      // CPU to pin to; -1 = not pinned
};

struct RtSettings {
    RtPolicy policy = RtPolicy::kEnforce;
    bool lock_memory = true;
    LoopRt io{90, 2};         // Falcon USB / CAN I/O loop
    LoopRt link{80, 3};
    LoopRt estimator{70, 3};
    LoopRt telemetry{0, -1};
    std::uint32_t stall_trip_ms = 500;  // the rate supervisor trips on a gap between ticks this long
    std::uint32_t period_us = 1000;     // every box loop's period: 1 kHz (§3.1); longer only under emulation
};

struct LinkSettings {
    std::string peer;                 // IPv4 address of the other box
    std::uint16_t peer_port = 47800;
    std::string bind = "0.0.0.0";
    std::uint16_t bind_port = 47800;
    std::string key_file;
    std::uint32_t lost_after = 20;    // cycles (libfranka: 20)
    std::uint32_t replay_window = 64; // sequence numbers
    std::uint32_t hello_every = 10;   // cycles between handshake attempts
    double force_ramp_s = 0.1;        // master: force feedback to zero over this after a loss
};

// The emulated world of the demo and the system tests (ignored with real devices).
inline constexpr int kMaxEmulationTrials = 128;  // emulation.trials: an Exp. 1 staircase's presentations fit
// kParticipant: the Exp. 2 operator as the participant only, for a rig a station leads (the station
// is the experimenter: it sets the mapping and k_p, the operator follows what the master runs).
enum class Operator : std::uint8_t { kNone, kExp2, kParticipant };
struct Emulation {
    std::vector<std::string> objects;  // slave: object name per pre-contact (trial), in order
    std::string objects_file;     // slave: the objects' file; default objects.toml beside the config
    Operator op = Operator::kNone;  // master: who holds the emulated Falcon's grip
    int trials = 4;               // master, exp2: trials the scripted operator runs
    std::vector<std::string> conditions;  // master, exp2: "variable" / "constant" per trial; missing = variable
    std::uint32_t seed = 1;       // sensor noise of the emulated devices
};

// The control core's defaults with the device ceilings it does not know (control/ includes no
// driver): the Falcon's maximum force is the default of control.force.falcon_force_limit_n.
inline control::ControlConfig control_defaults() {
    control::ControlConfig c;
    c.force.falcon_force_limit_n = falcon::kMaxForceN;
    return c;
}

// The box's camera, served by teleop-camera (tools/teleop-camera, a process of its own beside
// teleopd, which ignores this table; docs/station.md "The camera"). Kept in the box's config so that
// one file says what the box has; the station reads it for the stream's address.
struct CameraSettings {
    std::string device;              // V4L2 capture device, "/dev/video0"; "" = no camera
    std::string bind = "127.0.0.1";  // where teleop-camera listens (the station's browser must reach it)
    std::uint16_t port = 8081;
    std::uint32_t width = 640, height = 480;  // asked of the device exactly
    std::uint32_t fps = 15;          // at most this many frames a second reach a browser
    std::uint32_t jpeg_quality = 80; // for a device without MJPEG, whose frames are encoded here
};

struct TeleopConfig {
    std::string source;  // file the config came from
    Role role = Role::kMaster;
    HandDevice hand;
    FalconDevice falcon;
    LinkSettings link;
    RtSettings rt;
    std::string telemetry_name;  // segment /dev/shm/teleop-NAME; default: the role
    std::string can_log_file;    // "" = no CAN log; teleopd names one file per session after it
    std::uint32_t can_log_max_mb = 512;  // a session's log rotates (PATH.1) at this size
    std::uint32_t can_log_sessions = 0;  // 0: one file, appended; N: a file per session, the last N kept
    Mapping mapping = Mapping::kVariable;
    control::ControlConfig control = control_defaults();
    // Where control.mapping.ks_paper_per_si came from: date, objects, values (teleop-demo
    // --calibrate writes both); "" = not calibrated, the code's fallback (docs/mapping.md).
    std::string ks_calibration;
    std::string falcon_firmware;   // the user's Novint firmware file; "" = must already run
    double finger_lever_m = control::kFingerLeverM;  // joint torque -> fingertip force F_si = tau / lever
    std::uint32_t hand_probe_timeout_ms = 5;  // slave start-up: wait this long for each puck id (LB3: 5 ms)
    Emulation emulation;
    CameraSettings camera;
};

// Reads and validates FILE. On failure *error holds one line per problem.
bool load_config(const std::string& path, TeleopConfig* out, std::string* error);
// The same on text already in memory; `source_name` is what the messages call the file.
bool parse_config(std::string_view text, const std::string& source_name, TeleopConfig* out,
                  std::string* error);

// The camera stream's URL for the operator page, from the box configs a station is given: the one
// with camera.device set, http://camera.bind:camera.port/stream, a wildcard bind replaced by the
// master config's link.peer. "" (and true) when none sets a device; false and *why when two do, or
// the bind is the wildcard and no master config names the slave's address.
bool camera_stream_url(const std::vector<TeleopConfig>& boxes, std::string* url, std::string* why);

const char* to_string(Role r);
const char* to_string(RtPolicy p);

// What docs/config.md must say of each key the parser accepts ("link.lost_after"), from the schema
// (rt/config/schema.cpp), the one home of the ranges: its range column ("[0.1, 2]",
// "[10, 5000], ≥ kp_min_deg_per_m"; "" for a key that is not a number) and, for a number, its
// default as the docs write it.
struct KeyDoc {
    std::string key, range, default_value;
};
std::vector<KeyDoc> key_docs();

}  // namespace teleop::config
