// bench-link --flood [seconds]: the link loop at 1 kHz on real time over loopback, quiet and then
// flooded at 100 k datagrams/s from a foreign port (random junk, then junk carrying the live
// session id), side by side in one run: session losses at lost_after = 20 and the slave step's
// exec time per phase, as `key: value` lines. Not real-time on a shared VM: read the p99 next to
// the quiet figure of the same run, never alone.
#pragma once

namespace teleop::bench {

int flood_main(double seconds_per_phase);

}  // namespace teleop::bench
