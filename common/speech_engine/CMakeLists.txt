# The speech engine, in the order its parts depend on each other: streamed text, synthesis
# (eSpeak NG, the aligner, the timeline), audio output and its clock, playback, and audio
# from elsewhere (listen/).
add_subdirectory(stream)
add_subdirectory(synthesis)
add_subdirectory(audio)
add_subdirectory(playback)
add_subdirectory(listen)
