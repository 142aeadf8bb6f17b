// avspeech render: synthesizes a text offline into a WAV file and its timeline as JSON.
#include <fstream>
#include <iostream>

#include <google/protobuf/util/json_util.h>

#include "client/cli/commands.hpp"
#include "client/cli/local_speech.hpp"
#include "common/timeline_proto.hpp"
#include "server/audio/wav_file_sink.hpp"
#include "server/playback/timeline_store.hpp"

namespace po = boost::program_options;

namespace avspeech::cli {

int render_command(const std::vector<std::string>& args) {
  SpeechOptions speech;
  std::string text, wav_path, timeline_path;
  po::options_description options("render options");
  add_speech_options(options, speech);
  options.add_options()
      ("text", po::value(&text)->required(), "the text (or SSML with --ssml)")
      ("wav", po::value(&wav_path), "write the audio to this WAV file")
      ("timeline", po::value(&timeline_path), "write the timeline to this JSON file (- for stdout)");
  po::positional_options_description positional;
  positional.add("text", 1);
  int status = 0;
  if (!parse_command_line(args, "usage: avspeech render TEXT --wav OUT.wav --timeline OUT.json", options, positional,
                          status))
    return status;
  if (wav_path.empty() && timeline_path.empty()) {
    std::cerr << "avspeech render: give --wav, --timeline or both\n";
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
    id = local.engine->submit(make_request(speech, text), std::make_shared<SinkWriter>(wav, store));
  } catch (const std::invalid_argument& e) {
    std::cerr << "avspeech render: " << e.what() << "\n";
    return 1;
  }
  const SynthesisOutcome outcome = store->wait_finished(id);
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
  return 0;
}

}  // namespace avspeech::cli
