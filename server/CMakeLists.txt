add_subdirectory(speech)
add_subdirectory(audio)
add_subdirectory(playback)

# The network side of avspeechd: sessions, the TCP server, the speech service and its
# request handlers.
add_library(avspeech_server STATIC
  net/session.cpp
  net/tcp_server.cpp
  service/admission.cpp
  service/anchor_feed.cpp
  service/clients.cpp
  service/handlers/calibrate_handler.cpp
  service/handlers/get_status_handler.cpp
  service/handlers/list_voices_handler.cpp
  service/handlers/pause_resume_handler.cpp
  service/handlers/set_expression_handler.cpp
  service/handlers/speak_handler.cpp
  service/handlers/stop_handler.cpp
  service/handlers/subscribe_handler.cpp
  service/reply.cpp
  service/speech_queue.cpp
  service/speech_service.cpp
  service/status_report.cpp
  service/token_guard.cpp
  service/utterances.cpp)
target_include_directories(avspeech_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_server PUBLIC avspeech_playback Boost::boost PRIVATE avspeech_warnings)

# Fleet control: the MQTT bridge, a control client inside avspeechd.
add_library(avspeech_fleet STATIC fleet/fleet_bridge.cpp fleet/fleet_options.cpp fleet/seen_commands.cpp)
target_include_directories(avspeech_fleet PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_fleet PUBLIC avspeech_server avspeech_mqtt Boost::program_options PRIVATE avspeech_warnings)

add_subdirectory(daemon)
