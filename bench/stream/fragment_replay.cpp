#include "bench/stream/fragment_replay.hpp"

#include <fstream>
#include <stdexcept>

namespace avspeech::bench {
namespace {

std::string from_hex(const std::string& hex, const std::string& where) {
  if (hex.size() % 2 != 0) throw std::runtime_error(where + ": odd number of hex digits");
  std::string out;
  for (std::size_t i = 0; i < hex.size(); i += 2) out += static_cast<char>(std::stoi(hex.substr(i, 2), nullptr, 16));
  return out;
}

}  // namespace

std::vector<ScheduledFragment> read_schedule(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::vector<ScheduledFragment> out;
  int number = 0;
  for (std::string line; std::getline(in, line);) {
    ++number;
    if (line.empty() || line[0] == '#') continue;
    const auto tab = line.find('\t');
    const std::string where = path + ":" + std::to_string(number);
    if (tab == std::string::npos) throw std::runtime_error(where + ": no tab");
    out.push_back({std::stod(line.substr(0, tab)), from_hex(line.substr(tab + 1), where)});
  }
  return out;
}

FragmentReplay::FragmentReplay(std::shared_ptr<TextStream> stream, std::vector<ScheduledFragment> fragments)
    : stream_(std::move(stream)), fragments_(std::move(fragments)) {}

FragmentReplay::~FragmentReplay() { join(); }

void FragmentReplay::start() { thread_ = std::thread([this] { run(); }); }

void FragmentReplay::join() {
  if (thread_.joinable()) thread_.join();
}

void FragmentReplay::run() {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point opened = Clock::now();
  for (const ScheduledFragment& f : fragments_) {
    std::this_thread::sleep_until(opened + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(f.at_s)));
    for (;;) {
      const auto refusal = stream_->append(f.bytes);
      if (!refusal) {
        if (!first_fragment_at_) first_fragment_at_ = Clock::now();
        break;
      }
      if (refusal->kind != StreamRefusal::Kind::buffer_full) {
        failure_ = refusal->message;
        stream_->close();
        return;
      }
      ++refusals_;
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
  }
  stream_->close();
}

}  // namespace avspeech::bench
