#include "server/speech/phoneme_aligner.hpp"

#include <algorithm>

namespace avspeech {
namespace {

using Kind = PhonemeStart::Kind;

bool is_stop(int kind) { return kind == Kind::stop || kind == Kind::voiced_stop; }

}  // namespace

void PhonemeAligner::take_starts(const EngineChunk& chunk) {
  if (chunk.starts_lost && !starts_lost_) {
    starts_lost_ = true;  // positions counted from here on would be wrong: pair no more
    starts_.clear();
  }
  if (starts_lost_) return;
  for (const PhonemeStart& s : chunk.starts) {
    // eSpeak NG queues a phoneme's start again, unchanged, when its command queue was full
    // when it first did; the repeat always comes before the phoneme's event.
    if (last_start_ && *last_start_ == s) {
      ++repeats_;
      continue;
    }
    last_start_ = s;
    starts_.push_back(s);
  }
}

void PhonemeAligner::add(const EngineChunk& chunk, SampleIndex audio_end, const SynthesizedAudio* audio,
                         std::vector<EngineEvent>& out) {
  audio_end_ = std::max(audio_end_, audio_end);
  take_starts(chunk);
  for (const EngineEvent& e : chunk.events) {
    if (e.type == EngineEvent::Type::phoneme) on_phoneme(e, audio, out);
    else points_.push_back(e);
  }
}

void PhonemeAligner::finish(SampleIndex audio_end, const SynthesizedAudio* audio, std::vector<EngineEvent>& out) {
  audio_end_ = std::max(audio_end_, audio_end);
  if (phoneme_) {
    Held last = std::move(*phoneme_);
    phoneme_.reset();
    release(last, audio_end_, audio, out);
  }
  for (EngineEvent& p : points_) {
    p.sample = std::max(p.sample, emitted_);
    emitted_ = p.sample;
    out.push_back(std::move(p));
  }
  points_.clear();
}

SampleIndex PhonemeAligner::settled() const {
  SampleIndex s = audio_end_;  // starts still to come lie at or after the audio so far
  if (!starts_.empty()) s = std::min(s, starts_.front().sample);
  if (phoneme_) s = std::min(s, phoneme_->event.sample);
  for (const EngineEvent& p : points_) s = std::min(s, p.sample);
  return std::max(s, emitted_);
}

SampleIndex PhonemeAligner::start_of(const EngineEvent& e, const std::optional<PhonemeStart>& mark,
                                     const SynthesizedAudio* audio) const {
  if (!mark) return e.sample;
  switch (mark->kind) {
    case Kind::stop:
    case Kind::voiced_stop:
    case Kind::nasal:
      return mark->sample;  // the closure: where the sound before it stops
    case Kind::vowel:
      if (previous_kind_ == Kind::liquid) return mark->sample;  // the onset transition
      if (previous_kind_ == Kind::nasal && audio && e.sample > mark->sample)
        return audio->rise_start(mark->sample, e.sample, rules_.rise_window, rules_.rise_margin_db);
      return e.sample;
    default:
      return e.sample;
  }
}

void PhonemeAligner::on_phoneme(const EngineEvent& e, const SynthesizedAudio* audio, std::vector<EngineEvent>& out) {
  std::optional<PhonemeStart> mark;
  // The starts and the events come from the same loop over eSpeak NG's phoneme list, so
  // they pair in order; a start after its event cannot be this event's.
  if (!starts_.empty() && starts_.front().sample <= e.sample) {
    mark = starts_.front();
    starts_.pop_front();
  } else if (phoneme_ && phoneme_->mark && phoneme_->mark->sample <= e.sample &&
             (phoneme_->event_sample == e.sample || phoneme_->event.name.empty())) {
    // Two cases where the start this event needs went to the phoneme before it:
    //  - the same phoneme twice at one sample (a Latin geminate): its two starts are
    //    identical and were taken for a repeat; the first of the two lasts 0 ms;
    //  - an extra "" event with no start of its own (Mandarin, before a consonant) took it.
    mark = phoneme_->mark;
    if (phoneme_->event_sample != e.sample) {
      phoneme_->mark.reset();
      phoneme_->kind = -1;
      phoneme_->drop = false;  // a "" without a start is the pause eSpeak NG says it is
      phoneme_->event.sample = std::max(phoneme_->event.sample, phoneme_->event_sample);
    }
  } else if (!e.name.empty()) {
    ++unpaired_;  // a "" without a start is a pause the synthesizer did not generate: no loss
  }
  Held next{e, mark ? mark->kind : -1, e.sample, false, mark};
  next.event.sample = start_of(e, mark, audio);
  if (e.name.empty() && mark && mark->kind != Kind::pause) {
    // eSpeak NG names some sounds with no IPA: ";" (a glide between vowels, which its
    // vowel's transition covers) and, in Russian, an unstressed schwa.
    if (mark->kind == Kind::vowel) next.event.name = "\u0259";  // ə
    else next.drop = true;
  }
  if (phoneme_ && !phoneme_->mark) previous_kind_ = -1;
  const SampleIndex floor = std::max(emitted_, phoneme_ ? phoneme_->event.sample : emitted_);
  next.event.sample = std::clamp(next.event.sample, floor, std::max(floor, e.sample));
  if (phoneme_) {
    Held previous = std::move(*phoneme_);
    phoneme_.reset();
    release(previous, next.event.sample, audio, out);
  }
  // Words, sentences and marks that came before this phoneme start where it starts.
  for (EngineEvent& p : points_) {
    p.sample = std::clamp(std::min(p.sample, next.event.sample), emitted_, std::max(emitted_, next.event.sample));
    emitted_ = p.sample;
    out.push_back(std::move(p));
  }
  points_.clear();
  previous_kind_ = next.kind;
  phoneme_ = std::move(next);
}

void PhonemeAligner::release(Held& held, SampleIndex next_start, const SynthesizedAudio* audio,
                             std::vector<EngineEvent>& out) {
  EngineEvent& e = held.event;
  if (is_stop(held.kind) && next_start > e.sample) {
    SampleIndex released = held.event_sample;
    // Voicing that runs on through the closure (b d g after a vowel) puts the event at the
    // closure: the release is where the level rises out of the voice bar.
    if (released <= e.sample && audio)
      released = audio->rise_start(e.sample, next_start, rules_.rise_window, rules_.rise_margin_db);
    e.closure = std::clamp<SampleIndex>(released - e.sample, 0, next_start - e.sample);
  }
  emitted_ = std::max(emitted_, e.sample);
  if (!held.drop) out.push_back(std::move(e));
}

}  // namespace avspeech
