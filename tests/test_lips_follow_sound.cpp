// The mouth against the sound, at frame level, as a user gets it: `avspeech render --wav
// --timeline --poses` for every motion model, judged against the loudness of the WAV
// (bench/acoustic's check): no frame with the lips shut while a vowel sounds (within 15 dB
// of its peak), every p b m fully shut during its closure, and a p or b fully shut only once
// the vowel before it has died away; an m after another nasal too, however eSpeak NG split
// their murmur.
// ctest-labels: cli
// ctest-link: avspeech_acoustic
#include <catch2/catch.hpp>

#include <filesystem>
#include <sstream>

#include "bench/acoustic/acoustic_check.hpp"
#include "common/animation/motion_model.hpp"
#include "common/timeline_proto.hpp"
#include "tests/support/server_process.hpp"

using namespace avspeech;
using namespace avspeech::acoustic;

namespace {

struct Case {
  const char* voice;
  const char* text;
};

constexpr Case kCases[] = {
    {"en-us", "Papa, father."},
    {"en-us", "Maybe five thin cats chose a huge bowl of cheese?"},
    {"en-us", "Mama made a plum pie, and Bob kept the map by the lamp."},
    {"de", "Bitte ein Bier, Papa, am Abend im Bambus."},
};

struct Rendered {
  UtteranceTimeline timeline{0, 1};
  Recording recording;
  std::vector<PoseFrame> frames;
};

// `avspeech render` of the case with one motion model's poses at 200 fps, read back.
Rendered render(const std::filesystem::path& dir, const Case& c, std::string_view model) {
  const auto wav = dir / "speech.wav", timeline_path = dir / "timeline.json", poses = dir / "poses.tsv";
  const auto r = test::run_command(std::string(AVSPEECH_CLI) + " render '" + c.text + "' --voice " + c.voice +
                                   " --wav " + wav.string() + " --timeline " + timeline_path.string() +
                                   " --poses " + poses.string() + " --fps 200 --motion " + std::string(model) +
                                   " --data-dir " AVSPEECH_SOURCE_DATA_DIR " 2>&1");
  REQUIRE(r.status == 0);
  return {read_timeline_file(timeline_path), read_wav(wav), read_poses(poses.string())};
}

}  // namespace

TEST_CASE("every motion model keeps the lips open on sounding vowels and shuts them on every bilabial") {
  const auto dir = std::filesystem::temp_directory_path() / ("avspeech-lips-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  int vowel_frames = 0, bilabials = 0;
  for (const Case& c : kCases) {
    for (auto model : animation::kMotionModelNames) {
      INFO(c.voice << ": \"" << c.text << "\", motion " << model);
      const Rendered r = render(dir, c, model);
      const BandLevels levels(r.recording);
      const LipReport report = check_lips(levels, r.timeline, r.frames);
      std::ostringstream problems;
      for (const auto& p : report.problems) problems << p << "\n";
      INFO(problems.str());
      CHECK(report.vowel_frames > 20);
      CHECK(report.bilabials >= 2);
      CHECK(report.shut_on_vowel == 0);
      CHECK(report.never_shut == 0);
      CHECK(report.shut_before_silence == 0);
      vowel_frames += report.vowel_frames;
      bilabials += report.bilabials;
    }
  }
  std::filesystem::remove_all(dir);
  INFO(vowel_frames << " frames on sounding vowels, " << bilabials << " bilabials");
  CHECK(bilabials >= 5 * 20);
}

TEST_CASE("an m after another nasal shuts the lips fully, in every motion model") {
  // eSpeak NG's boundary between two nasals is unreliable: in "Ich stehe am frühen Morgen
  // auf." the timeline gave the m 11 ms, in "einen Mann" 2 ms, and the lips never stayed shut.
  constexpr Case kNasalCases[] = {
      {"de", "Ich stehe am frühen Morgen auf."},
      {"de", "Wir sehen einen Mann am frühen Morgen."},
      {"en-us", "I saw ten men, in my house."},
  };
  const auto dir = std::filesystem::temp_directory_path() / ("avspeech-nasals-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  int checked = 0;
  for (const Case& c : kNasalCases) {
    for (auto model : animation::kMotionModelNames) {
      INFO(c.voice << ": \"" << c.text << "\", motion " << model);
      const Rendered r = render(dir, c, model);
      const std::vector<PoseFrame>& frames = r.frames;
      const auto& ph = r.timeline.phonemes();
      const double rate = r.timeline.sample_rate();
      for (std::size_t i = 1; i < ph.size(); ++i) {
        if (!ph[i].ipa.starts_with("m") || classify(ph[i - 1].ipa) != SoundClass::nasal) continue;
        ++checked;
        const double from = static_cast<double>(ph[i].start) / rate, to = static_cast<double>(ph[i].end()) / rate;
        // Fully shut on at least three frames at 200 fps: held for 10 ms, not touched once.
        const auto shut = std::count_if(frames.begin(), frames.end(), [&](const PoseFrame& f) {
          return f.seconds >= from && f.seconds < to && f.lip_closure >= 0.95;
        });
        INFO(ph[i - 1].ipa << " " << ph[i].ipa << ": the m at " << from * 1000 << ".." << to * 1000 << " ms");
        CHECK(shut >= 3);
      }
    }
  }
  std::filesystem::remove_all(dir);
  CHECK(checked >= 5 * 5);  // five n m in the three texts, every model
}
