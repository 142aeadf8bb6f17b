# Lip sync for audio from elsewhere (another synthesizer, a recording, a microphone): the audio
# arriving, its decoding to the engine's rate, and the finders of its phonemes (alignment to a
# transcript, phone recognition, loudness), played by the engine as an utterance like speech.
# libsamplerate: the incoming audio's rate converted to the sink's by a well-tested converter.
# PocketSphinx (Debian's 5prealpha with its en-us models): phone-loop recognition.
pkg_check_modules(SAMPLERATE REQUIRED IMPORTED_TARGET samplerate)
# Debian's pocketsphinx.pc names /usr/include/sphinxbase, which no package installs (its headers
# are under the multiarch include folder): its folders are taken as far as they exist.
pkg_check_modules(POCKETSPHINX REQUIRED pocketsphinx)
set(pocketsphinx_includes)
foreach(dir ${POCKETSPHINX_INCLUDE_DIRS})
  if(IS_DIRECTORY ${dir})
    list(APPEND pocketsphinx_includes ${dir})
  endif()
endforeach()
add_library(avspeech_pocketsphinx INTERFACE)
target_include_directories(avspeech_pocketsphinx SYSTEM INTERFACE ${pocketsphinx_includes})
target_link_libraries(avspeech_pocketsphinx INTERFACE ${POCKETSPHINX_LINK_LIBRARIES})
add_library(avspeech_listen STATIC
  audio_input_settings.cpp
  audio_stream.cpp
  audio_utterance.cpp
  decoder_pool.cpp
  listen_data.cpp
  loudness_finder.cpp
  mfcc_features.cpp
  online_dtw.cpp
  pcm_decoder.cpp
  pcm_format.cpp
  phone_recognizer.cpp
  phone_table.cpp
  pitch_vote.cpp
  pocketsphinx_decoder.cpp
  reference_rendition.cpp
  transcript_aligner.cpp
  wav_reader.cpp)
target_include_directories(avspeech_listen PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_listen PUBLIC avspeech_speech PRIVATE PkgConfig::SAMPLERATE avspeech_pocketsphinx aubio_static nlohmann_json::nlohmann_json avspeech_warnings)
# How audio from elsewhere is played and read, compiled in like the prosody tracker's settings.
avspeech_embed_data(avspeech_listen ${AVSPEECH_SOURCE_DATA_DIR}/speech/audio-input.json shipped_audio_input_settings.inc)
