// avspeech_stream_gaps: the silence a streamed utterance has at each punctuation boundary,
// against the same text spoken in one call (bench step "stream", docs/benchmarks.md).
//   avspeech_stream_gaps --case LABEL TEXT SCHEDULE... [--tsv FILE] [--json FILE]
//                        [--stalls FILE] [--rules FILE] [--threshold 64] [--min-ms 20]
//                        [--stall-min-ms 30]
// For each case: the text in one Speak call, then streamed (SpeechEngine::enqueue_stream,
// the feeder's SCHEDULE replayed into its TextStream), then in one call again; in each the
// silent runs (|sample| <= threshold for >= min-ms), and at each boundary the longest one.
// eSpeak NG 1.51 differs from call to call within a process, so the two one-call runs show
// how much of a difference is its own. A stream's gap also counts the time the imagined
// DAC waited for its samples there (capture_consumer.hpp).
// A stall is a wait of the DAC that made the silence there (the silent run it fell in, and
// every wait in that run) longer than the same place's pause in the first one-call run by
// at least --stall-min-ms: silence that the text does not ask for. --stalls lists them, each
// with its kind: at a phrase boundary (punctuation before the next word) or inside a phrase.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "bench/stream/capture_consumer.hpp"
#include "bench/stream/fragment_replay.hpp"
#include "bench/stream/silent_gaps.hpp"
#include "common/data_files.hpp"
#include "common/json_line.hpp"
#include "common/viseme_mapping.hpp"
#include "common/speech_engine/stream/stream_rules.hpp"
#include "common/speech_engine/stream/text_stream.hpp"

using namespace avspeech;
using namespace avspeech::bench;

