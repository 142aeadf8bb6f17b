#include "bench/many_displays/run_benchmark.hpp"

#include <cstdlib>
#include <iostream>
#include <stdexcept>

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/util/delimited_message_util.h>

#include <boost/asio/redirect_error.hpp>
#include <boost/asio/use_awaitable.hpp>

#include "bench/support/clocks.hpp"
#include "bench/support/machine.hpp"
#include "common/clock_options.hpp"

namespace avspeech::many_displays {

namespace asio = boost::asio;
using asio::ip::tcp;
using std::chrono::steady_clock;

namespace {

double ns_to_ms(std::int64_t ns) { return static_cast<double>(ns) / 1e6; }
double ns_to_s(std::int64_t ns) { return static_cast<double>(ns) / 1e9; }

// Whether a captured segment carries a timeline chunk of `utterance`. A write from the server
// begins with a whole frame unless it finishes one a socket took only part of; such a
// segment does not parse and is passed over.
bool carries_timeline_of(std::string_view segment, UtteranceId utterance) {
  google::protobuf::io::CodedInputStream in(reinterpret_cast<const std::uint8_t*>(segment.data()),
                                            static_cast<int>(segment.size()));
  v1::Envelope message;
  bool clean_end = false;
  while (google::protobuf::util::ParseDelimitedFromCodedStream(&message, &in, &clean_end))
    if (message.has_timeline() && message.timeline().utterance() == utterance) return true;
  return false;
}

}  // namespace

Benchmark::Benchmark(asio::io_context& io, BenchOptions options, std::vector<std::string> texts, DaemonProcess& daemon)
    : io_(io), options_(std::move(options)), texts_(std::move(texts)), daemon_(daemon), control_(io),
      read_buffer_(256 * 1024) {}

void Benchmark::abort(const std::string& why) {
  if (abort_reason_.empty()) abort_reason_ = why;
  close();
}

void Benchmark::close() {
  control_.close();
  for (auto& d : displays_) d->close();
}

std::string Benchmark::explain(const std::string& what) {
  if (!abort_reason_.empty()) return abort_reason_;
  if (!daemon_.running()) return "avspeechd " + daemon_.exit_reason() + " during the run (" + what + ")";
  return what;
}

void Benchmark::check() {
  if (!abort_reason_.empty()) throw std::runtime_error(abort_reason_);
  if (!daemon_.running()) throw std::runtime_error("avspeechd " + daemon_.exit_reason());
}

asio::awaitable<void> Benchmark::sleep_until(steady_clock::time_point t) {
  asio::steady_timer timer(io_, t);
  boost::system::error_code ignored;
  co_await timer.async_wait(asio::redirect_error(asio::use_awaitable, ignored));
}

std::int64_t Benchmark::server_cpu_ns() {
  const auto t = cpu_time(daemon_.pid());
  if (!t) check();
  return t ? t->count() : 0;
}

asio::awaitable<Benchmark::Listeners> Benchmark::wait_for_daemon() {
  const auto deadline = steady_clock::now() + std::chrono::seconds(15);
  const auto loopback = [](int port) {
    return tcp::endpoint(asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port));
  };
  for (;;) {
    check();
    // The port file is written whole, with the web port in it when there is a web listener.
    if (const auto port = daemon_.port()) {
      if (options_.websocket_displays == 0) co_return Listeners{loopback(*port), {}};
      if (const auto web = daemon_.web_port()) co_return Listeners{loopback(*port), loopback(*web)};
      throw std::runtime_error("avspeechd has no web listener (--web-listen 127.0.0.1:0) for the WebSocket displays");
    }
    if (steady_clock::now() > deadline) throw std::runtime_error("avspeechd did not write its port within 15 s");
    co_await sleep_for(std::chrono::milliseconds(10));
  }
}

asio::awaitable<void> Benchmark::connect_displays(const Listeners& server) {
  const auto start = steady_clock::now();
  const std::span<char> buffer(read_buffer_);
  const int total = options_.displays + options_.websocket_displays;
  int websocket = 0;
  for (int i = 0; i < total; ++i) {
    // The WebSocket displays spread evenly among the TCP ones: the server sends a broadcast
    // to its displays in the order they connected.
    const bool on_websocket =
        static_cast<long>(i + 1) * options_.websocket_displays / total > static_cast<long>(websocket);
    if (on_websocket) {
      displays_.push_back(std::make_unique<LightDisplay>(
          io_, server.web, "ws-light-display-" + std::to_string(websocket), buffer, Transport::websocket));
      ++websocket;
    } else {
      displays_.push_back(std::make_unique<LightDisplay>(io_, server.tcp,
                                                         "light-display-" + std::to_string(i - websocket), buffer));
    }
    displays_.back()->start();
    if (i % 50 == 0) check();
    co_await sleep_until(start + options_.connect_spacing * (i + 1));
  }
}

