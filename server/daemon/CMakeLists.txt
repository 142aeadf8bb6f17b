add_executable(avspeechd main.cpp daemon_options.cpp)
target_include_directories(avspeechd PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeechd PRIVATE avspeech_server avspeech_options_file avspeech_warnings)
install(TARGETS avspeechd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT server)
