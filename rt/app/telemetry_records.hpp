// The product's telemetry records, each declared once as a list (the format and what expands it:
// ipc/telemetry_record.hpp): the struct (rt/app/telemetry.hpp), its channel's fields in the
// segment and its table in docs/teleopd.md (telemetry.cpp), and the copy that publishes it
// (TELEOP_TM_FILL in the publisher named above each list, whose names the `from` column uses).
// The command channel's record is ipc's (ipc/command_layout.hpp), the world's is the emulated
// world's (rt/world/world_telemetry.hpp): the same machinery, each in its own layer.
#pragma once

#include "ipc/telemetry_record.hpp"

// Published by SlaveControl::publish(now, estimating): view_, sample_ (the hand's), guard (the
// guard's counters), counters_ (the loop's).
#define TELEOP_SLAVE_SAMPLE(F, A, P)                                                                           \
    F(std::int64_t, t_ns, now, "ns", "the control tick's monotonic time")                                      \
    F(std::uint8_t, state, view_.state, "", "what the slave does (`app::SlaveState`: 0 idle, 1 following, 2 pre-contact, 3 grasping, 4 holding, 5 fault)") \
    F(std::uint8_t, mode, view_.mode, "", "the mode the master asks for (`app::Mode`: 0 idle, 1 pre-contact, 2 grasp, 3 release)") \
    F(std::uint8_t, contact, finger_bits(view_.contact), "", "contact bits, bit i = finger i (F1 F2 F3)")      \
    F(std::uint8_t, estimating, estimating, "", "1 while the estimator is fed (pre-contact)")                  \
    F(double, q1, sample_.angle[0], "rad", "F1 joint angle")                                                   \
    F(double, q2, sample_.angle[1], "rad", "F2 joint angle")                                                   \
    F(double, q3, sample_.angle[2], "rad", "F3 joint angle")                                                   \
    F(double, q_spread, sample_.angle[3], "rad", "spread angle")                                               \
    F(double, tau1, sample_.torque[0], "N*m", "F1 strain-gauge joint torque")                                  \
    F(double, tau2, sample_.torque[1], "N*m", "F2 strain-gauge joint torque")                                  \
    F(double, tau3, sample_.torque[2], "N*m", "F3 strain-gauge joint torque")                                  \
    F(double, f1, view_.force[0], "N", "F1 finger force F_si (filtered torque / lever)")                       \
    F(double, f2, view_.force[1], "N", "F2 finger force F_si")                                                 \
    F(double, f3, view_.force[2], "N", "F3 finger force F_si")                                                 \
    F(double, target1, view_.applied[0], "rad", "F1 applied set-point (after the guard)")                      \
    F(double, target2, view_.applied[1], "rad", "F2 applied set-point")                                        \
    F(double, target3, view_.applied[2], "rad", "F3 applied set-point")                                        \
    F(double, target_spread, view_.applied[3], "rad", "spread applied set-point")                              \
    F(double, ks_si, view_.stiffness.ks_si, "N*m/rad^n", "K_s in SI (Eq. 6)")                                  \
    F(double, ks_paper, view_.stiffness.ks_paper, "", "K_s in the paper's scale (`control.mapping.ks_paper_per_si`)") \
    F(double, ks_confidence, view_.stiffness.confidence, "", "confidence of K_s, 0..1")                        \
    F(double, k_p, view_.k_p, "rad/m", "k_p as the master sent it")                                            \
    F(std::uint64_t, guard_rejected, guard.rejected, "", "guard interventions so far: set-points rejected (not finite)") \
    F(std::uint64_t, guard_range, guard.range, "", "... limited to the joint range")                           \
    F(std::uint64_t, guard_rate, guard.rate, "", "... rate limited")                                           \
    F(std::uint64_t, guard_force_cap, guard.force_cap, "", "... held at the force cap")                        \
    F(std::uint64_t, guard_coordination, guard.coordination, "", "... held by the coordination")           \
    F(std::uint64_t, cmd_seq, view_.command_seq, "", "sequence number (within its session) of the master's command applied this tick; 0: none applied") \
    F(std::uint64_t, cmd_epoch, view_.command_epoch, "", "the link's session epoch of that command (sessions so far on this box); 0: none applied") \
    F(std::uint64_t, strain_stuck1, sample_.strain_stuck[0], "", "the hand driver's sensor checks so far (docs/barretthand.md): times F1's strain gauge froze (`strain_stuck_limit` identical replies: its torque not valid until it moves)") \
    F(std::uint64_t, strain_stuck2, sample_.strain_stuck[1], "", "... times F2's strain gauge froze")                \
    F(std::uint64_t, strain_stuck3, sample_.strain_stuck[2], "", "... times F3's strain gauge froze")                \
    F(std::uint64_t, position_jumps1, sample_.position_jumps[0], "", "... F1 position replies that jumped more than `position_jump_rad` from the last") \
    F(std::uint64_t, position_jumps2, sample_.position_jumps[1], "", "... F2 position jumps")                        \
    F(std::uint64_t, position_jumps3, sample_.position_jumps[2], "", "... F3 position jumps")                        \
    F(std::uint64_t, position_jumps_spread, sample_.position_jumps[3], "", "... spread position jumps")        \
    F(std::uint64_t, stale_hand, counters_.stale_hand, "", "the loops' hand-offs so far (docs/performance.md §1): slave-link ticks that found no new hand sample (the device loop late, or not yet pushed when control read)") \
    F(std::uint64_t, setpoint_dropped, counters_.setpoint_dropped, "", "... set-points the ring to hand-io refused (hand-io stalled)") \
    F(std::uint64_t, estimator_dropped, counters_.estimator_dropped, "", "... estimator samples the ring refused (the estimator loop stalled)") \
    F(std::uint64_t, io_samples_dropped, sample_.io_samples_dropped, "", "... hand samples hand-io's ring refused (slave-link stalled), as of the sample last taken") \
    F(std::uint64_t, io_setpoints_missed, sample_.io_setpoints_missed, "", "... hand-io set-point releases that found no new set-point (slave control late), as of that sample")