asio::awaitable<void> Benchmark::wait_until_ready() {
  const auto deadline = steady_clock::now() + options_.ready_timeout;
  const auto burst = static_cast<std::size_t>(shipped_clock_options().burst_samples);
  for (;;) {
    check();
    int ready = 0, failed = 0;
    const LightDisplay* first_failure = nullptr;
    for (const auto& d : displays_) {
      if (d->failed()) {
        ++failed;
        if (!first_failure) first_failure = d.get();
      } else if (d->welcomed() && d->clock_samples() >= burst) {
        ++ready;
      }
    }
    if (failed > 0)
      throw std::runtime_error(std::to_string(failed) + " of " + std::to_string(displays_.size()) +
                               " displays could not connect (first: " + first_failure->failure() + ")");
    if (ready == static_cast<int>(displays_.size())) co_return;
    if (steady_clock::now() > deadline)
      throw std::runtime_error("only " + std::to_string(ready) + " of " + std::to_string(displays_.size()) +
                               " displays were welcomed with a clock estimate in time");
    co_await sleep_for(std::chrono::milliseconds(20));
  }
}

asio::awaitable<void> Benchmark::speak(std::size_t index, RunFigures& figures) {
  Spoken s;
  s.text = texts_[index % texts_.size()];
  const std::uint64_t request_id = index + 1;
  v1::Envelope request;
  request.mutable_request()->set_id(request_id);
  request.mutable_request()->mutable_speak()->set_text(s.text);
  const auto deadline = steady_clock::now() + options_.utterance_timeout;
  bool capturing = tap_ != nullptr;
  if (capturing) tap_->open();
  s.speak_sent_ns = to_ns(local_now());
  co_await control_.send(request);
  for (;;) {
    const v1::Envelope m = co_await control_.receive(deadline);
    check();
    // Closed as soon as every display has read the chunk (so the capture surely holds it),
    // checked as the control connection's messages come: the result, STARTED, ...
    if (capturing && s.id != 0 && every_tcp_display_has(s.id)) {
      take_capture(s);
      capturing = false;
    }
    if (m.has_error() && m.error().request_id() == request_id)
      throw std::runtime_error("Speak refused: " + m.error().message());
    if (m.has_result() && m.result().request_id() == request_id) s.id = m.result().speak().utterance();
    if (!m.has_utterance_event() || m.utterance_event().utterance() != s.id || s.id == 0) continue;
    const auto& e = m.utterance_event();
    if (e.kind() == v1::UtteranceEvent::STARTED) s.started_ns = e.server_time_ns();
    if (e.kind() == v1::UtteranceEvent::FINISHED) {
      s.finished_ns = e.server_time_ns();
      break;
    }
    if (e.kind() == v1::UtteranceEvent::CANCELLED || e.kind() == v1::UtteranceEvent::FAILED)
      throw std::runtime_error("utterance " + std::to_string(s.id) + " did not finish: " +
                               v1::UtteranceEvent::Kind_Name(e.kind()) + " " + e.message());
  }
  if (capturing) take_capture(s);
  spoken_.push_back(s);
  read_clocks(figures);
}

bool Benchmark::every_tcp_display_has(UtteranceId utterance) const {
  for (const auto& d : displays_)
    if (d->transport() == Transport::tcp && !d->failed() && !d->arrival(utterance)) return false;
  return true;
}

void Benchmark::take_capture(Spoken& s) {
  if (display_on_port_.empty())
    for (std::size_t i = 0; i < displays_.size(); ++i)
      if (displays_[i]->transport() == Transport::tcp) display_on_port_[displays_[i]->local_port()] = i;
  s.first_chunk_sent_ns.assign(displays_.size(), 0);
  tap_->close([&](std::int64_t stamp_ns, std::uint16_t to_port, std::string_view payload) {
    const auto display = display_on_port_.find(to_port);
    if (display == display_on_port_.end()) return;
    std::int64_t& sent = s.first_chunk_sent_ns[display->second];
    if (sent == 0 && carries_timeline_of(payload, s.id)) sent = stamp_ns;
  });
  tap_dropped_ += tap_->dropped();
}

TransportFigures& Benchmark::of(RunFigures& figures, Transport transport) {
  for (auto& t : figures.transports)
    if (t.transport == transport) return t;
  figures.transports.push_back({});
  figures.transports.back().transport = transport;
  return figures.transports.back();
}

void Benchmark::read_clocks(RunFigures& figures) const {
  for (const auto& d : displays_) {
    if (d->failed()) continue;
    const auto reading = d->clock_at(local_now());
    if (!reading) continue;
    TransportFigures& t = of(figures, d->transport());
    t.clock_error_us.push_back(static_cast<double>(reading->error_ns) / 1e3);
    t.clock_bound_us.push_back(static_cast<double>(reading->bound_ns) / 1e3);
    if (std::abs(reading->error_ns) <= reading->bound_ns) ++t.clock_within_bound;
  }
}

