# avspeech_life_bench: the face's life (head motion, gaze, blinks) against the human figures
# (not a test; docs/benchmarks.md, suite step life).
add_executable(avspeech_life_bench main.cpp)
target_include_directories(avspeech_life_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_life_bench PRIVATE avspeech_bench_support avspeech_display_model avspeech_common
  avspeech_warnings)
