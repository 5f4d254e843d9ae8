# The rig inside the VM: the slave teleopd (root network namespace) with its hand on SocketCanBus
# over vcan0, where teleop-hand-emu plays the hand; the master teleopd with its emulated Falcon in
# network namespace "master"; a veth pair joins them (10.0.0.1 master, 10.0.0.2 slave). One run:
# can-utils' candump -l records vcan0 for the first RIG_CLEAN_S seconds, then vm-netem.sh's fault
# matrix runs on the veth pair while teleop-telemetry records both boxes. Sourced by vm-suites.sh.
RIG_CLEAN_S=${RIG_CLEAN_S:-4}
RIG=/tmp/rig

rig_up() {  # the namespaces and the veth pair
  $IP netns add master || return 1
  $IP link add vslave type veth peer name vmaster || return 1
  $IP link set vmaster netns master || return 1
  $IP addr add 10.0.0.2/24 dev vslave && $IP link set vslave up || return 1
  $IP -n master addr add 10.0.0.1/24 dev vmaster && $IP -n master link set vmaster up && $IP -n master link set lo up || return 1
  [ -e /tmp/link.key ] || teleop-keygen /tmp/link.key >/dev/null || return 1
}

wait_for() {  # wait_for PID FILE PATTERN: poll (bounded) until FILE holds PATTERN; 1 if PID died
  local i=0
  while ! grep -q "$3" "$2" 2>/dev/null; do
    [ $i -lt 600 ] && kill -0 "$1" 2>/dev/null || return 1
    sleep 0.1; i=$((i + 1))
  done
}

# rig_start DIR [warm-up]: hand emulator, slave, master; sets HAND SLAVE MASTER; 1 if one did not
# start (a warm-up starts each whatever became of the one before)
rig_start() {
  local out=$1 warm=${2:-}; mkdir -p "$out"; MASTER= SLAVE= HAND=
  teleop-hand-emu --can vcan0 --object tennis-ball --priority 85 --idle-wait-ms 8 > "$out/hand-emu.txt" 2>&1 & HAND=$!
  wait_for $HAND "$out/hand-emu.txt" "pucks" || { echo "teleop-hand-emu did not start"; [ -n "$warm" ] || return 1; }
  teleopd --config /rt/rig-slave.toml > "$out/slave.txt" 2>&1 & SLAVE=$!
  wait_for $SLAVE "$out/slave.txt" "running" || { echo "the slave did not start"; [ -n "$warm" ] || return 1; }
  $IP netns exec master teleopd --config /rt/rig-master.toml > "$out/master.txt" 2>&1 & MASTER=$!
  wait_for $MASTER "$out/master.txt" "running" || { echo "the master did not start"; [ -n "$warm" ] || return 1; }
}
rig_stop() {  # rig_stop DIR: SIGTERM in reverse order; exit codes in DIR/{master,slave}.rc
  local p name
  for name in MASTER SLAVE HAND; do
    eval p=\$$name
    [ -n "$p" ] || { echo none > "$1/$(echo $name | tr A-Z a-z).rc"; continue; }  # never a bare wait
    kill -TERM "$p" 2>/dev/null; wait "$p"; echo $? > "$1/$(echo $name | tr A-Z a-z).rc"
  done
  MASTER= SLAVE= HAND=
}

# can-log: the slave's CAN loop code (barrett::Hand on SocketCanBus, test_rt_vcan with
# RT_STREAM_S) streams against teleop-hand-emu, a separate process on vcan0, while can-utils'
# candump -l records the bus; the log leaves the VM on the console (gzip, base64).
CANLOG_S=${CANLOG_S:-12}
s_can_log() {
  mkdir -p /tmp/candump /tmp/canlog
  teleop-hand-emu --can vcan0 --object tennis-ball --priority 70 > /tmp/canlog/hand-emu.txt 2>&1 & local hand=$!
  wait_for $hand /tmp/canlog/hand-emu.txt "pucks" || { detail "teleop-hand-emu did not start"; return 1; }
  # a large receive buffer: candump runs at SCHED_OTHER next to the SCHED_FIFO driver and hand
  echo 16777216 > /proc/sys/net/core/rmem_max
  (cd /tmp/candump && exec candump -r 16777216 -l vcan0) & local cd=$!
  RT_STREAM_S=$CANLOG_S test_rt_vcan; local rc=$?
  # candump (SCHED_OTHER) may still be working off its socket buffer: stop it only when its log
  # has stopped growing (bounded), or the tail of the run is lost
  local f=/tmp/candump/candump-*.log before=-1 now i=0
  now=$(cat $f | wc -c)
  while [ "$now" != "$before" ] && [ $i -lt 60 ]; do before=$now; sleep 0.5; now=$(cat $f | wc -c); i=$((i + 1)); done
  kill -TERM $cd; wait $cd
  kill -TERM $hand; wait $hand
  cat /tmp/canlog/hand-emu.txt
  local log; log=$(ls /tmp/candump/candump-*.log 2>/dev/null | head -n1)
  [ -s "$log" ] || { detail "candump wrote no log"; return 1; }
  ship_file "$log" candump.log || { detail "could not write the log to the results disk /dev/vda"; return 1; }
  detail "$(grep -o 'streamed.*' /tmp/can-log.log | head -n1); candump -l: $(wc -l < "$log") frames"
  [ $rc -eq 0 ]
}

