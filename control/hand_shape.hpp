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

}  // namespace teleop::control
