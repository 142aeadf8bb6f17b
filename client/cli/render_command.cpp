// avspeech render: synthesizes a text offline into a WAV file and its timeline as JSON.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include <google/protobuf/util/json_util.h>

#include "client/cli/commands.hpp"
#include "client/display/face_renderer.hpp"
#include "client/core/frame_composer.hpp"
#include "common/data_files.hpp"
#include "client/cli/local_speech.hpp"
#include "client/cli/audio_input.hpp"
#include "client/cli/audio_sender.hpp"
#include "common/timeline_proto.hpp"
#include "common/speech_engine/listen/audio_utterance.hpp"
#include "common/speech_engine/listen/listen_data.hpp"
#include "common/speech_engine/audio/wav_file_sink.hpp"
#include "common/speech_engine/playback/timeline_store.hpp"

namespace po = boost::program_options;

namespace avspeech::cli {
namespace {

struct FrameOptions {
  std::string dir;    // one PNG per frame
  std::string poses;  // one TSV line per frame: time, phoneme, viseme, every pose parameter, the head's and eyes' angles
  double fps = 30;
  int width = 640, height = 480;
  std::string motion = "coarticulation";
  std::string face;               // a face's name or file; "" the default face
  bool still = false;             // the face's life off
  std::uint64_t life_seed = 0;    // what a server's welcome would give
};

// The video frames at a fixed rate, drawn (or only posed) by the display's own face and
// motion code.
int write_frames(const UtteranceTimeline& timeline, const FrameOptions& o, const std::string& data_dir) {
  const auto face = animation::FaceModel::load(animation::FaceModel::find(o.face, data_dir), data_dir);
  const auto motion = animation::make_motion_model(o.motion, face);
  const FrameComposer composer(*motion, life::LifeLayer(o.still));
  std::unique_ptr<display::OffscreenFace> offscreen;
  if (!o.dir.empty()) {
    std::filesystem::create_directories(o.dir);
    offscreen = std::make_unique<display::OffscreenFace>(o.width, o.height, display::look_of(face));
  }
  std::ofstream poses;
  if (!o.poses.empty()) {
    poses.open(o.poses);
    poses << "# time_s\tphoneme\tviseme";
    for (const auto p : animation::all_params()) poses << "\t" << animation::param_name(p);
    // then the head's and the eyes' angles in degrees (and the head's rise in face units)
    for (const auto p : animation::all_params())
      if (!animation::param_unit_suffix(p).empty()) poses << "\t" << animation::param_name(p) << animation::param_unit_suffix(p);
    poses << "\n";
  }
  const double seconds = static_cast<double>(timeline.covered_end()) / timeline.sample_rate();
  const auto frames = static_cast<int>(std::ceil(seconds * o.fps)) + 1;
  for (int k = 0; k < frames; ++k) {
    const double t = k / o.fps;
    // The utterance as if it had started at time 0 of the server's clock.
    const Frame f = composer.compose_at(&timeline, static_cast<SampleIndex>(std::llround(t * timeline.sample_rate())),
                                        {}, LifeClock(t, o.life_seed));
    if (poses.is_open()) {
      poses << t << "\t" << (f.phoneme && !f.phoneme->ipa.empty() ? f.phoneme->ipa : "-") << "\t"
            << viseme_name(f.viseme);
      for (const auto p : animation::all_params()) poses << "\t" << f.pose[p];
      for (const auto p : animation::all_params())
        if (!animation::param_unit_suffix(p).empty()) poses << "\t" << f.pose[p] * animation::param_unit_range(p);
      poses << "\n";
    }
    if (!offscreen) continue;
    offscreen->render(f.pose);
    char name[32];
    std::snprintf(name, sizeof name, "frame-%05d.png", k);
    offscreen->save_png(std::filesystem::path(o.dir) / name);
  }
  if (poses.is_open() && !poses) {
    std::cerr << "avspeech render: cannot write " << o.poses << "\n";
    return 1;
  }
  std::cerr << "avspeech render: " << frames << " frames at " << o.fps << " fps"
            << (o.dir.empty() ? "" : " in " + o.dir) << (o.poses.empty() ? "" : ", poses in " + o.poses) << "\n";
  return 0;
}

// Queues `input` as an utterance of audio from elsewhere, analysed as fast as it is read (nothing
// plays, so nothing is held back), and feeds it in. Returns its id once all of it is in.
UtteranceId analyse_audio(SpeechEngine& engine, AudioInput& input, std::optional<SpeechRequest> transcript,
                          const SpeechOptions& speech, unsigned look_ahead_ms,
                          std::shared_ptr<UtteranceConsumer> consumer) {
  AudioUtteranceOptions options;
  options.data = ListenData::load(speech.data_dir, engine.sample_rate());
  if (look_ahead_ms > 0) {
    if (auto problem = look_ahead_problem(options.settings, look_ahead_ms))
      throw std::runtime_error("--look-ahead: " + *problem);
    options.look_ahead = std::chrono::milliseconds(look_ahead_ms);
  }
  const AudioStreamLimits limits{options.settings.max_buffered, options.settings.max_total};
  options.stream = std::make_shared<AudioStream>(input.format(), limits);
  options.transcript = std::move(transcript);
  options.paced_by_playback = false;
  if (!options.transcript) options.recognizer_language = recognizer_knows_language(speech.voice);
  if (options.transcript) engine.check(*options.transcript);
  AudioStream& stream = *options.stream;
  const UtteranceId id = engine.enqueue_task(std::make_shared<AudioUtterance>(std::move(options)), std::move(consumer));
  const std::size_t piece = audio_piece_bytes(input);
  for (std::string pcm = input.read(piece); !pcm.empty(); pcm = input.read(piece)) {
    while (auto refused = stream.append(pcm)) {
      if (refused->kind == StreamRefusal::Kind::not_open) return id;  // it ended early: its outcome says why
      if (refused->kind != StreamRefusal::Kind::buffer_full) throw std::runtime_error(refused->message);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));  // the engine takes it as it works
    }
  }
  stream.close();
  return id;
}

}  // namespace

