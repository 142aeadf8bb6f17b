#pragma once
// avspeechd's live capture (--input-device): a control client of the speech service that lives
// inside the server, as the fleet bridge does. It reads a PortAudio input device, cuts what it
// hears into utterances by its level (VoiceSegmenter) and sends each as audio from elsewhere
// (OpenAudio, AppendAudio, CloseAudio), so that a voice far away speaks through the kiosk's face:
// each utterance is queued, stopped, paused and published like any other.
//
// Threads: everything runs on the network thread. The capture's callback only fills a lock-free
// ring; a timer drains it every drain_period and never waits. Live audio cannot wait either:
// what the service refuses (its queue or the stream's buffer full, the utterance stopped) is
// dropped, counted, and said once in the log.
#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "common/log.hpp"
#include "common/speech_engine/audio/portaudio_capture.hpp"
#include "common/speech_engine/listen/audio_input_settings.hpp"
#include "server/live/voice_segmenter.hpp"
#include "server/net/client_link.hpp"

namespace avspeech::live {

struct LiveInputOptions {
  LiveInputSettings settings;              // data/speech/audio-input.json, "live"
  std::chrono::milliseconds look_ahead{0};  // the engine's hold on audio from elsewhere
  std::string voice;                       // OpenAudio.voice: its language (empty: the server's default)
  std::string token;                       // for the hello, when the server has one
  // What the log's latency line adds up: the sink's device latency as it reports it, and the
  // extra output latency (--output-latency-ms).
  double sink_latency_s = 0;
  std::chrono::milliseconds extra_output_latency{0};
};

class LiveInput final : public ClientLink {
 public:
  // `capture` is read from the network thread only, and must outlive this.
  LiveInput(boost::asio::io_context& io, ClientHandler& service, PortAudioCapture& capture, LiveInputOptions options,
            Logger& log, std::uint64_t link_id);
  ~LiveInput() override;

  // Says hello to the service and starts reading the capture.
  void start();
  // Closes an open utterance (what was captured plays) and leaves the service. Network thread.
  void stop();

  struct Counters {
    std::uint64_t utterances = 0;      // opened and accepted
    std::uint64_t dropped_frames = 0;  // captured, refused by the service
    std::uint64_t lost_frames = 0;     // the ring between the callback and this was full
    std::uint64_t device_overflows = 0;
  };
  Counters counters() const;

  // ClientLink: what the service sends to this client.
  std::uint64_t link_id() const override { return link_id_; }
  std::string peer() const override { return "live input"; }
  std::string address() const override { return "live"; }  // one peer for the per-address limits
  bool is_loopback() const override { return true; }       // this machine's own device
  void send(const v1::Envelope& message) override;
  void send(const EncodedMessage&) override {}  // display broadcasts; this is not a display
  void send_uncounted(const v1::Envelope& message) override { send(message); }
  void admit() override {}
  void close_after_flush() override;

 private:
  enum class Sent { subscribe, open, append, close };
  struct Pending {
    Sent what = Sent::append;
    std::uint64_t frames = 0;  // of audio it carried
    std::uint64_t stream = 0;  // AppendAudio, CloseAudio: the stream it named
    bool had_audio = false;    // a CloseAudio with a last piece (sent again without it if refused)
  };
  // The utterance being sent: once refused (the open, or a piece it cannot go on after), the
  // rest of its audio is dropped until it would have closed.
  struct Current {
    std::uint64_t open_request = 0;
    std::uint64_t stream = 0;  // its utterance id once OpenAudio's Result came; 0 = the newest open one
    bool abandoned = false;
  };

  void schedule_drain();
  void drain();
  void carry(SegmentStep& step);
  std::uint64_t submit(v1::Request request, Pending pending);
  void on_result(const v1::Result& result);
  void on_error(const v1::Error& error);
  void on_utterance_event(const v1::UtteranceEvent& event);
  void refused(const std::string& why, std::uint64_t frames);
  void accepted();
  std::string pcm_bytes(const std::vector<std::int16_t>& samples) const;
  std::int64_t frames_ms(std::uint64_t frames) const;

  ClientHandler& service_;
  PortAudioCapture& capture_;
  const LiveInputOptions options_;
  Logger& log_;
  const std::uint64_t link_id_;
  boost::asio::steady_timer timer_;
  std::chrono::steady_clock::time_point next_drain_;
  VoiceSegmenter segmenter_;
  std::uint64_t first_recording_frame_ = 0;  // the capture's frame that is the segmenter's frame 0
  std::vector<std::int16_t> captured_;  // one drain's worth, reused
  std::vector<SegmentStep> steps_;      // reused

  bool welcomed_ = false;
  bool closed_ = false;
  std::uint64_t next_request_id_ = 1;
  std::map<std::uint64_t, Pending> pending_;  // awaiting their Result or Error
  std::optional<Current> current_;
  // When the first sample of the utterance an OpenAudio made reached this reader, and when the
  // device took it (by request, then by utterance): its STARTED event tells the delay to the DAC.
  struct FirstSample {
    ServerTime reached;
    std::optional<ServerTime> captured;
  };
  std::map<std::uint64_t, FirstSample> open_first_sample_;
  std::map<std::uint64_t, FirstSample> utterance_first_sample_;
  bool delay_reported_ = false;
  bool refusing_ = false;  // refusals have been logged and have not stopped yet
  std::uint64_t dropped_since_logged_ = 0;
  std::uint64_t lost_seen_ = 0;
  std::uint64_t overflows_seen_ = 0;
  Counters counters_;
};

}  // namespace avspeech::live
