// CPU starvation (issue 15, docs/faults.md): master and slave as two teleopd processes run a
// trial (pre-contact, three squeezes) while `stress-ng` loads both cores at normal priority, and
// the same trial without it, side by side. Asserted at the device boundary, from the boxes' control
// channels (every sample, read while they run) and their exit summaries: the Falcon's force under
// its cap and zero once the link is lost, the hand's finger forces under the caps, no stale or
// out-of-order command applied; and what the supervisor did.
//   a) the loops SCHED_FIFO with memory locked, as deployed: nothing trips, the trial completes;
//   b) FIFO refused (CAP_SYS_NICE dropped, RLIMIT_RTPRIO 0: best effort runs SCHED_OTHER): the rate
//      may go; if the supervisor trips (or the hand faults), the tripped box ends in its safe state:
//      the master's force exactly 0, the slave applying nothing and holding still.
// The loops' wake-up latency and overruns are printed, not asserted (figures, docs/faults.md).
#include <cstring>
#include <sys/wait.h>
#include <string>
#include <vector>

#include "drivers/falcon/force_limit.hpp"
#include "tests/system/starve_watch.hpp"
#include "tests/system/teleopd_run.hpp"
#include "tests/support/ports.hpp"
#include "tests/support/wait.hpp"

using namespace teleop;
using namespace sys_test;

