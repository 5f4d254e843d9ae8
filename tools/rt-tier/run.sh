#!/usr/bin/env bash
# make test-rt: the real-kernel tier. Fetches and unpacks the pinned PREEMPT_RT kernel
# (fetch-kernel.sh), builds the initramfs (mkinitramfs.sh), boots it under qemu (software
# emulation) with a timeout, and reads the serial console: one "RT-RESULT NAME PASS|FAIL" line per
# suite named in "RT-PLAN". Exits non-zero on a failed suite, a suite that never reported, a
# timeout or no RT-DONE. The candump log the VM sends back is written to build/rt/candump.log and
# checked here by the project's log tool and by can-utils' log2asc. docs/rt-tier.md.
set -uo pipefail
here=$(cd "$(dirname "$0")" && pwd)
. "$here/kernel.env"
out=${RT_OUT:-build/rt}
timeout_s=${RT_TIMEOUT:-240}
t_start=$(date +%s)
fail() { echo "test-rt: FAIL: $*"; echo "test-rt: $(( $(date +%s) - t_start )) s"; exit 1; }

"$here/fetch-kernel.sh" || fail "kernel package"
. "$out/kernel.selected"   # the pinned package, or the fallback fetch-kernel.sh announced
kver=${RT_KERNEL_PKG#linux-image-}
vmlinuz="$out/kernel/boot/vmlinuz-$kver"
"$here/mkinitramfs.sh" "$out/initrd.gz" || fail "initramfs"

# on the host: rt.policy = "enforce" must refuse a kernel that is not PREEMPT_RT
if [ "$(cat /sys/kernel/realtime 2>/dev/null)" != 1 ]; then
  key=$(mktemp -d); build/bin/teleop-keygen "$key/link.key" >/dev/null
  sed "s|/tmp/link.key|$key/link.key|" "$here/rt-enforce.toml" > "$key/enforce.toml"
  build/bin/teleopd --config "$key/enforce.toml" --duration 1 > "$key/out" 2>&1; rc=$?
  rm -rf "$key"
  [ $rc -eq 3 ] || fail "teleopd with rt.policy = enforce on the non-RT host exited $rc, not 3 (refused)"
  echo "test-rt: host kernel $(uname -r) is not PREEMPT_RT: teleopd rt.policy = enforce refused it (exit 3), as it must"
fi

# idle=halt: teleopd holds /dev/cpu_dma_latency at 0, which makes cpuidle poll instead of halt;
# a polling idle vCPU would take the host CPU the emulated working one needs. No isolcpus: an
# isolated vCPU takes no unpinned process, and the emulated machine needs both for the rig.
# clocksource=tsc tsc=reliable: under software emulation the kernel distrusts the TSC and falls
# back to the HPET, which the vDSO cannot read, so every clock_gettime became a system call and
# an emulated MMIO read (profile suite: 72 % of the CPU in the kernel with two boxes running; 27 %
# with the TSC). qemu's emulated TSC follows the host's clock, which is steady.
console="$out/console.log"
rm -f "$out/results.img" && truncate -s 64M "$out/results.img"   # the VM's /dev/vda, for files
echo "test-rt: booting $kver under qemu (software emulation, timeout ${timeout_s} s)"
timeout "$timeout_s" qemu-system-x86_64 -m 1024 -smp 2 -nographic -no-reboot -monitor none ${RT_QEMU_OPTS:-} \
  -kernel "$vmlinuz" -initrd "$out/initrd.gz" -drive "file=$out/results.img,format=raw,if=virtio" \
  -append "console=ttyS0 quiet panic=-1 idle=halt clocksource=tsc tsc=reliable rt.budget=$((timeout_s - 90)) ${RT_APPEND:-}" > "$console" 2>&1 < /dev/null
qrc=$?
tr -d '\r' < "$console" > "$console.tmp" && mv "$console.tmp" "$console"
[ $qrc -eq 124 ] && echo "test-rt: qemu timed out after ${timeout_s} s"

# The netem suite's recordings from the results disk, judged here by vm-netem.sh's netem_judge
# (the same awk the VM has; busybox awk on the emulated CPU took minutes over the CSVs).
netem_host() {
  local dir=$out/netem f rc
  rm -rf "$dir"; mkdir -p "$dir"
  for f in windows master-master.csv slave-slave.csv master-link.csv slave-link.csv master-loops.csv slave-loops.csv; do
    tar -xOf "$out/results.img" "netem-$f" > "$dir/$f" 2>/dev/null || { echo "test-rt: netem: $f is not on the results disk"; return 1; }
  done
  (NETEM_DIR=$dir NETEM_AWK=$here/netem-eval.awk; . "$here/vm-netem.sh"; netem_judge) > "$dir/rows.txt"; rc=$?
  sed 's/^/test-rt: netem: /' "$dir/rows.txt"
  # the fault matrix as markdown table rows (docs/faults.md takes them from a green run)
  { sed -n 's/^RT-NETEM-HEADER /| /p' "$dir/rows.txt" | sed 's/|/ | /g; s/$/ |/'
    sed -n 's/^RT-NETEM-HEADER //p' "$dir/rows.txt" | sed 's/[^|]*/ --- /g; s/^/|/; s/$/|/'
    sed -n 's/^RT-NETEM /| /p' "$dir/rows.txt" | sed 's/|/ | /g; s/$/ |/'; } | sed 's/^ | /| /; s/  */ /g' > "$out/faults-rows.md"
  echo "test-rt: fault matrix rows in $out/faults-rows.md"
  return $rc
}

status=0; slow=""
grep '^RT-KERNEL' "$console" | sed 's/^RT-KERNEL/test-rt: VM kernel:/'
grep '^RT-INFO' "$console" | sed 's/^RT-INFO /test-rt: /'
plan=$(sed -n 's/^RT-PLAN //p' "$console" | head -n1)
[ -n "$plan" ] || { echo "test-rt: no RT-PLAN line on the console (see $console)"; status=1; }
for s in $plan; do
  line=$(grep "^RT-RESULT $s " "$console" | head -n1)
  if [ -z "$line" ]; then echo "test-rt: suite $s: MISSING (no result line)"; status=1; continue; fi
  echo "test-rt: suite ${line#RT-RESULT }"
  case $line in
    "RT-RESULT $s PASS"*) ;;
    "RT-RESULT $s DATA"*)
      # Judged here: a safety invariant broken in any window fails the tier; windows that could
      # not be judged (a starved VM: the link already down when the fault began, too few
      # samples) leave the suite NOT PROVEN, fatal only with RT_STRICT=1 (docs/faults.md, "netem").
      netem_host; rc=$?
      case $rc in
        0) echo "test-rt: suite $s PASS (judged on the host)" ;;
        2) echo "test-rt: suite $s NOT PROVEN (judged on the host: no invariant failed, some faults not judged)"; slow="$slow $s" ;;
        *) echo "test-rt: suite $s FAIL (judged on the host: an invariant failed, docs/faults.md)"; status=1 ;;
      esac ;;
    "RT-RESULT $s SLOW"*) slow="$slow $s"; sed -n "/^RT-RESULT $s /,/^RT-/p" "$console" | grep '^    | ' | tail -n 12;;
    *) status=1; sed -n "/^RT-RESULT $s /,/^RT-/p" "$console" | grep '^    | ';;
  esac
