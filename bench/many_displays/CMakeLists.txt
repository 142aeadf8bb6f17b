# avspeech_many_displays: N light display clients (default 1,000 on TCP, and with
# --websocket-displays M more on the WebSocket listener, reported beside them) on one
# avspeechd while it speaks: first-chunk latency, clock-estimate error, server CPU and peak
# memory (issue 5; issue 14 for the WebSocket ones).
#   cmake --build build --target avspeech_many_displays && build/bench/many_displays/avspeech_many_displays
# Not a test: it prints figures and never fails because of them (see docs/benchmarks.md).
# The parts the soak (bench/soak) uses too: the daemon as a child, light displays, the
# control connection, /proc figures.
add_library(avspeech_light_clients STATIC
  control_link.cpp
  daemon_process.cpp
  light_display.cpp
  process_stats.cpp)
target_include_directories(avspeech_light_clients PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_light_clients PUBLIC
  avspeech_bench_support avspeech_client avspeech_common Boost::boost PRIVATE avspeech_warnings)

add_executable(avspeech_many_displays
  main.cpp
  bench_options.cpp
  figures.cpp
  packet_tap.cpp
  run_benchmark.cpp)
target_include_directories(avspeech_many_displays PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_many_displays PRIVATE
  avspeech_light_clients Boost::program_options avspeech_warnings)
target_compile_definitions(avspeech_many_displays PRIVATE
  AVSPEECH_DAEMON_PATH="$<TARGET_FILE:avspeechd>"
  AVSPEECH_MANY_DISPLAYS_TEXTS="${CMAKE_CURRENT_SOURCE_DIR}/sentences.txt")
# It starts the daemon of this build tree by default.
add_dependencies(avspeech_many_displays avspeechd)
