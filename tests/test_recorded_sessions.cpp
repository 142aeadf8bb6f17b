// The display engine through its C interface (client/engine/avspeech_engine.h, as every
// display uses it) against the recorded sessions (tests/sessions/*.jsonl: what a display
// received from a real avspeechd, and what the server's virtual DAC played when), fed the
// messages as the display received them, in the protocol's JSON; checked as
// tests/sessions/check_sessions.py checks them from Python and the browser's check from
// WebAssembly:
// 1. the stream as recorded: the server promises that an utterance's first chunk after a
//    welcome begins at 0 and each later one where the last ended, so by the rules
//    (docs/protocol.md section 7.1) the first is started, every other extended;
// 2. the sound: every 50 ms through what was played while the display was connected, the
//    model, fed what had arrived by then, hears the utterance that played at the position
//    that played, within the sync target (1 ms), with its timeline known that far;
// 3. the edits of tests/sessions/edits.json (a replayed chunk, a missed one, an overlap, a
//    whole timeline again...), with the outcome of every chunk as the rules state it.
// ctest-labels: unit
// ctest-link: avspeech_engine;avspeech_common
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <variant>
#include <vector>

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include <nlohmann/json.hpp>

#include "avspeech/v1/protocol.pb.h"
#include "client/engine/avspeech_engine.h"
#include "common/timeline.hpp"

using namespace avspeech;
namespace fs = std::filesystem;
using google::protobuf::Struct;
using google::protobuf::Value;

namespace {

const fs::path kSessions = fs::path(AVSPEECH_SOURCE_DATA_DIR).parent_path() / "tests" / "sessions";

Struct parse_struct(const std::string& json) {
  Struct s;
  const auto status = google::protobuf::util::JsonStringToMessage(json, &s);
  if (!status.ok()) throw std::runtime_error("not JSON: " + json.substr(0, 80));
  return s;
}

std::string to_json(const google::protobuf::Message& m) {
  std::string out;
  (void)google::protobuf::util::MessageToJsonString(m, &out);
  return out;
}

struct Received {
  std::int64_t at_ns = 0;
  std::optional<v1::Envelope> message;  // none: the connection closed
};

struct Truth {
  double start_ns = 0, latency_ns = 0, frames_per_second = 0;
  struct Run {
    double device_frame = 0, frames = 0, position = 0;
    UtteranceId utterance = 0;
  };
  std::vector<Run> runs;
};

struct Session {
  std::string name;
  std::vector<Received> stream;
  std::vector<Truth> truths;
};

Session load(const fs::path& path) {
  std::ifstream in(path);
  std::string line;
  Session s;
  bool header = true;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const Struct row = parse_struct(line);
    const auto& f = row.fields();
    if (header) {
      s.name = f.at("session").string_value();
      header = false;
    } else if (f.count("truth")) {
      Truth t;
      const auto& h = f.at("truth").struct_value().fields();
      t.start_ns = h.at("start_ns").number_value();
      t.latency_ns = h.at("latency_ns").number_value();
      t.frames_per_second = h.at("frames_per_second").number_value();
      for (const Value& r : f.at("runs").list_value().values()) {
        const auto& rf = r.struct_value().fields();
        t.runs.push_back({rf.at("device_frame").number_value(), rf.at("frames").number_value(),
                          rf.at("position").number_value(), static_cast<UtteranceId>(rf.at("utterance").number_value())});
      }
      s.truths.push_back(std::move(t));
    } else if (f.count("envelope")) {
      v1::Envelope e;
      REQUIRE(google::protobuf::util::JsonStringToMessage(to_json(f.at("envelope")), &e).ok());
      s.stream.push_back({std::stoll(f.at("receivedNs").string_value()), std::move(e)});
    } else if (f.count("connection") && f.at("connection").string_value() == "closed") {
      s.stream.push_back({std::stoll(f.at("receivedNs").string_value()), std::nullopt});
    }
  }
  return s;
}

// One engine, as a display holds it.
class Engine {
 public:
  Engine() : e_(avs_engine_create("{}")) { REQUIRE(std::string(avs_engine_error(e_)) == ""); }
  ~Engine() { avs_engine_destroy(e_); }
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;
  avs_engine* get() const { return e_; }

  // One message as received; the timeline outcome, if it was a timeline chunk.
  std::string receive(const google::protobuf::Message& m, std::int64_t at) {
    const std::string json = to_json(m);
    avs_engine_receive(e_, json.data(), json.size(), at);
    return avs_engine_last_chunk_outcome(e_);
  }
  std::string add(const v1::TimelineChunk& chunk) {
    v1::Envelope e;
    *e.mutable_timeline() = chunk;
    return receive(e, 0);
  }
  nlohmann::json heard_at(std::int64_t server_ns) {
    return nlohmann::json::parse(avs_engine_view_at_server_json(e_, server_ns));
  }
  nlohmann::json timeline(UtteranceId utterance) {
    return nlohmann::json::parse(avs_engine_timeline_json(e_, utterance));
  }

