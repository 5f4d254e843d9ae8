// The telemetry records, declared once. Each list below is the one home of its record: the struct
// (rt/app/telemetry.hpp), its channel's fields in the segment (telemetry.cpp) and the field table
// of docs/teleopd.md (checked by tests/rt/app/test_telemetry_docs.cpp) all expand it, so none of
// them can drift from the others. The order is the struct's layout: never reorder a live record
// without a layout version bump (readers that copy the struct would misread it).
//
// Each list takes three macros:
//   F(type, name, unit, meaning)                 a scalar field, published under `name`
//   A(type, name, count, prefix, unit, meaning)  an array, published as prefix0 .. prefix<count-1>
//   P(name, count)                               padding bytes, published as nothing
// Units are SI as the reader prints them ("" for counts, flags and enums).
#pragma once

#define TELEOP_SLAVE_SAMPLE(F, A, P)                                                                       \
    F(std::int64_t, t_ns, "ns", "the control tick's monotonic time")                                       \
    F(std::uint8_t, state, "", "what the slave does (`app::SlaveState`: 0 idle, 1 following, 2 pre-contact, 3 grasping, 4 holding, 5 fault)") \
    F(std::uint8_t, mode, "", "the mode the master asks for (`app::Mode`: 0 idle, 1 pre-contact, 2 grasp, 3 release)") \
    F(std::uint8_t, contact, "", "contact bits, bit i = finger i (F1 F2 F3)")                              \
    F(std::uint8_t, estimating, "", "1 while the estimator is fed (pre-contact)")                          \
    F(double, q1, "rad", "F1 joint angle")                                                                 \
    F(double, q2, "rad", "F2 joint angle")                                                                 \
    F(double, q3, "rad", "F3 joint angle")                                                                 \
    F(double, q_spread, "rad", "spread angle")                                                             \
    F(double, tau1, "N*m", "F1 strain-gauge joint torque")                                                 \
    F(double, tau2, "N*m", "F2 strain-gauge joint torque")                                                 \
    F(double, tau3, "N*m", "F3 strain-gauge joint torque")                                                 \
    F(double, f1, "N", "F1 finger force F_si (filtered torque / lever)")                                   \
    F(double, f2, "N", "F2 finger force F_si")                                                             \
    F(double, f3, "N", "F3 finger force F_si")                                                             \
    F(double, target1, "rad", "F1 applied set-point (after the guard)")                                    \
    F(double, target2, "rad", "F2 applied set-point")                                                      \
    F(double, target3, "rad", "F3 applied set-point")                                                      \
    F(double, target_spread, "rad", "spread applied set-point")                                            \
    F(double, ks_si, "N*m/rad^n", "K_s in SI (Eq. 6)")                                                     \
    F(double, ks_paper, "", "K_s in the paper's scale (`control.mapping.ks_paper_per_si`)")                \
    F(double, ks_confidence, "", "confidence of K_s, 0..1")                                                \
    F(double, k_p, "rad/m", "k_p as the master sent it")                                                   \
    F(std::uint64_t, guard_rejected, "", "guard interventions so far: set-points rejected (not finite)")   \
    F(std::uint64_t, guard_range, "", "... limited to the joint range")                                    \
    F(std::uint64_t, guard_rate, "", "... rate limited")                                                   \
    F(std::uint64_t, guard_force_cap, "", "... held at the force cap")                                     \
    F(std::uint64_t, guard_coordination, "", "... held by the coordination")

