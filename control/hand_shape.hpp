// The BH8-280 as every layer sees it: how many fingers and axes, and where on a finger its force
// acts. The one home of these facts (control/ is the layer every other one may include: it needs
// only the standard library).
#pragma once

namespace teleop::control {

inline constexpr int kFingers = 3;  // F1 F2 F3
inline constexpr int kAxes = 4;     // F1 F2 F3 spread: the order everywhere, on the wire too
// Distance from a finger's strain-gauge joint to its fingertip contact: F_si = tau / lever turns
// the joint torque into the finger force of Eq. (12) and the caps. The default of the config key
// devices.finger_lever_m (docs/config.md).
inline constexpr double kFingerLeverM = 0.05;
// A digit's drive stiffness k_d [N·m/rad] between the worm output and the link: the compliance the
// finger guard allows at the cap (lever / k_d rad per N). The real BH8-280's is UNCONFIRMED
// (docs/barretthand.md); this is the value the emulated hand models (drivers/hand_emu
// HandEmuConfig::drive_stiffness).
inline constexpr double kDriveStiffnessNmPerRad = 15.0;

}  // namespace teleop::control
