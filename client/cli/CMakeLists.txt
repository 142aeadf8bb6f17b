# avspeech: the command-line tool (offline speak, render and voices; the commands that talk to avspeechd; the fleet).
add_executable(avspeech
  audio_input.cpp
  audio_sender.cpp
  clock_command.cpp
  fleet_command.cpp
  main.cpp
  local_speech.cpp
  remote_commands.cpp
  remote_options.cpp
  render_command.cpp
  speak_command.cpp
  stdin_stream.cpp
  utterance_events.cpp
  voices_command.cpp)
target_include_directories(avspeech PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech PRIVATE avspeech_playback avspeech_listen avspeech_client avspeech_mqtt avspeech_display_core avspeech_face_render Boost::program_options avspeech_warnings)
install(TARGETS avspeech RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT cli)
