# The sync benchmark's parts: avspeech_jitter_proxy (a TCP proxy with random per-chunk
# delay) and, in this folder, the scripts that run the sync measurement and analyse it.
add_executable(avspeech_jitter_proxy jitter_proxy.cpp)
target_include_directories(avspeech_jitter_proxy PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_jitter_proxy PRIVATE avspeech_common avspeech_options_file Threads::Threads avspeech_warnings)
