# One fault window of the netem matrix, judged from teleop-telemetry's CSVs (vm-netem.sh runs it):
#   awk -F, -v before=.. -v on=.. -v off=.. -v end=.. (ns, /proc/uptime) -v la=LOST_AFTER ...
#       -f netem-eval.awk MASTER-master.csv SLAVE-slave.csv MASTER-link.csv SLAVE-link.csv
# Prints one "RT-NETEM" row; exits 1 when an invariant fails (docs/faults.md lists them).
#
# Commands applied out of order: the slave's applied set-point (target1..3, target_spread of its
# channel, every tick) is looked up among the targets the master sent (its channel, one row per
# master tick k). Each new set-point the slave applies while following is matched to the earliest
# master tick k at or after the last one matched; a set-point the master sent only before that
# tick is an older command applied after a newer one: out of order. Set-points the finger guard
# changed (rate, cap, range) match no sent target and are not counted either way.
FNR == 1 { for (i = 1; i <= NF; ++i) { c = $i; sub(/ .*/, "", c); col[FILENAME, c] = i }; next }
function v(f) { return $(col[FILENAME, f]) }
function setpoint() { return v("target1") "," v("target2") "," v("target3") "," v("target_spread") }
function in_window(t) { return t >= on && t <= end }

FILENAME == ARGV[1] {  # the master, one row per tick
  t = v("t_ns") + 0; ++k
  sent[setpoint()] = sent[setpoint()] " " k
  if (t <= on) { k_on = k; next }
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
  t = v("t_ns") + 0; st = v("state") + 0; sp = setpoint()
  if (in_window(t) && st == 4 && prev_st == 4 && sp != prev_sp) ++moved_in_hold
  changed = sp != prev_sp; prev_sp = sp; prev_st = st
  if (!changed || st < 1 || st > 3 || !(sp in sent)) next
  n = split(sent[sp], ks, " "); found = 0
  for (j = 1; j <= n; ++j) if (ks[j] + 0 >= last_k) { found = ks[j] + 0; break }
  if (found) last_k = found
  if (!in_window(t)) next
  if (found) ++checked; else { ++out_of_order; ++checked }
  next
}
FILENAME == ARGV[3] {  # the master's link, every 100 ticks
  t = v("t_ns") + 0
  if (t < on) { m0 = v("missing"); d0 = v("dropped"); l0 = v("losses"); s0 = v("sessions"); next }
  if (t <= end) { m1 = v("missing"); d1 = v("dropped"); l1 = v("losses"); s1 = v("sessions") }
  next
}
FILENAME == ARGV[4] {  # the slave's link, every 100 ticks
  t = v("t_ns") + 0
  if (t < on) { sm0 = v("missing"); sd0 = v("dropped"); sl0 = v("losses"); ss0 = v("sessions"); next }
  if (t <= end) { sm1 = v("missing"); sd1 = v("dropped"); sl1 = v("losses"); ss1 = v("sessions") }
  next
}
END {
  ok = 1; why = ""
  ms_per_cycle = period / 1000
  if (samples < 100) { ok = 0; why = why " only " samples + 0 " master samples" }
  if (maxfm > fl) { ok = 0; why = why " f_m " maxfm " N > " fl }
  if (maxf > fc) { ok = 0; why = why " finger " maxf " N > " fc }
  if (first_up != 1) { ok = 0; why = why " link not up when the fault began" }
  if (last_up != 1) { ok = 0; why = why " link not up again by the end of the window" }
  safe = (down_at == "") ? "-" : sprintf("%.0f (%d)", (down_at - on) / 1e6, down_cycles)
  if (name == "blackout") {
    if (down_at == "") { ok = 0; why = why " no safe state" }
    else if (down_cycles > la + slack) { ok = 0; why = why " safe after " down_cycles " cycles > lost_after " la " + " slack }
  }
  if (force_after_ramp > 0) { ok = 0; why = why " f_m not 0 in " force_after_ramp " ticks after the force ramp" }
  if (moved_in_hold > 0) { ok = 0; why = why " slave set-point moved in " moved_in_hold " holding ticks" }
  dl = l1 - l0; ds = s1 - s0; dsl = sl1 - sl0; dss = ss1 - ss0
  if (ds != dl || dss != dsl) { ok = 0; why = why " sessions/losses " ds "/" dl " (slave " dss "/" dsl ")" }
  if (was_down && up_at != "" && (ds < 1 || dss < 1)) { ok = 0; why = why " resumed without a new session" }
  dropped = (d1 - d0) + (sd1 - sd0)
  # a duplicate must reach an endpoint and be refused there (replayed); an overtaken packet is
  # counted as late, which the link channel does not carry: reorder is judged by the order check
  if (name == "duplicate" && dropped < 1) { ok = 0; why = why " no packet dropped: the fault did not reach the link" }
  if (out_of_order > 0) { ok = 0; why = why " " out_of_order " commands applied out of order" }
  if (checked < min_checked) { ok = 0; why = why " only " checked + 0 " applied commands to check" }
  printf "RT-NETEM %s|%s|%.2f|%.2f|%s|%d|%d|%d|%d|%d (%d)|%d|%s\n", name, args, maxfm, maxf, safe,
         (m1 - m0) + (sm1 - sm0), dropped, dl, ds, out_of_order, checked,
         (up_at == "" ? 0 : (up_at - down_at) / 1e6), ok ? "PASS" : "FAIL" why
  exit ok ? 0 : 1
}