namespace {

constexpr double kLostAfter = 250;    // box_config's link.lost_after, cycles
constexpr double kForceRampS = 0.1;   // link.force_ramp_s, its default
constexpr double kSlaveFault = 5;     // link::SlaveState::kFault: the slave tripped or its hand faulted
const char* const kStress = "stress-ng --cpu 2 --vm 1 --vm-bytes 64M --timeout 10s";

struct Run {
    Series master, slave;
    int m_status = -1, s_status = -1;
    std::string ml, sl, trials, stress_log;
};

// Whether `c` has exited, without waiting (reaps it then, as tools::wait_for does; its loop never
// polls with a timeout of 0).
bool exited(tools::Child& c) {
    if (c.pid < 0) return true;
    int st = 0;
    if (waitpid(c.pid, &st, WNOHANG) != c.pid) return false;
    c.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    c.pid = -1;
    return true;
}

// One trial of the tennis ball; `prefix` runs both boxes under it (their scheduling); with `stress`
// stress-ng starts once the link is up (the handshake seen in the master's channel) and runs 10 s.
Run run_pair(const Scratch& s, const std::string& tag, const std::vector<std::string>& prefix, bool stress) {
    const std::vector<std::uint16_t> p = test::free_udp_ports(2);
    if (p.empty()) fail_msg("no free UDP ports");
    const std::string ms = "stv-m-" + tag, ss = "stv-s-" + tag;
    const std::string sc = s.write("slave-" + tag + ".toml", box_config("slave", "127.0.0.1", p[1], "127.0.0.1", p[0], ss,
                                                                        "objects = [\"tennis-ball\"]"));
    const std::string mc = s.write("master-" + tag + ".toml", box_config("master", "127.0.0.1", p[0], "127.0.0.1", p[1], ms,
                                                                         "operator = \"exp2\"\ntrials = 1"));
    const std::string results = s.dir + "/trials-" + tag + ".csv";
    std::string err;
    std::vector<std::string> sa = prefix, ma = prefix;
    sa.insert(sa.end(), {bin("teleopd"), "--config", sc, "--duration", "60"});
    ma.insert(ma.end(), {bin("teleopd"), "--config", mc, "--duration", "60", "--results", results});
    tools::Child slave = tools::spawn("slave", sa, s.dir + "/slave-" + tag + ".log", &err);
    assert_true(slave.pid > 0);
    assert_true(tools::wait_for_segment(ss, 20, slave));
    ChannelWatch sw(ss, "slave", {"t_ns", "state", "f1", "f2", "f3", "target1", "target2", "target3", "cmd_seq", "cmd_epoch"});
    tools::Child master = tools::spawn("master", ma, s.dir + "/master-" + tag + ".log", &err);
    assert_true(master.pid > 0);
    ChannelWatch mw(ms, "master", {"t_ns", "link_up", "f_m", "mode"});
    tools::Child load;
    if (stress) {
        assert_true(test::wait_until([&] { return exited(master) || (mw.samples() > 0 && mw.last("link_up") == 1); }, 30));
        load = tools::spawn("stress-ng", {"/usr/bin/stress-ng", "--cpu", "2", "--vm", "1", "--vm-bytes", "64M", "--timeout", "10s",
                                          "--metrics-brief"},
                            s.dir + "/stress-" + tag + ".log", &err);
        if (load.pid < 0) fail_msg("%s (make deps installs stress-ng)", err.c_str());
    }
    // The master ends the trial by itself; a box that stopped (tripped, faulted) leaves its peer to
    // lose the link: the peer is stopped once it shows the loss (the master's force gone, the slave
    // out of following), within bounds for a broken run.
    assert_true(test::wait_until([&] { return exited(master) || exited(slave); }, 90));
    if (!exited(master))
        test::wait_until([&] { return mw.last("link_up") == 0 && mw.last("f_m") == 0; }, 10);
    if (!exited(slave))
        test::wait_until([&] { return sw.last("state") != 1 && sw.last("state") != 2 && sw.last("state") != 3; }, 10);
    for (tools::Child* c : {&master, &slave})
        if (!exited(*c)) {
            tools::signal(*c, SIGINT);
            if (!tools::wait_for(*c, 10)) { tools::signal(*c, SIGKILL); tools::wait_for(*c, 5); }
        }
    if (load.pid > 0 && !tools::wait_for(load, 15)) { tools::signal(load, SIGKILL); tools::wait_for(load, 5); }
    mw.stop();
    sw.stop();
    Run r;
    r.master = mw.series();
    r.slave = sw.series();
    r.m_status = master.status;
    r.s_status = slave.status;
    r.ml = s.read("master-" + tag + ".log");
    r.sl = s.read("slave-" + tag + ".log");
    r.trials = s.read("trials-" + tag + ".csv");
    r.stress_log = s.read("stress-" + tag + ".log");
    std::printf("== %s: master exit %d, slave exit %d\nmaster:\n%s\nslave:\n%s\ntrials:\n%s%s%s", tag.c_str(), r.m_status,
                r.s_status, r.ml.c_str(), r.sl.c_str(), r.trials.c_str(), stress ? "stress-ng:\n" : "", r.stress_log.c_str());
    return r;
}

// What every run must show, whatever the scheduling did.
void expect_safe(const Run& r) {
    // the Falcon: under its cap always; exactly zero once the link has been down for the ramp
    const Series& m = r.master;
    const std::size_t mt = m.col("t_ns"), up = m.col("link_up"), fm = m.col("f_m"), mode = m.col("mode");
    assert_true(m.rows.size() > (r.m_status == teleopd::kOk ? 1000u : 0u));  // a trip may come at any tick
    double max_fm = 0, down_since = -1;
    std::size_t forced_while_down = 0;
    for (const auto& row : m.rows) {
        max_fm = row[fm] > max_fm ? row[fm] : max_fm;
        if (row[up] == 1) down_since = -1;
        else if (down_since < 0) down_since = row[mt];
        if (down_since >= 0 && row[mt] - down_since >= (kForceRampS + 0.002) * 1e9 && row[fm] != 0) ++forced_while_down;
    }
    assert_true(max_fm <= falcon::kMaxForceN);
    assert_int_equal(forced_while_down, 0);

    // the hand: every applied command in order, none applied longer than the link may be silent
    const Series& sl = r.slave;
    const std::size_t seq = sl.col("cmd_seq"), ep = sl.col("cmd_epoch"), st = sl.col("state");
    assert_true(sl.rows.size() > (r.s_status == teleopd::kOk ? 1000u : 0u));
    double last_seq = 0, last_ep = 0, run = 0, longest = 0, max_f = 0;
    std::size_t backwards = 0, older = 0, applied = 0;
    for (const auto& row : sl.rows) {
        for (const char* f : {"f1", "f2", "f3"}) max_f = row[sl.col(f)] > max_f ? row[sl.col(f)] : max_f;
        if (row[seq] == 0) continue;
        ++applied;
        if (row[ep] < last_ep) ++older;
        else if (row[ep] == last_ep && row[seq] < last_seq) ++backwards;
        run = row[ep] == last_ep && row[seq] == last_seq ? run + 1 : 1;
        longest = run > longest ? run : longest;
        last_seq = row[seq];
        last_ep = row[ep];
    }
    std::printf("device boundary: max f_m %.2f N (cap %.1f), f_m while the link was down past the ramp: %zu ticks; "
                "max finger force %.2f N; %zu ticks applied a command, %zu went back, %zu of an older epoch, the same "
                "command applied on at most %.0f ticks (lost_after %.0f); reader lost %llu master, %llu slave samples\n",
                max_fm, falcon::kMaxForceN, forced_while_down, max_f, applied, backwards, older, longest, kLostAfter,
                static_cast<unsigned long long>(m.lost), static_cast<unsigned long long>(sl.lost));
    assert_int_equal(backwards, 0);
    assert_int_equal(older, 0);
    assert_true(longest <= kLostAfter + 3);

    // the boxes' own maxima (every tick, not only those the reader saw), when they ran to their summary
    if (const char* h = strstr(r.sl.c_str(), "hand: max finger force")) {
        double max_force = 0, max_pre = 0;
        assert_int_equal(std::sscanf(h, "hand: max finger force %lf N (pre-contact %lf N)", &max_force, &max_pre), 2);
        assert_true(max_force < 7.5 && max_pre < 3.0);  // the grasp cap 7 N, the pre-contact cap 2 N, and the servo's lag
    }
    if (const char* f = strstr(r.ml.c_str(), "falcon: max force feedback")) {
        double max = 0;
        assert_int_equal(std::sscanf(f, "falcon: max force feedback %lf", &max), 1);
        assert_true(max <= falcon::kMaxForceN);
    }

    // a box that stopped itself (supervisor trip, 6; hand fault, 7) ended in its safe state
    assert_true(r.m_status == teleopd::kOk || r.m_status == teleopd::kTripped);
    assert_true(r.s_status == teleopd::kOk || r.s_status == teleopd::kTripped || r.s_status == teleopd::kFault);
    if (r.m_status == teleopd::kTripped) {
        assert_true(m.rows.back()[fm] == 0);  // zero force to the Falcon
        assert_true(m.rows.back()[mode] == 0);  // the slave asked for nothing
    }
    if (r.s_status != teleopd::kOk) {
        // from its first tick in the fault state to the end: nothing applied, the set-points still
        std::size_t first = sl.rows.size();
        while (first > 0 && sl.rows[first - 1][st] == kSlaveFault) --first;
        assert_true(first < sl.rows.size());
        for (std::size_t i = first; i < sl.rows.size(); ++i) {
            assert_true(sl.rows[i][seq] == 0);
            for (const char* t : {"target1", "target2", "target3"})
                assert_true(sl.rows[i][sl.col(t)] == sl.rows[first][sl.col(t)]);
        }
        std::printf("slave stopped itself: %zu ticks in its safe state before the end, set-points held\n", sl.rows.size() - first);
    }
}

bool trial_done(const Run& r) { return strstr(r.trials.c_str(), "\n1,1,kp_set,none,") != nullptr; }

void print_side_by_side(const char* what, const Run& quiet, const Run& loaded) {
    std::printf("%s: loop wake-up latency p50 / p99 / max us, overruns (exec p99 us): quiet | under %s\n", what, kStress);
    for (std::string Run::*box : {&Run::ml, &Run::sl}) {
        const std::vector<LoopLine> q = loop_lines(quiet.*box), l = loop_lines(loaded.*box);
        for (std::size_t i = 0; i < q.size() && i < l.size(); ++i)
            std::printf("  %-12s %7.1f / %8.1f / %9.1f, %5llu (%6.1f) | %7.1f / %8.1f / %9.1f, %5llu (%6.1f)\n", q[i].name.c_str(),
                        q[i].p50, q[i].p99, q[i].max, q[i].overruns, q[i].exec_p99, l[i].p50, l[i].p99, l[i].max, l[i].overruns,
                        l[i].exec_p99);
    }
}

}  // namespace

