# One Catch2 (v2) binary per tests/test_*.cpp file, each registered with CTest, so a new
# test file needs no edit here. Labels come from a "// ctest-labels: a;b" line in the file,
# extra libraries to link from a "// ctest-link: lib1;lib2" line, environment variables
# from a "// ctest-env: NAME=value" line.
#
# Each test builds against what it uses and nothing more, so that a change to one part
# relinks only the tests of that part: the libraries of the folders it includes from (the
# table below), and, as build dependencies, only the programs it runs (named by the
# AVSPEECH_DAEMON, AVSPEECH_CLI and AVSPEECH_DISPLAY macros, or test::ServerProcess).
find_path(CATCH2_INCLUDE_DIR catch2/catch.hpp REQUIRED)

# The tests' own code is compiled without optimization: what they test (the libraries and
# programs) keeps the build's flags, and a test's Catch2 assertions and Asio glue compiled
# at -O0 take about 40 % less compile time than at -O2 (tests/test_server.cpp: 4.9 against
# 8.0 CPU seconds; docs/ci.md). In the sanitizer build (-Og) as well.
add_compile_options(-O0)

# A Python process that loads the engine's library (client/python/avspeech_engine.py) from a
# sanitized build needs the sanitizers' runtimes loaded first (LD_PRELOAD), since
# /usr/bin/python3 is not linked with them; empty in a normal build.
set(AVSPEECH_PYTHON_PRELOAD "")
if(AVSPEECH_SANITIZE)
  set(runtimes)
  # (clang's one runtime, shared, carries UBSan's handlers and the coverage hooks too)
  set(runtime_names libasan.so libubsan.so)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    set(runtime_names libclang_rt.asan-x86_64.so)
  endif()
  foreach(runtime ${runtime_names})
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=${runtime}
                    OUTPUT_VARIABLE runtime_path OUTPUT_STRIP_TRAILING_WHITESPACE)
    list(APPEND runtimes ${runtime_path})
  endforeach()
  string(JOIN ":" AVSPEECH_PYTHON_PRELOAD ${runtimes})
endif()

# Each test's CTest timeout, in seconds. The C++ tests' hang watchdog reports shortly before
# it (catch_main.cpp).
set(test_timeout 300)
add_library(avspeech_test_main STATIC catch_main.cpp support/test_support.cpp support/server_process.cpp
  support/piped_process.cpp support/bounds.cpp support/process_stats.cpp
  support/mosquitto_broker.cpp support/hang_watchdog.cpp support/private_pulseaudio.cpp)
target_compile_definitions(avspeech_test_main PRIVATE AVSPEECH_TEST_TIMEOUT_S=${test_timeout})
# Catch2's header, parsed once per build: every test program reuses this target's
# precompiled copy (about a second of each one's compile at -O0). Made from a target of its
# own with the tests' common flags: catch_main.cpp defines CATCH_CONFIG_MAIN before the
# header, so it cannot share it.
# (_REENTRANT, which SDL's flags define and Catch2 reads, is defined for every test alike, or
# a precompiled header made without it could not serve the display's tests.)
target_compile_definitions(avspeech_test_main PUBLIC _REENTRANT)
add_library(avspeech_test_pch OBJECT support/precompiled_catch.cpp)
target_link_libraries(avspeech_test_pch PRIVATE avspeech_test_main avspeech_warnings)  # the same flags as the tests', -Wpedantic too (it changes the predefined macros)
target_precompile_headers(avspeech_test_pch PRIVATE <catch2/catch.hpp>)
target_include_directories(avspeech_test_main PUBLIC ${CATCH2_INCLUDE_DIR} ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_test_main PUBLIC avspeech_speech)
# Speech from festival with its phone times (the ground truth for audio from elsewhere), for the
# tests that include it: it reads WAV files with the listen library.
add_library(avspeech_test_festival STATIC support/festival_speech.cpp)
target_link_libraries(avspeech_test_festival PUBLIC avspeech_test_main avspeech_listen PRIVATE avspeech_warnings)
target_compile_definitions(avspeech_test_main PUBLIC
  AVSPEECH_SOURCE_DATA_DIR="${AVSPEECH_SOURCE_DATA_DIR}"
  AVSPEECH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  AVSPEECH_TEST_SCRIPTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scripts"
  AVSPEECH_CLI="$<TARGET_FILE:avspeech>"
  AVSPEECH_DAEMON="$<TARGET_FILE:avspeechd>"
  AVSPEECH_DISPLAY="$<TARGET_FILE:avspeech-display>"
  AVSPEECH_SPEECHD_MODULE="$<TARGET_FILE:sd_avspeech>"
  AVSPEECH_PYTHON_DIR="${PROJECT_SOURCE_DIR}/client/python"
  AVSPEECH_PYTHON_GENERATED="${CMAKE_BINARY_DIR}/client/python/generated"
  AVSPEECH_ENGINE_LIBRARY="$<TARGET_FILE:avspeech_engine_shared>"
  AVSPEECH_PYTHON_PRELOAD="${AVSPEECH_PYTHON_PRELOAD}")

