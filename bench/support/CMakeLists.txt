# avspeech_bench_support: what every benchmark needs: statistics of its measurements (with
# their JSON form), its clocks, and a description of the machine for the report.
add_library(avspeech_bench_support STATIC
  clocks.cpp
  machine.cpp
  statistics.cpp)
target_include_directories(avspeech_bench_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_bench_support PUBLIC avspeech_common PRIVATE avspeech_warnings)
