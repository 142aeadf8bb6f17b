#include "common/speech_engine/synthesis/phoneme_aligner.hpp"

#include <algorithm>

namespace avspeech {
namespace {

using Kind = PhonemeStart::Kind;

bool is_stop(int kind) { return kind == Kind::stop || kind == Kind::voiced_stop; }
bool is_bilabial(const std::string& ipa) { return ipa.starts_with("m"); }  // m, mʲ, m̩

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
    emit(last, out);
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
  if (murmur_) s = std::min(s, murmur_->event.sample);
  for (const EngineEvent& p : murmur_points_) s = std::min(s, p.sample);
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
      if (previous_kind_ == Kind::liquid) {
        // eSpeak NG starts the vowel where it generates the onset transition, but the
        // liquid's own last frames already glide toward the vowel (en-gb "d l aI": the
        // formants leave the l 18 ms before): the vowel's sound starts where the spectrum
        // starts moving toward the vowel's, searched between the liquid's start and the
        // vowel's event, where the vowel has arrived. (A direction-blind change detector
        // would take the liquid's own motion for the vowel's.) The liquid keeps its minimum:
        // many glide toward the vowel from their first frame, and would otherwise vanish.
        // A lone modifier that eSpeak NG reports as a liquid (ru "n ʲ i", whose ʲ starts
        // where the vowel does) is no liquid of its own: the vowel starts at its start.
        if (audio && phoneme_ && !phoneme_->modifier && e.sample > phoneme_->event.sample)
          return audio->approach_start(std::min(phoneme_->event.sample + rules_.liquid_min, e.sample), e.sample, e.sample,
                                       rules_.approach_margin_db);
        return mark->sample;
      }
      if (previous_kind_ == Kind::nasal && audio && e.sample > mark->sample) {
        // After two nasals the level steps from the first murmur into the second where the
        // second starts (de "einen Mann": n to m, the formants' band 45 to 57 dB): the rise
        // into the vowel is searched once the window has left that step, else the step is it.
        const SampleIndex from = after_two_nasals_ && phoneme_
                                     ? std::clamp(phoneme_->event.sample + rules_.rise_window, mark->sample, e.sample)
                                     : mark->sample;
        return audio->rise_start(from, e.sample, rules_.rise_window, rules_.rise_margin_db);
      }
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
  Held next{e, mark ? mark->kind : -1, e.sample, false, mark, is_modifier_ && is_modifier_(e.name)};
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
  const bool two_nasals = phoneme_ && phoneme_->kind == Kind::nasal && next.kind == Kind::nasal;
  if (phoneme_) {
    Held previous = std::move(*phoneme_);
    phoneme_.reset();
    release(previous, next.event.sample, audio, out);
    if (two_nasals) murmur_ = std::move(previous);
    else emit(previous, out);
  }
  // Words, sentences and marks that came before this phoneme start where it starts (once
  // it is known where, when it is the second of two nasals).
  if (murmur_) murmur_points_.insert(murmur_points_.end(), points_.begin(), points_.end());
  else emit_points(points_, next.event.sample, out);
  points_.clear();
  after_two_nasals_ = two_nasals;
  previous_kind_ = next.kind;
  phoneme_ = std::move(next);
}

void PhonemeAligner::emit_points(std::vector<EngineEvent>& points, SampleIndex next_start, std::vector<EngineEvent>& out) {
  for (EngineEvent& p : points) {
    p.sample = std::clamp(std::min(p.sample, next_start), emitted_, std::max(emitted_, next_start));
    emitted_ = p.sample;
    out.push_back(std::move(p));
  }
}

void PhonemeAligner::emit(Held& held, std::vector<EngineEvent>& out) {
  emitted_ = std::max(emitted_, held.event.sample);
  if (!held.drop) out.push_back(std::move(held.event));
}

// n m, m n: one murmur, between whose two nasals eSpeak NG's boundary is unreliable (de
// "frühen Morgen", "einen Mann": the m got 2-11 ms). The bilabial takes at least its minimum
// from the other nasal, whose murmur it continues: the vowel's rise after them and the
// closure before them, where the sound does change, stay where they are.
void PhonemeAligner::share_murmur(Held& second, SampleIndex second_end) {
  const Held& first = *murmur_;
  const bool first_bilabial = is_bilabial(first.event.name), second_bilabial = is_bilabial(second.event.name);
  if (first_bilabial == second_bilabial) return;  // neither, or one closure of the lips
  const SampleIndex from = first.event.sample, to = std::max(second_end, second.event.sample);
  const SampleIndex need = std::min(rules_.bilabial_min_closure, (to - from) / 2);
  SampleIndex& boundary = second.event.sample;
  if (second_bilabial) boundary = std::min(boundary, to - need);
  else boundary = std::max(boundary, from + need);
}

void PhonemeAligner::release(Held& held, SampleIndex next_start, const SynthesizedAudio* audio,
                             std::vector<EngineEvent>& out) {
  EngineEvent& e = held.event;
  if (is_stop(held.kind) && next_start > e.sample) {
    SampleIndex released = held.event_sample;
    // Voicing that runs on through the closure (b d g after a vowel) puts the event at the
    // closure: the release is where the level rises out of the voice bar into the burst.
    // The burst is the stop's loudest point once the window has left the sound before it;
    // before a pause it fades into silence ("bought bread,": d's burst at 589 ms, the pause
    // at 635), so the rise into the next start would find none.
    if (released <= e.sample && audio) {
      const SampleIndex sounding = audio->trailing_silence_start(e.sample, next_start);
      const SampleIndex burst =
          audio->loudest(std::min(sounding, e.sample + rules_.rise_window), sounding, rules_.rise_window);
      // The rise into an abrupt burst spans one window; searched over two, the voice bar's
      // pitch ripple before them (a period is longer than the window in a low voice) cannot
      // pass for its foot ("the road.": d's ripple troughs 12 ms before its burst).
      const SampleIndex from = std::clamp(burst - 2 * rules_.rise_window, e.sample, std::max(e.sample, burst));
      released = audio->rise_start(from, std::max(e.sample, burst), rules_.rise_window, rules_.rise_margin_db);
    }
    e.closure = std::clamp<SampleIndex>(released - e.sample, 0, next_start - e.sample);
  }
  if (murmur_) {  // `held` is the second of two nasals: now both ends are known
    share_murmur(held, next_start);
    emit(*murmur_, out);
    murmur_.reset();
    emit_points(murmur_points_, e.sample, out);
    murmur_points_.clear();
  }
}

PhonemeAligner phoneme_aligner_for(const VisemeMapping& mapping, const std::string& language, int sample_rate) {
  const BoundaryTunables& rules = mapping.boundaries();
  const PhonemeAligner::Rules aligner_rules{ms_to_samples(rules.rise_window_ms, sample_rate), rules.rise_margin_db,
                                            ms_to_samples(rules.bilabial_min_closure_ms, sample_rate),
                                            rules.approach_margin_db, ms_to_samples(rules.liquid_min_ms, sample_rate)};
  return PhonemeAligner(aligner_rules, [&mapping, language](const std::string& ipa) {
    return !ipa.empty() && mapping.map(ipa, language).kind == MappedPhoneme::Kind::dropped;
  });
}

}  // namespace avspeech