# Included folder (or header) -> the library that holds it (or that it needs) (pairs: a
# regular expression on the #include lines, then the library).
set(included_libraries
  "#include \"client/net/" avspeech_client
  "#include \"client/speechd/" avspeech_speechd_module
  "#include \"client/core/" avspeech_client_core
  "#include \"common/speech_engine/(audio|playback)/" avspeech_playback
  "#include \"server/(net|service)/" avspeech_server
  "#include \"tests/support/shipped_look.hpp\"" avspeech_face_paint
  "#include \"common/speech_engine/listen/" avspeech_listen
  "#include \"tests/support/festival_speech.hpp\"" avspeech_test_festival)
# Program -> what in a test's source runs it.
set(run_programs
  avspeechd "AVSPEECH_DAEMON|tests/support/server_process.hpp"
  avspeech "AVSPEECH_CLI"
  avspeech-display "AVSPEECH_DISPLAY"
  sd_avspeech "AVSPEECH_SPEECHD_MODULE"
  avspeech_python_proto "AVSPEECH_PYTHON_GENERATED"
  avspeech_engine_shared "AVSPEECH_ENGINE_LIBRARY")

file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(source ${test_sources})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE avspeech_test_main avspeech_warnings)
  target_precompile_headers(${name} REUSE_FROM avspeech_test_pch)
  file(READ ${source} text)
  set(pairs ${included_libraries})
  while(pairs)
    list(POP_FRONT pairs pattern library)
    if(text MATCHES "${pattern}")
      target_link_libraries(${name} PRIVATE ${library})
    endif()
  endwhile()
  set(pairs ${run_programs})
  while(pairs)
    list(POP_FRONT pairs program pattern)
    if(text MATCHES "${pattern}")
      add_dependencies(${name} ${program})
    endif()
  endwhile()
  add_test(NAME ${name} COMMAND ${name})
  file(STRINGS ${source} link_line REGEX "^// ctest-link: ")
  if(link_line)
    string(REPLACE "// ctest-link: " "" extra_libraries "${link_line}")
    target_link_libraries(${name} PRIVATE ${extra_libraries})
  endif()
  file(STRINGS ${source} env_line REGEX "^// ctest-env: ")
  if(env_line)
    string(REPLACE "// ctest-env: " "" test_environment "${env_line}")
    set_tests_properties(${name} PROPERTIES ENVIRONMENT "${test_environment}")
  endif()
  file(STRINGS ${source} label_line REGEX "^// ctest-labels: ")
  if(label_line)
    string(REPLACE "// ctest-labels: " "" labels "${label_line}")
    set_tests_properties(${name} PROPERTIES LABELS "${labels}")
  endif()
  # test::skip_test() exits with 4: CTest reports that as skipped, not passed.
  set_tests_properties(${name} PROPERTIES TIMEOUT ${test_timeout} SKIP_RETURN_CODE 4)
endforeach()

