#!/usr/bin/env bash
# Builds the libFuzzer targets with Debian's clang (build-fuzz/) and runs each for a bounded
# time on a copy of its seed corpus (fuzz/corpus/<target>/); exits non-zero on any finding
# (the crashing input is left in build-fuzz/findings/<target>/). Called from .ci/run.
#   fuzz/run-fuzzers.sh [SECONDS_PER_TARGET]   (default 30)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-30}"
build_dir=build-fuzz
bash deploy/install-deps.sh
CC=clang CXX=clang++ cmake -S . -B "$build_dir" -DAVSPEECH_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
targets=(frame_decoder json_lines ssml service fleet_command)
cmake --build "$build_dir" -j"$(nproc)" --target "${targets[@]/#/fuzz_}"
export ASAN_OPTIONS="abort_on_error=0:halt_on_error=1:detect_leaks=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
failed=0
for t in "${targets[@]}"; do
  work="$build_dir/corpus/$t" findings="$build_dir/findings/$t"
  rm -rf "$work" "$findings"
  mkdir -p "$work" "$findings"
  cp fuzz/corpus/"$t"/* "$work"/
  echo "fuzz: $t for ${seconds} s"
  if ! "$build_dir/fuzz/fuzz_$t" -max_total_time="$seconds" -max_len=4096 -timeout=20 -rss_limit_mb=2048 \
      -print_final_stats=1 -artifact_prefix="$findings/" "$work" > "$build_dir/fuzz-$t.log" 2>&1; then
    echo "fuzz: $t FOUND A PROBLEM (log: $build_dir/fuzz-$t.log, input: $findings/)"
    tail -40 "$build_dir/fuzz-$t.log"
    failed=1
  else
    grep -E "stat::number_of_executed_units|stat::new_units_added" "$build_dir/fuzz-$t.log" | tr '\n' ' '
    echo
  fi
done
exit $failed
