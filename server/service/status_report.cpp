#include "server/service/status_report.hpp"

#include "common/anchor_proto.hpp"

namespace avspeech {

v1::Status StatusReport::now() const {
  v1::Status s;
  const AudioClock::Reading reading = sink_.clock().at(server_now());
  // A stopped utterance still at the DAC for the last few milliseconds is over for clients.
  const Utterance* current = utterances_.find(reading.utterance);
  PlaybackState state = current && current->cancelled ? PlaybackState::stopped : reading.state;
  // Pause and resume take effect for clients when asked, both ways: the clock's anchor
  // follows only at the audio thread's next frame, and a status read in between (the
  // fleet's, right after the resume's answer) would say "paused" until the next event.
  if (sink_.paused()) state = PlaybackState::paused;
  else if (state == PlaybackState::paused) state = PlaybackState::playing;
  s.set_state(to_proto(state));
  s.set_current_utterance(state == PlaybackState::stopped ? 0 : reading.utterance);
  s.set_queued_utterances(utterances_.waiting(reading.utterance));
  *s.mutable_expression() = expression_.current();
  *s.mutable_look() = look_.current();
  s.set_connections(static_cast<std::uint32_t>(clients_.size()));
  s.set_audio_output(sink_.description());
  return s;
}

}  // namespace avspeech
