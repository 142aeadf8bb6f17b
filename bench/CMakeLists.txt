# Benchmarks: programs that print figures, never tests (see docs/benchmarks.md).
# bench/run-suite.sh runs them all and writes the report.
add_subdirectory(support)         # avspeech_bench_support: statistics, clocks, the machine, for all of them
add_subdirectory(engine)          # avspeech_bench: synthesis speed, request latency
add_subdirectory(render)          # avspeech_render_bench: time per frame
add_subdirectory(life)            # avspeech_life_bench: blinks, head motion, gaze against the human figures
add_subdirectory(many_displays)   # avspeech_many_displays: 1,000 light displays on one server
add_subdirectory(fanout)         # avspeech_fanout_bench: one message to 1,000 TCP peers, sent in several ways
add_subdirectory(soak)            # avspeech_soak: displays, reconnects and hostile clients for an hour
add_subdirectory(sync)            # avspeech_jitter_proxy: the delaying TCP proxy of the sync runs
add_subdirectory(acoustic)        # avspeech_acoustic_check: boundaries and lips against the audio itself
add_subdirectory(stream)          # avspeech_stream_gaps: a streamed utterance's pauses against one call
