# The browser display's C++ half: the display engine (client/engine/, its C interface
# avspeech_engine.h) compiled by emscripten into web/avspeech_face.{js,wasm}, which avspeechd
# serves beside data/web/ (whose engine.js calls it); natively the tests check the same
# engine through the same C interface. A separate CMake run of this source tree in wasm/,
# configured with emcmake: see the EMSCRIPTEN branch of the top-level CMakeLists.txt.
if(EMSCRIPTEN)
  add_executable(avspeech_face browser_entry.cpp)
  target_link_libraries(avspeech_face PRIVATE avspeech_engine avspeech_warnings)
  # An ES module exporting createFaceModule(); the engine's C functions called as the
  # module's exports, int64 as BigInt (WASM_BIGINT); the memory grows with the canvas.
  target_link_options(avspeech_face PRIVATE
    -sMODULARIZE=1 -sEXPORT_ES6=1 -sEXPORT_NAME=createFaceModule -sENVIRONMENT=web
    -sALLOW_MEMORY_GROWTH=1 -sFILESYSTEM=0 -sWASM_BIGINT=1
    "-sEXPORTED_RUNTIME_METHODS=[UTF8ToString,HEAPU8,HEAPF64]" "-sEXPORTED_FUNCTIONS=[_main,_malloc,_free]")
  # The same engine for node (a CommonJS module), for the tests that replay the recorded
  # sessions through it (tests/sessions/check_sessions.mjs).
  add_executable(avspeech_engine_node browser_entry.cpp)
  target_link_libraries(avspeech_engine_node PRIVATE avspeech_engine avspeech_warnings)
  target_link_options(avspeech_engine_node PRIVATE
    -sMODULARIZE=1 -sEXPORT_NAME=createEngineModule -sENVIRONMENT=node -sNODEJS_CATCH_EXIT=0 -sNODEJS_CATCH_REJECTION=0
    -sALLOW_MEMORY_GROWTH=1 -sWASM_BIGINT=1
    "-sEXPORTED_RUNTIME_METHODS=[UTF8ToString,HEAPU8,HEAPF64]" "-sEXPORTED_FUNCTIONS=[_main,_malloc,_free]")
  # The C interface lives in a static library: keep every function of it.
  foreach(module avspeech_face avspeech_engine_node)
    target_link_options(${module} PRIVATE "LINKER:--whole-archive" $<TARGET_FILE:avspeech_engine>
                        "LINKER:--no-whole-archive")
  endforeach()
  return()
endif()

# The WebAssembly build, when emscripten is here (deploy/install-deps.sh installs it). Not in
# the sanitizer build, which checks native code. The emscripten cache (its libc and libc++
# for wasm, built at first use) is the user's, shared by every build tree.
find_program(AVSPEECH_EMCMAKE emcmake)
option(AVSPEECH_WEB_FACE "Build the browser display's WebAssembly face (needs emscripten)" ON)
if(AVSPEECH_WEB_FACE AND AVSPEECH_EMCMAKE AND NOT AVSPEECH_SANITIZE)
  include(ExternalProject)
  # emscripten 3.1.6's JS optimizer finds Debian's acorn only through NODE_PATH.
  set(emscripten_env ${CMAKE_COMMAND} -E env NODE_PATH=/usr/share/nodejs)
  set(werror OFF)
  if(AVSPEECH_WERROR)
    set(werror ON)
  endif()
  ExternalProject_Add(avspeech_face_wasm
    SOURCE_DIR ${PROJECT_SOURCE_DIR}
    BINARY_DIR ${CMAKE_BINARY_DIR}/wasm
    CONFIGURE_COMMAND ${emscripten_env} ${AVSPEECH_EMCMAKE} ${CMAKE_COMMAND} -S <SOURCE_DIR> -B <BINARY_DIR>
                      -DCMAKE_BUILD_TYPE=Release -DAVSPEECH_WERROR=${werror} -DAVSPEECH_UNITY_BUILD=${AVSPEECH_UNITY_BUILD}
    BUILD_COMMAND ${emscripten_env} ${CMAKE_COMMAND} --build <BINARY_DIR> -j2
    INSTALL_COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/web
    COMMAND ${CMAKE_COMMAND} -E copy <BINARY_DIR>/client/web/avspeech_face.js <BINARY_DIR>/client/web/avspeech_face.wasm
            ${CMAKE_BINARY_DIR}/web/
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/web-node
    COMMAND ${CMAKE_COMMAND} -E copy <BINARY_DIR>/client/web/avspeech_engine_node.js
            <BINARY_DIR>/client/web/avspeech_engine_node.wasm ${CMAKE_BINARY_DIR}/web-node/
    BUILD_ALWAYS ON
    BUILD_BYPRODUCTS ${CMAKE_BINARY_DIR}/web/avspeech_face.js ${CMAKE_BINARY_DIR}/web/avspeech_face.wasm)
  install(FILES ${CMAKE_BINARY_DIR}/web/avspeech_face.js ${CMAKE_BINARY_DIR}/web/avspeech_face.wasm
          DESTINATION ${CMAKE_INSTALL_DATADIR}/avspeech/web COMPONENT data)
else()
  message(WARNING "emscripten (emcmake) not found or not wanted: the browser display's face is not built, "
                  "and the page served at --web-listen will say so")
endif()
