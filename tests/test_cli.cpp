// The avspeech tool as a user runs it: speak on the virtual sink, render to files.
// ctest-labels: cli
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <google/protobuf/util/json_util.h>

#include "avspeech/v1/timeline.pb.h"
#include "tests/support/server_process.hpp"
#include "tests/support/test_support.hpp"

namespace {

using avspeech::test::lines_with;

avspeech::test::CommandResult run(const std::string& arguments) {
  return avspeech::test::run_command(std::string(AVSPEECH_CLI) + " " + arguments + " 2>/dev/null");
}

double number(const std::string& line, const std::string& key) {
  std::smatch m;
  REQUIRE(std::regex_search(line, m, std::regex("\"" + key + "\":(-?[0-9.]+)")));
  return std::stod(m[1]);
}

}  // namespace

TEST_CASE("avspeech speak prints each phoneme once it is audible, in order") {
  const auto r = run("speak 'First, a few practice questions.' --output virtual");
  REQUIRE(r.status == 0);
  const auto phonemes = lines_with(r.out, "\"event\":\"phoneme\"");
  const auto visemes = lines_with(r.out, "\"event\":\"viseme\"");
  REQUIRE(phonemes.size() >= 20);
  CHECK(visemes.size() >= phonemes.size());
  CHECK(phonemes[0].find("\"ipa\":\"f\"") != std::string::npos);
  double previous = -1;
  for (const auto& line : phonemes) {
    const double start = number(line, "start_ms");
    CHECK(start > previous);
    CHECK(number(line, "clock_ms") >= start);  // printed only once the clock has reached it
    previous = start;
  }
  CHECK(lines_with(r.out, "\"reason\":\"started\"").size() == 1);
  CHECK(lines_with(r.out, "\"reason\":\"ended\"").size() == 1);
  CHECK(lines_with(r.out, "\"event\":\"finished\"").size() == 1);
}

TEST_CASE("avspeech speak refuses an unknown voice with a clear message and status 1") {
  const auto r = run("speak hello --voice xx-nowhere --output virtual");
  CHECK(r.status == 1);
  CHECK(r.out.find("unknown voice") != std::string::npos);
}

// The timeline `avspeech render --timeline` wrote, as protobuf JSON.
static bool read_timeline(const std::filesystem::path& path, avspeech::v1::TimelineChunk& timeline) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return google::protobuf::util::JsonStringToMessage(text.str(), &timeline).ok();
}

TEST_CASE("avspeech render writes a WAV file and a timeline that covers it exactly") {
  const auto dir = std::filesystem::temp_directory_path() / ("avspeech-cli-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const auto wav = dir / "out.wav", json = dir / "out.json";
  const auto r = run("render '<speak>Is it <mark name=\"m\"/>raining?</speak>' --ssml --voice en-us --rate 200 --wav " +
                       wav.string() + " --timeline " + json.string());
  REQUIRE(r.status == 0);
  avspeech::v1::TimelineChunk timeline;
  REQUIRE(read_timeline(json, timeline));
  CHECK(timeline.final());
  CHECK(timeline.sample_rate() == 22050);
  REQUIRE(timeline.marks_size() == 1);
  CHECK(timeline.marks(0).name() == "m");
  REQUIRE(timeline.sentences_size() >= 1);
  CHECK(timeline.sentences(0).question());
  const auto bytes = std::filesystem::file_size(wav);
  CHECK(static_cast<std::int64_t>((bytes - 44) / 2) == timeline.end());
  std::filesystem::remove_all(dir);
}

TEST_CASE("avspeech render --frames writes one PNG per video frame at the rate asked for") {
  const auto dir = std::filesystem::temp_directory_path() / ("avspeech-frames-" + std::to_string(getpid()));
  const auto json = dir / "t.json";
  std::filesystem::create_directories(dir);
  const auto r = run("render 'Hello there.' --frames " + dir.string() + " --fps 20 --width 160 --height 120 --timeline " +
                     json.string());
  REQUIRE(r.status == 0);
  avspeech::v1::TimelineChunk timeline;
  REQUIRE(read_timeline(json, timeline));
  const double seconds = static_cast<double>(timeline.end()) / timeline.sample_rate();
  std::size_t pngs = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) pngs += e.path().extension() == ".png";
  CHECK(pngs == static_cast<std::size_t>(std::ceil(seconds * 20)) + 1);
  CHECK(std::filesystem::exists(dir / "frame-00000.png"));
  std::filesystem::remove_all(dir);
}
