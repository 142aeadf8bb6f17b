# Audio output and the audio clock: the callback's renderer, three sinks, the clock; and the
# PortAudio capture of live input.
add_library(avspeech_audio STATIC
  alsa_configuration.cpp
  audio_clock.cpp
  audio_output.cpp
  audio_renderer.cpp
  portaudio_capture.cpp
  portaudio_sink.cpp
  portaudio_system.cpp
  virtual_sink.cpp
  wav_file_sink.cpp)
target_include_directories(avspeech_audio PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_audio PUBLIC avspeech_common Threads::Threads PRIVATE PkgConfig::PORTAUDIO PkgConfig::ALSA avspeech_warnings)
