# Playback: feeds synthesized utterances (and generated calibration clicks) into an audio sink.
add_library(avspeech_playback STATIC click_track.cpp sink_writer.cpp timeline_store.cpp)
target_include_directories(avspeech_playback PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_playback PUBLIC avspeech_speech avspeech_audio PRIVATE avspeech_warnings)
