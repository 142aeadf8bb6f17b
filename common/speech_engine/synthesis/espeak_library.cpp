#include "common/speech_engine/synthesis/espeak_library.hpp"

#include "common/speech_engine/synthesis/marks_after_full_stops.hpp"
#include "common/speech_engine/synthesis/voice_lookup.hpp"
#include "common/utf8.hpp"

#include <algorithm>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <vector>

#include <espeak-ng/espeak_ng.h>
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

// Per-call state reached from the library's single global callback through user_data,
// and from its output hooks through `hooked_call` below.
struct CallContext {
  EngineChunkHandler* handler;
  std::vector<EngineEvent> events;
  std::vector<PhonemeStart> starts;  // reported since the last chunk
  SampleIndex hooked_samples = 0;    // samples the output hooks have seen
  SampleIndex delivered = 0;         // samples handed to the handler
  bool starts_lost = false;
  bool cancelled = false;
};

// eSpeak NG's output hooks are plain C function pointers without a user pointer, called
// from inside espeak_Synth on the calling thread. This pointer is how they find the call
// they belong to: it is set only while one EspeakLibrary::synthesize call runs (HookedCall
// below), on the one thread that owns the library, and is null at every other time. It is
// the only mutable file-level state, it is private to this file, and nothing else reads it.
CallContext* hooked_call = nullptr;

// Where each phoneme's generation starts. The voiced, unvoiced and silence hooks are each
// called once per output sample, so their count is the sample index.
void on_phoneme_symbol(char* mnemonic, int type) {
  if (!hooked_call || hooked_call->starts_lost) return;
  hooked_call->starts.push_back({mnemonic ? mnemonic : "", type, hooked_call->hooked_samples});
}
void on_sample(short) {
  if (hooked_call) ++hooked_call->hooked_samples;
}

// Installs the hooks for one synthesis call and removes them when it ends, however it ends.
class HookedCall {
 public:
  explicit HookedCall(CallContext& call) : hooks_{on_phoneme_symbol, on_sample, on_sample, on_sample} {
    hooked_call = &call;
    espeak_ng_SetOutputHooks(&hooks_);  // the library keeps the pointer: hooks_ outlives the call
  }
  ~HookedCall() {
    espeak_ng_SetOutputHooks(nullptr);
    hooked_call = nullptr;
  }
  HookedCall(const HookedCall&) = delete;
  HookedCall& operator=(const HookedCall&) = delete;

 private:
  espeak_ng_OUTPUT_HOOKS hooks_;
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
  context->delivered += static_cast<SampleIndex>(audio.size());
  // Every sample of a chunk passed through the hooks before the chunk is handed over; a
  // generator that bypasses them (Klatt voices) shows as a count that falls behind.
  if (context->hooked_samples != context->delivered) context->starts_lost = true;
  if (context->starts_lost) context->starts.clear();
  const EngineChunk chunk{audio, context->events, context->starts, context->starts_lost};
  const bool keep_going = context->handler->on_chunk(chunk);
  context->starts.clear();
  if (!keep_going) {
    context->cancelled = true;
    return 1;  // the only way to abort a SYNCHRONOUS call
  }
  return 0;
}

// espeak_VOICE.gender: 0 not specified, 1 male, 2 female (speak_lib.h).
VoiceGender gender_of(unsigned char espeak_gender) {
  switch (espeak_gender) {
    case 1: return VoiceGender::male;
    case 2: return VoiceGender::female;
    default: return VoiceGender::unknown;
  }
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
                   unpack_languages((*v)->languages), gender_of((*v)->gender), (*v)->age};
    // MBROLA voices are listed even when their databases are not installed.
    if (info.identifier.rfind("mb/", 0) == 0) continue;
    voices_.push_back(std::move(info));
  }
}

EspeakLibrary::~EspeakLibrary() { espeak_Terminate(); }

const VoiceInfo& EspeakLibrary::configure(const SpeechRequest& request, const std::string& variant) {
  const std::string wanted = request.voice.empty() ? "en-us" : request.voice;
  const VoiceInfo* voice = find_voice(voices_, wanted);
  if (!voice) throw std::invalid_argument("unknown voice \"" + wanted + "\" (list the installed voices with `avspeech voices`)");
  if (voice != loaded_voice_ || variant != loaded_variant_) {
    loaded_voice_ = nullptr;
    if (!variant.empty()) {
      // eSpeak NG's "voice+variant" name.
      if (espeak_SetVoiceByName((voice->identifier + "+" + variant).c_str()) != EE_OK)
        throw std::invalid_argument("eSpeak NG could not load voice \"" + voice->identifier + "\" with variant \"" +
                                    variant + "\"");
    } else if (espeak_SetVoiceByName(voice->identifier.c_str()) != EE_OK &&
        espeak_SetVoiceByName(voice->name.c_str()) != EE_OK) {
      espeak_VOICE properties{};
      properties.languages = voice->languages.empty() ? nullptr : voice->languages.front().c_str();
      if (espeak_SetVoiceByProperties(&properties) != EE_OK)
        throw std::invalid_argument("eSpeak NG could not load voice \"" + voice->identifier + "\"");
    }
    loaded_voice_ = voice;
    loaded_variant_ = variant;
  }
  const int rate = std::clamp(request.rate_wpm, SpeechLimits::kMinRateWpm, SpeechLimits::kMaxRateWpm);
  espeak_SetParameter(espeakRATE, rate, 0);
  espeak_SetParameter(espeakPITCH, request.pitch, 0);
  espeak_SetParameter(espeakVOLUME, request.volume, 0);
  espeak_SetParameter(espeakRANGE, request.pitch_range, 0);
  set_punctuation(request);
  return *voice;
}

void EspeakLibrary::set_punctuation(const SpeechRequest& request) {
  if (request.punctuation == SpokenPunctuation::some) {
    // eSpeak NG takes the list as wchar_t (UTF-32 here), zero-terminated.
    const std::u32string wide = utf8::decode(request.punctuation_characters);
    std::vector<wchar_t> list(wide.begin(), wide.end());
    list.push_back(0);
    espeak_SetPunctuationList(list.data());
  }
  const espeak_PUNCT_TYPE type = request.punctuation == SpokenPunctuation::all    ? espeakPUNCT_ALL
                                 : request.punctuation == SpokenPunctuation::some ? espeakPUNCT_SOME
                                                                                  : espeakPUNCT_NONE;
  espeak_SetParameter(espeakPUNCTUATION, type, 0);
}

bool EspeakLibrary::synthesize(const std::string& text, bool ssml, EngineChunkHandler& handler) {
  CallContext context{&handler, {}, {}};
  context.events.reserve(256);
  context.starts.reserve(64);
  unsigned int flags = espeakCHARS_UTF8 | espeakENDPAUSE | (ssml ? espeakSSML : 0u);
  espeak_ERROR result = EE_OK;
  {
    const HookedCall hooked(context);
    const std::string spoken = ssml ? marks_before_full_stops(text) : text;
    result = espeak_Synth(spoken.c_str(), spoken.size() + 1, 0, POS_CHARACTER, 0, flags, nullptr, &context);
  }
  if (ssml) loaded_voice_ = nullptr;  // SSML <voice> elements may have changed the library's voice
  if (result != EE_OK && !context.cancelled) throw std::runtime_error("eSpeak NG synthesis failed");
  return !context.cancelled;
}

}  // namespace avspeech
