add_subdirectory(net)
add_subdirectory(cli)
add_subdirectory(python)
