#!/usr/bin/env bash
# Builds the libFuzzer targets with Debian's clang (build-fuzz/) and runs each for a bounded
# time on a copy of its seed corpus (fuzz/corpus/<target>/); exits non-zero on any finding
# (the crashing input is left in build-fuzz/findings/<target>/). Called from .ci/run.
# Targets run side by side, one per core (each libFuzzer process is single-threaded, so each
# still gets its full SECONDS of one core).
#   fuzz/run-fuzzers.sh [SECONDS_PER_TARGET]   (default 30)
#   fuzz/run-fuzzers.sh --build-only           build the targets, fuzz nothing
set -euo pipefail
cd "$(dirname "$0")/.."
build_only=0
if [ "${1:-}" = "--build-only" ]; then
  build_only=1
  shift
fi
seconds="${1:-30}"
build_dir=build-fuzz
bash deploy/install-deps.sh
generator=()
if [ ! -f "$build_dir/CMakeCache.txt" ] && command -v ninja >/dev/null; then
  generator=(-G Ninja)
fi
# Line tables only (-g1): a finding's stack keeps function, file and line. -O1, as libFuzzer's
# own examples and OSS-Fuzz build (the build took 108 s at -O1 as at -O2, docs/ci.md).
CC=clang CXX=clang++ cmake -S . -B "$build_dir" "${generator[@]}" -DAVSPEECH_FUZZ=ON -DAVSPEECH_UNITY_BUILD=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" >/dev/null
targets=(frame_decoder json_lines ssml service fleet_command)
TIMEFORMAT="run-fuzzers: %R s wall, %U s user + %S s system CPU"
echo "run-fuzzers: building $build_dir"
time cmake --build "$build_dir" -j"$(nproc)" --target "${targets[@]/#/fuzz_}"
if [ "$build_only" = 1 ]; then
  exit 0
fi
export ASAN_OPTIONS="abort_on_error=0:halt_on_error=1:detect_leaks=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"

# fuzz_one TARGET: runs it; its exit status is left in $build_dir/fuzz-TARGET.status.
fuzz_one() {
  local t=$1 work="$build_dir/corpus/$1" findings="$build_dir/findings/$1" status=0
  rm -rf "$work" "$findings"
  mkdir -p "$work" "$findings"
  cp fuzz/corpus/"$t"/* "$work"/
  "$build_dir/fuzz/fuzz_$t" -max_total_time="$seconds" -max_len=4096 -timeout=20 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$findings/" "$work" > "$build_dir/fuzz-$t.log" 2>&1 || status=$?
  echo "$status" > "$build_dir/fuzz-$t.status"
}

jobs_at_once=$(nproc)
running=0
for t in "${targets[@]}"; do
  echo "fuzz: $t for ${seconds} s"
  fuzz_one "$t" &
  running=$((running + 1))
  if [ "$running" -ge "$jobs_at_once" ]; then
    wait -n || true
    running=$((running - 1))
  fi
done
wait

failed=0
for t in "${targets[@]}"; do
  if [ "$(cat "$build_dir/fuzz-$t.status")" != 0 ]; then
    echo "fuzz: $t FOUND A PROBLEM (log: $build_dir/fuzz-$t.log, input: $build_dir/findings/$t/)"
    tail -40 "$build_dir/fuzz-$t.log"
    failed=1
  else
    echo -n "fuzz: $t: "
    grep -E "stat::number_of_executed_units|stat::new_units_added" "$build_dir/fuzz-$t.log" | tr '\n' ' '
    echo
  fi
done
exit $failed
