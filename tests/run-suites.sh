#!/usr/bin/env bash
# Runs the CMocka suite binaries it is given (LABEL:PATH ...; make passes the suites it knows, so
# a binary left in build/ by a suite that no longer exists is never run), prints each suite's
# output, then one tally line "N passed, N failed" over all suites (also left in build/suites.tally).
# A binary that is missing counts failed. A suite running longer than SUITE_TIMEOUT seconds
# (default 1200) is killed and counted failed.
set -uo pipefail
passed=0; failed=0; failures=()
for spec in "$@"; do
  label=${spec%%:*}; t=${spec#*:}
  echo "== [$label] $(basename "$t")"
  if [ ! -x "$t" ]; then
    echo "run-suites: $t: no such suite binary (make builds it first)"
    failed=$((failed+1)); failures+=("[$label] $(basename "$t")")
    continue
  fi
  if timeout --kill-after=10 "${SUITE_TIMEOUT:-1200}" "$t"; then passed=$((passed+1)); else failed=$((failed+1)); failures+=("[$label] $(basename "$t")"); fi
done
for f in "${failures[@]}"; do echo "FAILED suite: $f"; done
echo "suites: $passed passed, $failed failed"
mkdir -p build && echo "$passed $failed" > build/suites.tally
[ "$failed" -eq 0 ]
