# The display engine (display_engine.hpp) and its C interface (avspeech_engine.h): one engine
# for every display, the same sources natively and in the browser's WebAssembly
# (client/web/). It reads the protocol's JSON with nlohmann-json (header-only, Debian's
# nlohmann-json3-dev), so it needs no protobuf and compiles to WebAssembly as it is.
add_library(avspeech_engine STATIC avspeech_engine.cpp display_engine.cpp engine_config.cpp protocol_json.cpp
  view_json.cpp)
# The shared library below compiles the C interface again: in the archive it must stay an
# object of its own, or linking the archive's other parts would bring a second copy in.
set_source_files_properties(avspeech_engine.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
target_include_directories(avspeech_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_engine PUBLIC avspeech_display_model avspeech_face_paint nlohmann_json::nlohmann_json
  PRIVATE avspeech_warnings)
if(EMSCRIPTEN)
  return()  # the browser's build: client/web/ links it into the module
endif()

# Natively a missing "face" is the default face, read from data/faces/default.json as
# every program finds its data files (which needs protobuf: avspeech_common).
target_compile_definitions(avspeech_engine PRIVATE AVSPEECH_ENGINE_DEFAULT_FACE)
target_link_libraries(avspeech_engine PRIVATE avspeech_common)

# libavspeech_engine.so, for hosts in other languages (the Python client loads it with
# ctypes): the same engine, exporting the C interface alone. Everything it links goes in,
# so those libraries are built position-independent.
foreach(part avspeech_engine avspeech_display_model avspeech_model avspeech_face_paint avspeech_common avspeech_proto)
  set_target_properties(${part} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endforeach()
add_library(avspeech_engine_shared SHARED avspeech_engine.cpp)
set_target_properties(avspeech_engine_shared PROPERTIES OUTPUT_NAME avspeech_engine
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_compile_definitions(avspeech_engine_shared PRIVATE AVSPEECH_ENGINE_DEFAULT_FACE)
target_link_libraries(avspeech_engine_shared PRIVATE avspeech_engine avspeech_common avspeech_warnings)
target_link_options(avspeech_engine_shared PRIVATE "LINKER:--exclude-libs,ALL")  # the C interface alone
install(TARGETS avspeech_engine_shared LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT cli)
install(FILES avspeech_engine.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/avspeech COMPONENT cli)
