// `--mode raw-rtf`: libespeak-ng driven directly, the baseline for the engine's overhead.
// It makes the same library calls as SpeechEngine does (same initialisation, same voice and
// parameter calls before each synthesis, same flags), but its callback only counts samples.
// Runs in a process of its own: eSpeak NG has one global state per process.
#include <algorithm>
#include <cctype>
#include <cstdint>
#include <iostream>
#include <string>

#include <espeak-ng/speak_lib.h>

#include "bench/engine/bench_config.hpp"
#include "bench/engine/cpu_pinning.hpp"
#include "bench/engine/modes.hpp"
#include "bench/engine/texts.hpp"
#include "bench/support/clocks.hpp"

namespace avspeech::bench {
namespace {

std::int64_t g_samples = 0;

int count_samples(short* wav, int sample_count, espeak_EVENT*) {
  if (wav && sample_count > 0) g_samples += sample_count;
  return 0;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// The voice SpeechEngine picks for an empty request voice ("en-us"): the identifier whose
// last part is en-us. Returns the identifier, or "en-us" itself when none matches.
std::string engine_default_voice() {
  for (const espeak_VOICE** v = espeak_ListVoices(nullptr); v && *v; ++v) {
    const std::string id = (*v)->identifier ? (*v)->identifier : "";
    if (id.rfind("mb/", 0) == 0) continue;
    if (lower(id.substr(id.rfind('/') + 1)) == "en-us") return id;
  }
  return "en-us";
}

}  // namespace

int run_raw_rtf(const Config& config) {
  if (config.cpu >= 0 && !pin_to_cpu(config.cpu)) std::cerr << "avspeech_bench: cannot pin to CPU " << config.cpu << "\n";
  const int rate = espeak_Initialize(AUDIO_OUTPUT_SYNCHRONOUS, config.buffer_ms, nullptr,
                                     espeakINITIALIZE_PHONEME_EVENTS | espeakINITIALIZE_PHONEME_IPA |
                                         espeakINITIALIZE_DONT_EXIT);
  if (rate <= 0) {
    std::cerr << "avspeech_bench: espeak_Initialize failed\n";
    return 1;
  }
  espeak_SetSynthCallback(count_samples);
  const std::string voice = engine_default_voice();
  const char* path = nullptr;
  std::cout << "version " << espeak_Info(&path) << "\n";
  std::cout << "voice " << voice << "\n";
  std::cout << "rate " << rate << "\n";

  const unsigned int flags = espeakCHARS_UTF8 | espeakENDPAUSE;
  for (int call = 0; call <= config.rtf_calls; ++call) {
    // Call 0 is the untimed-in-the-summary warm-up sentence (first voice load), as on the engine side.
    const std::string& text = call == 0 ? sentence_text() : paragraph_text();
    const std::int64_t setup_cpu0 = process_cpu_ns(), setup_wall0 = wall_ns();
    if (espeak_SetVoiceByName(voice.c_str()) != EE_OK) {
      std::cerr << "avspeech_bench: espeak_SetVoiceByName(" << voice << ") failed\n";
      return 1;
    }
    espeak_SetParameter(espeakRATE, 175, 0);
    espeak_SetParameter(espeakPITCH, 50, 0);
    espeak_SetParameter(espeakVOLUME, 100, 0);
    const std::int64_t setup_cpu = process_cpu_ns() - setup_cpu0, setup_wall = wall_ns() - setup_wall0;

    g_samples = 0;
    const std::int64_t cpu0 = process_cpu_ns(), wall0 = wall_ns();
    const espeak_ERROR result =
        espeak_Synth(text.c_str(), text.size() + 1, 0, POS_CHARACTER, 0, flags, nullptr, nullptr);
    const std::int64_t cpu = process_cpu_ns() - cpu0, wall = wall_ns() - wall0;
    if (result != EE_OK) {
      std::cerr << "avspeech_bench: espeak_Synth failed (" << result << ")\n";
      return 1;
    }
    std::cout << "call " << call << " " << g_samples << " " << cpu << " " << wall << " " << setup_cpu << " "
              << setup_wall << "\n";
  }
  espeak_Terminate();
  return 0;
}

}  // namespace avspeech::bench
