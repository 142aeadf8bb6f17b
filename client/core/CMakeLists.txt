# The client core: what every client of avspeechd does, as state machines fed with bytes and
# times, without sockets or threads (the transports beside it are in client/net/).
#
# avspeech_display_model: what a display knows (display_model.*) and what a frame shows
# (frame_composer.*, expression_layer.*, and life/: the head, gaze and blinks), on the
# protobuf-free shared model alone. This is
# the part the browser display compiles to WebAssembly: no protobuf, threads or sockets.
add_library(avspeech_display_model STATIC clock_exchange.cpp display_model.cpp expression_layer.cpp frame_composer.cpp frame_log_line.cpp
  overlay_text.cpp life/blinks.cpp life/gaze.cpp life/head_motion.cpp life/life_layer.cpp life/voice_pitch.cpp)
target_include_directories(avspeech_display_model PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_display_model PUBLIC avspeech_model PRIVATE avspeech_warnings)
if(EMSCRIPTEN)
  return()  # the browser display's build: the protobuf-free part alone
endif()

# The protocol's side: the protocol state machine (hello, clock exchange, requests) and the
# protocol's messages into the display model.
add_library(avspeech_client_core STATIC protocol_client.cpp model_messages.cpp)
target_include_directories(avspeech_client_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_client_core PUBLIC avspeech_display_model avspeech_common PRIVATE avspeech_warnings)

# The protobuf-free part must stay so. At configure time: nothing it links, however
# indirectly, is protobuf, Boost or a thread library. At build time: a program of it alone
# (display_model_alone.cpp) links without them; tests/test_display_model_alone.sh checks the
# program's dynamic dependencies and undefined symbols (no libprotobuf, no socket or thread
# calls) and runs it.
function(avspeech_link_closure target out)
  set(seen)
  set(pending ${target})
  while(pending)
    list(POP_FRONT pending current)
    if(current IN_LIST seen)
      continue()
    endif()
    list(APPEND seen ${current})
    if(TARGET ${current})
      get_target_property(linked ${current} INTERFACE_LINK_LIBRARIES)
      get_target_property(kind ${current} TYPE)
      if(NOT kind STREQUAL "INTERFACE_LIBRARY")
        get_target_property(private ${current} LINK_LIBRARIES)
        if(private)
          list(APPEND linked ${private})
        endif()
      endif()
      foreach(l IN LISTS linked)
        if(l AND NOT l MATCHES "^\\$<")
          list(APPEND pending ${l})
        endif()
      endforeach()
    endif()
  endwhile()
  set(${out} ${seen} PARENT_SCOPE)
endfunction()
avspeech_link_closure(avspeech_display_model display_model_links)
foreach(l IN LISTS display_model_links)
  if(l MATCHES "protobuf|avspeech_proto|avspeech_common$|Boost|Threads|pthread|SDL")
    message(FATAL_ERROR "avspeech_display_model must not depend on ${l} (it is the WebAssembly-ready core)")
  endif()
endforeach()

add_executable(avspeech_display_model_alone display_model_alone.cpp)
target_link_libraries(avspeech_display_model_alone PRIVATE avspeech_display_model avspeech_warnings)

# The sources of the WebAssembly-ready core, for tests/test_display_model_wasm.sh, which
# compiles the program above with emscripten (when it is installed) and runs it under node;
# first the folders of nlohmann-json and of the generated sources (common/).
set(wasm_sources -I${AVSPEECH_NLOHMANN_ONLY_DIR} -I${PROJECT_BINARY_DIR}/common/generated)
foreach(core_target avspeech_model avspeech_display_model avspeech_display_model_alone)
  get_target_property(directory ${core_target} SOURCE_DIR)
  get_target_property(sources ${core_target} SOURCES)
  foreach(source IN LISTS sources)
    list(APPEND wasm_sources ${directory}/${source})
  endforeach()
endforeach()
list(JOIN wasm_sources "\n" wasm_sources_text)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/display_model_alone_sources.txt "${wasm_sources_text}\n")
