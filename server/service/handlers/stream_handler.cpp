#include "server/service/handlers/stream_handler.hpp"

#include <algorithm>

#include "server/service/handlers/speech_settings.hpp"

namespace avspeech {
namespace {

template <typename Message>  // v1::AppendStream or v1::CloseStream
std::string_view fragment_of(const Message& m) {
  return m.fragment_case() == Message::kUtf8 ? std::string_view(m.utf8()) : std::string_view(m.text());
}

}  // namespace

StreamHandler::StreamHandler(boost::asio::io_context& io, SpeechQueue& queue, Logger& log, StreamOptions options,
                             std::string default_voice, std::size_t max_text_bytes)
    : queue_(queue), log_(log), options_(std::move(options)), default_voice_(std::move(default_voice)),
      max_text_bytes_(max_text_bytes),
      streams_(io, options_.idle_timeout,
               {"stream", [](const TextStream::State& s) { return s.unspoken_bytes > 0; },
                [this](UtteranceId id, const TextStream::State& s, bool gone, const std::string& client) {
                  log_.info("stream " + std::to_string(id) + ": " +
                            (gone ? "its connection (" + client + ") ended without closing it; speaking the " +
                                        std::to_string(s.received_bytes) + " bytes that arrived, then it ends"
                                  : "no text for " + std::to_string(options_.idle_timeout.count()) +
                                        " ms; closed, what arrived is spoken"));
                }}) {}

void StreamHandler::stop() { streams_.close_all(); }

void StreamHandler::on_client_gone(const ServiceClient& client) { streams_.client_gone(client); }

void StreamHandler::handle(ServiceClient& client, const v1::Request& request, Reply& reply) {
  switch (request.action_case()) {
    case v1::Request::kOpenStream: return open(client, request.open_stream(), reply);
    case v1::Request::kAppendStream:
      return append(client, request.append_stream().stream(), fragment_of(request.append_stream()), reply);
    case v1::Request::kCloseStream:
      return close(client, request.close_stream().stream(), fragment_of(request.close_stream()), reply);
    default: return reply.error(v1::ERROR_INTERNAL, "not a stream request");
  }
}

void StreamHandler::open(ServiceClient& client, const v1::OpenStream& request, Reply& reply) {
  if (const std::size_t n = streams_.open_by(client.id()); n >= options_.max_per_client)
    return reply.error(v1::ERROR_QUEUE_FULL, "this connection has " + std::to_string(n) +
                                                 " streams open, its limit; close one first");
  if (!fragment_fits(request.text(), reply)) return;
  auto text = std::make_shared<TextStream>(options_.rules, StreamLimits{options_.max_unspoken_bytes, max_text_bytes_},
                                           request.ssml());
  if (auto refused = text->append(request.text())) return reply.error(refusal_code(refused->kind), refused->message);
  const auto start = request.has_start_at_server_ns() ? std::optional(request.start_at_server_ns()) : std::nullopt;
  auto accepted = queue_.enqueue(reply, SpeechQueue::StreamWork{speech_settings(request, default_voice_), text},
                                 request.interrupt(), start);
  if (!accepted) return;
  streams_.add(accepted->utterance(), client.id(), std::move(text));
  v1::Result result;
  *result.mutable_stream() = *accepted;
  reply.result(std::move(result));
}

void StreamHandler::append(ServiceClient& client, std::uint64_t id, std::string_view fragment, Reply& reply) {
  const auto [found, text] = streams_.find(client, id, reply);
  if (!text) return;
  if (!fragment_fits(fragment, reply)) return;
  if (auto refused = text->append(fragment)) return reply.error(refusal_code(refused->kind), refused->message);
  answer_state(found, *text, reply);
}

void StreamHandler::close(ServiceClient& client, std::uint64_t id, std::string_view fragment, Reply& reply) {
  const auto [found, stream] = streams_.find(client, id, reply);
  if (!stream) return;
  TextStream& text = *stream;
  if (!fragment_fits(fragment, reply)) return;
  if (!fragment.empty())
    if (auto refused = text.append(fragment)) return reply.error(refusal_code(refused->kind), refused->message);
  if (const std::size_t dropped = text.close())
    return reply.error(v1::ERROR_INVALID_ARGUMENT,
                       "the stream's text ended inside a UTF-8 character: its last " + std::to_string(dropped) +
                           " bytes were dropped; the stream is closed and the rest is spoken");
  answer_state(found, text, reply);
}

bool StreamHandler::fragment_fits(std::string_view fragment, Reply& reply) const {
  if (fragment.size() <= options_.max_fragment_bytes) return true;
  reply.error(v1::ERROR_TOO_LARGE, "the fragment is " + std::to_string(fragment.size()) + " bytes; the limit is " +
                                       std::to_string(options_.max_fragment_bytes));
  return false;
}

void StreamHandler::answer_state(UtteranceId id, const TextStream& text, Reply& reply) const {
  const TextStream::State s = text.state();
  v1::Result result;
  auto* state = result.mutable_appended();
  state->set_stream(id);
  state->set_received_bytes(s.received_bytes);
  state->set_unspoken_bytes(s.unspoken_bytes);
  state->set_closed(s.closed);
  reply.result(std::move(result));
}

}  // namespace avspeech