done
grep -q '^RT-DONE' "$console" || { echo "test-rt: no RT-DONE marker (the VM did not finish)"; status=1; }

# the rig's logs, whole (the console has their tails)
for f in rig-hand-emu.txt rig-slave.txt rig-master.txt; do tar -xOf "$out/results.img" $f > "$out/$f" 2>/dev/null || rm -f "$out/$f"; done

# the candump log, in the tar archive the VM wrote to the results disk
rm -f "$out/candump.log"
if grep -q '^RT-FILE candump.log ' "$console"; then
  tar -xOf "$out/results.img" candump.log > "$out/candump.log" \
    || { echo "test-rt: the candump log is not on the results disk"; status=1; }
  "$here/check-canlog.sh" "$out/candump.log" || status=1
elif [[ " $plan " == *" can-log "* ]]; then
  echo "test-rt: no candump log came out of the VM"; status=1
fi


echo "test-rt: console log $console; $(( $(date +%s) - t_start )) s in all (limit 300 s)"
if [ -n "$slow" ]; then
  echo "test-rt: NOT PROVEN on this machine:$slow (a rig box stopped by the emulated CPUs' missed deadlines, or netem faults the starved VM left unjudged: see each suite's line above; docs/rt-tier.md, docs/faults.md)"
  [ "${RT_STRICT:-0}" = 1 ] && status=1
fi
[ $status -eq 0 ] && echo "test-rt: PASS${slow:+ (except the suites not proven above)}" || echo "test-rt: FAIL"
exit $status
