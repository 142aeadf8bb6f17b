# sd_avspeech: speech-dispatcher's output module, a control client of avspeechd, so that
# everything speech-dispatcher speaks (Orca, spd-say, the browsers' speechSynthesis) speaks
# through avspeechd, with its face (docs/speech-dispatcher.md). The protocol, the settings
# and the module are a library of their own, for the tests.
add_library(avspeech_speechd_module STATIC module_protocol.cpp module_options.cpp voice_settings.cpp output_module.cpp
  pipe_lines.cpp)
target_include_directories(avspeech_speechd_module PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_speechd_module PUBLIC avspeech_client avspeech_options_file PRIVATE avspeech_warnings)
add_executable(sd_avspeech sd_avspeech_main.cpp)
target_link_libraries(sd_avspeech PRIVATE avspeech_speechd_module avspeech_warnings)
# Where Debian's speech-dispatcher looks for modules and finds them by itself (no AddModule line
# needed): /usr/lib/speech-dispatcher-modules, not the multiarch library directory.
install(TARGETS sd_avspeech RUNTIME DESTINATION lib/speech-dispatcher-modules COMPONENT speechd)
