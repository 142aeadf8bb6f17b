# Sourced by the shell tests that run Python on the display engine's library:
# python_host ARGS... execs /usr/bin/python3 ARGS, with the sanitizers' runtimes preloaded when
# the build is sanitized ($AVSPEECH_PYTHON_PRELOAD, set by tests/CMakeLists.txt), and leak
# checking off for that process (the interpreter keeps its objects to the end by design; the
# engine's own leaks are checked in the C++ tests that link it).
python_host() {
  if [ -n "${AVSPEECH_PYTHON_PRELOAD:-}" ]; then
    export LD_PRELOAD=$AVSPEECH_PYTHON_PRELOAD ASAN_OPTIONS="${ASAN_OPTIONS:-}${ASAN_OPTIONS:+:}detect_leaks=0"
  fi
  exec /usr/bin/python3 "$@"
}
