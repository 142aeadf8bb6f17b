# avspeech_soak: one avspeechd for a long time (an hour by default) with N light displays,
# displays that keep reconnecting, a control client speaking without a pause and a hostile
# mix (clients that stop reading, garbage, idle and half-open sockets, wrong tokens), while
# the server's memory, descriptors and CPU are sampled. Run by `bench/run-suite.sh --only soak`.
# Not a test: it prints figures and says whether anything grew (see docs/benchmarks.md).
# (many_displays' bench_options.cpp for its read_texts.)
add_executable(avspeech_soak main.cpp hostile_clients.cpp soak_run.cpp ../many_displays/bench_options.cpp)
target_include_directories(avspeech_soak PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_soak PRIVATE avspeech_light_clients Boost::program_options avspeech_warnings)
target_compile_definitions(avspeech_soak PRIVATE
  AVSPEECH_DAEMON_PATH="$<TARGET_FILE:avspeechd>"
  AVSPEECH_SOAK_TEXTS="${PROJECT_SOURCE_DIR}/bench/many_displays/sentences.txt"
  AVSPEECH_MANY_DISPLAYS_TEXTS="${PROJECT_SOURCE_DIR}/bench/many_displays/sentences.txt")
add_dependencies(avspeech_soak avspeechd)
