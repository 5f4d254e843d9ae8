// Side-by-side peer for bench-falcon: libnifalcon's FalconKinematicStamper behind a C ABI, so the
// bench can dlopen it. Built outside the project's build by build-peer.sh against a libnifalcon
// checkout (never vendored); this file is ours, only its includes and calls are libnifalcon's.
// The timed unit is what libnifalcon's own loop does per tick: getPosition (its FK from the
// previous solution) then getForces at that position.
#include <array>

#include "falcon/kinematic/FalconKinematicStamper.h"

extern "C" {

void* peer_create() { return new libnifalcon::FalconKinematicStamper(true); }

void peer_destroy(void* k) { delete static_cast<libnifalcon::FalconKinematicStamper*>(k); }

// encoders in counts; force in N (Falcon frame); out: motor commands; pos: FK result [m].
int peer_tick(void* k, const int* encoders, const double* force, int* commands, double* pos) {
    auto* kin = static_cast<libnifalcon::FalconKinematicStamper*>(k);
    std::array<int, 3> enc{encoders[0], encoders[1], encoders[2]};
    std::array<double, 3> p{};
    if (!kin->getPosition(enc, p)) return 0;
    const std::array<double, 3> f{force[0], force[1], force[2]};
    std::array<int, 3> cmd{};
    if (!kin->getForces(p, f, cmd)) return 0;
    for (int i = 0; i < 3; ++i) {
        commands[i] = cmd[static_cast<std::size_t>(i)];
        pos[i] = p[static_cast<std::size_t>(i)];
    }
    return 1;
}

}  // extern "C"
