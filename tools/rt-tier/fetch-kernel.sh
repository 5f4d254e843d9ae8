#!/usr/bin/env bash
# Fetches the pinned PREEMPT_RT kernel package (kernel.env) into build/rt/ once and unpacks it into
# build/rt/kernel/ (no install: dpkg -x). Prints the package and version it uses.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
. "$here/kernel.env"
out=${RT_OUT:-build/rt}
deb="$out/${RT_KERNEL_PKG}_${RT_KERNEL_VERSION}_amd64.deb"
mkdir -p "$out"
echo "rt-tier: kernel package $RT_KERNEL_PKG=$RT_KERNEL_VERSION"
if [ ! -s "$deb" ]; then
  echo "rt-tier: downloading $RT_KERNEL_PKG=$RT_KERNEL_VERSION (about 70 MB, cached in $out)"
  get() { (cd "$out" && apt-get download -q "$RT_KERNEL_PKG=$RT_KERNEL_VERSION" 2>&1 | grep -v '^W: Download is performed unsandboxed' || true); }
  get
  # a fresh machine may have no package lists yet (or stale ones): update once and retry
  if [ ! -s "$deb" ] && [ "$(id -u)" -eq 0 ]; then apt-get update -qq && get; fi
  [ -s "$deb" ] || { echo "rt-tier: apt-get download did not produce $deb (apt-get update? is $RT_KERNEL_VERSION still in the archive? see kernel.env)" >&2; exit 1; }
fi
stamp="$out/kernel/.unpacked-$RT_KERNEL_VERSION"
if [ ! -e "$stamp" ]; then
  rm -rf "$out/kernel"
  mkdir -p "$out/kernel"
  dpkg -x "$deb" "$out/kernel"
  touch "$stamp"
fi
