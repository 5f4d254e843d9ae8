#!/usr/bin/env bash
# Fetches the PREEMPT_RT kernel package into build/rt/ once and unpacks it into build/rt/kernel/
# (no install: dpkg -x). The pinned one (kernel.env) first: from the cache, else apt-get download.
# Debian keeps only the newest build of a kernel ABI in the archive, so the pin breaks the day it is
# superseded: then the current build that linux-image-rt-amd64 depends on (apt-cache) is used, and
# said loudly; offline, a build cached earlier. Writes the choice to build/rt/kernel.selected,
# which run.sh and mkinitramfs.sh read, and prints it.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
. "$here/kernel.env"
out=${RT_OUT:-build/rt}
mkdir -p "$out"
deb_of() { echo "$out/${1}_${2}_amd64.deb"; }
download() {  # download PKG VERSION: apt-get download into $out; 0 if the .deb is there
  local deb; deb=$(deb_of "$1" "$2")
  [ -s "$deb" ] && return 0
  echo "rt-tier: downloading $1=$2 (about 70 MB, cached in $out)"
  (cd "$out" && apt-get download -q "$1=$2" 2>&1 | grep -v '^W: Download is performed unsandboxed' || true)
  [ -s "$deb" ]
}
current_rt() {  # the build linux-image-rt-amd64 depends on now, as "PKG VERSION"
  local pkg ver
  pkg=$(apt-cache depends linux-image-rt-amd64 2>/dev/null | sed -n 's/^ *Depends: \(linux-image-[0-9].*-rt-amd64\)$/\1/p' | head -n1)
  [ -n "$pkg" ] || return 1
  ver=$(apt-cache policy "$pkg" 2>/dev/null | sed -n 's/^ *Candidate: //p' | head -n1)
  [ -n "$ver" ] && [ "$ver" != "(none)" ] || return 1
  echo "$pkg $ver"
}
loud() { echo "rt-tier: ******** $* ********" >&2; }

pkg=$RT_KERNEL_PKG ver=$RT_KERNEL_VERSION
if ! download "$pkg" "$ver"; then
  # a fresh machine may have no package lists yet (or stale ones): update once and retry
  [ "$(id -u)" -eq 0 ] && apt-get update -qq 2>/dev/null || true
  if ! download "$pkg" "$ver"; then
    loud "the pinned kernel $pkg=$ver (tools/rt-tier/kernel.env) cannot be downloaded: superseded in the archive, or offline"
    if cur=$(current_rt) && download ${cur% *} ${cur#* }; then
      pkg=${cur% *} ver=${cur#* }
      loud "USING $pkg=$ver instead: the current linux-image-rt-amd64 dependency (apt-cache). Pin it in kernel.env"
    else
      cached=$(ls -t "$out"/linux-image-*-rt-amd64_*_amd64.deb 2>/dev/null | head -n1 || true)
      [ -n "$cached" ] || { echo "rt-tier: no PREEMPT_RT kernel package: neither $RT_KERNEL_PKG=$RT_KERNEL_VERSION nor the current linux-image-rt-amd64 dependency could be downloaded, and none is cached in $out" >&2; exit 1; }
      base=${cached##*/}; pkg=${base%%_*}; ver=${base#*_}; ver=${ver%_amd64.deb}
      loud "USING the cached $pkg=$ver ($cached): nothing newer could be resolved or downloaded"
    fi
  fi
fi
echo "rt-tier: kernel package $pkg=$ver$([ "$pkg=$ver" = "$RT_KERNEL_PKG=$RT_KERNEL_VERSION" ] && echo " (pinned)" || echo " (NOT the pinned $RT_KERNEL_PKG=$RT_KERNEL_VERSION)")"
printf 'RT_KERNEL_PKG=%s\nRT_KERNEL_VERSION=%s\n' "$pkg" "$ver" > "$out/kernel.selected"
stamp="$out/kernel/.unpacked-$pkg-$ver"
if [ ! -e "$stamp" ]; then
  rm -rf "$out/kernel"
  mkdir -p "$out/kernel"
  dpkg -x "$(deb_of "$pkg" "$ver")" "$out/kernel"
  touch "$stamp"
fi
