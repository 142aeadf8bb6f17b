#include "client/core/protocol_client.hpp"

#include <algorithm>

#include "common/protocol_constants.hpp"

namespace avspeech {
namespace {

// Clock requests remembered while their replies are awaited: more unanswered than this
// means replies are being lost, and the oldest are given up.
constexpr std::size_t kMaxUnansweredClockRequests = 16;

}  // namespace

v1::Envelope hello_message(v1::Role role, const std::string& name, const std::string& token) {
  v1::Envelope hello;
  hello.mutable_hello()->set_protocol_version(protocol::kVersion);
  hello.mutable_hello()->set_role(role);
  hello.mutable_hello()->set_client_name(name);
  hello.mutable_hello()->set_token(token);
  return hello;
}

ProtocolClient::ProtocolClient(Options options, Listener& listener)
    : options_(std::move(options)), listener_(listener), decoder_(protocol::kMaxServerMessageBytes) {}

void ProtocolClient::connected(std::int64_t) {
  decoder_ = FrameDecoder(protocol::kMaxServerMessageBytes);
  output_.clear();
  welcomed_ = false;
  warmed_up_ = false;
  next_clock_ns_.reset();
  unanswered_.clear();
  failure_.clear();
  if (options_.handshake) send(hello_message(options_.role, options_.name, options_.token));
  // The first exchange goes with the hello: the estimate is ready by the welcome.
  clock_due_ = options_.keep_clock;
}

void ProtocolClient::send(const v1::Envelope& message) {
  output_.push_back(options_.framing == Framing::stream ? encode_frame(message, options_.format)
                                                        : encode_message(message, options_.format));
}

std::uint64_t ProtocolClient::request(v1::Request request) {
  request.set_id(next_request_id_++);
  v1::Envelope e;
  *e.mutable_request() = std::move(request);
  send(e);
  return e.request().id();
}

void ProtocolClient::tick(std::int64_t now_ns) {
  if (next_clock_ns_ && now_ns >= *next_clock_ns_) {
    clock_due_ = true;
    next_clock_ns_.reset();
  }
}

void ProtocolClient::append_clock_request(std::int64_t t1, bool warm_up) {
  v1::Envelope request;
  request.mutable_clock_request()->set_client_send_ns(t1);
  send(request);
  unanswered_.push_back({t1, warm_up});
  while (unanswered_.size() > kMaxUnansweredClockRequests) unanswered_.pop_front();
}

void ProtocolClient::add_due_clock_request(std::int64_t now_ns) {
  if (clock_due_ && options_.warm_up_clock && !warmed_up_) {
    // Whatever waits goes first, with the warm-up; the real request is the next write.
    warmed_up_ = true;
    append_clock_request(now_ns, true);
  } else if (clock_due_) {
    clock_due_ = false;
    warmed_up_ = false;
    append_clock_request(now_ns, false);  // t1: the last moment before the write
    if (options_.keep_clock) next_clock_ns_ = now_ns + listener_.next_clock_interval().count();
  }
}

std::string ProtocolClient::take_output(std::int64_t now_ns) {
  add_due_clock_request(now_ns);
  std::string bytes;
  for (const std::string& piece : output_) bytes += piece;
  output_.clear();
  return bytes;
}

std::vector<std::string> ProtocolClient::take_messages(std::int64_t now_ns) {
  add_due_clock_request(now_ns);
  return std::exchange(output_, {});
}

bool ProtocolClient::received(std::string_view bytes, std::int64_t received_ns) {
  if (!failure_.empty()) return false;
  decoder_.feed(bytes);
  v1::Envelope message;
  for (;;) {
    const auto r = decoder_.next(message);
    if (r.kind == FrameDecoder::Result::Kind::need_more) return true;
    if (r.kind != FrameDecoder::Result::Kind::message) {
      failure_ = "bad data from the server: " + r.error;
      return false;
    }
    dispatch(message, received_ns);
    if (!failure_.empty()) return false;
  }
}

bool ProtocolClient::received_message(std::string_view bytes, WireFormat format, std::int64_t received_ns) {
  if (!failure_.empty()) return false;
  v1::Envelope message;
  const auto r = FrameDecoder::parse(bytes, format, message);
  if (r.kind != FrameDecoder::Result::Kind::message) {
    failure_ = "bad data from the server: " + r.error;
    return false;
  }
  dispatch(message, received_ns);
  return failure_.empty();
}

bool ProtocolClient::take_clock_reply(const v1::ClockReply& reply, std::int64_t received_ns) {
  const auto sent = std::find_if(unanswered_.begin(), unanswered_.end(),
                                 [&](const SentClockRequest& s) { return s.t1 == reply.client_send_ns(); });
  if (sent == unanswered_.end()) return false;
  const bool warm_up = sent->warm_up;
  unanswered_.erase(unanswered_.begin(), std::next(sent));  // the server answers in order
  if (!warm_up)
    listener_.on_clock_sample({reply.client_send_ns(), reply.server_receive_ns(), reply.server_send_ns(), received_ns});
  return true;
}

void ProtocolClient::dispatch(const v1::Envelope& message, std::int64_t received_ns) {
  if (message.has_clock_reply() && take_clock_reply(message.clock_reply(), received_ns)) return;
  if (message.has_welcome() && !welcomed_) {
    welcomed_ = true;
    listener_.on_welcome(message.welcome());
    if (!options_.handshake) listener_.on_message(message);
  } else if (message.has_error() && !welcomed_ && options_.handshake) {
    failure_ = "refused: " + message.error().message();
    listener_.on_refused(message.error());
  } else if (message.has_hello() || message.has_request() || message.has_clock_request()) {
    failure_ = "the server sent a client's message";
  } else {
    listener_.on_message(message);
  }
}

}  // namespace avspeech
