#!/usr/bin/env bash
# The measurement suite, in one command (see docs/benchmarks.md):
#   bash bench/run-suite.sh [--smoke] [--out DIR] [--only STEP]...
# installs what it needs, builds (build/, the same tree as deploy/run-tests.sh), runs every
# benchmark and writes DIR/report.md (default out/bench-report/) with its PNG plots.
# --no-build uses build/ as it is (or --build-dir DIR).
set -euo pipefail
cd "$(dirname "$0")/.."

build_dir=build
build=1
args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --no-build) build=0 ;;
    --build-dir) build_dir="$2"; shift ;;
    *) args+=("$1") ;;
  esac
  shift
done

if [ "$build" = 1 ]; then
  bash deploy/install-deps.sh
  cmake -S . -B "$build_dir" -DAVSPEECH_WERROR=ON >/dev/null
  cmake --build "$build_dir" -j"$(nproc)" --target avspeechd avspeech avspeech-display avspeech_python_proto \
    avspeech_bench avspeech_render_bench avspeech_many_displays avspeech_jitter_proxy avspeech_acoustic_check avspeech_soak avspeech_stream_gaps avspeech_life_bench
else
  bash deploy/install-browser-tests.sh  # the browser steps' playwright-core, if this checkout has none
fi
exec /usr/bin/python3 bench/suite/run_suite.py --build-dir "$build_dir" "${args[@]}"