int render_command(const std::vector<std::string>& args) {
  SpeechOptions speech;
  std::string text, wav_path, timeline_path;
  AudioOptions audio;
  FrameOptions frames;
  po::options_description options("render options");
  add_speech_options(options, speech);
  options.add_options()
      ("text", po::value(&text), "the text (or SSML with --ssml); with --audio, its transcript (optional)")
      ("wav", po::value(&wav_path), "write the audio to this WAV file (with --audio: at the engine's rate)")
      ("timeline", po::value(&timeline_path), "write the timeline to this JSON file (- for stdout)")
      ("frames", po::value(&frames.dir), "write one PNG per video frame into this directory")
      ("poses", po::value(&frames.poses), "write each frame's phoneme, viseme and pose to this TSV file")
      ("fps", po::value(&frames.fps)->default_value(30), "frame rate for --frames and --poses")
      ("width", po::value(&frames.width)->default_value(640), "frame width for --frames")
      ("height", po::value(&frames.height)->default_value(480), "frame height for --frames")
      ("motion", po::value(&frames.motion)->default_value("coarticulation"), "mouth motion for --frames")
      ("face", po::value(&frames.face), "the face drawn for --frames: a name in faces/ (e.g. photo) or a face file (default: the default face)")
      ("still", po::bool_switch(&frames.still), "no head motion or gaze, blinks on the rest schedule (the face's life off)")
      ("life-seed", po::value(&frames.life_seed)->default_value(0), "the seed the face's life is drawn from");
  add_audio_options(options, audio,
                    "instead of synthesizing TEXT, find the phonemes of this audio (a WAV file, or - for "
                    "standard input): aligned to TEXT when given, recognized when not (with --look-ahead, as the "
                    "server would with that look-ahead)");
  po::positional_options_description positional;
  positional.add("text", 1);
  int status = 0;
  if (!parse_command_line(args,
                          "usage: avspeech render TEXT --wav OUT.wav --timeline OUT.json\n"
                          "       avspeech render --audio IN.wav [TRANSCRIPT] --timeline OUT.json",
                          options, positional, status))
    return status;
  if (text.empty() && audio.path.empty()) {
    std::cerr << "avspeech render: no text (give TEXT, or --audio)\n";
    return 2;
  }
  if (wav_path.empty() && timeline_path.empty() && frames.dir.empty() && frames.poses.empty()) {
    std::cerr << "avspeech render: give --wav, --timeline, --frames, --poses or several\n";
    return 2;
  }

  std::unique_ptr<WavFileSink> sink;  // outlives the engine, whose thread writes into it
  LocalSpeech local(speech);
  const int rate = local.engine->sample_rate();
  // Without --wav the audio still goes through a sink, into /dev/null.
  sink = std::make_unique<WavFileSink>(wav_path.empty() ? "/dev/null" : wav_path, rate);
  WavFileSink& wav = *sink;
  auto store = std::make_shared<TimelineStore>();
  UtteranceId id = 0;
  try {
    if (audio.path.empty()) {
      id = local.engine->submit(make_request(speech, text), std::make_shared<SinkWriter>(wav, store));
    } else {
      AudioInput input(audio.path, audio.format);
      id = analyse_audio(*local.engine, input, text.empty() ? std::nullopt : std::optional(make_request(speech, text)),
                         speech, audio.look_ahead_ms, std::make_shared<SinkWriter>(wav, store));
    }
  } catch (const std::exception& e) {
    std::cerr << "avspeech render: " << e.what() << "\n";
    return 1;
  }
  const SynthesisOutcome outcome = store->wait_finished(id);
  for (const auto& note : outcome.notes) local.log.info(note);
  wav.close();
  if (outcome.end != SynthesisOutcome::End::completed) {
    std::cerr << "avspeech render: " << (outcome.error.empty() ? "cancelled" : outcome.error) << "\n";
    return 1;
  }
  if (!timeline_path.empty()) {
    v1::TimelineChunk message;
    store->with_timeline(id, [&](const UtteranceTimeline& t) { message = to_proto(t.as_chunk(), id, rate); });
    google::protobuf::util::JsonPrintOptions json;
    json.add_whitespace = true;
    json.preserve_proto_field_names = true;
    std::string out;
    (void)google::protobuf::util::MessageToJsonString(message, &out, json);
    if (timeline_path == "-") {
      std::cout << out;
    } else {
      std::ofstream file(timeline_path);
      file << out;
      if (!file) {
        std::cerr << "avspeech render: cannot write " << timeline_path << "\n";
        return 1;
      }
    }
  }
  for (const auto& p : outcome.unmapped) local.log.warn("phoneme \"" + p + "\" has no viseme mapping");
  if (!frames.dir.empty() || !frames.poses.empty()) {
    if (frames.fps <= 0 || frames.width < 16 || frames.height < 16) {
      std::cerr << "avspeech render: --fps must be positive and frames at least 16x16\n";
      return 2;
    }
    int result = 0;
    store->with_timeline(id, [&](const UtteranceTimeline& t) { result = write_frames(t, frames, speech.data_dir); });
    return result;
  }
  return 0;
}

}  // namespace avspeech::cli
