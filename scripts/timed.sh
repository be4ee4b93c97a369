#!/usr/bin/env bash
# Run one step of `make test` and print its wall time: `scripts/timed.sh NAME COMMAND...`.
# The times are appended to target/test-times.txt, which `make test` prints at its end.
set -uo pipefail
name="$1"; shift
start=$(date +%s)
"$@"
rc=$?
secs=$(( $(date +%s) - start ))
root="$(cd "$(dirname "$0")/.." && pwd)"
mkdir -p "$root/target"
printf '%-14s %4d s  %s\n' "$name" "$secs" "$([ $rc = 0 ] && echo ok || echo "FAILED ($rc)")" | tee -a "$root/target/test-times.txt"
exit $rc
