#!/usr/bin/env bash
# Installs the Debian 12 packages the project needs. Quiet when all are present; runs
# `apt-get update` only when something is missing; not root and missing: prints the command, fails.
#   tools/deps.sh            what building and testing need (make deps), and the npm packages of
#                            tests/station/foxglove-interop (npm ci, the versions its package-lock.json
#                            pins; again only when that lock changed)
#   tools/deps.sh --runtime  what a rig box that runs copied binaries needs (make deps-runtime):
#                            the shared libraries teleopd and teleop-camera link, gnuplot for teleop-plot, cyclictest,
#                            can-utils and iproute2 for the checks in docs/deploy.md
set -euo pipefail
if [ "${1:-}" = "--runtime" ]; then
  PACKAGES=(libusb-1.0-0 libsodium23 libtomlplusplus3 libjpeg62-turbo gnuplot-nox rt-tests can-utils iproute2 stress-ng)
else
  PACKAGES=(
    g++ make pkg-config
    libeigen3-dev libusb-1.0-0-dev libcmocka-dev libsodium-dev libtomlplusplus-dev libjpeg62-turbo-dev
    libboost-dev rt-tests can-utils gnuplot-nox umockdev libumockdev-dev iproute2
    qemu-system-x86 busybox-static cpio stress-ng
    clang-14 libclang-rt-14-dev
    psignifit
    nlohmann-json3-dev chromium chromium-driver python3-selenium
    nodejs npm
  )
fi
missing=()
for p in "${PACKAGES[@]}"; do
  # npm: also a Node.js build that bundles it (NodeSource's nodejs provides npm, and Debian's npm
  # package conflicts with it)
  if [ "$p" = npm ] && command -v npm >/dev/null; then continue; fi
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -gt 0 ]; then
  cmd="apt-get install -y --no-install-recommends ${missing[*]}"
  if [ "$(id -u)" -ne 0 ]; then
    echo "make deps: missing Debian packages: ${missing[*]}" >&2
    echo "make deps: run as root:  apt-get update && $cmd" >&2
    exit 1
  fi
  echo "make deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
[ "${1:-}" = "--runtime" ] && exit 0

# Foxglove's client library for test_station_foxglove_interop (no Debian package has it): the
# versions the lock pins, installed afresh by npm ci when the lock differs from the installed one's.
interop="$(dirname "$0")/../tests/station/foxglove-interop"
if ! cmp -s "$interop/package-lock.json" "$interop/node_modules/.teleop-installed-lock"; then
  echo "make deps: npm ci in tests/station/foxglove-interop"
  (cd "$interop" && npm ci --ignore-scripts --no-audit --no-fund --loglevel=error >/dev/null)
  cp "$interop/package-lock.json" "$interop/node_modules/.teleop-installed-lock"
fi
