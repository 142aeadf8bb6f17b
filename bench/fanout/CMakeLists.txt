# avspeech_fanout_bench: one message to each of N loopback TCP peers, sent in several ways,
# without the server: what the fan-out of a timeline chunk costs this machine (issue 15).
# liburing (Debian's liburing-dev): to measure io_uring's one system call for all the sends.
pkg_check_modules(LIBURING REQUIRED IMPORTED_TARGET liburing)
add_executable(avspeech_fanout_bench fanout_bench.cpp)
target_include_directories(avspeech_fanout_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_fanout_bench PRIVATE avspeech_bench_support PkgConfig::LIBURING Threads::Threads avspeech_warnings)