// Published by MasterControl::publish(now): view_, grip_ (the Falcon's sample last taken),
// counters_ (the loop's).
#define TELEOP_MASTER_SAMPLE(F, A, P)                                                                          \
    F(std::int64_t, t_ns, now, "ns", "the control tick's monotonic time")                                      \
    F(std::uint8_t, mode, view_.mode, "", "the mode asked of the slave (`app::Mode`)")                         \
    F(std::uint8_t, precontact, view_.precontact, "", "the pre-contact machine's state (`control::PreContactState`)") \
    F(std::uint8_t, selected, finger_bits(view_.selected), "", "selected fingers, bit i = finger i")           \
    F(std::uint8_t, contact, finger_bits(view_.contact), "", "contact bits from the slave, bit i = finger i")  \
    F(std::uint8_t, homed, view_.homed, "", "1 when the Falcon is homed")                                      \
    F(std::uint8_t, link_up, view_.link_up, "", "1 while the link is up")                                      \
    F(std::uint8_t, slave_state, view_.slave_state, "", "the slave's state as it reports it (`app::SlaveState`)") \
    F(std::uint8_t, abort, view_.abort, "", "why the last pre-contact aborted (`control::PreContactAbort`, 0: it did not)") \
    F(double, grip_x, view_.grip[0], "m", "grip position x (Falcon frame)")                                    \
    F(double, grip_y, view_.grip[1], "m", "grip position y")                                                   \
    F(double, grip_z, view_.grip[2], "m", "grip position z")                                                   \
    F(double, target1, view_.target[0], "rad", "F1 target sent (Eq. 11)")                                      \
    F(double, target2, view_.target[1], "rad", "F2 target sent")                                               \
    F(double, target3, view_.target[2], "rad", "F3 target sent")                                               \
    F(double, target_spread, view_.target[3], "rad", "spread target sent")                                     \
    F(double, f1, view_.finger_force[0], "N", "F1 finger force from the slave")                                \
    F(double, f2, view_.finger_force[1], "N", "F2 finger force from the slave")                                \
    F(double, f3, view_.finger_force[2], "N", "F3 finger force from the slave")                                \
    F(double, f_m, view_.f_m, "N", "F_m of Eq. (12), after the link's scale")                                  \
    F(double, force_scale, view_.force_scale, "", "the link's safety ramp, 0..1")                              \
    F(double, k_p_deg_per_m, view_.k_p / control::kRadPerDeg, "deg/m", "k_p in use (Eq. 9/14, ramped between grasps)") \
    F(double, ks_paper, view_.ks_paper, "", "K_s from the slave, paper scale")                                 \
    F(double, ks_confidence, view_.ks_confidence, "", "confidence of K_s, 0..1")                        \
    F(double, slave_q1, view_.slave_angle[0], "rad", "F1 joint angle the slave measured, as the master last received it") \
    F(double, slave_q2, view_.slave_angle[1], "rad", "F2 joint angle the slave measured (link report)")   \
    F(double, slave_q3, view_.slave_angle[2], "rad", "F3 joint angle the slave measured (link report)")   \
    F(double, slave_q_spread, view_.slave_angle[3], "rad", "spread angle the slave measured (link report)") \
    F(std::uint8_t, buttons, view_.buttons, "", "grip buttons held, bit b = button b+1 (they toggle F1, F2, F3, spread: docs/mapping.md)") \
    F(std::uint8_t, variable_mapping, view_.variable_mapping, "", "the mapping this tick ran: 1 variable (Eq. 14), 0 constant") \
    P(pad, 6)                                                                                                  \
    F(std::int64_t, lineage_grip_ns, grip_.lineage.grip, "ns", "haptic lineage (docs/performance.md §1): the tick (falcon-io's, monotonic) of the grip sample the force falcon-io wrote this ms reflects; 0: none") \
    F(double, lineage_ms, 1e-6 * static_cast<double>(grip_.lineage.total), "ms", "that force's write tick minus lineage_grip_ns: the haptic loop's end-to-end delay") \
    F(double, lineage_master_ms, 1e-6 * static_cast<double>(grip_.lineage.master_control), "ms", "its share: grip sample -> master-link sending the command") \
    F(double, lineage_link_ms, 1e-6 * static_cast<double>(grip_.lineage.link), "ms", "... both link hops (round trip less the slave's time)") \
    F(double, lineage_slave_ms, 1e-6 * static_cast<double>(grip_.lineage.slave_control), "ms", "... command taken -> set-points sent, slave (its clock)") \
    F(double, lineage_can_ms, 1e-6 * static_cast<double>(grip_.lineage.can), "ms", "... set-points sent -> the strain reading answering them (the CAN schedule)") \
    F(double, lineage_report_ms, 1e-6 * static_cast<double>(grip_.lineage.slave_report), "ms", "... strain reading -> report sent, slave") \
    F(double, lineage_force_ms, 1e-6 * static_cast<double>(grip_.lineage.master_force), "ms", "... report taken -> its force written to the Falcon") \
    F(std::uint64_t, stale_grip, counters_.stale_grip, "", "the loops' hand-offs so far (docs/performance.md §1): master-link ticks that found no new grip sample (falcon-io late, or not yet pushed when control read)") \
    F(std::uint64_t, force_dropped, counters_.force_dropped, "", "... force commands the ring to falcon-io refused (falcon-io stalled)") \
    F(std::uint64_t, io_samples_dropped, grip_.io_samples_dropped, "", "... grip samples falcon-io's ring refused (master-link stalled), as of the sample last taken") \
    F(std::uint64_t, io_force_timeouts, grip_.io_force_timeouts, "", "... falcon-io ticks that zeroed the force for want of a fresh command, as of that sample")