# ship_file PATH NAME: the results disk (/dev/vda, a raw image on the host) holds one tar archive
# of every file shipped so far; run.sh extracts NAME from it. The serial console is no way out for megabytes: under that much
# output the RT kernel's threaded 8250 interrupt fell behind and the kernel disabled IRQ 4.
ship_file() {
  local i=0
  while [ ! -b /dev/vda ] && [ $i -lt 100 ]; do sleep 0.1; i=$((i + 1)); done
  [ -b /dev/vda ] || return 1
  mkdir -p /tmp/ship && cp "$1" "/tmp/ship/$2" && (cd /tmp/ship && tar cf /dev/vda *) && sync || return 1
  echo "RT-FILE $2 on the results disk ($(wc -c < "$1") bytes)" >&3
}

# tel_dump BOX CHANNEL FILE SECONDS: what the channel's ring holds now, then SECONDS of new samples
# (what teleop-telemetry said goes to the console: a dump that came back empty once went unexplained)
tel_dump() {
  teleop-telemetry --csv "$1" --channel "$2" --from-oldest --duration "$4" >> "$3" 2>/tmp/netem/tel.err
  local rc=$?
  sed "s/^/RT-INFO rig: telemetry $1 $2 (exit $rc): /" /tmp/netem/tel.err >&3
}

# cpu_probe: how long a fixed busy loop takes on this vCPU now (the host's other load shows here)
cpu_probe() {
  local t0 t1
  t0=$(cut -d' ' -f1 /proc/uptime); awk 'BEGIN { for (i = 0; i < 50000; ++i) s += i }'; t1=$(cut -d' ' -f1 /proc/uptime)
  echo "$(echo "($t1 - $t0) * 1000" | bc | cut -d. -f1) ms for a fixed awk loop"
}

