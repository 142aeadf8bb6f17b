# avspeech_stream_gaps: the pauses of a streamed utterance against the same text in one
# call, at the engine (bench step "stream"; the rest of the step, over a real avspeechd, is
# bench/stream/*.py).
add_executable(avspeech_stream_gaps
  main.cpp
  capture_consumer.cpp
  fragment_replay.cpp
  silent_gaps.cpp)
target_include_directories(avspeech_stream_gaps PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_stream_gaps PRIVATE avspeech_speech avspeech_stream avspeech_common avspeech_warnings)
