# Streamed text: the buffer a streamed utterance's fragments arrive in, and the rules that cut
# it into pieces for synthesis (issue 13; docs/architecture.md, "Streamed speech").
add_library(avspeech_stream STATIC piece_cutter.cpp stream_pace.cpp stream_rules.cpp text_stream.cpp)
target_include_directories(avspeech_stream PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_stream PUBLIC avspeech_common Threads::Threads PRIVATE avspeech_warnings)
