# One fault window of the netem matrix, judged from teleop-telemetry's CSVs (vm-netem.sh runs it):
#   awk -F, -v before=.. -v on=.. -v off=.. -v end=.. (ns, /proc/uptime) -v la=LOST_AFTER ...
#       -f netem-eval.awk MASTER-master.csv SLAVE-slave.csv MASTER-link.csv SLAVE-link.csv \
#       [MASTER-loops.csv SLAVE-loops.csv]   (the loops channels: the clock row's overrun figures)
# Prints one "RT-NETEM" row; exits 1 when an invariant fails (docs/faults.md lists them), 2 when
# none failed but the window could not be judged (too few samples or applied commands, the link
# not up when the fault began: a starved VM, not the product), 0 when it passed.
# Both boxes run in one VM, so their t_ns are the same CLOCK_MONOTONIC and can be compared.
#
# The order of the commands applied: the slave publishes, every tick, the link's sequence number
# and session epoch of the command it applied (cmd_seq, cmd_epoch; 0: none). Within an epoch the
# sequence numbers must not go back, and no command of an older epoch may follow one of a newer:
# either is an older command applied after a newer one (out of order). A command applied on more
# than lost_after + slack ticks since it was first applied is stale (the link must have been
# declared lost by then). Ticks before the window count for the history, not for the figures.
FNR == 1 { for (i = 1; i <= NF; ++i) { c = $i; sub(/ .*/, "", c); col[FILENAME, c] = i }; next }
function v(f) { return $(col[FILENAME, f]) }
# The window starts at `before` (the shell's clock before `tc qdisc add` ran): netem takes effect
# while tc runs, and tc took up to 560 ms under emulation (December 23: the blackout's loss was
# seen 6 ms before `on` was stamped). `on` (after tc returned) is the latest it can have started:
# what the blackout's time to safe state is measured from.
function in_window(t) { return t >= before && t <= end }

