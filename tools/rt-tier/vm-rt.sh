# SCHED_FIFO and mlockall on the PREEMPT_RT kernel: function only. Inside software emulation the
# times mean nothing (a vCPU is a host thread that the host preempts), so these suites check that
# the real-time set-up is granted and the tools run, never a latency figure.
RT_NOTE="function only: times inside software emulation mean nothing"

s_rt_enforce() {
  [ -e /tmp/link.key ] || teleop-keygen /tmp/link.key >/dev/null || return 1
  teleopd --check --config /rt/rt-enforce.toml
  teleopd --config /rt/rt-enforce.toml --duration 2; local rc=$?
  grep -q "running (SCHED_FIFO)" /tmp/rt-enforce.log || { detail "teleopd with rt.policy = enforce did not start at SCHED_FIFO (exit $rc)"; return 1; }
  # Exit 6: the rate supervisor stopped the box because the emulated CPU missed the loops'
  # deadlines -- what it must do; under software emulation that is expected, not a failure.
  case $rc in
    0) detail "teleopd rt.policy = enforce started (SCHED_FIFO, mlockall) and stopped cleanly; $RT_NOTE" ;;
    6) detail "teleopd rt.policy = enforce started (SCHED_FIFO, mlockall); the rate supervisor then tripped on the emulated CPU's missed deadlines (exit 6, safe stop); $RT_NOTE" ;;
    *) detail "teleopd rt.policy = enforce started, then exited $rc"; return 1 ;;
  esac
}

RT_LOOPS=${RT_LOOPS:-1000}
s_latency() {
  teleop-latency -p 80 -m -l "$RT_LOOPS" -q || { detail "teleop-latency -p 80 -m -l $RT_LOOPS -q failed"; return 1; }
  detail "teleop-latency -p 80 -m -l $RT_LOOPS -q ran at SCHED_FIFO 80 with mlockall; $RT_NOTE"
}
s_cyclictest() {
  cyclictest -p 80 -m -l "$RT_LOOPS" -q || { detail "cyclictest -p 80 -m -l $RT_LOOPS -q failed"; return 1; }
  detail "cyclictest -p 80 -m -l $RT_LOOPS -q ran; $RT_NOTE"
}