# Shell tests: every tests/test_*.sh, run with bash in the build directory, with the same
# "# ctest-labels: a;b" and "# ctest-env: NAME=value" lines as the C++ tests and exit code 4
# for skipped. They find the build through AVSPEECH_BUILD_DIR, AVSPEECH_SOURCE_DIR,
# AVSPEECH_DAEMON, AVSPEECH_CLI, AVSPEECH_DISPLAY, AVSPEECH_ENGINE_LIBRARY and
# AVSPEECH_PYTHON_PRELOAD (tests/scripts/python-host.sh uses it).
file(GLOB test_scripts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.sh)
foreach(script ${test_scripts})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME ${name} COMMAND bash ${script} WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set(test_environment
    AVSPEECH_BUILD_DIR=${CMAKE_BINARY_DIR}
    AVSPEECH_SOURCE_DIR=${PROJECT_SOURCE_DIR}
    AVSPEECH_DAEMON=$<TARGET_FILE:avspeechd>
    AVSPEECH_CLI=$<TARGET_FILE:avspeech>
    AVSPEECH_DISPLAY=$<TARGET_FILE:avspeech-display>
    AVSPEECH_ENGINE_LIBRARY=$<TARGET_FILE:avspeech_engine_shared>
    AVSPEECH_PYTHON_PRELOAD=${AVSPEECH_PYTHON_PRELOAD})
  file(STRINGS ${script} env_line REGEX "^# ctest-env: ")
  if(env_line)
    string(REPLACE "# ctest-env: " "" extra_environment "${env_line}")
    list(APPEND test_environment ${extra_environment})
  endif()
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${test_environment}" TIMEOUT ${test_timeout} SKIP_RETURN_CODE 4)
  file(STRINGS ${script} label_line REGEX "^# ctest-labels: ")
  if(label_line)
    string(REPLACE "# ctest-labels: " "" labels "${label_line}")
    set_tests_properties(${name} PROPERTIES LABELS "${labels}")
  endif()
endforeach()

# How many of CTest's slots a test takes (deploy/run-tests.sh runs `ctest -j` with two slots
# per core, since most tests wait on the audio clock while speech plays in real time and use
# little CPU). Two slots: a test that keeps a core busy (chromium, em++, the benchmarks' smoke
# run, analyses that are slow under the sanitizers) or whose bounds are about a wall-clock
# time (the gap between anchors of a flooded server, frame gaps under Xvfb, PulseAudio
# playing and capturing in real time: test_portaudio_pulse saw device stalls of 52-135 ms
# in all three of its attempts at load 5.5, beside three other tests). Alone: the
# bounds of a few microseconds (a scheduled start, the time per evaluation of a motion model).
# docs/ci.md has the figures behind these.
set(two_slot_tests test_browser_page test_bench_smoke test_display_model_wasm test_hostile_clients test_server
  test_display_window test_lips_follow_sound test_clock_estimator test_acoustic_detector test_voice_coverage
  test_package test_portaudio_pulse test_live_input)
set(lone_tests test_scheduled_start test_motion_models)
foreach(name IN LISTS two_slot_tests)
  if(TEST ${name})
    set_tests_properties(${name} PROPERTIES PROCESSORS 2)
  endif()
endforeach()
foreach(name IN LISTS lone_tests)
  if(TEST ${name})
    set_tests_properties(${name} PROPERTIES RUN_SERIAL TRUE)
  endif()
endforeach()
# The longest tests start first, so that none of them begins last and holds the run up
# (a fresh build tree has no Testing/Temporary/CTestCostData.txt for CTest to order by).
# COST is only an order: the seconds each took in the sanitizer run of a clean clone
# (2026-12-24, docs/ci.md), the larger of its two runs for the browser and benchmark tests;
# test_home_assistant's is a guess from its 15 s in a RelWithDebInfo build.
set(test_costs test_streams 96 test_bench_smoke 64 test_fleet 63 test_python_stream 53 test_say_stream 45
  test_hostile_clients 45 test_recorded_sessions 37 test_lips_follow_sound 36 test_server 36 test_calibration 35
  test_voice_coverage 33 test_browser_page 32 test_web 26 test_home_assistant 22 test_python_client 24
  test_virtual_sink_clock 23 test_speechd_module 22 test_clock_estimator 21 test_display_model_wasm 21 test_package 22
  test_speech_dispatcher 14)
while(test_costs)
  list(POP_FRONT test_costs name cost)
  if(TEST ${name})
    set_tests_properties(${name} PROPERTIES COST ${cost})
  endif()
endwhile()