 private:
  avs_engine* e_;
};

// One received message into the engine, as a display's link hands it; the timeline outcome.
std::optional<std::string> feed(Engine& engine, const Received& r) {
  if (!r.message) {
    avs_engine_disconnected(engine.get(), r.at_ns);
    return std::nullopt;
  }
  const std::string outcome = engine.receive(*r.message, r.at_ns);
  if (r.message->has_timeline()) return outcome;
  return std::nullopt;
}

// Each utterance's chunks within one connection, keyed by (welcomes so far, utterance).
std::map<std::pair<int, UtteranceId>, std::vector<v1::TimelineChunk>> utterance_chunks(const Session& s) {
  std::map<std::pair<int, UtteranceId>, std::vector<v1::TimelineChunk>> out;
  int welcomes = 0;
  for (const Received& r : s.stream) {
    if (!r.message) continue;
    if (r.message->has_welcome()) ++welcomes;
    if (r.message->has_timeline()) out[{welcomes, r.message->timeline().utterance()}].push_back(r.message->timeline());
  }
  return out;
}

v1::TimelineChunk merged(const std::vector<v1::TimelineChunk>& chunks, std::size_t from, std::size_t to) {
  v1::TimelineChunk out = chunks.at(from);
  for (std::size_t i = from + 1; i <= to; ++i) out.MergeFrom(chunks.at(i));  // repeated fields append
  out.set_begin(chunks.at(from).begin());
  return out;
}

// The chunks an edits.json token stands for, with their recorded index (none: a made one).
std::vector<std::pair<std::optional<std::size_t>, v1::TimelineChunk>> expand(const std::string& token,
                                                                            const std::vector<v1::TimelineChunk>& chunks,
                                                                            bool not_final) {
  std::vector<std::pair<std::optional<std::size_t>, v1::TimelineChunk>> out;
  if (token == "whole") {
    out.push_back({std::nullopt, merged(chunks, 0, chunks.size() - 1)});
  } else if (token == "empty final") {
    v1::TimelineChunk last;
    last.set_utterance(chunks[0].utterance());
    last.set_sample_rate(chunks[0].sample_rate());
    last.set_begin(chunks.back().end());
    last.set_end(chunks.back().end());
    last.set_final(true);
    out.push_back({std::nullopt, last});
  } else if (const auto plus = token.find('+'); plus != std::string::npos) {
    out.push_back({std::nullopt, merged(chunks, std::stoul(token.substr(0, plus)), std::stoul(token.substr(plus + 1)))});
  } else {
    const std::size_t first = std::stoul(token);
    const std::size_t last = token.back() == '-' ? chunks.size() - 1 : first;
    for (std::size_t i = first; i <= last; ++i) {
      v1::TimelineChunk c = chunks.at(i);
      if (not_final) c.set_final(false);
      out.push_back({i, c});
    }
  }
  return out;
}

// What the engine knows of a timeline: its end, whether it is finished, its phonemes and visemes.
nlohmann::json state_of(nlohmann::json timeline) {
  if (!timeline.is_null()) timeline.erase("words");
  return timeline;
}

std::vector<fs::path> session_files() {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(kSessions))
    if (e.path().extension() == ".jsonl") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

