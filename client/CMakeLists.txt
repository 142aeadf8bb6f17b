add_subdirectory(core)
add_subdirectory(net)
add_subdirectory(cli)
add_subdirectory(python)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/display/CMakeLists.txt)
  add_subdirectory(display)
endif()
add_subdirectory(engine)  # after display/: it links the face painter
add_subdirectory(web)
