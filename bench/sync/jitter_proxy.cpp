// avspeech_jitter_proxy: a TCP proxy that holds every chunk of bytes, in each direction,
// for a random 0..max delay before passing it on, as a busy network would. Order is kept
// (TCP is a stream): a chunk never overtakes the one before it, so a chunk that draws a
// shorter delay than its predecessor waits for it.
//
// The sync benchmark puts a display behind it to measure how the clock estimate copes with
// asymmetric, varying network delay.
//
//   avspeech_jitter_proxy --to 127.0.0.1:5710 [--listen 127.0.0.1:0] [--port-file F]
//                         [--max-delay-ms 20] [--seed N]
#include <array>
#include <chrono>
#include <cstdio>
#include <deque>
#include <fstream>
#include <iostream>
#include <memory>
#include <random>
#include <vector>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>
#include <boost/program_options.hpp>

#include "common/host_port.hpp"
#include "common/options_file.hpp"

namespace {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;

struct ProxyOptions {
  std::string listen = "127.0.0.1:0";
  std::string to;
  std::string port_file;
  double max_delay_ms = 20;
  unsigned seed = 0;
};

// Delays drawn for every chunk of every connection; one generator, one network thread.
class DelaySource {
 public:
  DelaySource(double max_delay_ms, unsigned seed)
      : random_(seed ? seed : std::random_device{}()), delay_us_(0, static_cast<int>(max_delay_ms * 1000)) {}
  Clock::duration next() { return std::chrono::microseconds(delay_us_(random_)); }

 private:
  std::mt19937 random_;
  std::uniform_int_distribution<int> delay_us_;
};

// One direction of one connection: reads from `from`, holds each chunk until its release
// time, writes it to `to`. Closes both sockets' direction when either side ends.
class Pipe : public std::enable_shared_from_this<Pipe> {
 public:
  Pipe(tcp::socket& from, tcp::socket& to, DelaySource& delays, std::shared_ptr<void> keep_alive)
      : from_(from), to_(to), timer_(from.get_executor()), delays_(delays), keep_alive_(std::move(keep_alive)) {}

  void start() { read(); }

 private:
  struct Held {
    Clock::time_point release;
    std::vector<char> bytes;
  };

  void read() {
    from_.async_read_some(asio::buffer(buffer_), [self = shared_from_this()](boost::system::error_code ec, std::size_t n) {
      if (ec) return self->finish();
      // Never before the previous chunk: the stream's order is kept.
      Clock::time_point release = Clock::now() + self->delays_.next();
      if (!self->held_.empty() && release < self->held_.back().release) release = self->held_.back().release;
      self->held_.push_back({release, std::vector<char>(self->buffer_.begin(), self->buffer_.begin() + static_cast<long>(n))});
      if (self->held_.size() == 1 && !self->writing_) self->wait_for_head();
      self->read();
    });
  }

  void wait_for_head() {
    timer_.expires_at(held_.front().release);
    timer_.async_wait([self = shared_from_this()](boost::system::error_code ec) {
      if (ec) return;
      self->writing_ = true;
      asio::async_write(self->to_, asio::buffer(self->held_.front().bytes),
                        [self](boost::system::error_code write_ec, std::size_t) {
                          self->writing_ = false;
                          if (write_ec) return self->close_all();
                          self->held_.pop_front();
                          if (!self->held_.empty()) return self->wait_for_head();
                          if (self->ended_) self->shutdown_send();
                        });
    });
  }

  // The reading side ended: pass the end on once everything held has been written.
  void finish() {
    ended_ = true;
    if (held_.empty() && !writing_) shutdown_send();
  }
  void shutdown_send() {
    boost::system::error_code ignored;
    to_.shutdown(tcp::socket::shutdown_send, ignored);
  }
  void close_all() {
    boost::system::error_code ignored;
    from_.close(ignored);
    to_.close(ignored);
  }

