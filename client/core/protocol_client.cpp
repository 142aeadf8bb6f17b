#include "client/core/protocol_client.hpp"

#include "common/protocol_constants.hpp"

namespace avspeech {
v1::Envelope hello_message(v1::Role role, const std::string& name, const std::string& token) {
  v1::Envelope hello;
  hello.mutable_hello()->set_protocol_version(protocol::kVersion);
  hello.mutable_hello()->set_role(role);
  hello.mutable_hello()->set_client_name(name);
  hello.mutable_hello()->set_token(token);
  return hello;
}

ProtocolClient::ProtocolClient(Options options, Listener& listener)
    : options_(std::move(options)),
      listener_(listener),
      decoder_(protocol::kMaxServerMessageBytes),
      clock_({.keep = options_.keep_clock, .warm_up = options_.warm_up_clock}) {}

void ProtocolClient::connected(std::int64_t) {
  decoder_ = FrameDecoder(protocol::kMaxServerMessageBytes);
  output_.clear();
  welcomed_ = false;
  failure_.clear();
  if (options_.handshake) send(hello_message(options_.role, options_.name, options_.token));
  clock_.connected();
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

void ProtocolClient::add_due_clock_request(std::int64_t now_ns) {
  // Whatever waits goes first, with a warm-up; the real request is the next write.
  const auto due = clock_.take_due(now_ns, [this] { return listener_.next_clock_interval(); });
  if (!due) return;
  v1::Envelope request;
  request.mutable_clock_request()->set_client_send_ns(due->t1);
  send(request);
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
  const auto warm_up = clock_.answer(reply.client_send_ns());
  if (!warm_up) return false;
  if (!*warm_up)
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
