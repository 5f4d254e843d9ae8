// The Novint Falcon's force ceiling: Novint's "> 8.9 N" maximum force (paper §3.1). The one home
// of this safety limit: the driver never passes on more (FalconConfig::force_limit_n may only lower
// it), and the config key control.force.falcon_force_limit_n, whose default it is, may only lower
// it too (its range's upper bound reads this constant, rt/config/schema.cpp).
#pragma once

namespace teleop::falcon {

inline constexpr double kMaxForceN = 8.9;

}  // namespace teleop::falcon
