#!/usr/bin/env bash
# Builds avspeech and runs every test, on a fresh Debian 12 machine or an old one.
#   deploy/run-tests.sh              Release-like build (warnings are errors), all tests
#   deploy/run-tests.sh --sanitize   the same with AddressSanitizer + UndefinedBehaviorSanitizer
#   deploy/run-tests.sh [--sanitize] --build-only   configure and build, run no test (.ci/run
#                                    builds one tree this way while another tree's tests run)
# Extra arguments after the flags go to ctest (e.g. -L unit, -R clock). The normal run
# includes the package test (label "package": cpack, install, purge; as root only); the
# sanitizer run leaves it out, since the sanitized build is not what we ship, and leaves
# out the benchmarks and their smoke run (label "bench": figures, not product code) and the
# browser and WebAssembly tests (see below). docs/ci.md says where CI's time goes.
set -euo pipefail
cd "$(dirname "$0")/.."

build_dir=build
# Line tables only (-g1): backtraces and sanitizer reports keep function, file and line;
# full debug info made a third of the compile time of the Asio/Beast sources (docs/ci.md).
# A unity build (AVSPEECH_UNITY_BUILD): a fresh build in about two thirds of the time.
cmake_flags=(-DAVSPEECH_WERROR=ON -DAVSPEECH_UNITY_BUILD=ON "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG")
ctest_filter=()
sanitize=0
build_only=0
while [ $# -gt 0 ]; do
  case "$1" in
    --sanitize) sanitize=1 ;;
    --build-only) build_only=1 ;;
    *) break ;;
  esac
  shift
done
if [ "$sanitize" = 1 ]; then
  build_dir=build-sanitize
  # -Og, not -O0: the same compile time (a server batch 9.4 against 9.7 CPU s), and the
  # CPU-bound tests run in about half the time (test_clock_estimator 19.1 -> 10.9 s,
  # test_photo_face 18.9 -> 10.4; all the sanitizer tests 439 -> 356 CPU s; docs/ci.md).
  # The tests' own sources stay at -O0 (tests/CMakeLists.txt).
  cmake_flags=(-DAVSPEECH_WERROR=ON -DAVSPEECH_UNITY_BUILD=ON -DAVSPEECH_SANITIZE=ON -DCMAKE_BUILD_TYPE=Debug -DAVSPEECH_BENCHMARKS=OFF
               "-DCMAKE_CXX_FLAGS_DEBUG=-Og -g1")
  # (and not the browser and WebAssembly tests: the WebAssembly face is not built with the
  # sanitizers, which check native code; the native half of the browser display is tested by
  # test_browser_display, the display model's native build by test_display_core)
  ctest_filter=(-LE "package|bench|browser|wasm")
  export ASAN_OPTIONS="abort_on_error=0:halt_on_error=1:detect_leaks=1:strict_string_checks=1"
  export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
  export LSAN_OPTIONS="suppressions=$PWD/tests/sanitizer/lsan.supp:print_suppressions=0"
fi

bash deploy/install-deps.sh
# Ninja for a new build tree (an existing one keeps the generator it was made with).
generator=()
if [ ! -f "$build_dir/CMakeCache.txt" ] && command -v ninja >/dev/null; then
  generator=(-G Ninja)
fi
cmake -S . -B "$build_dir" "${generator[@]}" "${cmake_flags[@]}" >/dev/null
# Each step's wall and CPU time (CPU of all its processes, children included), for docs/ci.md.
TIMEFORMAT="run-tests: %R s wall, %U s user + %S s system CPU"
echo "run-tests: building $build_dir"
time cmake --build "$build_dir" -j"$(nproc)"
if [ "$build_only" = 1 ]; then
  exit 0
fi
cd "$build_dir"
echo "run-tests: testing in $build_dir"
# Two slots per core: most tests wait on the audio clock (they play speech in real time)
# and use little CPU. A test that keeps a core busy or bounds a time takes more slots, and
# the few whose bounds are a few microseconds run alone (tests/CMakeLists.txt).
time ctest --output-on-failure -j"$((2 * $(nproc)))" "${ctest_filter[@]}" "$@"
