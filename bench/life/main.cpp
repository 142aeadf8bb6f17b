// avspeech_life_bench: the face's life measured as the human studies measure people
// (data/faces/default.json's note). For a spoken timeline (`avspeech render --timeline`, with
// its prosody track) and for the same time of silence it samples the display's own life
// (client/core/life/) and reports:
//   - blinks per minute while speaking and at rest, and the share of blinks starting in a
//     pause or within 150 ms of one;
//   - the head's rotation per axis (standard deviation and range, degrees);
//   - the correlation of the head's pitch with the voice's pitch (F0) and loudness;
//   - the intervals between saccades;
//   - how far two displays of one server differ when their clocks differ by the sync
//     error (the pose at t against the pose at t + error).
// Writes --pitch-dat for the suite's plot: time, F0 (semitones), head pitch, blink.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <numeric>
#include <string>
#include <vector>

#include "bench/support/machine.hpp"
#include "bench/support/statistics.hpp"
#include "client/core/frame_composer.hpp"
#include "client/core/life/blinks.hpp"
#include "client/core/life/gaze.hpp"
#include "client/core/life/head_motion.hpp"
#include "client/core/life/voice_pitch.hpp"
#include "common/animation/face_model.hpp"
#include "common/animation/motion_model.hpp"
#include "common/data_files.hpp"
#include "common/json_line.hpp"
#include "common/timeline_proto.hpp"

namespace {

using namespace avspeech;
using animation::PoseParam;

constexpr double kStep = 0.005;          // seconds between samples (200 per second)
constexpr double kNearPause = 0.150;     // a blink this close to a pause counts as in it
constexpr double kSaccadeDegPerStep = 0.05;  // a gaze moving faster than 10 deg/s is in a saccade

const char* kUsage =
    "usage: avspeech_life_bench --timeline TIMELINE.json [--seed N] [--data-dir DIR] [--json FILE]\n"
    "                           [--pitch-dat FILE] [--clock-errors-ms 0.1,1]\n";

double degrees(const animation::Pose& p, PoseParam param) { return p[param] * animation::param_unit_range(param); }

struct Series {
  std::vector<double> yaw, pitch, roll;
};

struct Axis {
  double sd = 0, range = 0;
};

Axis axis(const std::vector<double>& v) {
  if (v.empty()) return {};
  const double mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  double sum = 0;
  for (const double x : v) sum += (x - mean) * (x - mean);
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  return {std::sqrt(sum / static_cast<double>(v.size())), *hi - *lo};
}

double correlation(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() < 3) return 0;
  const auto n = static_cast<double>(a.size());
  const double ma = std::accumulate(a.begin(), a.end(), 0.0) / n, mb = std::accumulate(b.begin(), b.end(), 0.0) / n;
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : 0;
}

// What one stretch of time (speaking or at rest) shows.
struct Stretch {
  double seconds = 0;
  int blinks = 0, blinks_in_pauses = 0;
  Series head;
  std::vector<double> saccade_intervals;
  std::vector<double> f0_semitones, pitch_when_voiced, loudness_db, pitch_when_sounding;
};

std::string stretch_json(const Stretch& s, bool speaking) {
  const Axis yaw = axis(s.head.yaw), pitch = axis(s.head.pitch), roll = axis(s.head.roll);
  const auto head = [](const Axis& a) { return JsonLine().add("sd_deg", a.sd).add("range_deg", a.range).str(); };
  JsonLine j;
  j.add("seconds", s.seconds)
      .add("blinks", s.blinks)
      .add("blinks_per_minute", s.seconds > 0 ? s.blinks / s.seconds * 60 : 0.0)
      .add_raw("head_yaw", head(yaw))
      .add_raw("head_pitch", head(pitch))
      .add_raw("head_roll", head(roll))
      .add("saccades", static_cast<std::int64_t>(s.saccade_intervals.size()))
      .add_raw("saccade_interval_s", bench::summary_json(bench::summarize(s.saccade_intervals)));
  if (speaking) {
    j.add("blinks_in_pauses_share", s.blinks > 0 ? static_cast<double>(s.blinks_in_pauses) / s.blinks : 0.0)
        .add("head_pitch_f0_correlation", correlation(s.pitch_when_voiced, s.f0_semitones))
        .add("head_pitch_loudness_correlation", correlation(s.pitch_when_sounding, s.loudness_db));
  }
  return j.str();
}

