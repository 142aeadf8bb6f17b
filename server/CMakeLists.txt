# The network side of avspeechd: sessions, the TCP server, the speech service and its
# request handlers.
add_library(avspeech_server STATIC
  net/connection_deadlines.cpp
  net/connection_registry.cpp
  net/listening.cpp
  net/outgoing_queue.cpp
  net/send_batch.cpp
  net/session.cpp
  net/tcp_server.cpp
  net/tcp_session.cpp
  service/admission.cpp
  service/anchor_feed.cpp
  service/clients.cpp
  service/handlers/audio_handler.cpp
  service/handlers/calibrate_handler.cpp
  service/handlers/get_status_handler.cpp
  service/handlers/list_voices_handler.cpp
  service/handlers/pause_resume_handler.cpp
  service/handlers/set_expression_handler.cpp
  service/handlers/speak_handler.cpp
  service/handlers/stop_handler.cpp
  service/handlers/stream_handler.cpp
  service/handlers/subscribe_handler.cpp
  service/reply.cpp
  service/speech_queue.cpp
  service/speech_service.cpp
  service/status_report.cpp
  service/token_guard.cpp
  service/utterances.cpp)
target_include_directories(avspeech_server PUBLIC ${PROJECT_SOURCE_DIR})
# liburing (Debian's liburing-dev): the sessions' writes that start together are submitted
# together, one system call for all of them (server/net/send_batch.hpp).
pkg_check_modules(LIBURING REQUIRED IMPORTED_TARGET liburing)
target_link_libraries(avspeech_server PUBLIC avspeech_playback avspeech_listen Boost::boost PRIVATE PkgConfig::LIBURING avspeech_warnings)

# The web listener: the browser display's pages over HTTP and the protocol over WebSocket
# (Boost.Beast, header-only, part of Debian's libboost-dev).
add_library(avspeech_web STATIC web/forwarded_client.cpp web/http_session.cpp web/page_connections.cpp web/request_policy.cpp
  web/static_files.cpp web/web_content.cpp web/web_server.cpp
  web/websocket_session.cpp)
target_include_directories(avspeech_web PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_web PUBLIC avspeech_server PRIVATE avspeech_warnings)
# Run from the build tree, the server also serves the WebAssembly face built there (web/).
target_compile_definitions(avspeech_web PRIVATE AVSPEECH_BUILD_WEB_DIR="${CMAKE_BINARY_DIR}/web")

# Fleet control: the MQTT bridge, a control client inside avspeechd.
# With mqtt-ha-discovery, also a device of Home Assistant's MQTT discovery (its configs are
# JSON made with nlohmann-json).
add_library(avspeech_fleet STATIC fleet/command_decoder.cpp fleet/fleet_bridge.cpp fleet/fleet_options.cpp
  fleet/home_assistant_discovery.cpp fleet/seen_commands.cpp)
target_include_directories(avspeech_fleet PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_fleet PUBLIC avspeech_server avspeech_mqtt Boost::program_options
  PRIVATE nlohmann_json::nlohmann_json avspeech_warnings)

# Live capture (--input-device): a control client inside avspeechd that cuts what a PortAudio
# input device hears into utterances of audio from elsewhere.
add_library(avspeech_live STATIC live/live_input.cpp live/voice_segmenter.cpp)
target_include_directories(avspeech_live PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_live PUBLIC avspeech_server PRIVATE avspeech_warnings)

add_subdirectory(daemon)
