#!/usr/bin/env bash
# Runs every CMocka suite binary in the given directories (DIR:LABEL ...), prints each suite's
# output, then one tally line "N passed, N failed" over all suites (also left in build/suites.tally).
# A suite running longer than SUITE_TIMEOUT seconds (default 1200) is killed and counted failed.
set -uo pipefail
passed=0; failed=0; failures=()
for spec in "$@"; do
  dir=${spec%%:*}; label=${spec#*:}
  [ -d "$dir" ] || continue
  for t in "$dir"/test_*; do
    [ -x "$t" ] || continue
    echo "== [$label] $(basename "$t")"
    if timeout --kill-after=10 "${SUITE_TIMEOUT:-1200}" "$t"; then passed=$((passed+1)); else failed=$((failed+1)); failures+=("[$label] $(basename "$t")"); fi
  done
done
for f in "${failures[@]}"; do echo "FAILED suite: $f"; done
echo "suites: $passed passed, $failed failed"
mkdir -p build && echo "$passed $failed" > build/suites.tally
[ "$failed" -eq 0 ]
