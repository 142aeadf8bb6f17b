add_executable(avspeechd main.cpp daemon_options.cpp)
target_include_directories(avspeechd PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeechd PRIVATE avspeech_server Boost::program_options avspeech_warnings)
