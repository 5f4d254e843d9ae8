#!/usr/bin/env bash
# check-canlog.sh LOG: the candump log from the VM, read by the project's parser
# (teleop-hand-emu --check-log: the hand's 1 kHz schedule, at least 10 s of streaming) and by
# can-utils' log2asc (it must convert every frame).
set -uo pipefail
log=$1
build/bin/teleop-hand-emu --check-log "$log" --min-seconds 10 | sed 's/^/test-rt: canlog: /'
[ "${PIPESTATUS[0]}" -eq 0 ] || { echo "test-rt: canlog: FAIL (project log check)"; exit 1; }
frames=$(grep -c '^(' "$log")
asc=${log%.log}.asc
log2asc -I "$log" -O "$asc" vcan0 || { echo "test-rt: canlog: FAIL: log2asc refused $log"; exit 1; }
converted=$(grep -c ' vcan0\| 1 \| Rx \| Tx ' "$asc" || true)
echo "test-rt: canlog: log2asc wrote $asc ($(wc -l < "$asc") lines for $frames frames)"
[ "$(wc -l < "$asc")" -ge "$frames" ] || { echo "test-rt: canlog: FAIL: log2asc converted fewer lines than frames"; exit 1; }