  tcp::socket& from_;
  tcp::socket& to_;
  asio::steady_timer timer_;
  DelaySource& delays_;
  std::shared_ptr<void> keep_alive_;  // the connection owning both sockets
  std::array<char, 16384> buffer_{};
  std::deque<Held> held_;
  bool writing_ = false, ended_ = false;
};

// A client connection and its upstream connection; alive while either pipe runs.
struct Connection {
  explicit Connection(asio::io_context& io) : client(io), upstream(io) {}
  tcp::socket client, upstream;
};

void connect_and_pipe(asio::io_context& io, tcp::socket client, const tcp::resolver::results_type& target,
                      DelaySource& delays) {
  auto connection = std::make_shared<Connection>(io);
  connection->client = std::move(client);
  connection->client.set_option(tcp::no_delay(true));
  asio::async_connect(connection->upstream, target,
                      [connection, &delays](boost::system::error_code ec, const tcp::endpoint&) {
                        if (ec) {
                          std::cerr << "avspeech_jitter_proxy: cannot reach the server: " << ec.message() << "\n";
                          return;  // the client socket closes with the connection
                        }
                        connection->upstream.set_option(tcp::no_delay(true));
                        std::make_shared<Pipe>(connection->client, connection->upstream, delays, connection)->start();
                        std::make_shared<Pipe>(connection->upstream, connection->client, delays, connection)->start();
                      });
}

void accept(asio::io_context& io, tcp::acceptor& acceptor, const tcp::resolver::results_type& target,
            DelaySource& delays) {
  acceptor.async_accept([&io, &acceptor, &target, &delays](boost::system::error_code ec, tcp::socket socket) {
    if (ec) return;
    connect_and_pipe(io, std::move(socket), target, delays);
    accept(io, acceptor, target, delays);
  });
}

bool parse(int argc, char** argv, ProxyOptions& o, int& status) {
  namespace po = boost::program_options;
  po::options_description d("avspeech_jitter_proxy options");
  d.add_options()("help,h", "show this help")
      ("to", po::value(&o.to)->required(), "HOST:PORT to forward to")
      ("listen", po::value(&o.listen)->default_value(o.listen), "HOST:PORT to listen on (port 0: any free port)")
      ("port-file", po::value(&o.port_file), "write the bound port to this file")
      ("max-delay-ms", po::value(&o.max_delay_ms)->default_value(o.max_delay_ms), "each chunk waits 0..this")
      ("seed", po::value(&o.seed)->default_value(0), "random seed (0 = random)");
  try {
    po::variables_map vm;
    if (!avspeech::read_options(argc, argv, d, vm, "")) {
      std::cout << d << "\n";
      status = 0;
      return false;
    }
    if (o.max_delay_ms < 0) throw po::error("--max-delay-ms must not be negative");
  } catch (const po::error& e) {
    std::cerr << "avspeech_jitter_proxy: " << e.what() << "\n" << d << "\n";
    status = 2;
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  ProxyOptions options;
  int status = 0;
  if (!parse(argc, argv, options, status)) return status;
  try {
    asio::io_context io;
    const auto listen = avspeech::parse_host_port(options.listen);
    const auto to = avspeech::parse_host_port(options.to);
    tcp::resolver resolver(io);
    const auto target = resolver.resolve(to.host, std::to_string(to.port));
    tcp::acceptor acceptor(io, tcp::endpoint(asio::ip::make_address(listen.host.empty() ? "0.0.0.0" : listen.host),
                                             listen.port));
    if (!options.port_file.empty()) {
      const std::string partial = options.port_file + ".partial";
      std::ofstream(partial) << acceptor.local_endpoint().port() << "\n";
      std::rename(partial.c_str(), options.port_file.c_str());
    }
    std::cerr << "avspeech_jitter_proxy: " << acceptor.local_endpoint() << " -> " << to.text() << ", each chunk held 0-"
              << options.max_delay_ms << " ms\n";
    DelaySource delays(options.max_delay_ms, options.seed);
    accept(io, acceptor, target, delays);
    asio::signal_set signals(io, SIGINT, SIGTERM);
    signals.async_wait([&](boost::system::error_code, int) { io.stop(); });
    io.run();
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "avspeech_jitter_proxy: " << e.what() << "\n";
    return 1;
  }
}
