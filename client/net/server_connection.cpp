#include "client/net/server_connection.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include <google/protobuf/util/json_util.h>

#include "common/host_port.hpp"
#include "common/socket_receive.hpp"
#include "common/time.hpp"

namespace avspeech {

namespace asio = boost::asio;
using asio::ip::tcp;

std::string to_json(const google::protobuf::Message& message) {
  std::string out;
  google::protobuf::util::JsonPrintOptions options;
  (void)google::protobuf::util::MessageToJsonString(message, &out, options);
  return out;
}

ServerConnection::ServerConnection(const std::string& server, Options options)
    : options_(std::move(options)), socket_(io_), decoder_(64 << 20) {
  const HostPort address = parse_host_port(server);
  tcp::resolver resolver(io_);
  boost::system::error_code ec;
  const auto endpoints = resolver.resolve(address.host, std::to_string(address.port), ec);
  if (ec) throw std::runtime_error("cannot resolve " + server + ": " + ec.message());
  asio::connect(socket_, endpoints, ec);
  if (ec) throw std::runtime_error("cannot connect to avspeechd at " + server + ": " + ec.message());
  socket_.set_option(tcp::no_delay(true));
  enable_receive_timestamps(socket_.native_handle());  // t4 of a clock reply: when it arrived
  if (!options_.say_hello) return;

  v1::Envelope hello;
  hello.mutable_hello()->set_protocol_version(1);
  hello.mutable_hello()->set_role(options_.role);
  hello.mutable_hello()->set_client_name(options_.name);
  hello.mutable_hello()->set_token(options_.token);
  send(hello);
  const auto answer = receive(options_.timeout);
  if (!answer) throw std::runtime_error("avspeechd at " + server + " did not answer the hello");
  if (answer->has_error()) throw std::runtime_error("avspeechd refused the connection: " + answer->error().message());
  if (!answer->has_welcome()) throw std::runtime_error("avspeechd answered the hello with something else");
  welcome_ = answer->welcome();
}

void ServerConnection::write(std::string_view bytes) { asio::write(socket_, asio::buffer(bytes.data(), bytes.size())); }

void ServerConnection::send(const v1::Envelope& message) { write(encode_frame(message, options_.format)); }

void ServerConnection::send_raw(std::string_view bytes) { write(bytes); }

std::uint64_t ServerConnection::send(v1::Request request) {
  request.set_id(next_id_++);
  v1::Envelope e;
  *e.mutable_request() = request;
  send(e);
  return request.id();
}

std::optional<v1::Envelope> ServerConnection::receive(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    v1::Envelope message;
    const auto r = decoder_.next(message);
    if (r.kind == FrameDecoder::Result::Kind::message) return message;
    if (r.kind != FrameDecoder::Result::Kind::need_more) throw std::runtime_error("bad message from avspeechd: " + r.error);
    boost::system::error_code wait_error = asio::error::would_block;
    socket_.async_wait(tcp::socket::wait_read, [&](boost::system::error_code ec) { wait_error = ec; });
    io_.restart();
    io_.run_until(deadline);
    if (wait_error == asio::error::would_block) {  // timed out: abandon the wait
      socket_.cancel();
      io_.restart();
      io_.run();
      return std::nullopt;
    }
    if (wait_error) throw std::runtime_error("connection to avspeechd closed: " + wait_error.message());
    const Received got = receive_stamped(socket_.native_handle(), buffer_);
    if (got.bytes < 0 && (got.error == EAGAIN || got.error == EWOULDBLOCK || got.error == EINTR)) continue;
    if (got.bytes <= 0)
      throw std::runtime_error(std::string("connection to avspeechd closed: ") +
                               (got.bytes == 0 ? "End of file" : std::strerror(got.error)));
    last_arrival_ns_ = got.arrival_ns();
    decoder_.feed(std::string_view(buffer_.data(), static_cast<std::size_t>(got.bytes)));
  }
}

v1::Envelope ServerConnection::await_answer(std::uint64_t id, std::chrono::milliseconds timeout,
                                            const std::function<void(const v1::Envelope&)>& on_other) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) break;
    auto message = receive(left);
    if (!message) break;
    if (message->has_result() && message->result().request_id() == id) return *message;
    if (message->has_error() && (message->error().request_id() == id || message->error().request_id() == 0))
      return *message;
    if (on_other) on_other(*message);
  }
  throw std::runtime_error("avspeechd did not answer request " + std::to_string(id) + " in time");
}

}  // namespace avspeech

namespace avspeech {

std::optional<ClockSample> ServerConnection::exchange_clock(std::chrono::milliseconds timeout,
                                                           const std::function<void(const v1::Envelope&)>& on_other) {
  // A send after idling takes some 40 us longer to reach the server's socket than one right
  // after another (cold caches on the way down the stack), while the server's reply always
  // goes out hot: so t2 - t1 would be longer than t4 - t3 and the offset biased by half the
  // difference (+15 us on loopback, measured). A first request warms the path; its reply,
  // whose t1 matches nothing, is passed over like any other message.
  v1::Envelope request;
  request.mutable_clock_request()->set_client_send_ns(to_ns(server_now()) - 1);
  write(encode_frame(request, options_.format));
  const std::int64_t t1 = to_ns(server_now());
  request.mutable_clock_request()->set_client_send_ns(t1);
  send(request);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return std::nullopt;
    auto message = receive(left);
    if (!message) return std::nullopt;
    const std::int64_t t4 = last_arrival_ns_;  // the kernel's stamp of the bytes that held it
    if (message->has_clock_reply() && message->clock_reply().client_send_ns() == t1) {
      const auto& r = message->clock_reply();
      return ClockSample{t1, r.server_receive_ns(), r.server_send_ns(), t4};
    }
    if (on_other) on_other(*message);
  }
}

}  // namespace avspeech
