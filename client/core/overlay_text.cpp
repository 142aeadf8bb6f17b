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
  // Not the offset itself: between a browser page's clock and the server's it is the age of
  // the page, which reads as nonsense; how far it moved since it settled means the same on
  // every host.
  char clock[80];
  if (view.clock_settled)
    std::snprintf(clock, sizeof clock, "clock moved %+.3f ms since it settled", view.offset_moved_ns / 1e6);
  else
    std::snprintf(clock, sizeof clock, "clock settling");
  std::snprintf(status, sizeof status, "%.0f fps   %s   rtt %.3f ms   bound %.3f ms   %s", fps, clock,
                view.round_trip_ns / 1e6, view.error_bound_ns / 1e6, connection);
  t.status = status;
  return t;
}

}  // namespace avspeech::display
