#include "server/service/handlers/stream_handler.hpp"

#include <algorithm>

#include "server/service/handlers/speech_settings.hpp"

namespace avspeech {
namespace {

// How often open streams are checked for the idle timeout: a tenth of it, at least 10 ms.
std::chrono::milliseconds idle_check_period(std::chrono::milliseconds timeout) {
  return std::max(std::chrono::milliseconds(10), timeout / 10);
}

template <typename Message>  // v1::AppendStream or v1::CloseStream
std::string_view fragment_of(const Message& m) {
  return m.fragment_case() == Message::kUtf8 ? std::string_view(m.utf8()) : std::string_view(m.text());
}

v1::ErrorCode error_code(StreamRefusal::Kind kind) {
  switch (kind) {
    case StreamRefusal::Kind::buffer_full: return v1::ERROR_QUEUE_FULL;
    case StreamRefusal::Kind::too_large: return v1::ERROR_TOO_LARGE;
    case StreamRefusal::Kind::invalid_text:
    case StreamRefusal::Kind::too_long:
    case StreamRefusal::Kind::not_open: break;
  }
  return v1::ERROR_INVALID_ARGUMENT;
}

}  // namespace

StreamHandler::StreamHandler(boost::asio::io_context& io, SpeechQueue& queue, Logger& log, StreamOptions options,
                             std::string default_voice, std::size_t max_text_bytes)
    : idle_timer_(io), queue_(queue), log_(log), options_(std::move(options)),
      default_voice_(std::move(default_voice)), max_text_bytes_(max_text_bytes) {
  watch_idle();
}

StreamHandler::~StreamHandler() {
  // The engine may still be waiting on a stream's text: nothing more will come.
  for (auto& [id, stream] : streams_) stream.text->close();
}

void StreamHandler::stop() {
  idle_timer_.cancel();
  for (auto& [id, stream] : streams_) stream.text->close();
}

void StreamHandler::handle(ServiceClient& client, const v1::Request& request, Reply& reply) {
  forget_finished();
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
  if (const std::size_t n = open_streams(client.id()); n >= options_.max_per_client)
    return reply.error(v1::ERROR_QUEUE_FULL, "this connection has " + std::to_string(n) +
                                                 " streams open, its limit; close one first");
  if (!fragment_fits(request.text(), reply)) return;
  auto text = std::make_shared<TextStream>(options_.rules, StreamLimits{options_.max_unspoken_bytes, max_text_bytes_},
                                           request.ssml());
  if (auto refused = text->append(request.text())) return reply.error(error_code(refused->kind), refused->message);
  const auto start = request.has_start_at_server_ns() ? std::optional(request.start_at_server_ns()) : std::nullopt;
  auto accepted = queue_.enqueue(reply, SpeechQueue::StreamWork{speech_settings(request, default_voice_), text},
                                 request.interrupt(), start);
  if (!accepted) return;
  streams_.emplace(accepted->utterance(), Stream{client.id(), std::move(text)});
  v1::Result result;
  *result.mutable_stream() = *accepted;
  reply.result(std::move(result));
}

void StreamHandler::append(ServiceClient& client, std::uint64_t id, std::string_view fragment, Reply& reply) {
  const auto it = find(client, id, reply);
  if (it == streams_.end()) return;
  if (!fragment_fits(fragment, reply)) return;
  if (auto refused = it->second.text->append(fragment)) return reply.error(error_code(refused->kind), refused->message);
  answer_state(it->first, *it->second.text, reply);
}

void StreamHandler::close(ServiceClient& client, std::uint64_t id, std::string_view fragment, Reply& reply) {
  const auto it = find(client, id, reply);
  if (it == streams_.end()) return;
  TextStream& text = *it->second.text;
  if (!fragment_fits(fragment, reply)) return;
  if (!fragment.empty())
    if (auto refused = text.append(fragment)) return reply.error(error_code(refused->kind), refused->message);
  if (const std::size_t dropped = text.close())
    return reply.error(v1::ERROR_INVALID_ARGUMENT,
                       "the stream's text ended inside a UTF-8 character: its last " + std::to_string(dropped) +
                           " bytes were dropped; the stream is closed and the rest is spoken");
  answer_state(it->first, text, reply);
}

bool StreamHandler::fragment_fits(std::string_view fragment, Reply& reply) const {
  if (fragment.size() <= options_.max_fragment_bytes) return true;
  reply.error(v1::ERROR_TOO_LARGE, "the fragment is " + std::to_string(fragment.size()) + " bytes; the limit is " +
                                       std::to_string(options_.max_fragment_bytes));
  return false;
}

std::map<UtteranceId, StreamHandler::Stream>::iterator StreamHandler::find(const ServiceClient& client,
                                                                            std::uint64_t id, Reply& reply) {
  if (id == 0) {
    // The newest stream this connection still has open: handy when typing JSON lines by hand.
    for (auto it = streams_.rbegin(); it != streams_.rend(); ++it)
      if (it->second.owner == client.id() && !it->second.text->state().closed) return std::prev(it.base());
    reply.error(v1::ERROR_INVALID_ARGUMENT, "this connection has no open stream");
    return streams_.end();
  }
  const auto it = streams_.find(id);
  if (it == streams_.end()) {
    reply.error(v1::ERROR_INVALID_ARGUMENT, "no stream " + std::to_string(id) + " (ended, or never opened)");
    return it;
  }
  if (it->second.owner != client.id()) {
    reply.error(v1::ERROR_INVALID_ARGUMENT, "stream " + std::to_string(id) + " belongs to another connection");
    return streams_.end();
  }
  return it;
}

std::size_t StreamHandler::open_streams(std::uint64_t owner) const {
  return static_cast<std::size_t>(std::count_if(streams_.begin(), streams_.end(), [&](const auto& entry) {
    const TextStream::State s = entry.second.text->state();
    return entry.second.owner == owner && !s.closed && !s.over;
  }));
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

void StreamHandler::on_client_gone(const ServiceClient& client) {
  for (auto& [id, stream] : streams_) {
    if (stream.owner != client.id()) continue;
    const TextStream::State s = stream.text->state();
    if (s.closed || s.over) continue;
    stream.text->close();
    log_.info("stream " + std::to_string(id) + ": its connection (" + client.name + ") ended without closing it; " +
              "speaking the " + std::to_string(s.received_bytes) + " bytes that arrived, then it ends");
  }
  forget_finished();
}

void StreamHandler::forget_finished() {
  std::erase_if(streams_, [](const auto& entry) { return entry.second.text->state().over; });
}

void StreamHandler::watch_idle() {
  idle_timer_.expires_after(idle_check_period(options_.idle_timeout));
  idle_timer_.async_wait([this](boost::system::error_code ec) {
    if (ec) return;
    for (auto& [id, stream] : streams_) {
      const TextStream::State s = stream.text->state();
      // Text still waiting to be spoken (a stream queued behind others) is not idleness.
      if (s.closed || s.over || s.unspoken_bytes > 0 || stream.text->idle_for() < options_.idle_timeout) continue;
      stream.text->close();
      log_.info("stream " + std::to_string(id) + ": no text for " +
                std::to_string(options_.idle_timeout.count()) + " ms; closed, what arrived is spoken");
    }
    forget_finished();
    watch_idle();
  });
}

}  // namespace avspeech
