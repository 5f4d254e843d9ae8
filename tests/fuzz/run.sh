#!/usr/bin/env bash
# Runs the libFuzzer targets (build/fuzz/bin/fuzz_*), one after the other, and prints one line per
# target: executions per second, edges covered (libFuzzer's cov:), corpus size.
#   run.sh SECONDS TARGET...          make fuzz: fuzz each target SECONDS; new inputs are kept in
#                                     build/fuzz/corpus/<target>/ (the committed seeds are read)
#   run.sh --check SECONDS TARGET...  make test: replay every committed input of
#                                     tests/fuzz/corpus/<target>/ once, then fuzz SECONDS from a
#                                     scratch copy
# A crash, a sanitizer report or a broken property fails the target; the input is left in
# build/fuzz/artifacts/<target>/ (copy it to tests/fuzz/corpus/<target>/regression_<what>.bin
# once the bug is fixed). Exit status 1 if any target failed.
set -uo pipefail
check=0
if [ "${1:-}" = "--check" ]; then check=1; shift; fi
seconds=$1; shift
failed=(); found=(); lines=()
for t in "$@"; do
  bin=build/fuzz/bin/$t
  seeds=tests/fuzz/corpus/$t
  arts=build/fuzz/artifacts/$t
  mkdir -p "$seeds" "$arts"
  log=build/fuzz/$t.log
  nseeds=$(find "$seeds" -type f | wc -l)
  if [ $check = 1 ]; then
    work=$(mktemp -d build/fuzz/scratch.XXXXXX)
    # Replay: every committed input once (regressions first: they are named for their bug).
    if ! "$bin" -runs=0 -artifact_prefix="$arts/" "$seeds" >"$log" 2>&1; then
      echo "FAILED $t: a committed input of $seeds fails again (log: $log)"; tail -20 "$log"
      failed+=("$t"); rm -rf "$work"; continue
    fi
  else
    work=build/fuzz/corpus/$t
    mkdir -p "$work"
  fi
  echo "== fuzz $t for ${seconds}s"
  "$bin" -max_total_time="$seconds" -print_final_stats=1 -timeout=20 -artifact_prefix="$arts/" \
         "$work" "$seeds" >"$log" 2>&1
  rc=$?
  status_line=$(grep -E '^#[0-9]+' "$log" | tail -1)
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$status_line")
  corp=$(sed -n 's/.* corp: \([0-9]*\).*/\1/p' <<<"$status_line")
  line=$(printf '%-20s %9s execs %7s exec/s  cov: %5s edges  corpus: %4s inputs (%d committed)' \
         "$t" "${execs:-?}" "${rate:-?}" "${cov:-?}" "${corp:-?}" "$nseeds")
  if [ $rc -ne 0 ] && [ $check = 1 ]; then
    # A finding of the brief run in make test is reported loudly but does not gate it: the
    # committed corpus gates (replayed above); a new input joins it, named, with its fix.
    line="$line  NEW FINDING (not gating; log: $log)"
    found+=("$t"); grep -E 'ERROR|property failed|SUMMARY|Test unit written' "$log" | head -5
  elif [ $rc -ne 0 ]; then
    line="$line  FAILED (log: $log)"
    failed+=("$t"); grep -E 'ERROR|property failed|SUMMARY|Test unit written' "$log" | head -5
  fi
  echo "$line"; lines+=("$line")
  [ $check = 1 ] && rm -rf "$work"
done
echo "fuzz summary ($([ $check = 1 ] && echo "corpus replay + ${seconds}s" || echo "${seconds}s") per target):"
for l in "${lines[@]}"; do echo "  $l"; done
mkdir -p build/fuzz && echo "${#lines[@]} ${#failed[@]}" > build/fuzz/tally
[ ${#found[@]} -gt 0 ] && echo "fuzz: NEW FINDINGS in the brief run (build/fuzz/artifacts/): ${found[*]}"
if [ ${#failed[@]} -gt 0 ]; then echo "fuzz: FAILED: ${failed[*]}"; exit 1; fi
echo "fuzz: ${#lines[@]} targets, no failure"
