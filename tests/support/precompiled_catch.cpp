// The source avspeech_test_pch compiles so that CMake makes Catch2's precompiled header,
// which every test program reuses (tests/CMakeLists.txt).
