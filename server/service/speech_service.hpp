#pragma once
// The speech server's logic, on the network thread: a small dispatcher. A client's first
// message must be a hello (Admission decides); after it, each request goes to the one
// RequestHandler for its kind (server/service/handlers/), once the client's role allows
// it. What the handlers share lives beside them: the clients (Clients), the utterances and
// their events (Utterances), the engine's queue and its timelines (SpeechQueue), the audio
// clock's anchors (AnchorFeed), the face's expression and the Status.
//
// It never waits on the engine or the audio callback: the engine's news arrives by
// asio::post, the clock is polled on a timer.
#include <map>
#include <memory>
#include <vector>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "common/log.hpp"
#include "common/speech_engine/audio/audio_sink.hpp"
#include "server/net/client_link.hpp"
#include "server/service/admission.hpp"
#include "server/service/anchor_feed.hpp"
#include "server/service/clients.hpp"
#include "server/service/face_expression.hpp"
#include "server/service/request_handler.hpp"
#include "server/service/service_options.hpp"
#include "server/service/speech_queue.hpp"
#include "server/service/status_report.hpp"
#include "server/service/utterances.hpp"
#include "common/speech_engine/synthesis/speech_engine.hpp"

namespace avspeech {

class SpeechService final : public ClientHandler {
 public:
  SpeechService(boost::asio::io_context& io, SpeechEngine& engine, AudioSink& sink, Logger& log,
                ServiceOptions options);
  ~SpeechService() override;

  void start();
  void stop();  // cancels speech, stops the timers

  void on_message(ClientLink& link, const v1::Envelope& message) override;
  void on_disconnect(ClientLink& link) override;

  std::size_t clients() const { return clients_.size(); }

 private:
  void on_hello(ServiceClient& client, const v1::Hello& hello);
  // A display that joins gets what it needs to draw the right mouth now: the expression,
  // every live timeline whole and the recent anchors.
  void send_join_bundle(ClientLink& link);
  void dispatch(ServiceClient& client, const v1::Request& request);
  void add(std::unique_ptr<RequestHandler> handler);

  const ServiceOptions options_;
  Clients clients_;
  Admission admission_;
  Utterances utterances_;
  FaceExpression expression_;
  FaceLookDirection look_;
  SpeechQueue queue_;
  AnchorFeed anchors_;
  StatusReport status_;
  std::vector<std::unique_ptr<RequestHandler>> handlers_;
  std::map<v1::Request::ActionCase, RequestHandler*> handler_for_;
};

}  // namespace avspeech