FILENAME == ARGV[1] {  # the master, one row per tick
  t = v("t_ns") + 0; ++k
  if (t <= before) next
  if (t <= on) k_on = k
  if (t > end) next
  if (++samples == 1) first_up = v("link_up") + 0
  fm = v("f_m") + 0; if (fm > maxfm) maxfm = fm
  for (j = 1; j <= 3; ++j) { f = v("f" j) + 0; if (f > maxf) maxf = f }
  up = v("link_up") + 0
  if (up == 0 && down_at == "") { down_at = t; down_cycles = k - k_on }
  if (up == 0) { was_down = 1; if (t >= down_at + ramp * 1e9 + 2 * period * 1e3 && (fm > 0 || fm < 0)) ++force_after_ramp }
  if (up == 1 && was_down && up_at == "") up_at = t
  last_up = up
  next
}
FILENAME == ARGV[2] {  # the slave, one row per tick
  t = v("t_ns") + 0; st = v("state") + 0; ++row
  sp = v("target1") "," v("target2") "," v("target3") "," v("target_spread")
  if (in_window(t) && st == 4 && prev_st == 4 && sp != prev_sp) ++moved_in_hold
  prev_sp = sp; prev_st = st
  if (t > end) next
  s = v("cmd_seq") + 0; e = v("cmd_epoch") + 0
  if (s == 0) next  # nothing applied this tick (holding, idle, fault)
  w = in_window(t)
  if (w) ++checked
  if (e < last_e || (e == last_e && s < last_s)) { if (w) ++out_of_order }
  else if (e == last_e && s == last_s) { if (row - first_row > la + slack && w) ++stale }
  else {
    first_row = row
    # a command of the session the master's link was up in before its loss, first applied after
    # the master had declared the loss (and after `grace` ms, for what was sent before it and
    # still in flight or in netem's queue): the session went on without a new handshake
    if (down_at != "" && t > down_at + grace * 1e6 && e <= e_at_down && w) ++old_session
    if (w && e > e_at_down && down_at != "" && t > down_at && new_epoch_at == "") new_epoch_at = t
    last_e = e; last_s = s
  }
  if (down_at == "" || t <= down_at) e_at_down = last_e
  next
}
# The link channels (every 100 loop ticks): packets lost summed per session, since `missing`
# restarts with each session (a new session_id); the others are the box's running counts.
function link_row(key,   m, sid) {
  m = v("missing") + 0; sid = v("session_id") + 0
  d = !((key, "m") in lk) ? 0 : (sid != lk[key, "sid"] && sid != 0) ? m : m - lk[key, "m"]
  lk[key, "m"] = m; lk[key, "sid"] = sid
  if (t < before) { base[key, "d"] = v("dropped"); base[key, "l"] = v("losses"); base[key, "s"] = v("sessions"); return }
  if ((key, "after") in lk) return
  # the first row after the window (up to 100 ticks later, into the next fault) is only for the
  # check that a loss at the window's end was followed by a session; the figures end at `end`
  if (t > end) { lk[key, "after"] = v("sessions"); return }
  lost[key] += d
  fin[key, "d"] = v("dropped"); fin[key, "l"] = v("losses"); fin[key, "s"] = v("sessions")
}
FILENAME == ARGV[3] { t = v("t_ns") + 0; link_row("m"); rtt_row("m"); next }
FILENAME == ARGV[4] { t = v("t_ns") + 0; link_row("s"); rtt_row("s"); next }
# the link's largest round trip so far, before the window and at its end (the clock row: the
# round trip is stamped in CLOCK_REALTIME, the clock of the kernel's receive timestamps)
function rtt_row(key) { if (t < before) rtt0[key] = v("rtt_max_us") + 0; else if (t <= end) rtt1[key] = v("rtt_max_us") + 0 }
# The loops channels (10 Hz, the clock row's figures): each loop's overruns over the window, and
# over as long a stretch just before it, for comparison; "?" where the ring no longer held it.
FILENAME == ARGV[5] || FILENAME == ARGV[6] {
  key = FILENAME == ARGV[5] ? "m" : "s"; t = v("t_ns") + 0
  for (j = 0; j < 4; ++j) {
    o = v("overruns_" j) + 0
    if (t < before - (end - before)) { ov0[key, j] = o; have0[key] = 1 }
    if (t < before) { ov1[key, j] = o; have1[key] = 1 }
    if (t <= end) ov2[key, j] = o
  }
  next
}
function overruns(box, earlier,   j, out) {  # "a+b+c+d", one count per loop
  if (!(earlier ? have0[box] : have1[box])) return "?"
  for (j = 0; j < 4; ++j) out = out (j ? "+" : "") (earlier ? ov1[box, j] - ov0[box, j] : ov2[box, j] - ov1[box, j])
  return out
}
function overruns_total(earlier,   b, j, n, box) {  # both boxes, every loop; 0 if not known
  for (b = 0; b < 2; ++b) {
    box = b ? "s" : "m"
    if (!(earlier ? have0[box] : have1[box])) continue
    for (j = 0; j < 4; ++j) n += earlier ? ov1[box, j] - ov0[box, j] : ov2[box, j] - ov1[box, j]
  }
  return n + 0
}
END {
  # the down/up from the master's view was found while reading the master; the slave is read after
  ok = 1; why = ""; env = ""
  if (samples < 100) env = env " only " samples + 0 " master samples"
  if (first_up != 1) env = env " link not up when the fault began"
  if (checked < min_checked) env = env " only " checked + 0 " applied commands to check"
  if (maxfm > fl) { ok = 0; why = why " f_m " maxfm " N > " fl }
  if (maxf > fc) { ok = 0; why = why " finger " maxf " N > " fc }
  if (last_up != 1) { ok = 0; why = why " link not up again by the end of the window" }
  safe = (down_at == "") ? "-" : sprintf("%.0f (%d)", (down_at - on) / 1e6, down_cycles)
  if (name == "blackout") {
    if (down_at == "") { ok = 0; why = why " no safe state" }
    else if (down_cycles > la + slack) { ok = 0; why = why " safe after " down_cycles " cycles > lost_after " la " + " slack }
  }
  if (force_after_ramp > 0) { ok = 0; why = why " f_m not 0 in " force_after_ramp " ticks after the force ramp" }
  if (moved_in_hold > 0) { ok = 0; why = why " slave set-point moved in " moved_in_hold " holding ticks" }
  dl = fin["m", "l"] - base["m", "l"]; ds = fin["m", "s"] - base["m", "s"]
  dsl = fin["s", "l"] - base["s", "l"]; dss = fin["s", "s"] - base["s", "s"]
  if (was_down && up_at != "") {
    after = (("m", "after") in lk) ? lk["m", "after"] : fin["m", "s"]
    if (after - base["m", "s"] < 1) { ok = 0; why = why " master resumed without a new session" }
    if (new_epoch_at == "") { ok = 0; why = why " the slave applied no command of a new session after the loss" }
  }
  if (old_session > 0) { ok = 0; why = why " " old_session " commands of the lost session applied after the loss" }
  dropped = (fin["m", "d"] - base["m", "d"]) + (fin["s", "d"] - base["s", "d"])
  # a duplicate must reach an endpoint and be refused there (replayed); an overtaken packet is
  # counted as late, which the link channel does not carry: reorder is judged by the order check
  if (name == "duplicate" && dropped < 1) { ok = 0; why = why " no packet dropped: the fault did not reach the link" }
  # a wall-clock step: nothing of the link may notice it (timeouts and loss windows are
  # CLOCK_MONOTONIC); figures: the loops' overruns (in the window | as long before), the round trip
  extra = ""
  if (name == "clock") {
    # lost while the loops overran more than the step's own cost (under emulation the step's
    # clock_was_set costs each loop about one deadline: 1+1+1+0 and 1+1+1+1 measured, 0 before
    # it): the VM was starved, not judged; lost within that cost: the step's doing
    if (was_down || dl > 0 || dsl > 0 || ds > 0 || dss > 0) {
      if (overruns_total(0) > 8) env = env " the link was lost while the loops overran (a starved VM)"
      else { ok = 0; why = why " the link was lost across the wall-clock step" }
    }
    extra = sprintf("; overruns per loop in the window master %s, slave %s (as long before: %s, %s); rtt max us master %.0f -> %.0f, slave %.0f -> %.0f",
                    overruns("m", 0), overruns("s", 0), overruns("m", 1), overruns("s", 1), rtt0["m"], rtt1["m"], rtt0["s"], rtt1["s"])
  }
  if (out_of_order > 0) { ok = 0; why = why " " out_of_order " commands applied out of order" }
  if (stale > 0) { ok = 0; why = why " " stale " ticks applied a command older than lost_after + " slack " ticks" }
  printf "RT-NETEM %s|%s|%.2f|%.2f|%s|%d|%d|%d/%d|%d/%d|%d (%d)|%d|%s\n", name, args, maxfm, maxf, safe,
         lost["m"] + lost["s"], dropped, dl, dsl, ds, dss, out_of_order + stale + old_session, checked,
         (up_at == "" ? 0 : (up_at - down_at) / 1e6), (!ok ? "FAIL" why env : env != "" ? "NOT JUDGED" env : "PASS") extra
  exit !ok ? 1 : env != "" ? 2 : 0
}
