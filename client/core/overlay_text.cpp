#include "client/core/overlay_text.hpp"

#include <cstdio>

namespace avspeech::display {

OverlayText overlay_text(const Frame& frame, const SpeechView& view, double fps) {
  OverlayText t;
  if (frame.timeline && frame.state != PlaybackState::stopped) {
    const UtteranceTimeline& tl = *frame.timeline;
    const SentenceStart* sentence = tl.sentence_at(frame.position);
    SampleIndex from = sentence ? sentence->start : 0, to = tl.covered_end();
    for (const auto& s : tl.sentences())
      if (s.start > from) {
        to = s.start;
        break;
      }
    // The sentence's words, one space apart; the one heard is a run of its own.
    for (const auto& w : tl.words()) {
      if (w.start < from || w.start >= to) continue;
      const bool heard = &w == frame.word, first = t.caption.empty();
      if (!first && !heard && !t.caption.back().highlighted) {
        t.caption.back().text += ' ' + w.text;
        continue;
      }
      if (heard && !first) t.caption.back().text += ' ';  // the space before the word heard
      t.caption.push_back({first || heard ? w.text : ' ' + w.text, heard});
    }
    if (frame.phoneme) t.phoneme = frame.phoneme->is_pause() ? "(pause)" : "/" + frame.phoneme->ipa + "/";
    t.viseme = std::string(viseme_name(frame.viseme));
  }
  char status[200];
  const char* connection = view.connection == ConnectionState::connected    ? "connected"
                           : view.connection == ConnectionState::connecting ? "connecting"
                                                                            : "disconnected";
  std::snprintf(status, sizeof status, "%.0f fps   offset %+.3f ms   rtt %.3f ms   bound %.3f ms   %s", fps,
                view.offset_ns / 1e6, view.round_trip_ns / 1e6, view.error_bound_ns / 1e6, connection);
  t.status = status;
  return t;
}

}  // namespace avspeech::display
