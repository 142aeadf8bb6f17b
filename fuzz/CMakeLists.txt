# libFuzzer targets (configure with clang and -DAVSPEECH_FUZZ=ON; fuzz/run-fuzzers.sh does it
# all): the frame decoder (binary and JSON lines), the JSON-lines parser, the engine's SSML
# check and synthesis, the speech service's hello and request handling behind a fake
# ClientLink, and the fleet's command decoder (an MQTT payload under any clock). Seed corpora
# are in fuzz/corpus/<target>/.
foreach(target frame_decoder json_lines ssml service fleet_command)
  add_executable(fuzz_${target} ${target}_fuzzer.cpp)
  target_include_directories(fuzz_${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(fuzz_frame_decoder PRIVATE avspeech_common)
target_link_libraries(fuzz_json_lines PRIVATE avspeech_common)
target_link_libraries(fuzz_ssml PRIVATE avspeech_speech)
target_link_libraries(fuzz_service PRIVATE avspeech_server)
target_link_libraries(fuzz_fleet_command PRIVATE avspeech_fleet)
target_compile_definitions(fuzz_ssml PRIVATE AVSPEECH_SOURCE_DATA_DIR="${AVSPEECH_SOURCE_DATA_DIR}")
target_compile_definitions(fuzz_service PRIVATE AVSPEECH_SOURCE_DATA_DIR="${AVSPEECH_SOURCE_DATA_DIR}")
