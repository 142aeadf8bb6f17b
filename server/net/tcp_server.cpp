#include "server/net/tcp_server.hpp"

#include <fcntl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <stdexcept>

#include "server/net/listening.hpp"

namespace avspeech {

namespace asio = boost::asio;
using asio::ip::tcp;

namespace {

bool out_of_descriptors(const boost::system::error_code& ec) {
  return ec == asio::error::no_descriptors || ec.value() == ENFILE || ec == asio::error::no_buffer_space ||
         ec == asio::error::no_memory;
}

int open_reserve() { return ::open("/dev/null", O_RDONLY | O_CLOEXEC); }

}  // namespace

TcpServer::TcpServer(asio::io_context& io, ConnectionRegistry& registry, Logger& log, SessionLimits session_limits,
                     bool batch_writes)
    : io_(io), registry_(registry), log_(log), session_limits_(session_limits), batch_(io),
      batch_writes_(batch_writes && batch_.enabled()), reserve_fd_(open_reserve()) {
  log_.info(batch_writes_ ? "fan-out: writes that start together go out in one io_uring submission"
                          : "fan-out: one system call per client write (" +
                                (batch_writes ? batch_.disabled_because() : std::string("--send-batch off")) + ")");
}

TcpServer::~TcpServer() {
  if (reserve_fd_ >= 0) ::close(reserve_fd_);
}

tcp::endpoint TcpServer::listen(const HostPort& address) {
  auto acceptor = open_listening(io_, address, "listen", "give each its own listen port", true);
  const tcp::endpoint bound = acceptor->local_endpoint();
  acceptors_.push_back(std::move(acceptor));
  accept(*acceptors_.back());
  return bound;
}

bool TcpServer::all_loopback() const { return avspeech::all_loopback(acceptors_); }

void TcpServer::accept(tcp::acceptor& acceptor) {
  acceptor.async_accept([this, &acceptor](boost::system::error_code ec, tcp::socket socket) {
    if (stopped_ || ec == asio::error::operation_aborted) return;
    if (ec) return on_accept_error(acceptor, ec);
    on_accepted(std::move(socket));
    accept(acceptor);
  });
}

void TcpServer::on_accepted(tcp::socket socket) {
  auto session = std::make_shared<TcpSession>(std::move(socket), registry_.next_id(), registry_, log_,
                                              session_limits_, batch_writes_ ? &batch_ : nullptr);
  if (!registry_.add(session)) return session->close();  // not registered: its disconnect is ignored
  session->start();
}

void TcpServer::on_accept_error(tcp::acceptor& acceptor, const boost::system::error_code& ec) {
  if (out_of_descriptors(ec)) {
    // Free one for the waiting client at the expense of the oldest that has not said hello;
    // failing that, take the waiting connection with the reserve and close it: its client
    // hears "no" at once, and the backlog does not keep the listener readable (a busy loop).
    if (!registry_.free_one() && reserve_fd_ >= 0) {
      ::close(reserve_fd_);
      const int fd = ::accept4(acceptor.native_handle(), nullptr, nullptr, SOCK_CLOEXEC);
      if (fd >= 0) ::close(fd);
      reserve_fd_ = open_reserve();
    }
  }
  log_.peer("accept", LogLevel::warning,
            "accept: " + ec.message() + "; accepting again in " +
                std::to_string(registry_.limits().accept_backoff.count()) + " ms");
  auto timer = std::make_shared<asio::steady_timer>(io_, registry_.limits().accept_backoff);
  timer->async_wait([this, timer, &acceptor](boost::system::error_code wait_ec) {
    if (!wait_ec && !stopped_) accept(acceptor);
  });
}

void TcpServer::stop() {
  stopped_ = true;
  for (auto& a : acceptors_) {
    boost::system::error_code ignored;
    a->close(ignored);
  }
}

}  // namespace avspeech
