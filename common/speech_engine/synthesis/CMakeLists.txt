# Speech synthesis: the eSpeak NG adapter, the timeline it produces, the engine thread.
add_library(avspeech_speech STATIC
  espeak_library.cpp
  held_audio.cpp
  marks_after_full_stops.cpp
  phoneme_aligner.cpp
  prosody_tracker.cpp
  spectral_envelope.cpp
  speech_engine.cpp
  timeline_builder.cpp
  voice_lookup.cpp)
target_include_directories(avspeech_speech PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_speech PUBLIC avspeech_common avspeech_stream Threads::Threads PRIVATE PkgConfig::ESPEAK_NG aubio_static nlohmann_json::nlohmann_json avspeech_warnings)
# The prosody tracker's settings, compiled in: every engine (the server's, the CLI's) measures alike.
avspeech_embed_data(avspeech_speech ${AVSPEECH_SOURCE_DATA_DIR}/speech/prosody.json shipped_prosody_settings.inc)
