#include "common/timeline_proto.hpp"

#include <limits>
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

namespace {

// Evenly spaced frames share a run: one piece of a streamed utterance has one spacing.
void add_prosody_runs(v1::TimelineChunk& m, const std::vector<ProsodyFrame>& frames) {
  for (std::size_t i = 0, j; i < frames.size(); i = j) {
    v1::ProsodyRun* run = m.add_prosody();
    run->set_first(frames[i].position);
    j = i + 1;
    if (j < frames.size() && frames[j].position - frames[i].position <= std::numeric_limits<std::int32_t>::max()) {
      const SampleIndex hop = frames[j].position - frames[i].position;
      run->set_hop(static_cast<std::int32_t>(hop));
      while (j < frames.size() && frames[j].position - frames[j - 1].position == hop) ++j;
    }
    for (std::size_t k = i; k < j; ++k) {
      run->add_f0_hz(frames[k].f0_hz);
      run->add_loudness_db(frames[k].loudness_db);
    }
  }
}

}  // namespace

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
  add_prosody_runs(m, chunk.prosody);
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
  for (const auto& run : m.prosody())
    append_prosody_run(c.prosody, run.first(), run.hop(), {run.f0_hz().data(), static_cast<std::size_t>(run.f0_hz_size())},
                       {run.loudness_db().data(), static_cast<std::size_t>(run.loudness_db_size())});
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
