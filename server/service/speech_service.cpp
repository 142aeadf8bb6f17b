#include "server/service/speech_service.hpp"

#include <stdexcept>

#include "common/protocol_constants.hpp"
#include "common/timeline_proto.hpp"
#include "server/service/handlers/audio_handler.hpp"
#include "server/service/handlers/calibrate_handler.hpp"
#include "server/service/handlers/get_status_handler.hpp"
#include "server/service/handlers/list_voices_handler.hpp"
#include "server/service/handlers/pause_resume_handler.hpp"
#include "server/service/handlers/set_expression_handler.hpp"
#include "server/service/handlers/speak_handler.hpp"
#include "server/service/handlers/stop_handler.hpp"
#include "server/service/handlers/stream_handler.hpp"
#include "server/service/handlers/subscribe_handler.hpp"
#include "server/service/reply.hpp"

namespace avspeech {

SpeechService::SpeechService(boost::asio::io_context& io, SpeechEngine& engine, AudioSink& sink, Logger& log,
                             ServiceOptions options)
    : options_(std::move(options)),
      admission_(io, options_, clients_, log),
      utterances_(io, clients_),
      expression_(clients_),
      look_(clients_, v1::Look{}),
      queue_(io, engine, sink, utterances_, clients_, log, options_.max_queued_utterances),
      anchors_(io, sink.clock(), utterances_, clients_, options_.clock_poll, [this] { queue_.publish_pending(); }),
      status_(sink, utterances_, expression_, look_, clients_) {
  add(std::make_unique<SpeakHandler>(queue_, options_.default_voice, options_.max_text_bytes));
  add(std::make_unique<StreamHandler>(io, queue_, log, options_.streams, options_.default_voice,
                                      options_.max_text_bytes));
  add(std::make_unique<AudioHandler>(io, queue_, log, options_.audio, options_.default_voice, options_.max_text_bytes));
  add(std::make_unique<CalibrateHandler>(queue_, options_.calibration, log));
  add(std::make_unique<StopHandler>(queue_));
  add(std::make_unique<PauseResumeHandler>(sink));
  add(std::make_unique<SetExpressionHandler>(expression_));
  add(std::make_unique<LookHandler>(look_));
  add(std::make_unique<ListVoicesHandler>(engine.voices()));
  add(std::make_unique<GetStatusHandler>(status_));
  add(std::make_unique<SubscribeHandler>());
}

SpeechService::~SpeechService() = default;

void SpeechService::add(std::unique_ptr<RequestHandler> handler) {
  for (const v1::Request::ActionCase action : handler->actions())
    if (!handler_for_.emplace(action, handler.get()).second)
      throw std::logic_error("two request handlers for action " + std::to_string(action));
  handlers_.push_back(std::move(handler));
}

void SpeechService::start() { anchors_.start(); }

void SpeechService::stop() {
  for (const auto& handler : handlers_) handler->stop();
  anchors_.stop();
  utterances_.stop();
  queue_.shut_down();
}

void SpeechService::on_message(ClientLink& link, const v1::Envelope& message) {
  ServiceClient& client = clients_.of(link);
  if (!client.admitted()) {
    if (!message.has_hello()) {
      send_error(link, v1::ERROR_BAD_MESSAGE, "the first message must be a hello");
      link.close_after_flush();
      return;
    }
    on_hello(client, message.hello());
    return;
  }
  if (message.has_request()) {
    dispatch(client, message.request());
  } else if (message.has_hello()) {
    send_error(link, v1::ERROR_BAD_MESSAGE, "hello was already received on this connection");
  } else {
    send_error(link, v1::ERROR_BAD_MESSAGE, "clients may send hello, clock_request and request messages only");
  }
}

void SpeechService::on_disconnect(ClientLink& link) {
  admission_.forget(link.link_id());
  if (const ServiceClient* client = clients_.find(link.link_id()))
    for (const auto& handler : handlers_) handler->on_client_gone(*client);
  clients_.remove(link.link_id());
}

void SpeechService::on_hello(ServiceClient& client, const v1::Hello& hello) {
  // Before this client counts as a display: a joiner gets each timeline whole (below), so
  // what is waiting to be published must reach the others first, not the joiner twice.
  queue_.publish_pending();
  if (!admission_.admit(client, hello)) return;
  ClientLink& link = *client.link;
  v1::Envelope welcome;
  auto* w = welcome.mutable_welcome();
  w->set_protocol_version(protocol::kVersion);
  w->set_server_name(options_.name);
  w->set_sample_rate(queue_.sample_rate());
  *w->mutable_status() = status_.now();
  w->set_server_time_ns(to_ns(server_now()));
  w->set_life_seed(options_.life_seed);
  link.send(welcome);
  if (client.role == v1::ROLE_DISPLAY) send_join_bundle(link);
}

void SpeechService::send_join_bundle(ClientLink& link) {
  // However large, it does not count against the display's queue bound.
  link.send_uncounted(expression_.envelope());
  link.send_uncounted(look_.envelope());
  for (const auto& [id, u] : utterances_.all()) {
    v1::Envelope t;
    *t.mutable_timeline() = to_proto(u.timeline.as_chunk(), id, u.timeline.sample_rate());
    link.send_uncounted(t);
  }
  anchors_.send_recent(link);
}

void SpeechService::dispatch(ServiceClient& client, const v1::Request& request) {
  Reply reply(*client.link, request.id());
  const auto found = handler_for_.find(request.action_case());
  if (found == handler_for_.end()) return reply.error(v1::ERROR_BAD_MESSAGE, "request has no action");
  RequestHandler& handler = *found->second;
  switch (handler.permission()) {
    case RequestHandler::Permission::anyone: break;
    case RequestHandler::Permission::control:
      if (client.role != v1::ROLE_CONTROL)
        return reply.error(v1::ERROR_UNAUTHORIZED, "displays may only ask for status, voices and events");
      break;
    case RequestHandler::Permission::calibration:
      if (!client.may_calibrate)
        return reply.error(v1::ERROR_UNAUTHORIZED, "a display needs the control token to ask for calibration clicks");
      break;
  }
  handler.handle(client, request, reply);
}

}  // namespace avspeech