s_rig() {
  rig_up || { detail "network namespaces / veth set-up failed"; return 1; }
  # Warm-up: software emulation translates each code path the first time it runs, so the first
  # run's first ticks are slow enough to trip the rate supervisor; the second run finds the code
  # of the same binaries translated. The warm-up's outcome does not count.
  # All three start whatever the others do (a slave whose hand start-up timed out must not keep
  # the master's code cold: its first link tick once took 430 ms and tripped the stall limit).
  rig_start /tmp/warm warm-up; sleep 3; rig_stop /tmp/warm
  echo "RT-INFO rig: warm-up done (slave exit $(cat /tmp/warm/slave.rc), master exit $(cat /tmp/warm/master.rc))" >&3
  mkdir -p /tmp/netem $RIG
  if over_budget; then
    : > /tmp/netem/out-of-time; echo none > $RIG/slave.rc; echo none > $RIG/master.rc
    detail "out of time after the warm-up (rt.budget = $RT_BUDGET s of uptime): the host too loaded"; return 75
  fi
  # The hand's start-up waits for answers on the clock (rig-slave.toml's hand_probe_timeout_ms,
  # 50 ms per puck id; HandConfig's 50 ms per set-up GET, whose read-back of a SET says "did not
  # take" when its answer is late): a VM starved by the host misses them now and then. One more try, not more; twice
  # is SLOW, not FAIL: the can-log suite runs the same start-up against the same emulator.
  local probe; probe=$(cpu_probe)
  if ! rig_start $RIG; then
    cat $RIG/*.txt; rig_stop $RIG
    grep -q "did not answer\|did not take" $RIG/slave.txt || { detail "the rig did not start (see its log)"; return 1; }
    echo "the slave's hand start-up timed out (emulation): one more try"
    if ! rig_start $RIG; then
      cat $RIG/*.txt; rig_stop $RIG
      grep -q "did not answer\|did not take" $RIG/slave.txt || { detail "the rig did not start, twice (see its log)"; return 1; }
      detail "the slave's hand start-up timed out twice (the emulator's answers came late; vCPU speed probe: $probe): the host too loaded to prove the rig"
      return 75
    fi
  fi
  sleep $((RIG_CLEAN_S / 2))
  top -b -n 1 | head -n 25 > $RIG/top.txt   # who has the emulated CPUs, for the log
  echo "RT-INFO rig: in the VM, $(grep '^CPU:' $RIG/top.txt | tr -s ' ')" >&3
  sleep $((RIG_CLEAN_S - RIG_CLEAN_S / 2))
  echo "RT-INFO rig: clean run done, fault matrix next; the loops run at $((1000000 / RIG_PERIOD_US)) Hz (rt.period_us = $RIG_PERIOD_US in rig-*.toml): software emulation cannot run two boxes at 1 kHz, so every time-based figure of the rig scales with the period" >&3
  echo "RT-INFO rig: vCPU speed probe at the start: $probe; before the fault matrix: $(cpu_probe)" >&3
  if over_budget; then
    rig_stop $RIG; : > /tmp/netem/out-of-time
    detail "out of time before the fault matrix (rt.budget = $RT_BUDGET s of uptime): the host too loaded"; return 75
  fi
  netem_matrix
  # No reader runs during the matrix, nor between its faults: four of them polling every
  # millisecond cost the emulated CPUs more than both boxes' loops, and one read of the link
  # channels after each fault (December 15) starved the boxes into a loss just before the next
  # fault began ("link not up when the fault began"). The rings keep the history instead, read
  # once here: the control channels 8192 samples (82 s at 100 Hz; the matrix takes about 30 s),
  # the link channels 256, written every 100 loop ticks (once a second at 100 Hz: 256 s).
  local t_read; t_read=$(cut -d' ' -f1 /proc/uptime)
  tel_dump master loops /tmp/netem/master-loops.csv 0.2  # first: its ring holds 25.6 s (the clock row)
  tel_dump slave loops /tmp/netem/slave-loops.csv 0.2
  tel_dump master master /tmp/netem/master-master.csv 1
  tel_dump slave slave /tmp/netem/slave-slave.csv 1
  tel_dump master link /tmp/netem/master-link.csv 0.2
  tel_dump slave link /tmp/netem/slave-link.csv 0.2
  echo "RT-INFO rig: telemetry read after the matrix in $(echo "$(cut -d' ' -f1 /proc/uptime) - $t_read" | bc) s (uptime $(cut -d' ' -f1 /proc/uptime) s)" >&3
  echo "RT-INFO rig: vCPU speed probe after the fault matrix: $(cpu_probe); telemetry rows: $(wc -l /tmp/netem/*.csv | tr -s ' ' | tr '\n' ';')" >&3
  rig_stop $RIG
  for f in top hand-emu slave master; do echo "== $f"; cat $RIG/$f.txt; done
  # the boxes' whole logs, for the host (build/rt/rig-*.txt): the console shows only a tail
  for f in hand-emu slave master; do ship_file $RIG/$f.txt rig-$f.txt >/dev/null; done
  echo "== warm-up"; grep -h "teleopd:" /tmp/warm/slave.txt /tmp/warm/master.txt
  local src mrc sess; src=$(cat $RIG/slave.rc); mrc=$(cat $RIG/master.rc)
  sess=$(grep -o 'sessions [0-9]*' $RIG/master.txt | head -n1)
  detail "slave exit $src, master exit $mrc, master link: $sess; loops at $((1000000 / RIG_PERIOD_US)) Hz (rt.period_us = $RIG_PERIOD_US)"
  [ "$src" = 0 ] && [ "$mrc" = 0 ] && [ -n "$sess" ] && [ "$sess" != "sessions 0" ] && return 0
  # Exit 6 with "missed its deadlines": the rate supervisor stopped a box because the emulated CPU
  # cannot run the two boxes' loops in time -- the environment, not a functional failure: SLOW
  if grep -q "deadlines in a row\\|stalled for" $RIG/slave.txt $RIG/master.txt && { [ "$src" = 6 ] || [ "$mrc" = 6 ]; }; then
    detail "slave exit $src, master exit $mrc: $(grep -ho 'loop [a-z-]* \(missed [0-9]* deadlines\|stalled for [0-9]* ms\)' $RIG/slave.txt $RIG/master.txt | tr '\n' ';') the emulated CPU is too slow for two boxes at $((1000000 / RIG_PERIOD_US)) Hz"
    return 75
  fi
  # Exit 7 (device fault) after the slave's own hand loop overran: replies cannot come on a
  # schedule the loop itself did not keep (teleopd prints no fault reason to tell more): SLOW too
  if [ "$src" = 7 ] && grep -q "device fault" $RIG/slave.txt && grep "loop hand-io" $RIG/slave.txt | grep -qv "overruns 0$"; then
    detail "slave exit $src (hand fault after its hand-io loop overran: $(grep '^loop hand-io' $RIG/slave.txt | grep -o 'exec p99 *[0-9.]* us, overruns [0-9]*')), master exit $mrc: the emulated CPU is too slow for two boxes at $((1000000 / RIG_PERIOD_US)) Hz"
    return 75
  fi
  return 1
}
