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
using std::chrono::steady_clock;

std::string to_json(const google::protobuf::Message& message) {
  std::string out;
  google::protobuf::util::JsonPrintOptions options;
  (void)google::protobuf::util::MessageToJsonString(message, &out, options);
  return out;
}

namespace {

ProtocolClient::Options protocol_options(const ServerConnection::Options& o) {
  ProtocolClient::Options p;
  p.role = o.role;
  p.name = o.name;
  p.token = o.token;
  p.format = o.format;
  p.handshake = o.say_hello;
  p.warm_up_clock = o.warm_up_clock;
  return p;
}

}  // namespace

ServerConnection::ServerConnection(const std::string& server, Options options)
    : options_(std::move(options)), socket_(io_), protocol_(protocol_options(options_), *this) {
  const HostPort address = parse_host_port(server);
  tcp::resolver resolver(io_);
  boost::system::error_code ec;
  const auto endpoints = resolver.resolve(address.host, std::to_string(address.port), ec);
  if (ec) throw std::runtime_error("cannot resolve " + server + ": " + ec.message());
  asio::connect(socket_, endpoints, ec);
  if (ec) throw std::runtime_error("cannot connect to avspeechd at " + server + ": " + ec.message());
  socket_.set_option(tcp::no_delay(true));
  enable_receive_timestamps(socket_.native_handle());  // t4 of a clock reply: when it arrived
  protocol_.connected(to_ns(local_now()));
  flush();
  if (!options_.say_hello) return;
  const Deadline deadline = steady_clock::now() + options_.timeout;
  try {
    while (!protocol_.welcomed())
      if (!read_until(deadline)) throw std::runtime_error("avspeechd at " + server + " did not answer the hello");
  } catch (const std::runtime_error&) {
    if (refusal_) throw std::runtime_error("avspeechd refused the connection: " + refusal_->message());
    throw;
  }
}

void ServerConnection::flush() {
  while (protocol_.has_output()) {
    const std::string bytes = protocol_.take_output(to_ns(local_now()));
    asio::write(socket_, asio::buffer(bytes));  // one write each: a clock warm-up goes alone
  }
}

void ServerConnection::send(const v1::Envelope& message) {
  protocol_.send(message);
  flush();
}

void ServerConnection::send_raw(std::string_view bytes) {
  protocol_.send_raw(bytes);
  flush();
}

std::uint64_t ServerConnection::send(v1::Request request) {
  const auto id = protocol_.request(std::move(request));
  flush();
  return id;
}

bool ServerConnection::read_until(Deadline deadline) {
  for (;;) {
    boost::system::error_code wait_error = asio::error::would_block;
    socket_.async_wait(tcp::socket::wait_read, [&](boost::system::error_code ec) { wait_error = ec; });
    io_.restart();
    io_.run_until(deadline);
    if (wait_error == asio::error::would_block) {  // timed out: abandon the wait
      socket_.cancel();
      io_.restart();
      io_.run();
      return false;
    }
    if (wait_error) throw std::runtime_error("connection to avspeechd closed: " + wait_error.message());
    const Received got = receive_stamped(socket_.native_handle(), buffer_);
    if (got.bytes < 0 && (got.error == EAGAIN || got.error == EWOULDBLOCK || got.error == EINTR)) continue;
    if (got.bytes <= 0)
      throw std::runtime_error(std::string("connection to avspeechd closed: ") +
                               (got.bytes == 0 ? "End of file" : std::strerror(got.error)));
    if (!protocol_.received(std::string_view(buffer_.data(), static_cast<std::size_t>(got.bytes)), got.arrival_ns()))
      throw std::runtime_error("avspeechd: " + protocol_.failure());
    flush();  // what a reply made due: the real clock request, once its warm-up's reply is in
    return true;
  }
}

std::optional<v1::Envelope> ServerConnection::receive(std::chrono::milliseconds timeout) {
  const Deadline deadline = steady_clock::now() + timeout;
  while (inbox_.empty())
    if (!read_until(deadline)) return std::nullopt;
  v1::Envelope message = std::move(inbox_.front());
  inbox_.pop_front();
  return message;
}

v1::Envelope ServerConnection::await_answer(std::uint64_t id, std::chrono::milliseconds timeout,
                                            const std::function<void(const v1::Envelope&)>& on_other) {
  const Deadline deadline = steady_clock::now() + timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - steady_clock::now());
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

std::optional<ClockSample> ServerConnection::exchange_clock(std::chrono::milliseconds timeout,
                                                           const std::function<void(const v1::Envelope&)>& on_other) {
  samples_.clear();
  protocol_.exchange_clock();
  flush();
  const Deadline deadline = steady_clock::now() + timeout;
  for (;;) {
    while (!inbox_.empty()) {
      const v1::Envelope message = std::move(inbox_.front());
      inbox_.pop_front();
      if (on_other) on_other(message);
    }
    if (!samples_.empty()) return samples_.front();
    if (!read_until(deadline)) return std::nullopt;
  }
}

}  // namespace avspeech
