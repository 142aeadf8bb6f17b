#pragma once
// The timeline of one utterance: what is heard at every sample. Built from chunks while the
// utterance is still being synthesized; every chunk is final for the samples it covers, so
// a lookup never changes its answer once the chunk holding the position has arrived.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/time.hpp"
#include "common/viseme.hpp"

namespace avspeech {

// A phoneme from where its sound starts to where the next one's starts. A stop starts at
// its closure (the silence or voice bar while the lips or tongue are shut), and `closure`
// says how long that lasts: the release (burst, aspiration) follows at start + closure.
struct PhonemeSegment {
  std::string ipa;  // empty = pause
  SampleIndex start = 0;
  SampleIndex duration = 0;
  SampleIndex closure = 0;  // stops: samples of closure from `start`; 0 for every other sound
  SampleIndex end() const { return start + duration; }
  SampleIndex release() const { return start + closure; }
  bool is_pause() const { return ipa.empty(); }
};

struct VisemeSegment {
  Viseme viseme = Viseme::sil;
  SampleIndex start = 0;
  SampleIndex duration = 0;
  std::uint32_t phoneme = 0;  // index of the phoneme it belongs to, within the utterance
  SampleIndex end() const { return start + duration; }
};

// Text offsets count Unicode code points of the request text (SSML markup included).
struct WordSegment {
  std::string text;
  std::uint32_t text_begin = 0;
  std::uint32_t text_length = 0;
  SampleIndex start = 0;
  SampleIndex duration = 0;
  SampleIndex end() const { return start + duration; }
};

// A sentence lasts until the next one starts or the utterance ends.
struct SentenceStart {
  std::uint32_t text_begin = 0;
  SampleIndex start = 0;
  bool question = false;
};

struct Mark {
  std::string name;
  SampleIndex position = 0;
};

// The voice's pitch and loudness about one instant, as the server measured them on its own
// audio: the analysis window centred on `position` (the server's prosody tracker says how
// long it is and how far apart frames are).
struct ProsodyFrame {
  SampleIndex position = 0;
  float f0_hz = 0;        // 0: unvoiced or silent
  float loudness_db = 0;  // the window's mean square, dB relative to full scale (<= 0)
  friend bool operator==(const ProsodyFrame&, const ProsodyFrame&) = default;
};

// The part of a timeline that covers samples [begin, end). Its items start inside that
// range (marks of the final chunk may sit exactly at its end).
struct TimelineChunk {
  SampleIndex begin = 0;
  SampleIndex end = 0;
  bool final = false;  // the utterance has no samples after `end`
  std::vector<PhonemeSegment> phonemes;
  std::vector<VisemeSegment> visemes;
  std::vector<WordSegment> words;
  std::vector<SentenceStart> sentences;
  std::vector<Mark> marks;
  std::vector<ProsodyFrame> prosody;  // in position order, within [begin, end)
};

// Appends the frames of a run as the wire gives them (docs/protocol.md, ProsodyRun): `first`,
// then every `hop` samples, one value of each list per frame. Throws std::invalid_argument
// when the lists differ in length, or hop is not positive for more than one frame, or a
// position would pass the int64 range.
void append_prosody_run(std::vector<ProsodyFrame>& frames, SampleIndex first, std::int64_t hop,
                        std::span<const float> f0_hz, std::span<const float> loudness_db);

// Appends `next`, the chunk that follows `chunk` (next.begin == chunk.end), to `chunk`: the
// two as one message. Items keep their utterance-wide positions and indices.
void extend(TimelineChunk& chunk, const TimelineChunk& next);

class UtteranceTimeline {
 public:
  UtteranceTimeline(UtteranceId id, int sample_rate);

  // Throws std::invalid_argument when the chunk does not continue the timeline
  // (gap, overlap, unsorted or out-of-range items) or arrives after the final one.
  void append(const TimelineChunk& chunk);

  UtteranceId id() const { return id_; }
  int sample_rate() const { return sample_rate_; }
  SampleIndex covered_end() const { return covered_end_; }
  bool finished() const { return finished_; }

  // nullptr when no phoneme is sounding at p: the face is at rest.
  const PhonemeSegment* phoneme_at(SampleIndex p) const;
  std::optional<std::uint32_t> phoneme_index_at(SampleIndex p) const;
  // sil when nothing is sounding.
  Viseme viseme_at(SampleIndex p) const;
  const VisemeSegment* viseme_segment_at(SampleIndex p) const;
  const WordSegment* word_at(SampleIndex p) const;
  const SentenceStart* sentence_at(SampleIndex p) const;

  const std::vector<PhonemeSegment>& phonemes() const { return phonemes_; }
  const std::vector<VisemeSegment>& visemes() const { return visemes_; }
  const std::vector<WordSegment>& words() const { return words_; }
  const std::vector<SentenceStart>& sentences() const { return sentences_; }
  const std::vector<Mark>& marks() const { return marks_; }
  const std::vector<ProsodyFrame>& prosody() const { return prosody_; }

  // Everything so far as one chunk starting at 0: what a late joiner needs.
  TimelineChunk as_chunk() const;

 private:
  UtteranceId id_;
  int sample_rate_;
  SampleIndex covered_end_ = 0;
  bool finished_ = false;
  std::vector<PhonemeSegment> phonemes_;
  std::vector<VisemeSegment> visemes_;
  std::vector<WordSegment> words_;
  std::vector<SentenceStart> sentences_;
  std::vector<Mark> marks_;
  std::vector<ProsodyFrame> prosody_;
};

}  // namespace avspeech