void Benchmark::gather_arrivals(RunFigures& figures) const {
  for (const Spoken& s : spoken_) {
    for (auto& t : figures.transports) {
      UtteranceFigures& u = t.utterances.emplace_back();
      u.id = s.id;
      u.text = s.text;
      u.audio_s = s.started_ns > 0 ? ns_to_s(s.finished_ns - s.started_ns) : 0;
    }
    for (std::size_t i = 0; i < displays_.size(); ++i) {
      const auto& d = displays_[i];
      UtteranceFigures& u = of(figures, d->transport()).utterances.back();
      if (d->transport() == Transport::tcp && !s.first_chunk_sent_ns.empty()) {
        const std::int64_t sent = s.first_chunk_sent_ns[i];
        if (sent != 0) u.from_speak_sent_ms.push_back(ns_to_ms(sent - s.speak_sent_ns));
        else ++u.unseen;
      }
      const TimelineArrival* a = d->arrival(s.id);
      if (!a) {
        ++u.missing;
        continue;
      }
      if (!a->complete) ++u.incomplete;
      u.from_speak_ms.push_back(ns_to_ms(a->first_chunk_kernel_ns - s.speak_sent_ns));
      u.from_speak_read_ms.push_back(ns_to_ms(a->first_chunk_read_ns - s.speak_sent_ns));
      // (The displays run on the server's machine, so their local clock reads server time.)
      if (s.started_ns > 0) u.from_started_ms.push_back(ns_to_ms(a->first_chunk_kernel_ns - s.started_ns));
    }
  }
  for (const auto& d : displays_) {
    if (!d->failed()) continue;
    TransportFigures& t = of(figures, d->transport());
    if (t.displays_lost++ == 0) t.first_loss = d->failure();
  }
}

asio::awaitable<RunFigures> Benchmark::run() {
  RunFigures f;
  f.options = options_;
  f.machine = bench::describe_machine();
  // Every transport's figures, even one whose displays all failed: TCP first.
  of(f, Transport::tcp).displays = options_.displays;
  if (options_.websocket_displays > 0) of(f, Transport::websocket).displays = options_.websocket_displays;
  const Listeners server = co_await wait_for_daemon();
  if (options_.packet_tap) {
    try {
      tap_ = std::make_unique<PacketTap>(server.tcp.port());
      f.packet_tap = "on";
    } catch (const std::exception& e) {
      f.packet_tap = e.what();
      std::cerr << e.what() << "; measuring with the displays' receive stamps only\n";
    }
  }
  co_await control_.connect(server.tcp, steady_clock::now() + std::chrono::seconds(5));
  co_await sleep_for(std::chrono::milliseconds(200));  // the daemon's start-up settles
  if (const auto m = memory_use(daemon_.pid())) f.server_rss_before_displays_kb = m->rss_kb;

  std::cerr << "connecting " << options_.displays << " displays to 127.0.0.1:" << server.tcp.port();
  if (options_.websocket_displays > 0)
    std::cerr << " and " << options_.websocket_displays << " to ws://127.0.0.1:" << server.web.port() << "/ws";
  std::cerr << "\n";
  const std::int64_t connect_wall0 = to_ns(local_now()), connect_cpu0 = server_cpu_ns();
  co_await connect_displays(server);
  co_await wait_until_ready();
  f.displays_ready = static_cast<int>(displays_.size());
  f.connect_s = ns_to_s(to_ns(local_now()) - connect_wall0);
  f.server_cpu_connect_s = ns_to_s(server_cpu_ns() - connect_cpu0);
  co_await sleep_for(options_.settle);
  if (const auto m = memory_use(daemon_.pid())) f.server_rss_with_displays_kb = m->rss_kb;

  std::cerr << "all ready after " << f.connect_s << " s; speaking " << options_.utterances << " utterances\n";
  const std::int64_t wall0 = to_ns(local_now()), cpu0 = server_cpu_ns(), own0 = bench::process_cpu_ns();
  for (int i = 0; i < options_.utterances; ++i) {
    co_await speak(static_cast<std::size_t>(i), f);
    std::cerr << "  utterance " << spoken_.back().id << " done\n";
    if (i + 1 < options_.utterances) co_await sleep_for(options_.gap);
  }
  f.speaking_s = ns_to_s(to_ns(local_now()) - wall0);
  f.server_cpu_speaking_s = ns_to_s(server_cpu_ns() - cpu0);
  f.own_cpu_speaking_s = ns_to_s(bench::process_cpu_ns() - own0);
  co_await sleep_for(options_.gap);
  check();
  read_clocks(f);  // and once more at the end
  if (const auto m = memory_use(daemon_.pid())) f.server_memory_end = *m;
  gather_arrivals(f);
  f.packet_tap_dropped = tap_dropped_;
  f.load_average_after = bench::load_average();
  close();
  co_return f;
}

}  // namespace avspeech::many_displays
