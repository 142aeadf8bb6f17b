#include "common/timeline_proto.hpp"

#include <optional>
#include <stdexcept>

#include "common/proto_json.hpp"

namespace avspeech {

v1::Viseme to_proto(Viseme viseme) {
  switch (viseme) {
    case Viseme::sil: return v1::sil;
    case Viseme::PP: return v1::PP;
    case Viseme::FF: return v1::FF;
    case Viseme::TH: return v1::TH;
    case Viseme::DD: return v1::DD;
    case Viseme::kk: return v1::kk;
    case Viseme::CH: return v1::CH;
    case Viseme::SS: return v1::SS;
    case Viseme::nn: return v1::nn;
    case Viseme::RR: return v1::RR;
    case Viseme::aa: return v1::aa;
    case Viseme::E: return v1::E;
    case Viseme::ih: return v1::ih;
    case Viseme::oh: return v1::oh;
    case Viseme::ou: return v1::ou;
  }
  return v1::sil;
}

std::optional<Viseme> from_proto(v1::Viseme viseme) {
  for (const Viseme v : all_visemes())
    if (to_proto(v) == viseme) return v;
  return std::nullopt;
}

v1::TimelineChunk to_proto(const TimelineChunk& chunk, UtteranceId utterance, int sample_rate) {
  v1::TimelineChunk m;
  m.set_utterance(utterance);
  m.set_sample_rate(sample_rate);
  m.set_begin(chunk.begin);
  m.set_end(chunk.end);
  m.set_final(chunk.final);
  for (const auto& p : chunk.phonemes) {
    auto* out = m.add_phonemes();
    out->set_ipa(p.ipa);
    out->set_start(p.start);
    out->set_duration(p.duration);
    out->set_closure(p.closure);
  }
  for (const auto& v : chunk.visemes) {
    auto* out = m.add_visemes();
    out->set_viseme(to_proto(v.viseme));
    out->set_start(v.start);
    out->set_duration(v.duration);
    out->set_phoneme(v.phoneme);
  }
  for (const auto& w : chunk.words) {
    auto* out = m.add_words();
    out->set_text(w.text);
    out->set_text_begin(w.text_begin);
    out->set_text_length(w.text_length);
    out->set_start(w.start);
    out->set_duration(w.duration);
  }
  for (const auto& s : chunk.sentences) {
    auto* out = m.add_sentences();
    out->set_text_begin(s.text_begin);
    out->set_start(s.start);
    out->set_question(s.question);
  }
  for (const auto& k : chunk.marks) {
    auto* out = m.add_marks();
    out->set_name(k.name);
    out->set_position(k.position);
  }
  return m;
}

TimelineChunk from_proto(const v1::TimelineChunk& m) {
  TimelineChunk c;
  c.begin = m.begin();
  c.end = m.end();
  c.final = m.final();
  for (const auto& p : m.phonemes()) c.phonemes.push_back({p.ipa(), p.start(), p.duration(), p.closure()});
  for (const auto& v : m.visemes()) {
    const std::optional<Viseme> viseme = from_proto(v.viseme());
    if (!viseme) throw std::invalid_argument("timeline chunk has an unknown viseme " + std::to_string(v.viseme()));
    c.visemes.push_back({*viseme, v.start(), v.duration(), v.phoneme()});
  }
  for (const auto& w : m.words()) c.words.push_back({w.text(), w.text_begin(), w.text_length(), w.start(), w.duration()});
  for (const auto& s : m.sentences()) c.sentences.push_back({s.text_begin(), s.start(), s.question()});
  for (const auto& k : m.marks()) c.marks.push_back({k.name(), k.position()});
  return c;
}

UtteranceTimeline read_timeline_file(const std::filesystem::path& path) {
  v1::TimelineChunk message;
  load_json_message(path, message);
  UtteranceTimeline timeline(message.utterance(), message.sample_rate());
  timeline.append(from_proto(message));
  return timeline;
}

}  // namespace avspeech