#define TELEOP_MASTER_SAMPLE(F, A, P)                                                                      \
    F(std::int64_t, t_ns, "ns", "the control tick's monotonic time")                                       \
    F(std::uint8_t, mode, "", "the mode asked of the slave (`app::Mode`)")                                 \
    F(std::uint8_t, precontact, "", "the pre-contact machine's state (`control::PreContactState`)")                                     \
    F(std::uint8_t, selected, "", "selected fingers, bit i = finger i")                                    \
    F(std::uint8_t, contact, "", "contact bits from the slave, bit i = finger i")                          \
    F(std::uint8_t, homed, "", "1 when the Falcon is homed")                                               \
    F(std::uint8_t, link_up, "", "1 while the link is up")                                                 \
    F(std::uint8_t, slave_state, "", "the slave's state as it reports it (`app::SlaveState`)")             \
    F(std::uint8_t, abort, "", "why the last pre-contact aborted (`control::PreContactAbort`, 0: it did not)")                         \
    F(double, grip_x, "m", "grip position x (Falcon frame)")                                               \
    F(double, grip_y, "m", "grip position y")                                                              \
    F(double, grip_z, "m", "grip position z")                                                              \
    F(double, target1, "rad", "F1 target sent (Eq. 11)")                                                   \
    F(double, target2, "rad", "F2 target sent")                                                            \
    F(double, target3, "rad", "F3 target sent")                                                            \
    F(double, target_spread, "rad", "spread target sent")                                                  \
    F(double, f1, "N", "F1 finger force from the slave")                                                   \
    F(double, f2, "N", "F2 finger force from the slave")                                                   \
    F(double, f3, "N", "F3 finger force from the slave")                                                   \
    F(double, f_m, "N", "F_m of Eq. (12), after the link's scale")                                         \
    F(double, force_scale, "", "the link's safety ramp, 0..1")                                             \
    F(double, k_p_deg_per_m, "deg/m", "k_p in use (Eq. 9/14, ramped between grasps)")                      \
    F(double, ks_paper, "", "K_s from the slave, paper scale")                                             \
    F(double, ks_confidence, "", "confidence of K_s, 0..1")

#define TELEOP_LINK_SAMPLE(F, A, P)                                                                        \
    F(std::int64_t, t_ns, "ns", "monotonic time")                                                          \
    F(std::uint8_t, state, "", "link state (0 down, 1 up, 2 lost)")                                        \
    P(pad, 7)                                                                                              \
    F(double, success_rate, "", "command success rate over the last 100 cycles")                           \
    F(double, rtt_last_us, "us", "last round-trip time")                                                   \
    F(double, rtt_mean_us, "us", "mean round-trip time")                                                   \
    F(double, rtt_p99_us, "us", "99th percentile round-trip time")                                         \
    F(double, rtt_max_us, "us", "largest round-trip time")                                                 \
    F(std::uint64_t, fresh, "", "fresh packets received")                                                  \
    F(std::uint64_t, sent, "", "packets sent")                                                             \
    F(std::uint64_t, missing, "", "packets missing (sequence gaps)")                                       \
    F(std::uint64_t, dropped, "", "packets dropped (bad, stale, replayed, forged)")                        \
    F(std::uint64_t, sessions, "", "sessions established")                                                 \
    F(std::uint64_t, losses, "", "times the link was lost")                                                \
    F(std::uint64_t, missed_cycles, "", "cycles without a fresh packet")                                  \
    F(std::uint64_t, session_id, "", "the session's id, the same on both boxes (0: none); recordings carry it")

// Index i is the i-th loop the box hands its runner (docs/teleopd.md's loop table, in order).
#define TELEOP_LOOPS_SAMPLE(F, A, P)                                                                       \
    F(std::int64_t, t_ns, "ns", "monotonic time")                                                          \
    A(double, latency_last_us, 4, "latency_us_", "us", "loop i: last wake-up latency")                     \
    A(double, latency_max_us, 4, "latency_max_us_", "us", "loop i: largest wake-up latency")               \
    A(std::uint64_t, ticks, 4, "ticks_", "", "loop i: ticks")                                              \
    A(std::uint64_t, overruns, 4, "overruns_", "", "loop i: overruns")

// The struct members of a list.
#define TELEOP_TM_MEMBER(type, name, unit, meaning) type name;
#define TELEOP_TM_ARRAY_MEMBER(type, name, count, prefix, unit, meaning) type name[count];
#define TELEOP_TM_PAD_MEMBER(name, count) std::uint8_t name[count];
#define TELEOP_TM_STRUCT(list) list(TELEOP_TM_MEMBER, TELEOP_TM_ARRAY_MEMBER, TELEOP_TM_PAD_MEMBER)
