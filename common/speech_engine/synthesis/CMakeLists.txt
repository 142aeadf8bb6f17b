# Speech synthesis: the eSpeak NG adapter, the timeline it produces, the engine thread.
add_library(avspeech_speech STATIC
  espeak_library.cpp
  phoneme_aligner.cpp
  spectral_envelope.cpp
  speech_engine.cpp
  timeline_builder.cpp
  voice_lookup.cpp)
target_include_directories(avspeech_speech PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_speech PUBLIC avspeech_common avspeech_stream Threads::Threads PRIVATE PkgConfig::ESPEAK_NG avspeech_warnings)
