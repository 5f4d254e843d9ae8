# profile: where the emulated CPUs' time goes (in no default plan: RT_APPEND="rt.only=profile";
# the benches only with RT_EXTRA_BINS="build/bin/bench-falcon build/bin/bench-control"). Prints to
# the console: the clock source, the benches, each box alone, then the rig's three processes
# together with every thread's CPU time (/proc/PID/task/*/stat) over a fixed span.
s_profile() { s_profile_body >&3 2>&1; }

cpu_of() {  # cpu_of PID: "name utime+stime (ticks)" per thread
  local t
  for t in /proc/$1/task/*; do
    awk '{ sub(/^[0-9]+ \(/, ""); n = $0; sub(/\).*/, "", n); sub(/^[^)]*\) /, ""); printf "  %-16s %5d ticks\n", n, $12 + $13 }' "$t/stat"
  done
}

s_profile_body() {
  echo "clocksource: $(cat /sys/devices/system/clocksource/clocksource0/current_clocksource) (available: $(cat /sys/devices/system/clocksource/clocksource0/available_clocksource))"
  echo "cmdline: $(cat /proc/cmdline)"
  echo "vCPU speed probe: $(cpu_probe)"
  mkdir -p /tmp/b/tools/deploy /tmp/b/tests/control && cp /etc/teleop/objects.toml /tmp/b/tools/deploy/
  for b in bench-falcon bench-control; do command -v $b >/dev/null && { echo "== $b"; (cd /tmp/b && $b); }; done
  rig_up
  echo "== master alone, 3 s"
  $IP netns exec master teleopd --config /rt/rig-master.toml --duration 3; echo "exit $?"
  echo "== hand-emu + slave alone, 3 s"
  teleop-hand-emu --can vcan0 --object tennis-ball --priority 85 --idle-wait-ms 8 > /tmp/pe.txt 2>&1 & local h=$!
  sleep 1
  teleopd --config /rt/rig-slave.toml --duration 3; echo "exit $?"
  kill -TERM $h; wait $h; cat /tmp/pe.txt
  echo "== all three: CPU ticks (1/$(getconf CLK_TCK 2>/dev/null || echo 100) s) per thread over 5 s, after 3 s"
  mkdir -p /tmp/prof; rig_start /tmp/prof || { cat /tmp/prof/*.txt; return 0; }
  sleep 3
  local p; for p in $HAND $SLAVE $MASTER; do echo "pid $p start"; cpu_of $p; done
  head -n 1 /proc/stat
  sleep 5
  for p in $HAND $SLAVE $MASTER; do echo "pid $p end"; cpu_of $p; done
  head -n 1 /proc/stat
  top -b -n 1 | head -n 4
  echo "vCPU speed probe: $(cpu_probe)"
  rig_stop /tmp/prof
  cat /tmp/prof/*.txt
}
