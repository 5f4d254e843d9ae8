// teleopd's exit codes (docs/teleopd.md): scripts and systemd tell the failure apart by them.
#pragma once

namespace teleop::teleopd {

enum Exit : int {
    kOk = 0,             // stopped by SIGINT/SIGTERM, a stop command, --duration, or the scripted operator finished
    kCheckFailed = 1,    // --check found something to fix
    kConfig = 2,         // the config file is missing or invalid (units: RestartPreventExitStatus)
    kRealtime = 3,       // rt.policy = "enforce" and the machine cannot give what it asks (same)
    kDevice = 4,         // the hand or the Falcon did not start (CAN, USB, firmware)
    kLink = 5,           // key file or socket could not be set up
    kTripped = 6,        // a loop missed its deadlines: the rate supervisor stopped the box
    kFault = 7,          // a device fault during the run (hand fault, Falcon disconnect)
    kTelemetry = 8,      // the telemetry or command segment could not be created, or telemetry was truncated while running
    kInUse = 9,          // another instance holds one of this box's devices or its telemetry name
    kUsage = 64,         // bad command line (EX_USAGE)
};

}  // namespace teleop::teleopd
