#!/usr/bin/env bash
# make soak, real-time half: the two-process rig (slave and master teleopd over UDP on 127.0.0.1,
# the demo's configs with their own names and ports) for SOAK_SECONDS, the scripted Exp. 2 operator
# on the master, a telemetry reader attached to each box all the time, and teleop-ctl choosing the
# slave's next object whenever none is chosen (so the objects cycle past the 16-name trial list
# and the command channel is used all along). The slave runs the whole soak as one process; the
# master runs rounds of at most 16 trials (the operator's most), a new process and a new session
# each. Every 10 s the RSS and the open descriptors of both teleopd are sampled
# (build/soak/resources.csv). Pass: every trial done with 3 squeezes (and k_p set if variable); the slave's RSS
# and descriptors after the warm-up (the first round) never above the warm-up's (RSS + 256 kB
# slack for the allocator), every master's the same within its round; both boxes exit 0.
# Prints the overrun and drop lines of both boxes' exit summaries.
set -uo pipefail
secs=${1:-1800}
out=build/soak
mkdir -p "$out"; rm -f "$out"/*.csv "$out"/*.log
bin=build/bin
[ -f "$out/link.key" ] || "$bin/teleop-keygen" "$out/link.key" >/dev/null || exit 1
mk_cfg() {  # role name bind_port peer_port extra
  sed -e "s|^name = .*|name = \"soak-$1\"|" -e "s|^bind_port = .*|bind_port = $3|" -e "s|^peer_port = .*|peer_port = $4|" \
      -e "s|^key_file = .*|key_file = \"$PWD/$out/link.key\"|" -e '/^\[can\]/,/^log_file/d' \
      -e "s|^objects_file = .*||" tools/deploy/demo-$1.toml > "$out/$1.toml"
  printf '%s\n' "$5" >> "$out/$1.toml"
}
objects='"plush-doll", "ocean-ball", "tennis-ball", "toy-egg", "water-bottle"'
mk_cfg slave slave 47822 47821 ""
sed -i "s|^objects = .*|objects = [$objects]\nobjects_file = \"$PWD/tools/deploy/objects.toml\"|" "$out/slave.toml"
mk_cfg master master 47821 47822 ""
sed -i "s|^trials = .*|trials = 16|" "$out/master.toml"

cleanup() { for p in ${pids:-}; do kill "$p" 2>/dev/null; done; }
trap cleanup EXIT
"$bin/teleopd" --config "$out/slave.toml" --duration $((secs + 120)) > "$out/slave.log" 2>&1 &
slave=$!; pids="$slave"
for _ in $(seq 200); do [ -e /dev/shm/teleop-soak-slave ] && break; sleep 0.1; done
"$bin/teleop-telemetry" --csv soak-slave --channel slave > /dev/null 2>"$out/reader-slave.log" &
pids="$pids $!"
echo "t_s,slave_rss_kb,slave_fds,master_pid,master_rss_kb,master_fds" > "$out/resources.csv"
sample() {  # pid -> "rss fds"
  local r; r=$(awk '/^VmRSS:/ {print $2}' /proc/$1/status 2>/dev/null); echo "${r:-0} $(ls /proc/$1/fd 2>/dev/null | wc -l)"
}
names=(plush-doll ocean-ball tennis-ball toy-egg water-bottle); next=0
start=$(date +%s); round=0; status=0; last_sample=0
while [ $(( $(date +%s) - start )) -lt "$secs" ]; do
  left=$(( secs - ($(date +%s) - start) ))
  "$bin/teleopd" --config "$out/master.toml" --duration "$left" --results "$out/trials-$round.csv" > "$out/master-$round.log" 2>&1 &
  master=$!; pids="$pids $master"
  for _ in $(seq 200); do [ -e /dev/shm/teleop-soak-master ] && break; sleep 0.1; done
  "$bin/teleop-telemetry" --csv soak-master --channel master > /dev/null 2>>"$out/reader-master.log" &
  reader=$!; pids="$pids $reader"
  while kill -0 "$master" 2>/dev/null; do
    # the slave's next object, when none is chosen: the objects cycle past the trial list
    st=$("$bin/teleop-ctl" --segment soak-slave status 2>&1); echo "$(( $(date +%s) - start )) s: $st" >> "$out/status.log"
    if grep -q "placed next (the trial list's)" <<<"$st"; then
      "$bin/teleop-ctl" --segment soak-slave object "${names[next % 5]}" >> "$out/ctl.log" 2>&1 && next=$((next + 1))
    fi
    now=$(( $(date +%s) - start ))
    if [ $((now - last_sample)) -ge 10 ]; then
      read srss sfds < <(sample "$slave"); read mrss mfds < <(sample "$master")
      echo "$now,$srss,$sfds,$master,$mrss,$mfds" >> "$out/resources.csv"; last_sample=$now
    fi
    sleep 1
  done
  wait "$master"; rc=$?
  kill "$reader" 2>/dev/null; wait "$reader" 2>/dev/null
  echo "round $round: master exit $rc, $(($(wc -l < "$out/trials-$round.csv" 2>/dev/null || echo 1) - 1)) trials"
  [ $rc -eq 0 ] || status=1
  round=$((round + 1))
done
kill -INT "$slave"; wait "$slave"; src=$?
[ $src -eq 0 ] || { echo "slave exit $src"; status=1; }
trap - EXIT; cleanup

# Trials: done, three squeezes, and the pre-contact of its condition: k_p set under the variable
# mapping, none under the constant one (the demo config mixes both; teleopd --results columns).
cat "$out"/trials-*.csv 2>/dev/null | awk -F, '$1 == "trial" {for (i = 1; i <= NF; i++) col[$i] = i; next}
  {n++; pc_ok = $col["condition"] == "constant" ? $col["precontact"] == "idle" : $col["precontact"] == "kp_set"
   if ($col["done"] == 1 && pc_ok && $col["squeezes"] == 3) ok++; else bad++}
  END {printf "trials: %d, successful %d, failed %d\n", n, ok, bad; exit (bad > 0 || n == 0)}' || status=1
# Resources after the warm-up: the slave against its first-round level, each master within its round.
awk -F, 'NR == 1 {next} {rows++; t[rows]=$1; srss[rows]=$2; sfds[rows]=$3; mp[rows]=$4; mrss[rows]=$5; mfds[rows]=$6}
  END {
    if (rows < 3) {print "resources: too few samples"; exit 1}
    w = int(rows / 4) + 1; if (w > 18) w = 18   # warm-up: the first quarter, at most 3 minutes
    sw = srss[w]; fw = sfds[w]; smax = 0; fmax = 0
    for (i = w; i <= rows; i++) { if (srss[i] > smax) smax = srss[i]; if (sfds[i] > fmax) fmax = sfds[i] }
    bad = (smax > sw + 256 || fmax > fw)
    # each master against its own second sample (its first is taken while it starts up)
    for (i = 1; i <= rows; i++) { k = mp[i]; seen[k]++; if (seen[k] == 2) { mr[k] = mrss[i]; mf[k] = mfds[i] }
      if (seen[k] > 2 && (mrss[i] > mr[k] + 256 || mfds[i] > mf[k])) mbad++ }
    printf "slave RSS after warm-up (%d s) %d kB -> max %d kB, fds %d -> max %d; master samples growing within a round: %d\n", t[w], sw, smax, fw, fmax, mbad + 0
    exit (bad || mbad > 0)
  }' "$out/resources.csv" || status=1
echo "slave:"; grep -E '^(loop |link)' "$out/slave.log" | sed 's/^/  /'
for f in "$out"/master-*.log; do echo "$(basename "$f" .log):"; grep -E '^(loop |link)' "$f" | sed 's/^/  /'; done
echo "objects chosen by teleop-ctl on the slave: $next (accepted)"
echo "soak two-process: ${secs} s, $round master rounds: $([ $status = 0 ] && echo PASS || echo FAIL)"
exit $status
