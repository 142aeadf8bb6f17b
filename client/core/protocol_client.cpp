#include "client/core/protocol_client.hpp"

#include "common/protocol_constants.hpp"

namespace avspeech {

ProtocolClient::ProtocolClient(Options options, Listener& listener)
    : options_(std::move(options)), listener_(listener), decoder_(protocol::kMaxServerMessageBytes) {}

void ProtocolClient::connected(std::int64_t) {
  decoder_ = FrameDecoder(protocol::kMaxServerMessageBytes);
  output_.clear();
  welcomed_ = false;
  next_clock_ns_.reset();
  failure_.clear();
  v1::Envelope hello;
  hello.mutable_hello()->set_protocol_version(protocol::kVersion);
  hello.mutable_hello()->set_role(options_.role);
  hello.mutable_hello()->set_client_name(options_.name);
  hello.mutable_hello()->set_token(options_.token);
  send(hello);
  // The first exchange goes with the hello: the estimate is ready by the welcome.
  clock_due_ = options_.keep_clock;
}

void ProtocolClient::send(const v1::Envelope& message) { append_frame(message, options_.format, output_); }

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

std::string ProtocolClient::take_output(std::int64_t now_ns) {
  if (clock_due_) {
    clock_due_ = false;
    v1::Envelope request;
    request.mutable_clock_request()->set_client_send_ns(now_ns);  // t1: the last moment before the write
    append_frame(request, options_.format, output_);
    next_clock_ns_ = now_ns + listener_.next_clock_interval().count();
  }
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

void ProtocolClient::dispatch(const v1::Envelope& message, std::int64_t received_ns) {
  if (message.has_clock_reply()) {
    const auto& c = message.clock_reply();
    listener_.on_clock_sample({c.client_send_ns(), c.server_receive_ns(), c.server_send_ns(), received_ns});
  } else if (message.has_welcome()) {
    welcomed_ = true;
    listener_.on_welcome(message.welcome());
  } else if (message.has_error() && !welcomed_) {
    failure_ = "refused: " + message.error().message();
    listener_.on_refused(message.error());
  } else if (message.has_hello() || message.has_request() || message.has_clock_request()) {
    failure_ = "the server sent a client's message";
  } else {
    listener_.on_message(message);
  }
}

}  // namespace avspeech
