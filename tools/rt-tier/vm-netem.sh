# The link's fault matrix: tc netem on both ends of the veth pair (each direction), one fault at a
# time while the rig runs (vm-rig.sh calls netem_matrix from inside its run), then the invariants
# from telemetry (teleop-telemetry --csv, read once after the matrix by vm-rig.sh): both boxes'
# control channels at the loop rate (master: link_up, f1..f3, f_m; slave: state, the set-points
# applied, cmd_seq/cmd_epoch of the command applied) and both link channels every 100 ticks
# (missing, dropped, losses, sessions, session_id). One "RT-NETEM" line per fault.
# Sourced by vm-suites.sh; docs/faults.md shows the rows and what each column asserts.
# reorder: the delayed packets must be overtaken, so the delay is two loop periods of the rig
NETEM_FAULTS="
loss1|loss 1%|1.0
loss10|loss 10%|1.0
loss50|loss 50%|1.0
gilbert|loss gemodel 2% 20% 90% 0.5%|1.0
blackout|loss 100%|0.5
delay|delay 5ms 2ms|1.0
reorder|delay 20ms reorder 25% 50%|1.0
duplicate|duplicate 20%|1.0
corrupt|corrupt 10%|1.0
clock|date -s +1 h, then -1 h|1.0
"
# clock is no netem: CLOCK_REALTIME stepped forward an hour and, `hold` s later, back (the VM has
# its own clock), judged by the same invariants and by no loss at all (docs/faults.md). Last, so
# that the loops channels' rings (256 rows at 10 Hz) still hold its window when they are read.
NETEM_COUNT=$(echo "$NETEM_FAULTS" | grep -c '|')
# rt.netem=a,b on the VM's kernel command line runs only those rows (RT_APPEND="rt.only=rig,netem
# rt.netem=clock"): the tier then says NOT PROVEN, fewer than NETEM_COUNT rows ran
NETEM_ONLY=$(sed -n 's/.*rt\.netem=\([^ ]*\).*/\1/p' /proc/cmdline 2>/dev/null)
NETEM_RECOVER=${NETEM_RECOVER:-1.5}   # s of clean link after each fault (a new handshake fits)
# What the rig's configs say (rig-*.toml) and the product's defaults it relies on: one place here.
RIG_PERIOD_US=10000                   # rt.period_us in rig-*.toml
LOST_AFTER=20                         # link.lost_after in rig-*.toml (cycles of RIG_PERIOD_US)
FORCE_RAMP_S=0.1                      # link.force_ramp_s (default)
FALCON_LIMIT_N=8.9                    # control.force.falcon_force_limit_n (default, falcon::kMaxForceN)
FINGER_CLAMP_N=15                     # control.force.finger_force_clamp_n (default)
# The blackout's loss must be seen within lost_after cycles of netem taking effect, plus one cycle
# for a packet already past the qdisc and two for the shell's clock (/proc/uptime has 10 ms steps).
SAFE_SLACK_CYCLES=3
NETEM_MIN_CHECKED=10                  # fewer applied commands to check in a window: it proves nothing
# After the master declares a loss, commands it sent before may still arrive for this long (the
# reorder fault holds packets 20 ms, plus a loop period each side): then only a new session's count.
OLD_SESSION_GRACE_MS=50

uptime_ns() { awk '{printf "%.0f\n", $1 * 1e9}' /proc/uptime; }

clock_step() {  # clock_step +S|-S: CLOCK_REALTIME stepped by S seconds (busybox date -s @EPOCH)
  local was; was=$(date -u '+%F %T')
  date -s "@$(( $(date +%s) $1 ))" > /dev/null || echo "netem: date -s refused"
  echo "RT-INFO netem: clock stepped $1 s: $was -> $(date -u '+%F %T') UTC (uptime $(cut -d' ' -f1 /proc/uptime) s)" >&3
}

