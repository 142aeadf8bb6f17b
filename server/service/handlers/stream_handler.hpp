#pragma once
// OpenStream, AppendStream, CloseStream: speech whose text is still arriving (issue 13,
// docs/protocol.md section 8.2). A stream is an utterance in the speech queue like any
// other (Stop, interrupt, pause and resume act on it); this handler keeps, per stream, the
// text buffer the engine reads its pieces from and the connection that owns it. A stream
// whose connection goes, or that stays idle past the timeout, is closed: what arrived is
// spoken, and the utterance ends.
#include <cstdint>
#include <memory>
#include <string>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "common/log.hpp"
#include "server/service/handlers/owned_streams.hpp"
#include "server/service/request_handler.hpp"
#include "server/service/service_options.hpp"
#include "server/service/speech_queue.hpp"
#include "common/speech_engine/stream/text_stream.hpp"

namespace avspeech {

class StreamHandler final : public RequestHandler {
 public:
  // `max_text_bytes`: a whole stream's text is bounded as one Speak's is.
  StreamHandler(boost::asio::io_context& io, SpeechQueue& queue, Logger& log, StreamOptions options,
                std::string default_voice, std::size_t max_text_bytes);

  std::vector<v1::Request::ActionCase> actions() const override {
    return {v1::Request::kOpenStream, v1::Request::kAppendStream, v1::Request::kCloseStream};
  }
  Permission permission() const override { return Permission::control; }
  void handle(ServiceClient& client, const v1::Request& request, Reply& reply) override;
  void on_client_gone(const ServiceClient& client) override;
  void stop() override;

 private:
  void open(ServiceClient& client, const v1::OpenStream& request, Reply& reply);
  void append(ServiceClient& client, std::uint64_t id, std::string_view fragment, Reply& reply);
  void close(ServiceClient& client, std::uint64_t id, std::string_view fragment, Reply& reply);
  // Whether a fragment is within --stream-fragment-kb; sends ERROR_TOO_LARGE when not.
  bool fragment_fits(std::string_view fragment, Reply& reply) const;
  void answer_state(UtteranceId id, const TextStream& text, Reply& reply) const;

  SpeechQueue& queue_;
  Logger& log_;
  const StreamOptions options_;
  const std::string default_voice_;
  const std::size_t max_text_bytes_;
  OwnedStreams<TextStream> streams_;
};

}  // namespace avspeech