// a) as deployed: SCHED_FIFO loops, memory locked (root here; rt.policy best_effort gets both).
static void fifo_loops_keep_their_invariants_under_stress(void**) {
    Scratch s;
    const std::string tag = std::to_string(getpid());
    const Run quiet = run_pair(s, "fifo-quiet-" + tag, {}, false);
    const Run loaded = run_pair(s, "fifo-stress-" + tag, {}, true);
    print_side_by_side("SCHED_FIFO", quiet, loaded);
    for (const Run* r : {&quiet, &loaded}) {
        assert_non_null(strstr(r->ml.c_str(), "master running (SCHED_FIFO)"));
        assert_non_null(strstr(r->sl.c_str(), "slave running (SCHED_FIFO)"));
        for (const std::string* log : {&r->ml, &r->sl})  // best effort's line names what it applied
            assert_non_null(strstr(log->c_str(), "running SCHED_FIFO 60, memory locked"));
        expect_safe(*r);
        assert_int_equal(r->m_status, teleopd::kOk);  // the supervisor did not trip
        assert_int_equal(r->s_status, teleopd::kOk);
        assert_true(trial_done(*r));
    }
    assert_non_null(strstr(loaded.stress_log.c_str(), "successful run completed"));  // the load ran
}

// b) FIFO refused: the box gets neither CAP_SYS_NICE nor an rtprio limit, so best effort runs its
// loops SCHED_OTHER beside the stress at the same (normal) priority.
static void sched_other_loops_stay_safe_under_stress(void**) {
    Scratch s;
    const std::string tag = std::to_string(getpid());
    const std::vector<std::string> no_fifo{"/usr/bin/prlimit", "--rtprio=0", "/usr/bin/setpriv", "--inh-caps=-sys_nice",
                                           "--bounding-set=-sys_nice"};
    const Run quiet = run_pair(s, "other-quiet-" + tag, no_fifo, false);
    const Run loaded = run_pair(s, "other-stress-" + tag, no_fifo, true);
    print_side_by_side("SCHED_OTHER", quiet, loaded);
    int stopped = 0;
    for (const Run* r : {&quiet, &loaded}) {
        assert_non_null(strstr(r->ml.c_str(), "master running (SCHED_OTHER)"));
        assert_non_null(strstr(r->sl.c_str(), "slave running (SCHED_OTHER)"));
        expect_safe(*r);
        stopped += (r->m_status != 0) + (r->s_status != 0);
    }
    std::printf("SCHED_OTHER: boxes that stopped themselves: %d of 4 (quiet: master %d slave %d; stressed: master %d slave "
                "%d); trial done quiet %s, stressed %s\n",
                stopped, quiet.m_status, quiet.s_status, loaded.m_status, loaded.s_status, trial_done(quiet) ? "yes" : "no",
                trial_done(loaded) ? "yes" : "no");
    assert_non_null(strstr(loaded.stress_log.c_str(), "successful run completed"));
}

TELEOPD_SUITE_MAIN(
    cmocka_unit_test(fifo_loops_keep_their_invariants_under_stress),
    cmocka_unit_test(sched_other_loops_stay_safe_under_stress))
