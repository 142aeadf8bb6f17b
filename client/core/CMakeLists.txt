# The client core: what every client of avspeechd does, as state machines fed with bytes and
# times, without sockets or threads. display_model.* is protobuf-free (the browser display
# compiles it to WebAssembly); protocol_client.* and model_messages.* speak protobuf.
add_library(avspeech_display_model STATIC display_model.cpp)
target_include_directories(avspeech_display_model PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_display_model PUBLIC avspeech_common PRIVATE avspeech_warnings)

add_library(avspeech_client_core STATIC protocol_client.cpp model_messages.cpp)
target_include_directories(avspeech_client_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_client_core PUBLIC avspeech_display_model avspeech_common PRIVATE avspeech_warnings)
