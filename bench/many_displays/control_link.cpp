#include "bench/many_displays/control_link.hpp"

#include <stdexcept>

#include <boost/asio/redirect_error.hpp>
#include <boost/asio/use_awaitable.hpp>

namespace avspeech::many_displays {

namespace asio = boost::asio;
using asio::ip::tcp;

ControlLink::ControlLink(asio::io_context& io, std::string token) : io_(io), token_(std::move(token)), wake_(io) {}

void ControlLink::on_message(const v1::Envelope& message) {
  inbox_.push_back(message);
  wake_.cancel();
}

void ControlLink::on_disconnected(const std::string& why, std::optional<std::chrono::milliseconds>) {
  lost_ = refusal_.empty() ? why : "refused: " + refusal_;
  wake_.cancel();
}

asio::awaitable<bool> ControlLink::wait(Deadline deadline) {
  wake_.expires_at(deadline);
  boost::system::error_code ec;
  co_await wake_.async_wait(asio::redirect_error(asio::use_awaitable, ec));
  co_return ec == asio::error::operation_aborted;  // woken by news, not by the deadline
}

asio::awaitable<void> ControlLink::connect(tcp::endpoint server, Deadline deadline) {
  AsyncConnection::Options o;
  o.server = server.address().to_string() + ":" + std::to_string(server.port());
  o.protocol.role = v1::ROLE_CONTROL;
  o.protocol.name = "avspeech_many_displays control";
  o.protocol.token = token_;
  connection_ = std::make_unique<AsyncConnection>(io_, std::move(o), static_cast<AsyncConnection::Listener&>(*this));
  connection_->start();
  while (!connection_->welcomed()) {
    if (!lost_.empty()) throw std::runtime_error("control connection: " + lost_);
    if (!co_await wait(deadline) && !connection_->welcomed() && lost_.empty())
      throw std::runtime_error("control connection: no welcome in time");
  }
}

asio::awaitable<void> ControlLink::send(const v1::Envelope& message) {
  if (!lost_.empty() || !connection_) throw std::runtime_error("control connection lost: " + lost_);
  connection_->send(message);
  co_return;
}

asio::awaitable<v1::Envelope> ControlLink::receive(Deadline deadline) {
  while (inbox_.empty()) {
    if (!lost_.empty()) throw std::runtime_error("control connection lost: " + lost_);
    if (!co_await wait(deadline) && inbox_.empty() && lost_.empty())
      throw std::runtime_error("control connection: timed out waiting for the server");
  }
  v1::Envelope message = std::move(inbox_.front());
  inbox_.pop_front();
  co_return message;
}

void ControlLink::close() {
  wake_.cancel();
  if (connection_) connection_->close();
}

}  // namespace avspeech::many_displays