// Filled by link_sample(t_ns, e) (telemetry.cpp): e the endpoint, s its supervision, c its counters.
#define TELEOP_LINK_SAMPLE(F, A, P)                                                                            \
    F(std::int64_t, t_ns, t_ns, "ns", "monotonic time")                                                        \
    F(std::uint8_t, state, e.decision().state, "", "link state (0 down, 1 up, 2 lost)")                        \
    P(pad, 7)                                                                                                  \
    F(double, success_rate, s.success_rate(), "", "command success rate over the last 100 cycles")             \
    F(double, rtt_last_us, 1e-3 * static_cast<double>(s.rtt().last()), "us", "last round-trip time")           \
    F(double, rtt_mean_us, 1e-3 * static_cast<double>(s.rtt().mean()), "us", "mean round-trip time")           \
    F(double, rtt_p99_us, 1e-3 * static_cast<double>(s.rtt().quantile(0.99)), "us", "99th percentile round-trip time") \
    F(double, rtt_max_us, 1e-3 * static_cast<double>(s.rtt().max()), "us", "largest round-trip time")          \
    F(std::uint64_t, fresh, c.fresh.load(std::memory_order_relaxed), "", "fresh packets received")             \
    F(std::uint64_t, sent, c.sent.load(std::memory_order_relaxed), "", "packets sent")                         \
    F(std::uint64_t, missing, s.packets_missing(), "", "packets missing (sequence gaps)")                      \
    F(std::uint64_t, dropped, c.total_drops(), "", "packets dropped (bad, stale, replayed, forged)")           \
    F(std::uint64_t, sessions, c.sessions.load(std::memory_order_relaxed), "", "sessions established")         \
    F(std::uint64_t, losses, c.losses.load(std::memory_order_relaxed), "", "times the link was lost")          \
    F(std::uint64_t, missed_cycles, s.missed_cycles(), "", "cycles without a fresh packet")                    \
    F(std::uint64_t, session_id, e.session_id(), "", "the session's id, the same on both boxes (0: none); recordings carry it") \
    F(double, rtt_p50_us, 1e-3 * static_cast<double>(s.rtt().quantile(0.5)), "us", "median network round trip (10 us bins)") \
    F(double, peer_offset_us, 1e-3 * static_cast<double>(e.peer_clock_offset()), "us", "the peer's clock minus ours (NTP style, last round trip)")