TEST_CASE("the display engine follows the recorded sessions as the rules and the sound say") {
  const Struct edits = parse_struct([] {
    std::ifstream in(kSessions / "edits.json");
    return std::string(std::istreambuf_iterator<char>(in), {});
  }());
  const double tolerance_ms = edits.fields().at("tolerance_ms").number_value();
  const auto files = session_files();
  REQUIRE(files.size() >= 4);
  for (const fs::path& file : files) {
    const Session s = load(file);
    INFO("session " << s.name);

    // 1. The stream as recorded.
    {
      Engine model;
      avs_engine_connected(model.get(), 0);
      std::map<UtteranceId, std::int64_t> known;  // the promised next begin, since the welcome
      int chunks = 0;
      for (const Received& r : s.stream) {
        if (r.message && r.message->has_welcome()) known.clear();
        const auto outcome = feed(model, r);
        if (!outcome) continue;
        ++chunks;
        const auto& c = r.message->timeline();
        INFO("utterance " << c.utterance() << " [" << c.begin() << ", " << c.end() << ")");
        const auto it = known.find(c.utterance());
        CHECK(c.begin() == (it == known.end() ? 0 : it->second));
        CHECK(*outcome == (it == known.end() ? "started" : "extended"));
        known[c.utterance()] = c.end();
      }
      CHECK(chunks > 0);
    }

    // 2. The sound.
    {
      std::vector<std::pair<std::int64_t, std::int64_t>> connected;
      constexpr std::int64_t kNotConnected = -1;
      std::int64_t since = kNotConnected;  // when the display was welcomed
      for (const Received& r : s.stream) {
        if (!r.message && since != kNotConnected) {
          connected.push_back({since, r.at_ns});
          since = kNotConnected;
        }
        if (r.message && r.message->has_welcome()) since = r.at_ns;
      }
      if (since != kNotConnected) connected.push_back({since, std::numeric_limits<std::int64_t>::max()});
      struct Instant {
        std::int64_t t;
        UtteranceId utterance;
        double position;
      };
      std::vector<Instant> instants;
      for (const Truth& truth : s.truths) {
        const double origin = truth.start_ns + truth.latency_ns;
        for (const auto& run : truth.runs) {
          if (run.utterance == 0) continue;
          const double begin = origin + run.device_frame * 1e9 / truth.frames_per_second;
          const double end = origin + (run.device_frame + run.frames) * 1e9 / truth.frames_per_second;
          for (double t = begin + 2e6; t < end - 2e6; t += 50e6) {
            const auto at = static_cast<std::int64_t>(t);
            if (std::none_of(connected.begin(), connected.end(), [&](auto span) { return span.first < at && at < span.second; }))
              continue;
            const double frame = (static_cast<double>(at) - origin) * truth.frames_per_second / 1e9;
            instants.push_back({at, run.utterance, run.position + frame - run.device_frame});
          }
        }
      }
      std::sort(instants.begin(), instants.end(), [](const Instant& a, const Instant& b) { return a.t < b.t; });
      REQUIRE(!instants.empty());
      Engine model;
      avs_engine_connected(model.get(), 0);
      std::size_t next = 0;
      int wrong = 0;
      double worst = 0;
      for (const Instant& i : instants) {
        while (next < s.stream.size() && s.stream[next].at_ns <= i.t) feed(model, s.stream[next++]);
        const nlohmann::json v = model.heard_at(i.t);
        const UtteranceId utterance = v["utterance"];
        const double position = v["position"];
        const nlohmann::json t = model.timeline(utterance);
        const int rate = t.is_null() ? 22050 : t["sample_rate"].get<int>();
        const double off = std::abs(position - i.position);
        const bool known = !t.is_null() && (t["finished"] == true || t["covered_end"].get<double>() > i.position);
        const bool right = utterance == i.utterance && v["state"] == "PLAYBACK_PLAYING" &&
                           off <= tolerance_ms * rate / 1000 && known;
        if (utterance == i.utterance) worst = std::max(worst, off);
        if (!right && ++wrong <= 5)
          UNSCOPED_INFO("at " << i.t << ": heard utterance " << utterance << " at " << position
                              << ", played " << i.utterance << " at " << i.position << (known ? "" : " (timeline missing)"));
      }
      UNSCOPED_INFO(s.name << ": " << instants.size() << " instants, worst " << worst << " samples");
      CHECK(wrong == 0);
    }

    // 3. The edits.
    for (const auto& [key, recorded] : utterance_chunks(s)) {
      // A queued utterance's joining chunk is empty: the edits are about chunks with items.
      std::vector<v1::TimelineChunk> chunks;
      std::copy_if(recorded.begin(), recorded.end(), std::back_inserter(chunks),
                   [](const v1::TimelineChunk& c) { return c.end() > c.begin() || c.final(); });
      if (chunks.size() < 3 || chunks[0].begin() != 0) continue;
      Engine plain;
      for (const auto& c : chunks) plain.add(c);
      const auto expected_end = state_of(plain.timeline(key.second));
      for (const Value& edit_value : edits.fields().at("edits").list_value().values()) {
        const auto& edit = edit_value.struct_value().fields();
        INFO("utterance " << key.second << " (" << chunks.size() << " chunks): " << edit.at("name").string_value());
        Engine model;
        for (const Value& step_value : edit.at("feed").list_value().values()) {
          const auto& step = step_value.list_value().values();
          const std::string token = step[0].string_value(), outcome = step[1].string_value();
          const bool not_final = step.size() > 2 && step[2].string_value() == "not final";
          for (const auto& [index, chunk] : expand(token, chunks, not_final)) {
            const std::string want = outcome != "recorded" ? outcome : index == 0u ? "started" : "extended";
            INFO(token << " [" << chunk.begin() << ", " << chunk.end() << ")");
            CHECK(model.add(chunk) == want);
          }
        }
        auto want_end = expected_end;
        const std::string end_rule = edit.count("end") ? edit.at("end").string_value() : "";
        if (end_rule == "none") want_end = nullptr;
        if (end_rule == "finished" && !want_end.is_null()) want_end["finished"] = true;
        CHECK(state_of(model.timeline(key.second)) == want_end);
      }
    }
  }
}