// Whether a pause of the timeline lies within kNearPause of position p.
bool near_pause(const UtteranceTimeline& t, SampleIndex p) {
  const auto near = static_cast<SampleIndex>(kNearPause * t.sample_rate());
  for (const auto& ph : t.phonemes())
    if (ph.is_pause() && ph.start - near <= p && p < ph.end() + near) return true;
  return false;
}

// The loudness of the prosody frame nearest p.
double loudness_at(const UtteranceTimeline& t, double p) {
  const auto& f = t.prosody();
  const auto it = std::lower_bound(f.begin(), f.end(), p, [](const ProsodyFrame& x, double at) { return x.position < at; });
  return it == f.end() ? (f.empty() ? -100.0 : f.back().loudness_db) : it->loudness_db;
}

Stretch sample(const FrameComposer& composer, const UtteranceTimeline* t, double seconds, std::uint64_t seed,
               std::ofstream* dat) {
  Stretch s;
  s.seconds = seconds;
  const double start = 1000;  // server time of the stretch's start
  bool closing = false, moving = false;
  double last_saccade = -1;
  life::Gaze last_gaze;
  bool have_gaze = false;
  for (double at = 0; at < seconds; at += kStep) {
    const double position = t ? at * t->sample_rate() : 0;
    const animation::Pose p = composer.compose_at(t, position, {}, LifeClock(start + at, seed)).pose;
    const double yaw = degrees(p, PoseParam::head_yaw), pitch = degrees(p, PoseParam::head_pitch);
    s.head.yaw.push_back(yaw);
    s.head.pitch.push_back(pitch);
    s.head.roll.push_back(degrees(p, PoseParam::head_roll));
    const double blink = p[PoseParam::blink];
    if (blink > 0.05 && !closing) {
      ++s.blinks;
      if (t && near_pause(*t, static_cast<SampleIndex>(position))) ++s.blinks_in_pauses;
    }
    closing = blink > 0.05;
    // The gaze in the world: the eyes in the head plus the head.
    const life::Gaze g{degrees(p, PoseParam::gaze_yaw) + yaw, degrees(p, PoseParam::gaze_pitch) + pitch};
    if (have_gaze) {
      const bool now_moving = std::hypot(g.yaw_deg - last_gaze.yaw_deg, g.pitch_deg - last_gaze.pitch_deg) > kSaccadeDegPerStep;
      if (now_moving && !moving) {
        if (last_saccade >= 0) s.saccade_intervals.push_back(at - last_saccade);
        last_saccade = at;
      }
      moving = now_moving;
    }
    last_gaze = g;
    have_gaze = true;
    if (t) {
      const life::SmoothedPitch voice = life::smoothed_pitch(*t, position, 0.03 * t->sample_rate());
      if (voice.voicing > 0.5) {
        s.f0_semitones.push_back(voice.semitones);
        s.pitch_when_voiced.push_back(pitch);
      }
      const double db = loudness_at(*t, position);
      if (db > -50) {
        s.loudness_db.push_back(db);
        s.pitch_when_sounding.push_back(pitch);
      }
      if (dat)
        *dat << at << "\t" << (voice.voicing > 0.5 ? std::to_string(voice.semitones) : "NaN") << "\t" << pitch << "\t"
             << yaw << "\t" << blink << "\n";
    }
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  std::string timeline_path, data_dir, json_path, dat_path;
  std::uint64_t seed = 42;
  std::vector<double> clock_errors_ms = {0.1, 0.5, 1.0};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--timeline" && has_value) timeline_path = argv[++i];
    else if (a == "--data-dir" && has_value) data_dir = argv[++i];
    else if (a == "--json" && has_value) json_path = argv[++i];
    else if (a == "--pitch-dat" && has_value) dat_path = argv[++i];
    else if (a == "--seed" && has_value) seed = std::stoull(argv[++i]);
    else {
      std::cerr << kUsage;
      return 2;
    }
  }
  if (timeline_path.empty()) {
    std::cerr << kUsage;
    return 2;
  }
  try {
    const auto face = animation::FaceModel::load(find_data_file("faces/default.json", data_dir));
    const auto motion = animation::make_motion_model("coarticulation", face);
    const FrameComposer composer(*motion);
    const UtteranceTimeline timeline = read_timeline_file(timeline_path);
    const double seconds = static_cast<double>(timeline.covered_end()) / timeline.sample_rate();
    std::ofstream dat;
    if (!dat_path.empty()) dat.open(dat_path);
    const Stretch speaking = sample(composer, &timeline, seconds, seed, dat.is_open() ? &dat : nullptr);
    const Stretch rest = sample(composer, nullptr, std::max(seconds, 120.0), seed, nullptr);

    // Two displays of one server: the same pose for the same server instant; a clock error
    // shifts the instant, and the poses differ by what the face moves in that time.
    std::string displays = "[";
    for (std::size_t e = 0; e < clock_errors_ms.size(); ++e) {
      double head = 0, gaze = 0, blink = 0, mouth = 0;
      for (double at = 0; at < seconds; at += 0.01) {
        const double err = clock_errors_ms[e] / 1000;
        const auto pose = [&](double when) {
          return composer.compose_at(&timeline, when * timeline.sample_rate(), {}, LifeClock(1000 + when, seed)).pose;
        };
        const animation::Pose a = pose(at), b = pose(at + err);
        for (const auto p : {PoseParam::head_yaw, PoseParam::head_pitch, PoseParam::head_roll})
          head = std::max(head, std::abs(degrees(a, p) - degrees(b, p)));
        for (const auto p : {PoseParam::gaze_yaw, PoseParam::gaze_pitch})
          gaze = std::max(gaze, std::abs(degrees(a, p) - degrees(b, p)));
        blink = std::max(blink, std::abs(a[PoseParam::blink] - b[PoseParam::blink]));
        mouth = std::max(mouth, std::abs(a[PoseParam::jaw] - b[PoseParam::jaw]));
      }
      if (e) displays += ",";
      displays += JsonLine()
                      .add("clock_error_ms", clock_errors_ms[e])
                      .add("head_max_deg", head)
                      .add("gaze_max_deg", gaze)
                      .add("blink_max", blink)
                      .add("jaw_max", mouth)
                      .str();
    }
    displays += "]";
    // And with no clock error at all, two displays' poses are equal to the bit.
    bool identical = true;
    const FrameComposer other(*motion);
    for (double at = 0; at < seconds; at += 0.037)
      identical = identical && composer.compose_at(&timeline, at * timeline.sample_rate(), {}, LifeClock(1000 + at, seed)).pose ==
                                   other.compose_at(&timeline, at * timeline.sample_rate(), {}, LifeClock(1000 + at, seed)).pose;

    const bench::Machine machine = bench::describe_machine();
    const std::string json = JsonLine()
                                 .add("bench", "life")
                                 .add("date", machine.date)
                                 .add("timeline", timeline_path)
                                 .add("seed", seed)
                                 .add_raw("speaking", stretch_json(speaking, true))
                                 .add_raw("rest", stretch_json(rest, false))
                                 .add_raw("two_displays", displays)
                                 .add("same_instant_identical", identical)
                                 .str();
    std::cout << json << "\n";
    if (!json_path.empty()) {
      std::ofstream file(json_path);
      file << json << "\n";
      if (!file) throw std::runtime_error("cannot write " + json_path);
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "avspeech_life_bench: " << e.what() << "\n";
    return 1;
  }
}
