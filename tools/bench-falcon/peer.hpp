// bench-falcon's side-by-side peer: libnifalcon's Stamper kinematics, loaded at run time from
// the shared object tools/bench-falcon/peer/build-peer.sh builds (never linked into the product).
#pragma once

#include <string>

namespace bench_falcon {

class Peer {
public:
    // Loads $BENCH_FALCON_PEER or build/peer/libfalcon_peer.so; available() says whether it did,
    // why_not() why not.
    Peer();
    ~Peer();
    Peer(const Peer&) = delete;
    Peer& operator=(const Peer&) = delete;

    bool available() const noexcept { return lib_ != nullptr; }
    const std::string& why_not() const noexcept { return why_not_; }
    // A fresh FalconKinematicStamper (its FK starts from its own initial position).
    void restart();
    // One libnifalcon tick: getPosition (FK from its previous solution) then getForces there.
    bool tick(const int encoders[3], const double force[3], int commands[3], double position[3]) noexcept {
        return tick_(kin_, encoders, force, commands, position) != 0;
    }

private:
    using CreateFn = void* (*)();
    using DestroyFn = void (*)(void*);
    using TickFn = int (*)(void*, const int*, const double*, int*, double*);
    void* lib_ = nullptr;
    void* kin_ = nullptr;
    CreateFn create_ = nullptr;
    DestroyFn destroy_ = nullptr;
    TickFn tick_ = nullptr;
    std::string why_not_;
};

}  // namespace bench_falcon
