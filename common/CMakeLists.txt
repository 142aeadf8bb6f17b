# The shared model without protobuf, threads or sockets: time, timeline, visemes, audio
# anchors, clock estimation, and the face's pose, model and mouth motion (animation/). The
# client core that the browser display compiles to WebAssembly is built on it alone.
add_library(avspeech_model STATIC
  animation/articulation_rules.cpp
  animation/coarticulation_motion.cpp
  animation/face_model.cpp
  animation/face_text.cpp
  animation/keyed_motion.cpp
  animation/motion_model.cpp
  animation/pose.cpp
  animation/shape_schedule.cpp
  animation/spring_motion.cpp
  animation/step_motion.cpp
  audio_anchor.cpp
  clock_estimator.cpp
  clock_options.cpp
  json_line.cpp
  timeline.cpp
  viseme.cpp)
target_include_directories(avspeech_model PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_model PUBLIC nlohmann_json::nlohmann_json PRIVATE avspeech_warnings)
# The clock estimator's tunables are compiled in from their data file (clock_options.hpp).
avspeech_embed_data(avspeech_model ${AVSPEECH_SOURCE_DATA_DIR}/clock/estimator.json shipped_clock_options.inc)
if(EMSCRIPTEN)
  return()  # the browser display's build needs the model alone
endif()

# The rest of the shared code: protobuf conversions and files, framing, the face file,
# data files, text helpers, secrets kept in files, logging, kernel receive stamps (and stamped_socket.hpp, those
# stamps under a Boost.Beast stream, header-only: its users, the client's and the server's
# WebSocket, link Boost::boost).
add_library(avspeech_common STATIC
  animation/face_file.cpp
  anchor_proto.cpp
  data_files.cpp
  framing.cpp
  host_port.cpp
  log.cpp
  proto_json.cpp
  secret_file.cpp
  socket_receive.cpp
  timeline_proto.cpp
  utf8.cpp
  viseme_mapping.cpp)
target_include_directories(avspeech_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_common PUBLIC avspeech_model avspeech_proto PRIVATE avspeech_warnings)
include(GNUInstallDirs)
target_compile_definitions(avspeech_common PRIVATE
  AVSPEECH_SOURCE_DATA_DIR="${AVSPEECH_SOURCE_DATA_DIR}"
  AVSPEECH_INSTALLED_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/avspeech")

# Command line + config file parsing, shared by avspeechd and avspeech-display.
add_library(avspeech_options_file STATIC options_file.cpp)
target_include_directories(avspeech_options_file PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_options_file PUBLIC Boost::program_options PRIVATE avspeech_warnings)

# MQTT (libmosquitto): the fleet's broker connection and topic names, shared by avspeechd
# and the tools that command a fleet.
pkg_check_modules(MOSQUITTO REQUIRED IMPORTED_TARGET libmosquitto)
add_library(avspeech_mqtt STATIC mqtt/broker_address.cpp mqtt/fleet_topics.cpp mqtt/mqtt_connection.cpp)
target_include_directories(avspeech_mqtt PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_mqtt PUBLIC PkgConfig::MOSQUITTO Threads::Threads PRIVATE avspeech_warnings)

# The speech engine: eSpeak NG, the aligner and the timeline builder, streamed text, the
# audio sinks and clock, and playback. avspeechd and the CLI's offline commands both link it.
add_subdirectory(speech_engine)
