add_subdirectory(speech)
add_subdirectory(audio)
add_subdirectory(playback)

# The network side of avspeechd: sessions, the TCP server, the speech service.
add_library(avspeech_server STATIC
  net/session.cpp
  net/tcp_server.cpp
  service/speech_service.cpp
  service/token_guard.cpp)
target_include_directories(avspeech_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_server PUBLIC avspeech_playback Boost::boost PRIVATE avspeech_warnings)

add_subdirectory(daemon)
