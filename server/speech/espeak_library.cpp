#include "server/speech/espeak_library.hpp"

#include "server/speech/voice_lookup.hpp"

#include <algorithm>
#include <cstring>
#include <optional>
#include <stdexcept>

#include <espeak-ng/speak_lib.h>

namespace avspeech {
namespace {

// espeak_VOICE::languages packs (priority byte, NUL-terminated code) pairs, ending with a 0 byte.
std::vector<std::string> unpack_languages(const char* packed) {
  std::vector<std::string> out;
  if (!packed) return out;
  while (*packed != 0) {
    const char* code = packed + 1;
    out.emplace_back(code);
    packed = code + std::strlen(code) + 1;
  }
  return out;
}

// Per-call state reached from the library's single global callback through user_data.
struct CallContext {
  EngineChunkHandler* handler;
  std::vector<EngineEvent> events;
  bool cancelled = false;
};

std::optional<EngineEvent::Type> event_type(espeak_EVENT_TYPE type) {
  switch (type) {
    case espeakEVENT_WORD: return EngineEvent::Type::word;
    case espeakEVENT_SENTENCE: return EngineEvent::Type::sentence;
    case espeakEVENT_MARK: return EngineEvent::Type::mark;
    case espeakEVENT_PHONEME: return EngineEvent::Type::phoneme;
    case espeakEVENT_END: return EngineEvent::Type::clause_end;
    default: return std::nullopt;  // SAMPLERATE, LIST_TERMINATED, MSG_TERMINATED, PLAY
  }
}

int synth_callback(short* wav, int sample_count, espeak_EVENT* events) {
  auto* context = events ? static_cast<CallContext*>(events->user_data) : nullptr;
  if (!context || context->cancelled) return 1;
  if (!wav) return 0;  // SYNCHRONOUS mode's end of message
  context->events.clear();
  for (espeak_EVENT* e = events; e->type != espeakEVENT_LIST_TERMINATED; ++e) {
    const auto type = event_type(e->type);
    if (!type) continue;
    EngineEvent out{*type, e->sample, e->text_position, e->length, {}};
    if (*type == EngineEvent::Type::phoneme) {
      out.name.assign(e->id.string, strnlen(e->id.string, sizeof e->id.string));  // may fill all 8 bytes
    } else if (*type == EngineEvent::Type::mark && e->id.name) {
      out.name = e->id.name;
    }
    context->events.push_back(std::move(out));
  }
  const std::span<const std::int16_t> audio(reinterpret_cast<const std::int16_t*>(wav),
                                            static_cast<std::size_t>(std::max(sample_count, 0)));
  if (!context->handler->on_chunk(audio, context->events)) {
    context->cancelled = true;
    return 1;  // the only way to abort a SYNCHRONOUS call
  }
  return 0;
}

}  // namespace

EspeakLibrary::EspeakLibrary(int buffer_ms, const std::filesystem::path& data_dir) {
  const std::string dir = data_dir.string();
  sample_rate_ = espeak_Initialize(AUDIO_OUTPUT_SYNCHRONOUS, buffer_ms, dir.empty() ? nullptr : dir.c_str(),
                                   espeakINITIALIZE_PHONEME_EVENTS | espeakINITIALIZE_PHONEME_IPA |
                                       espeakINITIALIZE_DONT_EXIT);
  if (sample_rate_ <= 0) throw std::runtime_error("eSpeak NG failed to initialise (is espeak-ng-data installed?)");
  espeak_SetSynthCallback(synth_callback);
  for (const espeak_VOICE** v = espeak_ListVoices(nullptr); v && *v; ++v) {
    VoiceInfo info{(*v)->name ? (*v)->name : "", (*v)->identifier ? (*v)->identifier : "",
                   unpack_languages((*v)->languages), (*v)->gender, (*v)->age};
    // MBROLA voices are listed even when their databases are not installed.
    if (info.identifier.rfind("mb/", 0) == 0) continue;
    voices_.push_back(std::move(info));
  }
}

EspeakLibrary::~EspeakLibrary() { espeak_Terminate(); }

const VoiceInfo& EspeakLibrary::configure(const SpeechRequest& request) {
  const std::string wanted = request.voice.empty() ? "en-us" : request.voice;
  const VoiceInfo* voice = find_voice(voices_, wanted);
  if (!voice) throw std::invalid_argument("unknown voice \"" + wanted + "\" (list the installed voices with `avspeech voices`)");
  if (voice != loaded_voice_) {
    loaded_voice_ = nullptr;
    if (espeak_SetVoiceByName(voice->identifier.c_str()) != EE_OK &&
        espeak_SetVoiceByName(voice->name.c_str()) != EE_OK) {
      espeak_VOICE properties{};
      properties.languages = voice->languages.empty() ? nullptr : voice->languages.front().c_str();
      if (espeak_SetVoiceByProperties(&properties) != EE_OK)
        throw std::invalid_argument("eSpeak NG could not load voice \"" + voice->identifier + "\"");
    }
    loaded_voice_ = voice;
  }
  const int rate = std::clamp(request.rate_wpm, SpeechLimits::kMinRateWpm, SpeechLimits::kMaxRateWpm);
  espeak_SetParameter(espeakRATE, rate, 0);
  espeak_SetParameter(espeakPITCH, request.pitch, 0);
  espeak_SetParameter(espeakVOLUME, request.volume, 0);
  return *voice;
}

bool EspeakLibrary::synthesize(const std::string& text, bool ssml, EngineChunkHandler& handler) {
  CallContext context{&handler, {}, false};
  context.events.reserve(256);
  unsigned int flags = espeakCHARS_UTF8 | espeakENDPAUSE | (ssml ? espeakSSML : 0u);
  const espeak_ERROR result =
      espeak_Synth(text.c_str(), text.size() + 1, 0, POS_CHARACTER, 0, flags, nullptr, &context);
  if (ssml) loaded_voice_ = nullptr;  // SSML <voice> elements may have changed the library's voice
  if (result != EE_OK && !context.cancelled) throw std::runtime_error("eSpeak NG synthesis failed");
  return !context.cancelled;
}

}  // namespace avspeech
