#pragma once
// OpenAudio, AppendAudio, CloseAudio: audio from elsewhere (issue 24, docs/protocol.md section
// 8.3). The audio is an utterance in the speech queue like any other (Stop, interrupt, pause and
// resume act on it); this handler keeps, per audio stream, the buffer the engine reads it from
// and the connection that owns it. A stream whose connection goes, or that stays idle past the
// timeout, is closed: what arrived plays, and the utterance ends.
#include <cstdint>
#include <memory>
#include <string>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "common/log.hpp"
#include "common/speech_engine/listen/audio_stream.hpp"
#include "common/speech_engine/listen/decoder_pool.hpp"
#include "server/service/handlers/owned_streams.hpp"
#include "server/service/request_handler.hpp"
#include "server/service/service_options.hpp"
#include "server/service/speech_queue.hpp"

namespace avspeech {

class AudioHandler final : public RequestHandler {
 public:
  AudioHandler(boost::asio::io_context& io, SpeechQueue& queue, Logger& log, AudioOptions options,
               std::string default_voice, std::size_t max_text_bytes);

  std::vector<v1::Request::ActionCase> actions() const override {
    return {v1::Request::kOpenAudio, v1::Request::kAppendAudio, v1::Request::kCloseAudio};
  }
  Permission permission() const override { return Permission::control; }
  void handle(ServiceClient& client, const v1::Request& request, Reply& reply) override;
  void on_client_gone(const ServiceClient& client) override;
  void stop() override;

 private:
  void open(ServiceClient& client, const v1::OpenAudio& request, Reply& reply);
  void append(ServiceClient& client, std::uint64_t id, const std::string& pcm, bool close, Reply& reply);
  bool piece_fits(const std::string& pcm, Reply& reply) const;
  void answer_state(UtteranceId id, const AudioStream& audio, Reply& reply) const;

  SpeechQueue& queue_;
  Logger& log_;
  const AudioOptions options_;
  const std::string default_voice_;
  const std::size_t max_text_bytes_;
  // Phone recognition's decoders, made once and lent to each utterance in turn.
  const std::shared_ptr<DecoderPool> decoders_ = std::make_shared<DecoderPool>();
  OwnedStreams<AudioStream> streams_;
};

}  // namespace avspeech
