# Connections to avspeechd for the tools (and tests).
add_library(avspeech_client STATIC server_connection.cpp)
target_include_directories(avspeech_client PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_client PUBLIC avspeech_common Boost::boost PRIVATE avspeech_warnings)
