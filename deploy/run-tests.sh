#!/usr/bin/env bash
# Builds avspeech and runs every test, on a fresh Debian 12 machine or an old one.
#   deploy/run-tests.sh              Release-like build (warnings are errors), all tests
#   deploy/run-tests.sh --sanitize   the same with AddressSanitizer + UndefinedBehaviorSanitizer
# Extra arguments after the flags go to ctest (e.g. -L unit, -R clock). The normal run
# includes the package test (label "package": cpack, install, purge; as root only); the
# sanitizer run leaves it out, since the sanitized build is not what we ship, and leaves
# out the benchmarks and their smoke run (label "bench": figures, not product code), which
# keeps CI well under 20 minutes.
set -euo pipefail
cd "$(dirname "$0")/.."

build_dir=build
cmake_flags=(-DAVSPEECH_WERROR=ON)
ctest_filter=()
if [ "${1:-}" = "--sanitize" ]; then
  shift
  build_dir=build-sanitize
  cmake_flags+=(-DAVSPEECH_SANITIZE=ON -DCMAKE_BUILD_TYPE=Debug -DAVSPEECH_BENCHMARKS=OFF)
  # (and not the browser and WebAssembly tests: the WebAssembly face is not built with the
  # sanitizers, which check native code; the native half of the browser display is tested by
  # test_browser_display, the display model's native build by test_display_core)
  ctest_filter=(-LE "package|bench|browser|wasm")
  export ASAN_OPTIONS="abort_on_error=0:halt_on_error=1:detect_leaks=1:strict_string_checks=1"
  export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
  export LSAN_OPTIONS="suppressions=$PWD/tests/sanitizer/lsan.supp:print_suppressions=0"
fi

bash deploy/install-deps.sh
cmake -S . -B "$build_dir" "${cmake_flags[@]}" >/dev/null
cmake --build "$build_dir" -j"$(nproc)"
cd "$build_dir"
ctest --output-on-failure -j"$(nproc)" "${ctest_filter[@]}" "$@"
