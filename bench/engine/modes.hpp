#pragma once
// The benchmark's child-process modes. Each prints its raw measurements on stdout, one
// record a line ("call ...", "lat ..."), for the parent to summarize; each owns eSpeak NG
// alone in its process.
#include "bench/engine/bench_config.hpp"

namespace avspeech::bench {

// libespeak-ng directly: "call K SAMPLES SYNTH_CPU_NS SYNTH_WALL_NS SETUP_CPU_NS SETUP_WALL_NS".
int run_raw_rtf(const Config& config);

// SpeechEngine with a consumer that counts samples: "call K SAMPLES CPU_NS WALL_NS 0 0".
// `prosody` false: the engine without its prosody track (the pitch detection's cost apart).
int run_engine_rtf(const Config& config, bool prosody);

// SpeechEngine -> SinkWriter -> VirtualSink, request to first sample:
// "lat TEXT K SUBMIT_NS STARTED_NS HANDED_NS DAC_NS CANCEL_NS" (all from the request, -1 = missed).
int run_latency(const Config& config, bool prosody);

}  // namespace avspeech::bench