namespace {

struct Case {
  std::string label, text_path, schedule_path;
};

struct Options {
  std::vector<Case> cases;
  std::string tsv_path, json_path, stalls_path, rules_path;
  int threshold = 64;
  double min_ms = 20;
  double stall_min_ms = 30;
};

// One run of a text: its audio's pauses at each boundary (keyed by the next word's start).
struct Run {
  std::map<std::uint32_t, Boundary> boundaries;
  std::map<std::uint32_t, double> pause_ms, waited_ms;
  std::map<std::uint32_t, double> word_pause_ms;  // at every boundary between two words
  std::map<std::uint32_t, std::string> word_punctuation;  // there: "" between two words of a phrase
  std::vector<SilentRun> silent;
  std::vector<CaptureConsumer::Underrun> underruns;
  std::vector<WordSegment> words;
  double first_sound_ms = 0;  // from the stream's start to its first sample heard
  SampleIndex samples = 0;
  double waited_elsewhere_ms = 0;  // underruns not inside a pause
  std::string problem;             // timeline error or an outcome other than completed
};

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

Run measure(const CaptureConsumer& capture, const std::string& text, const Options& options) {
  Run run;
  const int rate = capture.timeline().sample_rate();
  const double ms_per_sample = 1000.0 / rate;
  run.samples = static_cast<SampleIndex>(capture.samples().size());
  run.problem = capture.timeline_error();
  if (capture.outcome().end != SynthesisOutcome::End::completed)
    run.problem += (run.problem.empty() ? "" : "; ") + std::string("not completed: ") + capture.outcome().error;
  const auto runs = silent_runs(capture.samples(), options.threshold,
                                static_cast<SampleIndex>(options.min_ms / ms_per_sample));
  run.silent = runs;
  run.underruns = capture.underruns();
  run.words = capture.timeline().words();
  for (const Boundary& b : word_boundaries(capture.timeline(), text)) {
    const auto pause = pause_in(runs, b.from, b.to);
    run.word_pause_ms[b.next_word_begin] = pause ? static_cast<double>(pause->length) * ms_per_sample : 0.0;
    run.word_punctuation[b.next_word_begin] = b.punctuation;
  }
  std::vector<bool> underrun_counted(capture.underruns().size(), false);
  for (const Boundary& b : punctuation_boundaries(capture.timeline(), text)) {
    const auto pause = pause_in(runs, b.from, b.to);
    run.boundaries[b.next_word_begin] = b;
    run.pause_ms[b.next_word_begin] = pause ? static_cast<double>(pause->length) * ms_per_sample : 0.0;
    double waited = 0;
    for (std::size_t i = 0; pause && i < capture.underruns().size(); ++i) {
      const auto& u = capture.underruns()[i];
      if (u.at >= pause->start && u.at <= pause->end()) {
        waited += u.ms;
        underrun_counted[i] = true;
      }
    }
    run.waited_ms[b.next_word_begin] = waited;
  }
  for (std::size_t i = 0; i < capture.underruns().size(); ++i)
    if (!underrun_counted[i]) run.waited_elsewhere_ms += capture.underruns()[i].ms;
  return run;
}

Run one_call(SpeechEngine& engine, const std::string& text, const Options& options) {
  auto capture = std::make_shared<CaptureConsumer>();
  SpeechRequest request;
  request.text = text;
  engine.submit(request, capture);
  capture->wait();
  return measure(*capture, text, options);
}

struct Stall {
  SampleIndex at = 0;          // the first sample heard after the wait
  std::uint32_t next_word = 0; // code point where the word after it begins
  double silence_ms = 0;       // at the DAC: the silent run's samples and the waits in it
  double one_call_ms = 0;      // the pause there in one call
  double waited_ms = 0;
  // Where it fell: at a phrase boundary (punctuation between the words, where speech pauses
  // anyway: a pause made longer) or inside a phrase (between two words: a hesitation).
  bool at_phrase_boundary = false;
  double excess() const { return silence_ms - one_call_ms; }
  const char* kind() const { return at_phrase_boundary ? "boundary" : "inside"; }
};

// The stream's waits that lengthened a silence beyond the one call's pause at that place.
std::vector<Stall> stalls(const Run& stream, const Run& one_call, double ms_per_sample, double min_ms) {
  std::vector<Stall> out;
  std::vector<bool> taken(stream.underruns.size(), false);
  for (std::size_t i = 0; i < stream.underruns.size(); ++i) {
    if (taken[i]) continue;
    const auto& u = stream.underruns[i];
    Stall stall;
    stall.at = u.at;
    const auto run = std::find_if(stream.silent.begin(), stream.silent.end(),
                                  [&](const SilentRun& r) { return r.start <= u.at && u.at <= r.end(); });
    SampleIndex from = u.at, to = u.at;
    if (run != stream.silent.end()) {
      from = run->start;
      to = run->end();
      stall.silence_ms = static_cast<double>(run->length) * ms_per_sample;
    }
    for (std::size_t j = i; j < stream.underruns.size(); ++j) {
      if (stream.underruns[j].at < from || stream.underruns[j].at > to) continue;
      stall.waited_ms += stream.underruns[j].ms;
      taken[j] = true;
    }
    stall.silence_ms += stall.waited_ms;
    // The place: the first word that starts at or after the wait.
    const auto next = std::find_if(stream.words.begin(), stream.words.end(),
                                   [&](const WordSegment& w) { return w.start >= from; });
    if (next != stream.words.end()) {
      stall.next_word = next->text_begin;
      const auto pause = one_call.word_pause_ms.find(next->text_begin);
      if (pause != one_call.word_pause_ms.end()) stall.one_call_ms = pause->second;
      const auto punctuation = one_call.word_punctuation.find(next->text_begin);
      stall.at_phrase_boundary = punctuation != one_call.word_punctuation.end() && !punctuation->second.empty();
    }
    if (stall.excess() >= min_ms) out.push_back(stall);
  }
  return out;
}

Run streamed(SpeechEngine& engine, const StreamRules& rules, const std::string& text, const Case& c,
             const Options& options, int& refusals) {
  auto capture = std::make_shared<CaptureConsumer>();
  auto stream = std::make_shared<TextStream>(rules, StreamLimits{}, false);
  FragmentReplay replay(stream, read_schedule(c.schedule_path));
  engine.enqueue_stream(SpeechRequest{}, stream, capture);
  replay.start();
  capture->wait();
  replay.join();
  refusals = replay.refusals();
  Run run = measure(*capture, text, options);
  if (capture->first_heard() && replay.first_fragment_at())
    run.first_sound_ms =
        std::chrono::duration<double, std::milli>(*capture->first_heard() - *replay.first_fragment_at()).count();
  if (!replay.failure().empty()) run.problem += (run.problem.empty() ? "" : "; ") + replay.failure();
  return run;
}

int usage() {
  std::cerr << "usage: avspeech_stream_gaps --case LABEL TEXT SCHEDULE... [--tsv FILE] [--json FILE] "
               "[--stalls FILE] [--rules FILE] [--threshold 64] [--min-ms 20] [--stall-min-ms 30]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--case" && i + 3 < argc) {
      options.cases.push_back({argv[i + 1], argv[i + 2], argv[i + 3]});
      i += 3;
    } else if (a == "--tsv" && i + 1 < argc) {
      options.tsv_path = argv[++i];
    } else if (a == "--json" && i + 1 < argc) {
      options.json_path = argv[++i];
    } else if (a == "--stalls" && i + 1 < argc) {
      options.stalls_path = argv[++i];
    } else if (a == "--rules" && i + 1 < argc) {
      options.rules_path = argv[++i];
    } else if (a == "--stall-min-ms" && i + 1 < argc) {
      options.stall_min_ms = std::stod(argv[++i]);
    } else if (a == "--threshold" && i + 1 < argc) {
      options.threshold = std::stoi(argv[++i]);
    } else if (a == "--min-ms" && i + 1 < argc) {
      options.min_ms = std::stod(argv[++i]);
    } else {
      return usage();
    }
  }
  if (options.cases.empty()) return usage();
  try {
    const VisemeMapping mapping = VisemeMapping::load(find_data_file("visemes/espeak-ipa.json"));
    const StreamRules rules =
        StreamRules::load(options.rules_path.empty() ? find_data_file("speech/streaming.json")
                                                   : std::filesystem::path(options.rules_path));
    SpeechEngine engine(mapping, SpeechEngine::Options{});
    // eSpeak NG's first call in a process is unlike the later ones: not a
    // fair reference for any of them.
    one_call(engine, "Warming up, once.", options);
    std::ofstream tsv;
    if (!options.tsv_path.empty()) {
      tsv.open(options.tsv_path);
      tsv << "# case\tnext_word\tpunctuation\tone_call_a_ms\tstream_ms\tstream_waited_ms\tone_call_b_ms\n";
    }
    std::ofstream stalls_tsv;
    if (!options.stalls_path.empty()) {
      stalls_tsv.open(options.stalls_path);
      stalls_tsv << "# case\tat_ms\tnext_word\tsilence_ms\tone_call_ms\twaited_ms\tstall_ms\tkind\n";
    }
    std::string cases_json;
    std::printf("%-10s %10s %10s %10s %10s %12s\n", "case", "boundaries", "matched", "refusals", "waited ms",
                "problems");
    for (const Case& c : options.cases) {
      const std::string text = read_text(c.text_path);
      int refusals = 0;
      const Run a = one_call(engine, text, options);
      const Run s = streamed(engine, rules, text, c, options, refusals);
      const Run b = one_call(engine, text, options);
      int matched = 0;
      double waited = s.waited_elsewhere_ms;
      for (const auto& [word, boundary] : a.boundaries) {
        if (!s.boundaries.count(word) || !b.boundaries.count(word)) continue;
        ++matched;
        waited += s.waited_ms.at(word);
        if (tsv)
          tsv << c.label << "\t" << word << "\t" << boundary.punctuation << "\t" << a.pause_ms.at(word) << "\t"
              << s.pause_ms.at(word) << "\t" << s.waited_ms.at(word) << "\t" << b.pause_ms.at(word) << "\n";
      }
      const double ms_per_sample = 1000.0 / engine.sample_rate();
      const std::vector<Stall> found = stalls(s, a, ms_per_sample, options.stall_min_ms);
      double stall_ms = 0, stall_max_ms = 0, stream_waited_ms = 0;
      std::map<std::string, std::pair<std::int64_t, double>> by_kind{{"inside", {0, 0.0}}, {"boundary", {0, 0.0}}};
      for (const Stall& st : found) {
        stall_ms += st.excess();
        stall_max_ms = std::max(stall_max_ms, st.excess());
        auto& [count, longest] = by_kind[st.kind()];
        ++count;
        longest = std::max(longest, st.excess());
        if (stalls_tsv)
          stalls_tsv << c.label << "\t" << static_cast<double>(st.at) * ms_per_sample << "\t" << st.next_word << "\t"
                     << st.silence_ms << "\t" << st.one_call_ms << "\t" << st.waited_ms << "\t" << st.excess() << "\t" << st.kind() << "\n";
      }
      for (const auto& u : s.underruns) stream_waited_ms += u.ms;
      // The same measure between the two one-call runs: what eSpeak NG's own variation would count.
      int one_call_excess = 0;
      for (const auto& [word, pause] : b.word_pause_ms)
        if (a.word_pause_ms.count(word) && pause - a.word_pause_ms.at(word) >= options.stall_min_ms) ++one_call_excess;
      const std::string problems = a.problem + (a.problem.empty() || s.problem.empty() ? "" : "; ") + s.problem +
                                   (b.problem.empty() ? "" : "; " + b.problem);
      std::printf("%-10s %10zu %10d %10d %10.1f %12s\n", c.label.c_str(), a.boundaries.size(), matched, refusals,
                  waited, problems.empty() ? "none" : problems.c_str());
      cases_json += (cases_json.empty() ? "" : ",") + JsonLine()
                                                         .add("label", c.label)
                                                         .add("boundaries", static_cast<std::int64_t>(a.boundaries.size()))
                                                         .add("stream_boundaries", static_cast<std::int64_t>(s.boundaries.size()))
                                                         .add("matched", matched)
                                                         .add("refusals", refusals)
                                                         .add("one_call_samples", static_cast<std::int64_t>(a.samples))
                                                         .add("stream_samples", static_cast<std::int64_t>(s.samples))
                                                         .add("waited_ms", waited)
                                                         .add("waited_outside_pauses_ms", s.waited_elsewhere_ms)
                                                         .add("stream_ms", static_cast<double>(s.samples) * ms_per_sample + stream_waited_ms)
                                                         .add("first_sound_ms", s.first_sound_ms)
                                                         .add("text_bytes", static_cast<std::int64_t>(text.size()))
                                                         .add("one_call_ms", static_cast<double>(a.samples) * ms_per_sample)
                                                         .add("stalls", static_cast<std::int64_t>(found.size()))
                                                         .add("stall_ms", stall_ms)
                                                         .add("stall_max_ms", stall_max_ms)
                                                         .add("stalls_inside", by_kind["inside"].first)
                                                         .add("stall_inside_max_ms", by_kind["inside"].second)
                                                         .add("stalls_boundary", by_kind["boundary"].first)
                                                         .add("stall_boundary_max_ms", by_kind["boundary"].second)
                                                         .add("one_call_b_longer", one_call_excess)
                                                         .add("problems", problems)
                                                         .str();
    }
    if (!options.json_path.empty()) {
      std::ofstream json(options.json_path);
      json << JsonLine()
                  .add("threshold", options.threshold)
                  .add("min_ms", options.min_ms)
                  .add("stall_min_ms", options.stall_min_ms)
                  .add("sample_rate", engine.sample_rate())
                  .add_raw("cases", "[" + cases_json + "]")
                  .str()
           << "\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "avspeech_stream_gaps: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
