#!/usr/bin/env bash
# mkinitramfs.sh OUT.cpio.gz: the rt tier's initramfs. Static busybox; the kernel modules the
# suites need (modules.sh resolves their dependencies); the project's programs and suites as built
# by the Makefile (dynamic: copied with every shared library ldd names, and the loader); iproute2's
# ip and tc, can-utils' candump and rt-tests' cyclictest the same way; the configs and scripts of
# this directory. Debug info is stripped from the copies to keep the image small.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
. "$here/kernel.env"
out=$1
# the package fetch-kernel.sh chose: the pinned one, or the fallback it announced
[ -s "${RT_OUT:-build/rt}/kernel.selected" ] && . "${RT_OUT:-build/rt}/kernel.selected"
root=${RT_OUT:-build/rt}/root
kver=${RT_KERNEL_PKG#linux-image-}
moddir=${RT_OUT:-build/rt}/kernel/lib/modules/$kver
MODULES=(can can-raw can-dev vcan veth sch_netem virtio_blk virtio_pci vivid)  # virtio: the results disk; vivid: the camera suite
PROJECT_BINS=(build/bin/teleopd build/bin/teleop-hand-emu build/bin/teleop-telemetry build/bin/teleop-keygen
              build/bin/teleop-latency build/tests/test_rt_vcan build/bin/teleop-camera build/tests/test_rt_camera)
# RT_EXTRA_BINS: more of the project's programs, e.g. the benches for the profile suite
PROJECT_BINS+=(${RT_EXTRA_BINS:-})
HOST_BINS=(/usr/sbin/ip /usr/sbin/tc /usr/bin/candump /usr/bin/cangen /usr/bin/cyclictest)

rm -rf "$root"
mkdir -p "$root"/{bin,sbin,etc/teleop,proc,sys,dev,tmp,run,lib/modules,rt,var/run}
cp /bin/busybox "$root/bin/busybox"
: > "$root/lib/modules/order"
# the resolved load order is cached next to the unpacked kernel, keyed by the module list
order=${RT_OUT:-build/rt}/modules-$kver.order
if [ ! -s "$order" ] || [ "$(head -n1 "$order")" != "# ${MODULES[*]}" ]; then
  { echo "# ${MODULES[*]}"; "$here/modules.sh" "$moddir" "${MODULES[@]}"; } > "$order.tmp" && mv "$order.tmp" "$order"
fi
while IFS= read -r ko; do
  cp "$moddir/$ko" "$root/lib/modules/"
  echo "${ko##*/}" >> "$root/lib/modules/order"
done < <(grep -v '^#' "$order")

copy_with_libs() {  # $1 binary, $2 destination dir in the image
  local bin=$1 dest=$2
  [ -x "$bin" ] || { echo "mkinitramfs: $bin is missing (build it first)" >&2; exit 1; }
  mkdir -p "$root$dest"
  strip --strip-debug -o "$root$dest/$(basename "$bin")" "$bin"
  local lib
  for lib in $(ldd "$bin" | grep -o '/[^ ]*' ); do
    [ -e "$root$lib" ] && continue
    mkdir -p "$root$(dirname "$lib")"
    cp -L "$lib" "$root$lib"
  done
}
for b in "${PROJECT_BINS[@]}"; do copy_with_libs "$b" /bin; done
for b in "${HOST_BINS[@]}"; do copy_with_libs "$b" /usr/bin; done
cp "$here/init" "$root/init"
cp "$here"/vm-*.sh "$here"/*.awk "$here"/*.toml "$root/rt/"
cp "$here/../deploy/objects.toml" "$root/etc/teleop/objects.toml"
chmod +x "$root/init"
echo "$RT_KERNEL_PKG $RT_KERNEL_VERSION" > "$root/etc/rt-kernel"
(cd "$root" && find . | cpio -o -H newc --quiet | gzip -1) > "$out"
echo "rt-tier: initramfs $out ($(du -h "$out" | cut -f1))"
