#!/usr/bin/env bash
# Runs the whole test suite N times and prints the spread of every bounded figure beside
# its bound (tests/scripts/bound_spread.py), to show that no bound sits inside its noise.
#   bash tests/scripts/bound-spread.sh 5 --sanitize     five sanitizer runs
#   bash tests/scripts/bound-spread.sh 3 -R hostile     three runs of some tests
# Arguments after N go to deploy/run-tests.sh. Each run's CTest log is kept in
# out/bound-spread/ (a failed run is counted and its log kept too).
set -uo pipefail
cd "$(dirname "$0")/../.."
runs=${1:?usage: bound-spread.sh N [run-tests.sh arguments]}
shift
build=build
[ "${1:-}" = "--sanitize" ] && build=build-sanitize
out=out/bound-spread
rm -rf "$out" && mkdir -p "$out"
failed=0
for i in $(seq 1 "$runs"); do
  echo "bound-spread: run $i of $runs"
  if ! bash deploy/run-tests.sh "$@" > "$out/run-$i.out" 2>&1; then
    failed=$((failed + 1))
    echo "bound-spread: run $i failed (see $out/run-$i.out)"
  fi
  tail -n 3 "$out/run-$i.out"
  cp "$build/Testing/Temporary/LastTest.log" "$out/run-$i.log"
done
python3 tests/scripts/bound_spread.py "$out"/run-*.log | tee "$out/spread.md"
echo "bound-spread: $failed of $runs runs failed"
[ "$failed" -eq 0 ]
