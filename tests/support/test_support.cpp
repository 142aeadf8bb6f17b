#include "tests/support/test_support.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <unistd.h>

#include <google/protobuf/util/json_util.h>

#include "avspeech/v1/timeline.pb.h"

namespace avspeech::test {
namespace {

class Collector final : public UtteranceConsumer {
 public:
  explicit Collector(Rendered& out) : out_(out) {}
  void on_started(UtteranceId id, int sample_rate, const VoiceInfo&) override {
    out_.id = id;
    out_.sample_rate = sample_rate;
    out_.timeline = UtteranceTimeline(id, sample_rate);
  }
  void on_timeline(UtteranceId, const TimelineChunk& chunk) override {
    out_.chunks.push_back(chunk);
    try {
      out_.timeline.append(chunk);
    } catch (const std::exception& e) {
      out_.timeline_error = e.what();  // never throw into eSpeak NG's C callback
    }
  }
  bool on_audio(UtteranceId, std::span<const std::int16_t> samples, const std::atomic<bool>&) override {
    const auto end = static_cast<SampleIndex>(out_.samples.size() + samples.size());
    if (end > out_.timeline.covered_end()) out_.timeline_before_audio = false;
    out_.samples.insert(out_.samples.end(), samples.begin(), samples.end());
    return true;
  }
  void on_finished(UtteranceId, const SynthesisOutcome& outcome) override {
    out_.outcome = outcome;
    done_.set_value();
  }
  std::future<void> done() { return done_.get_future(); }

 private:
  Rendered& out_;
  std::promise<void> done_;
};

}  // namespace

void skip_test(const std::string& why) {
  std::printf("SKIPPED: %s\n", why.c_str());
  std::fflush(stdout);
  std::_Exit(4);
}

std::vector<std::string> lines_with(const std::string& text, const std::string& needle) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (line.find(needle) != std::string::npos) out.push_back(line);
  return out;
}

std::vector<std::string> words_rendered(const std::string& cli, const std::string& text) {
  const std::string timeline_file =
      std::filesystem::temp_directory_path() / ("avspeech-words-" + std::to_string(getpid()) + ".json");
  std::string quoted = "'";
  for (const char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  quoted += "'";
  const int status = std::system((cli + " render " + quoted + " --timeline " + timeline_file + " >/dev/null 2>&1").c_str());
  std::ifstream in(timeline_file);
  std::stringstream json;
  json << in.rdbuf();
  std::filesystem::remove(timeline_file);
  v1::TimelineChunk timeline;
  if (status != 0 || !google::protobuf::util::JsonStringToMessage(json.str(), &timeline).ok())
    throw std::runtime_error("avspeech render could not say \"" + text + "\"");
  std::vector<std::string> words;
  for (const auto& w : timeline.words()) words.push_back(w.text());
  return words;
}

bool wait_until(const std::function<bool()>& condition, std::chrono::milliseconds limit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < deadline) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return condition();
}

const VisemeMapping& shipped_mapping() {
  static const VisemeMapping mapping =
      VisemeMapping::load(std::string(AVSPEECH_SOURCE_DATA_DIR) + "/visemes/espeak-ipa.json");
  return mapping;
}

const animation::FaceModel& shipped_face() {
  static const animation::FaceModel face = animation::FaceModel::load_default(AVSPEECH_SOURCE_DATA_DIR);
  return face;
}

SpeechEngine& shared_engine() {
  static SpeechEngine engine(shipped_mapping(), SpeechEngine::Options{});
  return engine;
}

Rendered render(SpeechEngine& engine, SpeechRequest request) {
  Rendered out;
  auto collector = std::make_shared<Collector>(out);
  auto done = collector->done();
  engine.submit(std::move(request), collector);
  done.wait();
  return out;
}

Rendered render(SpeechRequest request) { return render(shared_engine(), std::move(request)); }

Rendered render(const std::string& text) {
  SpeechRequest r;
  r.text = text;
  return render(std::move(r));
}

}  // namespace avspeech::test
