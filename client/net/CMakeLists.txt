# The transports beside the client core (client/core/): AsyncConnection (TCP) and
# WebSocketConnection on a given io_context (the display, the benchmarks), sharing AsyncLink;
# ServerConnection blocking (the CLI, the tests); JsonLinesConnection, the protocol's JSON
# lines for a host that speaks it through the display engine (avspeech-display); the
# connecting (tcp_connect) and the reconnection policy (retry_backoff) they all share.
add_library(avspeech_client STATIC async_link.cpp async_connection.cpp websocket_connection.cpp server_connection.cpp
  json_lines_connection.cpp tcp_connect.cpp)
target_include_directories(avspeech_client PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_client PUBLIC avspeech_client_core avspeech_common Boost::boost PRIVATE avspeech_warnings)
