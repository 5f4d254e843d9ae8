# The link's fault matrix: tc netem on both ends of the veth pair (each direction), one fault at a
# time while the rig runs (vm-rig.sh calls netem_matrix from inside its run), then the invariants
# from telemetry (teleop-telemetry --csv): the master's channel at 1 kHz (link_up, f1..f3, f_m),
# both link channels at 10 Hz (missing, dropped, losses, sessions). One "RT-NETEM" line per fault.
NETEM_FAULTS="
loss1|loss 1%|1.0
loss10|loss 10%|1.0
loss50|loss 50%|1.0
gilbert|loss gemodel 2% 20% 90% 0.5%|1.0
blackout|loss 100%|0.5
delay|delay 5ms 2ms|1.0
reorder|delay 5ms reorder 25% 50%|1.0
duplicate|duplicate 20%|1.0
corrupt|corrupt 10%|1.0
"
NETEM_RECOVER=${NETEM_RECOVER:-1.0}   # s of clean link after each fault
FALCON_LIMIT_N=8.9                    # control.force.falcon_force_limit_n (default)
FINGER_CLAMP_N=15                     # control.force.finger_force_clamp_n (default)
LOST_AFTER=100                        # link.lost_after in rig-*.toml (cycles of 1 ms)

uptime_ns() { awk '{printf "%.0f\n", $1 * 1e9}' /proc/uptime; }

netem_matrix() {  # runs inside rig_run; writes /tmp/netem/windows: name|args|t_on|t_off
  mkdir -p /tmp/netem; : > /tmp/netem/windows
  echo "$NETEM_FAULTS" | while IFS='|' read -r name args hold; do
    [ -n "$name" ] || continue
    local on off
    on=$(uptime_ns)
    $TC qdisc add dev vslave root netem $args && $TC -n master qdisc add dev vmaster root netem $args \
      || echo "netem: tc refused '$args'"
    sleep "$hold"
    $TC qdisc del dev vslave root; $TC -n master qdisc del dev vmaster root
    off=$(uptime_ns)
    sleep "$NETEM_RECOVER"
    echo "$name|$args|$on|$off" >> /tmp/netem/windows
  done
}

# netem_eval NAME ARGS T_ON T_OFF: one result row from the CSVs; exit 1 if an invariant fails
netem_eval() {
  local name=$1 args=$2 on=$3 off=$4 end
  end=$(awk -v o="$off" -v r="$NETEM_RECOVER" 'BEGIN{printf "%.0f", o + r * 1e9}')
  awk -F, -v on="$on" -v off="$off" -v end="$end" -v fl="$FALCON_LIMIT_N" -v fc="$FINGER_CLAMP_N" \
      -v la="$LOST_AFTER" -v name="$name" -v args="$args" '
    FNR == 1 { for (i = 1; i <= NF; ++i) col[FILENAME, $i] = i; next }
    function v(f) { return $(col[FILENAME, f]) }
    FILENAME ~ /master-master/ {
      t = v("t_ns"); if (t < on || t > end) next
      ++samples
      fm = v("f_m") + 0; if (fm > maxfm) maxfm = fm
      for (k = 1; k <= 3; ++k) { f = v("f" k) + 0; if (f > maxf) maxf = f }
      up = v("link_up") + 0
      if (up == 0 && down_at == "") down_at = t
      if (up == 0) was_down = 1
      if (up == 1 && was_down && up_at == "") up_at = t
      last_up = up
      next
    }
    FILENAME ~ /master-link/ {
      t = v("t_ns"); if (t < on) { m0 = v("missing"); d0 = v("dropped"); l0 = v("losses"); s0 = v("sessions"); next }
      if (t <= end) { m1 = v("missing"); d1 = v("dropped"); l1 = v("losses"); s1 = v("sessions") }
      next
    }
    FILENAME ~ /slave-link/ {
      t = v("t_ns"); if (t < on) { sm0 = v("missing"); sl0 = v("losses"); ss0 = v("sessions"); next }
      if (t <= end) { sm1 = v("missing"); sl1 = v("losses"); ss1 = v("sessions") }
      next
    }
    END {
      ok = 1; why = ""
      if (samples < 100) { ok = 0; why = why " only " samples + 0 " telemetry samples" }
      if (maxfm > fl) { ok = 0; why = why " f_m " maxfm " N > " fl }
      if (maxf > fc) { ok = 0; why = why " finger " maxf " N > " fc }
      safe = (down_at == "") ? "-" : sprintf("%.0f", (down_at - on) / 1e6)
      if (name == "blackout") {
        if (down_at == "") { ok = 0; why = why " no safe state" }
        else if ((down_at - on) / 1e6 > 2 * la + 20) { ok = 0; why = why " safe after " safe " ms" }
        if (last_up != 1) { ok = 0; why = why " no recovery" }
      }
      dl = l1 - l0; ds = s1 - s0; dsl = sl1 - sl0; dss = ss1 - ss0
      if (ds != dl || dss != dsl) { ok = 0; why = why " sessions/losses " ds "/" dl " (slave " dss "/" dsl ")" }
      if (was_down && up_at != "" && ds < 1) { ok = 0; why = why " resumed without a new session" }
      printf "RT-NETEM %s|%s|%.2f|%.2f|%s|%d|%d|%d|%d|%d|%s\n", name, args, maxfm, maxf, safe,
             (m1 - m0) + (sm1 - sm0), d1 - d0, dl, ds, (up_at == "" ? 0 : (up_at - down_at) / 1e6),
             ok ? "PASS" : "FAIL" why
      exit ok ? 0 : 1
    }' /tmp/netem/master-master.csv /tmp/netem/master-link.csv /tmp/netem/slave-link.csv
}

s_netem() {
  [ -s /tmp/netem/windows ] || { detail "the rig did not run the fault matrix"; return 1; }
  if [ "$(cat $RIG/slave.rc)" != 0 ] || [ "$(cat $RIG/master.rc)" != 0 ]; then
    detail "the rig's boxes stopped early (slave exit $(cat $RIG/slave.rc), master exit $(cat $RIG/master.rc)): nothing to evaluate"
    grep -q "deadlines in a row\|stalled for\|device fault" $RIG/slave.txt $RIG/master.txt && return 75
    return 1
  fi
  local n=0 bad=0 name args on off line
  echo "RT-NETEM-HEADER fault|netem|max f_m N|max finger N|to safe ms|packets lost|dropped|losses|sessions|down ms|result" >&3
  while IFS='|' read -r name args on off; do
    line=$(netem_eval "$name" "$args" "$on" "$off"); local rc=$?
    echo "$line"; echo "$line" >&3
    n=$((n + 1)); [ $rc -eq 0 ] || bad=$((bad + 1))
  done < /tmp/netem/windows
  grep -h "link drops\|^link:" /tmp/rig/master.txt /tmp/rig/slave.txt >&3
  detail "$n faults, $bad failed (rows: RT-NETEM lines)"
  [ $bad -eq 0 ] && [ $n -eq 9 ]
}
