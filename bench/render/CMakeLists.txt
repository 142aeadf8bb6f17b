# avspeech_render_bench: time per frame of composing the pose and of drawing the face headless
# (not a test; see docs/benchmarks.md).
#   cmake --build build --target avspeech_render_bench && build/bench/render/avspeech_render_bench
add_executable(avspeech_render_bench
  main.cpp
  render_options.cpp)
target_include_directories(avspeech_render_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_render_bench PRIVATE
  avspeech_bench_support avspeech_display_core avspeech_face_render avspeech_warnings)
# The fixed timeline walked through: "Hello world. How are you today? Let me show you what I
# can say." (4.1 s) as `avspeech render
# --timeline` wrote it, so that the benchmark needs no eSpeak NG.
target_compile_definitions(avspeech_render_bench PRIVATE
  AVSPEECH_RENDER_BENCH_TIMELINE="${CMAKE_CURRENT_SOURCE_DIR}/timeline.json"
  AVSPEECH_BENCH_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
