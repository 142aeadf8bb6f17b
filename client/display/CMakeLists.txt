# The display's drawing: the parametric face as geometry, then pixels, with no window system
# (what the native display and the browser display's WebAssembly, client/web/, both draw
# with), and SDL2 around it.
add_library(avspeech_face_paint STATIC
  face_look.cpp
  outline.cpp
  head_geometry.cpp
  eye_geometry.cpp
  brow_geometry.cpp
  nose_geometry.cpp
  mouth_geometry.cpp
  head_projection.cpp
  coverage_raster.cpp
  rgba_image.cpp
  photo_look.cpp
  photo_mesh.cpp
  photo_warp.cpp
  texture_raster.cpp
  photo_face_painter.cpp
  face_painter.cpp)
target_include_directories(avspeech_face_paint PUBLIC ${PROJECT_SOURCE_DIR})
# stb_image (Debian's libstb-dev): header-only here, searched outside Emscripten's sysroot too.
find_path(STB_IMAGE_INCLUDE_DIR stb_image.h PATHS /usr/include/stb NO_CMAKE_FIND_ROOT_PATH REQUIRED)
target_include_directories(avspeech_face_paint SYSTEM PRIVATE ${STB_IMAGE_INCLUDE_DIR})
target_link_libraries(avspeech_face_paint PUBLIC avspeech_model PRIVATE avspeech_warnings)
if(EMSCRIPTEN)
  return()  # the browser display's build: the painter alone
endif()

if(NOT TARGET PkgConfig::SDL2)
  pkg_check_modules(SDL2 REQUIRED IMPORTED_TARGET sdl2)
endif()
if(NOT TARGET PkgConfig::SDL2_IMAGE)
  pkg_check_modules(SDL2_IMAGE REQUIRED IMPORTED_TARGET SDL2_image)
endif()
if(NOT TARGET PkgConfig::SDL2_TTF)
  pkg_check_modules(SDL2_TTF REQUIRED IMPORTED_TARGET SDL2_ttf)
endif()

# The face on SDL surfaces and renderers.
add_library(avspeech_face_render STATIC
  face_renderer.cpp
  renderer_face.cpp
  sdl.cpp)
target_include_directories(avspeech_face_render PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_face_render
  PUBLIC avspeech_face_paint avspeech_common PkgConfig::SDL2 PkgConfig::SDL2_IMAGE PkgConfig::SDL2_TTF
  PRIVATE avspeech_warnings)

# The display's side of the display engine, without SDL: the speech state its two threads
# share (a locked DisplayEngine, client/engine/), its network link (a JsonLinesConnection
# on a thread of its own, with the calibration clicks) and the pacing of its frames. What a
# frame shows is the engine's.
add_library(avspeech_display_core STATIC
  frame_pacer.cpp
  server_link.cpp
  speech_state.cpp)
target_include_directories(avspeech_display_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech_display_core PUBLIC avspeech_client avspeech_engine Threads::Threads
  PRIVATE avspeech_warnings)

# avspeech-display: the window (or headless) frame loop.
add_executable(avspeech-display
  calibration_flash.cpp
  display_latency.cpp
  display_main.cpp
  display_options.cpp
  frame_log.cpp
  frame_loop.cpp
  key_controls.cpp
  screen.cpp
  snapshots.cpp
  text_overlay.cpp)
target_include_directories(avspeech-display PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(avspeech-display PRIVATE avspeech_display_core avspeech_face_render avspeech_options_file avspeech_warnings)
