// avspeech_acoustic_check: timelines against their own audio, independent of eSpeak NG.
//   avspeech_acoustic_check --case LABEL WAV TIMELINE.json [--poses LABEL POSES.tsv]...
//                           [--json FILE] [--offsets FILE]
// For every case (a WAV and the timeline `avspeech render` wrote with it): per class of
// boundary, the median and p90 of |timeline - acoustic landmark| (bench/acoustic/
// acoustic_check.hpp); for every poses file (the frames of one motion model on the case of
// the same label): frames with the lips shut on a sounding vowel, bilabials that never shut.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "avspeech/v1/timeline.pb.h"
#include "bench/acoustic/acoustic_check.hpp"
#include "bench/acoustic/photo_lips.hpp"
#include "common/json_line.hpp"
#include "common/proto_json.hpp"
#include "common/timeline_proto.hpp"

using namespace avspeech;
using namespace avspeech::acoustic;

namespace {

struct Case {
  std::string label, wav, timeline;
};
struct Poses {
  std::string label, model, path;
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size())));
  return v[std::clamp<std::size_t>(rank, 1, v.size()) - 1];
}


int usage() {
  std::cerr << "usage: avspeech_acoustic_check --case LABEL WAV TIMELINE [--poses LABEL MODEL POSES]... "
               "[--photo-face FACE.json] [--json FILE] [--offsets FILE]\n"
               "  --photo-face: the coarticulation poses again, drawn with that photo face, the lips judged on its pixels\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<Case> cases;
  std::vector<Poses> poses;
  std::string json_path, offsets_path, photo_face;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--case" && i + 3 < argc) {
      cases.push_back({argv[i + 1], argv[i + 2], argv[i + 3]});
      i += 3;
    } else if (a == "--poses" && i + 3 < argc) {
      poses.push_back({argv[i + 1], argv[i + 2], argv[i + 3]});
      i += 3;
    } else if (a == "--photo-face" && i + 1 < argc) {
      photo_face = argv[++i];
    } else if (a == "--json" && i + 1 < argc) {
      json_path = argv[++i];
    } else if (a == "--offsets" && i + 1 < argc) {
      offsets_path = argv[++i];
    } else {
      return usage();
    }
  }
  if (cases.empty()) return usage();
  try {
    std::ofstream offsets;
    if (!offsets_path.empty()) {
      offsets.open(offsets_path);
      offsets << "# case\tclass\tipa\ttimeline_s\toffset_ms\n";
    }
    std::string cases_json;
    std::printf("%-10s %-26s %5s %6s %9s %9s %9s %9s\n", "case", "boundary", "n", "missed", "signed p50", "|x| p50",
                "|x| p90", "|x| max");
    for (const Case& c : cases) {
      const Recording recording = read_wav(c.wav);
      const BandLevels levels(recording);
      const SpectralShape shape(recording);
      const UtteranceTimeline timeline = read_timeline_file(c.timeline);
      const auto offsets_found = measure_boundaries(levels, shape, timeline);
      std::map<std::string, std::vector<double>> by_class;
      std::map<std::string, int> missed;
      for (const auto& b : offsets_found) {
        if (!b.landmark) {
          ++missed[b.measured];
          continue;
        }
        by_class[b.measured].push_back(b.offset_ms());
        if (offsets) offsets << c.label << "\t" << b.measured << "\t" << b.ipa << "\t" << b.timeline << "\t" << b.offset_ms() << "\n";
      }
      std::string classes_json;
      for (const auto& name : measured_classes()) {
        const auto& v = by_class[name];
        std::vector<double> absolute(v.size());
        std::transform(v.begin(), v.end(), absolute.begin(), [](double x) { return std::abs(x); });
        const double p50 = percentile(absolute, 0.5), p90 = percentile(absolute, 0.9), mx = percentile(absolute, 1.0);
        const double signed50 = percentile(v, 0.5);
        if (!v.empty() || missed[name] > 0)
          std::printf("%-10s %-26s %5zu %6d %9.1f %9.1f %9.1f %9.1f\n", c.label.c_str(), name.c_str(), v.size(),
                      missed[name], signed50, p50, p90, mx);
        if (v.empty()) continue;
        classes_json += (classes_json.empty() ? "" : ",") + JsonLine()
                                                               .add("class", name)
                                                               .add("n", static_cast<std::int64_t>(v.size()))
                                                               .add("missed", static_cast<std::int64_t>(missed[name]))
                                                               .add("signed_p50_ms", signed50)
                                                               .add("abs_p50_ms", p50)
                                                               .add("abs_p90_ms", p90)
                                                               .add("abs_max_ms", mx)
                                                               .str();
      }
      std::string lips_json;
      std::vector<Poses> judged;
      for (const Poses& p : poses) {
        if (p.label != c.label) continue;
        judged.push_back(p);
        if (!photo_face.empty() && p.model == "coarticulation") judged.push_back({p.label, "photo-pixels", p.path});
      }
      for (const Poses& p : judged) {
        const LipReport r = check_lips(levels, timeline,
                                       p.model == "photo-pixels" ? photo_pixel_frames(p.path, photo_face) : read_poses(p.path));
        std::printf("%-10s lips, %-14s vowel frames %d, shut on a sounding vowel %d; bilabials %d, never shut %d, "
                    "shut before the sound stopped %d\n",
                    c.label.c_str(), p.model.c_str(), r.vowel_frames, r.shut_on_vowel, r.bilabials, r.never_shut,
                    r.shut_before_silence);
        for (std::size_t k = 0; k < std::min<std::size_t>(r.problems.size(), 5); ++k)
          std::printf("             %s\n", r.problems[k].c_str());
        lips_json += (lips_json.empty() ? "" : ",") + JsonLine()
                                                          .add("model", p.model)
                                                          .add("vowel_frames", static_cast<std::int64_t>(r.vowel_frames))
                                                          .add("shut_on_vowel", static_cast<std::int64_t>(r.shut_on_vowel))
                                                          .add("bilabials", static_cast<std::int64_t>(r.bilabials))
                                                          .add("never_shut", static_cast<std::int64_t>(r.never_shut))
                                                          .add("shut_before_silence",
                                                               static_cast<std::int64_t>(r.shut_before_silence))
                                                          .str();
      }
      cases_json += (cases_json.empty() ? "" : ",") + JsonLine()
                                                          .add("label", c.label)
                                                          .add("seconds", recording.seconds())
                                                          .add_raw("classes", "[" + classes_json + "]")
                                                          .add_raw("lips", "[" + lips_json + "]")
                                                          .str();
    }
    if (!json_path.empty()) {
      std::ofstream json(json_path);
      json << "{\"cases\":[" << cases_json << "]}\n";
      if (!json) throw std::runtime_error("cannot write " + json_path);
    }
  } catch (const std::exception& e) {
    std::cerr << "avspeech_acoustic_check: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
