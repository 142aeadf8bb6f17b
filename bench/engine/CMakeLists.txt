# avspeech_bench: synthesis speed and request latency figures (not a test; see docs/benchmarks.md).
#   cmake --build build --target avspeech_bench && build/bench/engine/avspeech_bench
add_executable(avspeech_bench
  main.cpp
  bench_config.cpp
  child_process.cpp
  cpu_pinning.cpp
  engine_modes.cpp
  raw_espeak.cpp
  texts.cpp)
target_include_directories(avspeech_bench PRIVATE ${PROJECT_SOURCE_DIR})
# The raw mode drives libespeak-ng directly, in a process of its own.
target_link_libraries(avspeech_bench PRIVATE avspeech_bench_support avspeech_playback PkgConfig::ESPEAK_NG avspeech_warnings)
target_compile_definitions(avspeech_bench PRIVATE AVSPEECH_BENCH_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
