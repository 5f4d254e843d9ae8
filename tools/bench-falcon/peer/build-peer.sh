#!/bin/bash
# Builds bench-falcon's side-by-side peer: libnifalcon's Stamper kinematics (one .cpp and the
# headers it needs from a checkout) and our C-ABI shim into build/peer/libfalcon_peer.so, which
# bench-falcon loads at run time (BENCH_FALCON_PEER overrides the path). Nothing of libnifalcon
# enters the repository: the checkout stays where it is.
#   tools/bench-falcon/peer/build-peer.sh [/path/to/libnifalcon]   (default ../peer/libnifalcon beside the tree)
# Get a checkout: git clone https://github.com/libnifalcon/libnifalcon
set -euo pipefail
src=${1:-$(cd "$(dirname "$0")/../../.." && pwd)/../peer/libnifalcon}
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../../.." && pwd)
out=$root/build/peer
if [[ ! -f $src/src/kinematic/FalconKinematicStamper.cpp ]]; then
    echo "build-peer: no libnifalcon checkout at $src (src/kinematic/FalconKinematicStamper.cpp missing)" >&2
    exit 1
fi
mkdir -p "$out"
# The same optimisation level as the project's default build (-O2), so the comparison is about
# the code, not the flags.
${CXX:-g++} -O2 -std=c++17 -fPIC -shared -w -I"$src/include" \
    "$src/src/kinematic/FalconKinematicStamper.cpp" "$here/stamper_shim.cc" -o "$out/libfalcon_peer.so"
echo "build-peer: $out/libfalcon_peer.so"