// Index i is the i-th loop the box hands its runner (docs/teleopd.md's loop table, in order).
// Published by teleopd's Chores::publish_loops(now): loop(i) the i-th loop's counters.
#define TELEOP_LOOPS_SAMPLE(F, A, P)                                                                           \
    F(std::int64_t, t_ns, now, "ns", "monotonic time")                                                         \
    A(double, latency_last_us, 4, "latency_us_", 1e-3 * static_cast<double>(loop(i).last_latency.load(std::memory_order_relaxed)), "us", "loop i: last wake-up latency") \
    A(double, latency_max_us, 4, "latency_max_us_", 1e-3 * static_cast<double>(loop(i).max_latency.load(std::memory_order_relaxed)), "us", "loop i: largest wake-up latency") \
    A(std::uint64_t, ticks, 4, "ticks_", loop(i).ticks.load(std::memory_order_relaxed), "", "loop i: ticks")   \
    A(std::uint64_t, overruns, 4, "overruns_", loop(i).overruns.load(std::memory_order_relaxed), "", "loop i: overruns")

// ---- the loops' wake-up latency, every wake-up counted (issue 12, bench-station) ----
// One record per loop and slice of kLatencySlice of its rt::LatencyBins (rt/latency_bins.hpp: 1 us
// bins below 32 us, then 32 per octave to 8192 us), every loop of the box's runner, each chores
// tick. Published by teleopd's Chores::publish_latency(now): li the loop's index, first the slice's
// first bin, b the loop's LatencyBins. Counts are cumulative: a reader diffs two publications.
#define TELEOP_LATENCY_SAMPLE(F, A, P)                                                                         \
    F(std::int64_t, t_ns, now, "ns", "monotonic time, the same in every record of one publication")            \
    F(std::uint16_t, loop, li, "", "the loop's index in the box's runner (as in the `loops` channel; the slave's chores is 4)") \
    F(std::uint16_t, first_bin, first, "", "the latency bin `n_0` counts; `n_j` counts bin first_bin + j")     \
    P(pad, 4)                                                                                                  \
    F(std::uint64_t, late, b.late.load(std::memory_order_relaxed), "", "the loop's wake-ups so far 8192 us or more late") \
    A(std::uint64_t, n, 32, "n_", b.n[first + i].load(std::memory_order_relaxed), "", "the loop's wake-ups so far in bin first_bin + j")
