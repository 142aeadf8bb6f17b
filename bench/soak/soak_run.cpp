#include "bench/soak/soak_run.hpp"

#include <filesystem>
#include <iostream>
#include <stdexcept>

#include <boost/asio/co_spawn.hpp>
#include <boost/asio/redirect_error.hpp>
#include <boost/asio/use_awaitable.hpp>

#include "bench/many_displays/process_stats.hpp"
#include "common/time.hpp"

namespace avspeech::soak {

namespace asio = boost::asio;
using asio::ip::tcp;
using std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {

asio::awaitable<void> sleep_for(asio::io_context& io, steady_clock::duration d) {
  asio::steady_timer timer(io, d);
  boost::system::error_code ignored;
  co_await timer.async_wait(asio::redirect_error(asio::use_awaitable, ignored));
}

std::size_t open_descriptors(pid_t pid) {
  std::error_code ec;
  const std::filesystem::directory_iterator fds("/proc/" + std::to_string(pid) + "/fd", ec);
  return ec ? 0 : static_cast<std::size_t>(std::distance(fds, std::filesystem::directory_iterator{}));
}

}  // namespace

Soak::Soak(asio::io_context& io, SoakOptions options, std::vector<std::string> texts,
           many_displays::DaemonProcess& daemon)
    : io_(io), options_(std::move(options)), texts_(std::move(texts)), daemon_(daemon), control_(io, "soak-token"),
      read_buffer_(256 * 1024) {}

void Soak::close() {
  closed_ = true;
  if (hostile_) hostile_->stop();
  control_.close();
  for (auto& d : displays_) d->close();
  for (auto& v : visitors_) v.display->close();
}

asio::awaitable<void> Soak::speak_forever() {
  v1::Envelope subscribe;
  subscribe.mutable_request()->set_id(1);
  subscribe.mutable_request()->mutable_subscribe()->set_words(true);
  co_await control_.send(subscribe);
  std::uint64_t id = 1;
  while (!closed_) {
    v1::Envelope speak;
    speak.mutable_request()->set_id(++id);
    speak.mutable_request()->mutable_speak()->set_text(texts_[utterances_ % texts_.size()]);
    co_await control_.send(speak);
    std::uint64_t utterance = 0;
    for (;;) {
      const v1::Envelope m = co_await control_.receive(steady_clock::now() + 60s);
      if (m.has_error() && m.error().request_id() == id) throw std::runtime_error("Speak refused: " + m.error().message());
      if (m.has_result() && m.result().request_id() == id) utterance = m.result().speak().utterance();
      if (!m.has_utterance_event() || m.utterance_event().utterance() != utterance || utterance == 0) continue;
      const auto kind = m.utterance_event().kind();
      if (kind == v1::UtteranceEvent::FINISHED || kind == v1::UtteranceEvent::CANCELLED ||
          kind == v1::UtteranceEvent::FAILED)
        break;
    }
    ++utterances_;
    co_await sleep_for(io_, 300ms);
  }
}

void Soak::reconnect_one() {
  const auto now = steady_clock::now();
  for (auto it = visitors_.begin(); it != visitors_.end();) {
    if (now >= it->leave && !it->display->failed()) it->display->close();
    // Closed a while ago: its handlers have all run.
    if (now >= it->leave + 5s) it = visitors_.erase(it);
    else ++it;
  }
  auto display = std::make_unique<many_displays::LightDisplay>(io_, server_, "soak-visitor-" + std::to_string(reconnections_),
                                                              std::span<char>(read_buffer_));
  display->start();
  visitors_.push_back({std::move(display), now + options_.reconnect_stay});
  ++reconnections_;
}

void Soak::sample(SoakFigures& f, double t_s, std::int64_t& last_cpu_ns, std::int64_t& last_wall_ns) {
  Sample s;
  s.t_s = t_s;
  if (const auto m = many_displays::memory_use(daemon_.pid())) s.rss_kb = m->rss_kb;
  s.descriptors = open_descriptors(daemon_.pid());
  const std::int64_t cpu = many_displays::cpu_time(daemon_.pid()).value_or(std::chrono::nanoseconds(0)).count();
  const std::int64_t wall = to_ns(local_now());
  if (last_wall_ns > 0) s.cpu_percent = 100.0 * static_cast<double>(cpu - last_cpu_ns) / static_cast<double>(wall - last_wall_ns);
  last_cpu_ns = cpu;
  last_wall_ns = wall;
  for (const auto& d : displays_)
    if (d->welcomed() && !d->failed()) ++s.displays_connected;
  f.samples.push_back(s);
  std::cerr << "t " << static_cast<int>(t_s) << " s: rss " << s.rss_kb << " KiB, " << s.descriptors
            << " descriptors, cpu " << s.cpu_percent << " %, " << s.displays_connected << " displays, "
            << utterances_ << " utterances, " << reconnections_ << " reconnections\n";
}

asio::awaitable<SoakFigures> Soak::run() {
  SoakFigures f;
  f.options = options_;
  const auto deadline = steady_clock::now() + 15s;
  while (!daemon_.port()) {
    if (!daemon_.running()) throw std::runtime_error("avspeechd " + daemon_.exit_reason());
    if (steady_clock::now() > deadline) throw std::runtime_error("avspeechd did not write its port within 15 s");
    co_await sleep_for(io_, 10ms);
  }
  server_ = tcp::endpoint(asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(*daemon_.port()));
  co_await control_.connect(server_, steady_clock::now() + 5s);
  for (int i = 0; i < options_.displays; ++i) {
    displays_.push_back(std::make_unique<many_displays::LightDisplay>(io_, server_, "soak-display-" + std::to_string(i),
                                                                     std::span<char>(read_buffer_)));
    displays_.back()->start();
    co_await sleep_for(io_, 2ms);
  }
  asio::co_spawn(io_, speak_forever(), [this](std::exception_ptr e) {
    if (e && !closed_) {
      try {
        std::rethrow_exception(e);
      } catch (const std::exception& x) {
        std::cerr << "the control client stopped: " << x.what() << "\n";
      }
    }
  });
  hostile_ = std::make_unique<HostileClients>(io_, server_, options_.hostile_rate);
  hostile_->start();

  const auto start = steady_clock::now();
  const auto end = start + options_.duration;
  auto next_sample = start, next_reconnect = start;
  std::int64_t last_cpu = 0, last_wall = 0;
  while (steady_clock::now() < end) {
    if (!daemon_.running()) throw std::runtime_error("avspeechd " + daemon_.exit_reason() + " during the soak");
    const auto now = steady_clock::now();
    if (now >= next_reconnect) {
      reconnect_one();
      next_reconnect += options_.reconnect_interval;
    }
    if (now >= next_sample) {
      sample(f, std::chrono::duration<double>(now - start).count(), last_cpu, last_wall);
      next_sample += options_.sample_interval;
    }
    co_await sleep_for(io_, std::min(next_sample, next_reconnect) - steady_clock::now());
  }
  sample(f, std::chrono::duration<double>(steady_clock::now() - start).count(), last_cpu, last_wall);
  f.utterances = utterances_;
  f.reconnections = reconnections_;
  for (const auto& d : displays_) {
    if (!d->failed()) continue;
    if (f.displays_lost++ == 0) f.first_loss = d->failure();
  }
  f.hostile = hostile_->counts();
  co_return f;
}

}  // namespace avspeech::soak
