# The rig inside the VM: the slave teleopd (root network namespace) with its hand on SocketCanBus
# over vcan0, where teleop-hand-emu plays the hand; the master teleopd with its emulated Falcon in
# network namespace "master"; a veth pair joins them (10.0.0.1 master, 10.0.0.2 slave). One run:
# can-utils' candump -l records vcan0 for the first RIG_CLEAN_S seconds, then vm-netem.sh's fault
# matrix runs on the veth pair while teleop-telemetry records both boxes. Sourced by vm-suites.sh.
RIG_CLEAN_S=${RIG_CLEAN_S:-12}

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

s_rig() {
  rig_up || { detail "network namespaces / veth set-up failed"; return 1; }
  local out=/tmp/rig; mkdir -p $out /tmp/candump /tmp/netem
  teleop-hand-emu --can vcan0 --object tennis_ball --priority 70 > $out/hand-emu.txt 2>&1 & local hand=$!
  wait_for $hand $out/hand-emu.txt "pucks" || { detail "teleop-hand-emu did not start"; cat $out/hand-emu.txt; return 1; }
  (cd /tmp/candump && exec candump -l vcan0) & local cd=$!
  teleopd --config /rt/rig-slave.toml > $out/slave.txt 2>&1 & local slave=$!
  wait_for $slave $out/slave.txt "running" || { detail "the slave did not start"; cat $out/slave.txt $out/hand-emu.txt; kill $slave $hand $cd; return 1; }
  $IP netns exec master teleopd --config /rt/rig-master.toml > $out/master.txt 2>&1 & local master=$!
  wait_for $master $out/master.txt "running" || { detail "the master did not start"; cat $out/*.txt; kill $master $slave $hand $cd; return 1; }
  sleep "$RIG_CLEAN_S"
  kill -INT $cd; wait $cd
  # the readers start with the fault matrix (the emulated CPU cannot spare them earlier)
  teleop-telemetry --csv master --channel master > /tmp/netem/master-master.csv 2>/tmp/netem/tel1.err & local t1=$!
  teleop-telemetry --csv master --channel link > /tmp/netem/master-link.csv 2>/tmp/netem/tel2.err & local t2=$!
  teleop-telemetry --csv slave --channel link > /tmp/netem/slave-link.csv 2>/tmp/netem/tel3.err & local t3=$!
  sleep 1
  echo "RT-INFO rig: clean run done ($(grep -c . /tmp/candump/candump-*.log) frames), fault matrix next" >&3
  netem_matrix
  kill -TERM $t1 $t2 $t3; wait $t1 $t2 $t3
  kill -TERM $master; wait $master; echo $? > $out/master.rc
  kill -TERM $slave; wait $slave; echo $? > $out/slave.rc
  kill -TERM $hand; wait $hand
  echo "== slave"; cat $out/slave.txt; echo "== master"; cat $out/master.txt; echo "== hand-emu"; cat $out/hand-emu.txt
  local log; log=$(ls /tmp/candump/candump-*.log 2>/dev/null | head -n1)
  [ -s "$log" ] || { detail "candump wrote no log"; return 1; }
  { echo "RT-FILE candump.log BEGIN"; gzip -c "$log" | base64; echo "RT-FILE candump.log END"; } >&3
  local src mrc sess; src=$(cat $out/slave.rc); mrc=$(cat $out/master.rc)
  sess=$(grep -o 'sessions [0-9]*' $out/master.txt | head -n1)
  detail "slave exit $src, master exit $mrc, master link: $sess; candump $(wc -l < "$log") frames in ${RIG_CLEAN_S} s"
  [ "$src" = 0 ] && [ "$mrc" = 0 ] && [ -n "$sess" ] && [ "$sess" != "sessions 0" ]
}