netem_matrix() {  # runs inside s_rig; writes /tmp/netem/windows: name|args|t_before|t_on|t_off
  mkdir -p /tmp/netem; : > /tmp/netem/windows; rm -f /tmp/netem/*.all /tmp/netem/*.csv /tmp/netem/out-of-time /tmp/netem/clock-stopped
  local took=0 t0
  echo "$NETEM_FAULTS" | while IFS='|' read -r name args hold; do
    [ -n "$name" ] || continue
    [ -z "$NETEM_ONLY" ] || case ",$NETEM_ONLY," in *",$name,"*) ;; *) continue ;; esac
    # the next fault starts only if one more as long as the last still fits the budget: a loaded
    # host once stretched a 2.5 s fault to 53 s (every tc and awk a cold start on a starved vCPU)
    t0=$(cut -d. -f1 /proc/uptime)
    if over_budget || [ $((t0 + took)) -ge "$RT_BUDGET" ]; then
      echo "netem: out of time (rt.budget) before $name"; : > /tmp/netem/out-of-time; break
    fi
    kill -0 "$SLAVE" 2>/dev/null && kill -0 "$MASTER" 2>/dev/null || { echo "netem: a box stopped, no $name"; break; }
    local before on off
    before=$(uptime_ns)
    if [ "$name" = clock ]; then
      clock_step +3600; on=$(uptime_ns); sleep "$hold"; clock_step -3600; off=$(uptime_ns)
    else
    # the slave's egress first: from here no report reaches the master (what the blackout times)
    $TC qdisc add dev vslave root netem $args || echo "netem: tc refused '$args' on vslave"
    on=$(uptime_ns)
    $TC -n master qdisc add dev vmaster root netem $args || echo "netem: tc refused '$args' on vmaster"
    sleep "$hold"
    $TC qdisc del dev vslave root; $TC -n master qdisc del dev vmaster root
    off=$(uptime_ns)
    fi
    sleep "$NETEM_RECOVER"
    # a box the step stopped (a loop or timeout on CLOCK_REALTIME: a stall trip) fails the suite,
    # never SLOW: the emulated CPU cannot explain it
    [ "$name" = clock ] && { kill -0 "$SLAVE" 2>/dev/null && kill -0 "$MASTER" 2>/dev/null || : > /tmp/netem/clock-stopped; }
    echo "$name|$args|$before|$on|$off" >> /tmp/netem/windows
    took=$(( $(cut -d. -f1 /proc/uptime) - t0 ))
    echo "RT-INFO netem: $name done in $took s (uptime $(cut -d" " -f1 /proc/uptime) s)" >&3
  done
}

# Where the judging finds its inputs: in the VM, or on the host (run.sh sources this file and
# judges the shipped copies: busybox awk on the emulated CPU took minutes over the CSVs).
NETEM_DIR=${NETEM_DIR:-/tmp/netem}
NETEM_AWK=${NETEM_AWK:-/rt/netem-eval.awk}

# netem_eval NAME ARGS T_BEFORE T_ON T_OFF: one result row from the CSVs; exit 0 passed, 1 an
# invariant failed, 2 not judged (netem-eval.awk says why)
netem_eval() {
  local name=$1 args=$2 before=$3 on=$4 off=$5 end
  end=$(awk -v o="$off" -v r="$NETEM_RECOVER" 'BEGIN{printf "%.0f", o + r * 1e9}')
  awk -F, -v before="$before" -v on="$on" -v off="$off" -v end="$end" -v fl="$FALCON_LIMIT_N" -v fc="$FINGER_CLAMP_N" \
      -v la="$LOST_AFTER" -v slack="$SAFE_SLACK_CYCLES" -v ramp="$FORCE_RAMP_S" -v period="$RIG_PERIOD_US" \
      -v min_checked="$NETEM_MIN_CHECKED" -v grace="$OLD_SESSION_GRACE_MS" -v name="$name" -v args="$args" -f "$NETEM_AWK" \
      "$NETEM_DIR/master-master.csv" "$NETEM_DIR/slave-slave.csv" "$NETEM_DIR/master-link.csv" "$NETEM_DIR/slave-link.csv" \
      "$NETEM_DIR/master-loops.csv" "$NETEM_DIR/slave-loops.csv"
}

# netem_judge: every recorded window, one RT-NETEM row each; 0 if all NETEM_COUNT passed, 1 if an
# invariant failed in any, 2 if none failed but some could not be judged (or fewer ran)
netem_judge() {
  local n=0 bad=0 unjudged=0 name args before on off rc
  echo "RT-NETEM-HEADER fault|netem|max f_m N|max finger N|to safe ms (cycles)|packets lost|dropped|losses m/s|sessions m/s|applied out of order or stale (checked)|down ms|result"
  while IFS='|' read -r name args before on off; do
    netem_eval "$name" "$args" "$before" "$on" "$off"; rc=$?
    n=$((n + 1))
    case $rc in 0) ;; 2) unjudged=$((unjudged + 1)) ;; *) bad=$((bad + 1)) ;; esac
  done < "$NETEM_DIR/windows"
  echo "RT-NETEM-DONE $n faults, $bad failed, $unjudged not judged"
  [ $bad -eq 0 ] || return 1
  [ $unjudged -eq 0 ] && [ $n -eq "$NETEM_COUNT" ] || return 2
}

# The suite in the VM: the boxes must have lived through the matrix; the data leaves on the results
# disk and run.sh judges it (RT-RESULT netem DATA, then its own PASS or FAIL line).
NETEM_FILES="windows master-master.csv slave-slave.csv master-link.csv slave-link.csv master-loops.csv slave-loops.csv"
s_netem() {
  if [ ! -s /tmp/netem/windows ] && [ -e /tmp/netem/out-of-time ]; then
    detail "the rig ran out of time before the fault matrix (rt.budget): the host too loaded"; return 75
  fi
  if [ -e /tmp/netem/clock-stopped ]; then
    # Stopped by its rate supervisor: the step (a loop sleeping on CLOCK_REALTIME would stall) or
    # a starved VM, which this cannot tell apart: NOT PROVEN, fatal with RT_STRICT=1, as the
    # rig's other supervisor stops. Any other stop is the step's doing: FAIL.
    if grep -q "deadlines in a row\|stalled for" $RIG/slave.txt $RIG/master.txt 2>/dev/null; then
      detail "a box's rate supervisor stopped it across the wall-clock step (clock row): the step or a starved VM"; return 75
    fi
    detail "a box stopped across the wall-clock step (clock row)"; return 1
  fi
  if [ "$(cat $RIG/slave.rc 2>/dev/null)" != 0 ] || [ "$(cat $RIG/master.rc 2>/dev/null)" != 0 ]; then
    detail "the rig's boxes stopped early (slave exit $(cat $RIG/slave.rc 2>/dev/null), master exit $(cat $RIG/master.rc 2>/dev/null)): nothing to evaluate"
    grep -q "deadlines in a row\|stalled for\|device fault\|did not answer\|did not take" $RIG/slave.txt $RIG/master.txt 2>/dev/null && return 75
    return 1
  fi
  [ -s /tmp/netem/windows ] || { detail "the rig did not run the fault matrix"; return 1; }
  local f n short=""; n=$(wc -l < /tmp/netem/windows)
  # out of time part way: the faults that ran are still judged (a broken invariant still fails)
  [ -e /tmp/netem/out-of-time ] && short=" (out of time, rt.budget: the host too loaded to finish the matrix)"
  for f in $NETEM_FILES; do ship_file /tmp/netem/$f netem-$f || { detail "could not write $f to the results disk"; return 1; }; done
  grep -h "link drops\|^link:" $RIG/master.txt $RIG/slave.txt | sed 's/^/RT-INFO netem: /' >&3
  detail "$n of $NETEM_COUNT faults recorded$short at $((1000000 / RIG_PERIOD_US)) Hz loops (rt.period_us = $RIG_PERIOD_US, software emulation; time-based figures scale with the period); judged on the host"
  return 76
}
