# Sourced by /init inside the rt tier's VM. Each suite is a shell function; `suite NAME FUNC` runs
# it with its output in /tmp/NAME.log and prints exactly one line
#   RT-RESULT NAME PASS|FAIL detail
# (on FAIL the log's tail follows, indented). RT-PLAN first names every suite, so the host notices
# one that never reported. A suite sets its detail by writing /tmp/detail.
IP=/usr/bin/ip TC=/usr/bin/tc  # iproute2's: busybox's ash prefers its own applets by bare name
exec 3>&1  # the console: a suite's own output goes to its log, its RT-FILE blocks to fd 3
RT_SUITES="modules realtime vcan hand-emu can-log rig netem rt-enforce latency cyclictest camera"
# rt.only=a,b on the kernel command line (RT_APPEND="rt.only=vcan" tools/rt-tier/run.sh) runs a subset
only=$(sed -n 's/.*rt\.only=\([^ ]*\).*/\1/p' /proc/cmdline)
[ -n "$only" ] && RT_SUITES=$(echo "$only" | tr ',' ' ')
# rt.budget=S (run.sh: its qemu timeout less what the later suites need): the rig stops by this
# uptime, SLOW, rather than let the timeout end the whole run
RT_BUDGET=$(sed -n 's/.*rt\.budget=\([0-9]*\).*/\1/p' /proc/cmdline); RT_BUDGET=${RT_BUDGET:-200}
over_budget() { [ "$(cut -d. -f1 /proc/uptime)" -ge "$RT_BUDGET" ]; }
echo "RT-PLAN $RT_SUITES"

suite() {
  local name=$1 fn=$2 rc t0 t1
  : > /tmp/detail
  t0=$(cut -d' ' -f1 /proc/uptime)
  "$fn" > "/tmp/$name.log" 2>&1; rc=$?
  t1=$(cut -d' ' -f1 /proc/uptime)
  local took; took=$(echo "$t1 - $t0" | bc)
  if [ $rc -eq 0 ]; then
    echo "RT-RESULT $name PASS $(cat /tmp/detail) [${took} s]"
  elif [ $rc -eq 76 ]; then  # recorded here, judged on the host (run.sh)
    echo "RT-RESULT $name DATA $(cat /tmp/detail) [${took} s]"
  elif [ $rc -eq 75 ]; then  # the emulated machine too slow to prove it (see docs/rt-tier.md)
    echo "RT-RESULT $name SLOW $(cat /tmp/detail) [${took} s]"
    tail -n 40 "/tmp/$name.log" | sed 's/^/    | /'
  else
    echo "RT-RESULT $name FAIL $(cat /tmp/detail) (exit $rc) [${took} s]"
    tail -n 40 "/tmp/$name.log" | sed 's/^/    | /'
  fi
}
detail() { echo "$*" > /tmp/detail; }

s_modules() {
  lsmod
  [ -z "$modfail" ] || { detail "insmod or vcan0 failed:$modfail"; return 1; }
  detail "$(wc -l < /lib/modules/order) modules loaded ($(tr '\n' ' ' < /lib/modules/order)), vcan0 up"
}

s_realtime() {
  uname -a
  [ "$(cat /sys/kernel/realtime 2>/dev/null)" = 1 ] || { detail "/sys/kernel/realtime is not 1"; return 1; }
  uname -v | grep -q PREEMPT_RT || { detail "uname -v lacks PREEMPT_RT"; return 1; }
  detail "$(uname -r), /sys/kernel/realtime = 1, PREEMPT_RT"
}

s_vcan() {
  test_rt_vcan || { detail "test_rt_vcan failed"; return 1; }
  grep -q SKIPPED "/tmp/vcan.log" && { detail "test_rt_vcan skipped tests inside the VM"; return 1; }
  detail "test_rt_vcan: $(grep -c '^\[       OK \]' /tmp/vcan.log) tests passed on vcan0"
}

s_hand_emu() {
  teleop-hand-emu --version && teleop-hand-emu --help >/dev/null || return 1
  teleop-hand-emu --can vcan9 && { detail "no error for a missing interface"; return 1; }
  # SIGTERM once it runs (its banner comes after the handlers): a bare sleep lost that race on a loaded host
  teleop-hand-emu --can vcan0 > /tmp/hand-emu-term.txt 2>&1 & local pid=$!
  wait_for $pid /tmp/hand-emu-term.txt "pucks" || { detail "teleop-hand-emu did not start"; return 1; }
  kill -TERM $pid; wait $pid; local rc=$?
  [ $rc -eq 0 ] || { detail "SIGTERM: exit $rc"; return 1; }
  detail "--version, --help, missing interface refused, SIGTERM exit 0"
}

. /rt/vm-rig.sh
. /rt/vm-netem.sh
. /rt/vm-rt.sh
. /rt/vm-profile.sh
. /rt/vm-camera.sh

for s in $RT_SUITES; do suite "$s" "s_$(echo "$s" | tr '-' '_')"; done
