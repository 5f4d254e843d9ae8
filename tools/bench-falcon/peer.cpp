#include "tools/bench-falcon/peer.hpp"

#include <dlfcn.h>

#include <cstdlib>

namespace bench_falcon {

Peer::Peer() {
    const char* env = std::getenv("BENCH_FALCON_PEER");
    const std::string path = env != nullptr && *env != '\0' ? env : "build/peer/libfalcon_peer.so";
    lib_ = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (lib_ == nullptr) {
        const char* e = dlerror();
        why_not_ = "cannot load " + path + " (" + (e != nullptr ? e : "?") +
                   "); build it with tools/bench-falcon/peer/build-peer.sh <libnifalcon checkout>";
        return;
    }
    create_ = reinterpret_cast<CreateFn>(dlsym(lib_, "peer_create"));
    destroy_ = reinterpret_cast<DestroyFn>(dlsym(lib_, "peer_destroy"));
    tick_ = reinterpret_cast<TickFn>(dlsym(lib_, "peer_tick"));
    if (create_ == nullptr || destroy_ == nullptr || tick_ == nullptr) {
        why_not_ = path + " lacks peer_create/peer_destroy/peer_tick: rebuild it with build-peer.sh";
        dlclose(lib_);
        lib_ = nullptr;
        return;
    }
    kin_ = create_();
}

Peer::~Peer() {
    if (lib_ == nullptr) return;
    destroy_(kin_);
    dlclose(lib_);
}

void Peer::restart() {
    destroy_(kin_);
    kin_ = create_();
}

}  // namespace bench_falcon
