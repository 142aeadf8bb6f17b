add_subdirectory(speech)
add_subdirectory(audio)
add_subdirectory(playback)
