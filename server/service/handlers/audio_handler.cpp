#include "server/service/handlers/audio_handler.hpp"

#include <algorithm>

#include "common/speech_engine/listen/audio_utterance.hpp"
#include "common/speech_engine/listen/listen_data.hpp"
#include "common/speech_engine/listen/phone_recognizer.hpp"

namespace avspeech {
namespace {

PcmFormat format_of(const v1::AudioFormat& f) {
  PcmFormat format;
  format.sample_rate = f.sample_rate();
  format.channels = f.channels() == 0 ? 1 : static_cast<int>(std::min<std::uint32_t>(f.channels(), 1000));
  format.encoding = f.encoding() == v1::AudioFormat::F32LE ? PcmFormat::Encoding::f32le : PcmFormat::Encoding::s16le;
  return format;
}

// The options with their data files read, if they came without (tests; avspeechd reads them
// from its --data-dir at start-up).
AudioOptions with_data(AudioOptions options, int sample_rate) {
  if (!options.data) options.data = ListenData::load({}, sample_rate);
  return options;
}

}  // namespace

AudioHandler::AudioHandler(boost::asio::io_context& io, SpeechQueue& queue, Logger& log, AudioOptions options,
                           std::string default_voice, std::size_t max_text_bytes)
    : queue_(queue), log_(log), options_(with_data(std::move(options), queue.sample_rate())), default_voice_(std::move(default_voice)),
      max_text_bytes_(max_text_bytes),
      streams_(io, options_.idle_timeout,
               {"audio stream", [](const AudioStream::State& s) { return s.buffered_bytes > 0; },
                [this](UtteranceId id, const AudioStream::State& s, bool gone, const std::string& client) {
                  log_.info("audio " + std::to_string(id) + ": " +
                            (gone ? "its connection (" + client + ") ended without closing it; playing what arrived (" +
                                        std::to_string(s.received_bytes) + " bytes), then it ends"
                                  : "no audio for " + std::to_string(options_.idle_timeout.count()) +
                                        " ms; closed, what arrived plays"));
                }}) {
  if (!options_.prepare_recognizer) return;
  PhoneRecognizer::Options recognizer;
  recognizer.decoders = decoders_;
  recognizer.data = options_.data->recognizer;
  PhoneRecognizer::prepare(recognizer);
}

void AudioHandler::stop() { streams_.close_all(); }

void AudioHandler::on_client_gone(const ServiceClient& client) { streams_.client_gone(client); }

void AudioHandler::handle(ServiceClient& client, const v1::Request& request, Reply& reply) {
  switch (request.action_case()) {
    case v1::Request::kOpenAudio: return open(client, request.open_audio(), reply);
    case v1::Request::kAppendAudio:
      return append(client, request.append_audio().stream(), request.append_audio().pcm(), false, reply);
    case v1::Request::kCloseAudio:
      return append(client, request.close_audio().stream(), request.close_audio().pcm(), true, reply);
    default: return reply.error(v1::ERROR_INTERNAL, "not an audio request");
  }
}

void AudioHandler::open(ServiceClient& client, const v1::OpenAudio& request, Reply& reply) {
  if (const std::size_t n = streams_.open_by(client.id()); n >= options_.max_per_client)
    return reply.error(v1::ERROR_QUEUE_FULL, "this connection has " + std::to_string(n) +
                                                 " audio streams open, its limit; close one first");
  if (!request.has_format() || request.format().sample_rate() == 0)
    return reply.error(v1::ERROR_INVALID_ARGUMENT, "OpenAudio needs its format: the sample rate at least");
  const PcmFormat format = format_of(request.format());
  if (auto problem = pcm_format_problem(format)) return reply.error(v1::ERROR_INVALID_ARGUMENT, *problem);
  if (!piece_fits(request.pcm(), reply)) return;
  if (request.has_look_ahead_ms())
    if (auto problem = look_ahead_problem(options_.input, request.look_ahead_ms()))
      return reply.error(v1::ERROR_INVALID_ARGUMENT, *problem);

  SpeechRequest settings;
  settings.voice = request.voice().empty() ? default_voice_ : request.voice();
  settings.text = request.transcript();
  settings.ssml = request.ssml();
  if (settings.text.size() > max_text_bytes_)
    return reply.error(v1::ERROR_INVALID_ARGUMENT, "the transcript is " + std::to_string(settings.text.size()) +
                                                       " bytes; the limit is " + std::to_string(max_text_bytes_));
  auto audio = std::make_shared<AudioStream>(
      format, AudioStreamLimits{options_.input.max_buffered, options_.input.max_total});
  if (auto refused = audio->append(request.pcm())) return reply.error(refusal_code(refused->kind), refused->message);
  if (request.close()) audio->close();

  AudioUtteranceOptions task;
  task.stream = audio;
  if (!settings.text.empty()) task.transcript = settings;
  task.settings = options_.input;
  if (request.has_look_ahead_ms()) task.look_ahead = std::chrono::milliseconds(request.look_ahead_ms());
  task.recognizer_language = recognizer_knows_language(settings.voice);
  task.decoders = decoders_;
  task.data = options_.data;
  const auto start = request.has_start_at_server_ns() ? std::optional(request.start_at_server_ns()) : std::nullopt;
  const bool has_text = !settings.text.empty();
  auto accepted = queue_.enqueue(
      reply, SpeechQueue::TaskWork{std::make_shared<AudioUtterance>(std::move(task)), std::move(settings), has_text},
      request.interrupt(), start);
  if (!accepted) return;
  streams_.add(accepted->utterance(), client.id(), std::move(audio));
  v1::Result result;
  *result.mutable_audio() = *accepted;
  reply.result(std::move(result));
}

void AudioHandler::append(ServiceClient& client, std::uint64_t id, const std::string& pcm, bool close, Reply& reply) {
  const auto [found, stream] = streams_.find(client, id, reply);
  if (!stream) return;
  AudioStream& audio = *stream;
  if (!piece_fits(pcm, reply)) return;
  if (!pcm.empty())
    if (auto refused = audio.append(pcm)) return reply.error(refusal_code(refused->kind), refused->message);
  if (close)
    if (const std::size_t dropped = audio.close())
      return reply.error(v1::ERROR_INVALID_ARGUMENT,
                         "the audio ended inside a frame: its last " + std::to_string(dropped) +
                             " bytes were dropped; the stream is closed and the rest plays");
  answer_state(found, audio, reply);
}

bool AudioHandler::piece_fits(const std::string& pcm, Reply& reply) const {
  if (pcm.size() <= options_.max_piece_bytes) return true;
  reply.error(v1::ERROR_TOO_LARGE, "the piece of audio is " + std::to_string(pcm.size()) + " bytes; the limit is " +
                                       std::to_string(options_.max_piece_bytes));
  return false;
}

void AudioHandler::answer_state(UtteranceId id, const AudioStream& audio, Reply& reply) const {
  const AudioStream::State s = audio.state();
  v1::Result result;
  auto* state = result.mutable_audio_state();
  state->set_stream(id);
  state->set_received_ms(static_cast<std::uint64_t>(audio.duration_of(s.received_bytes).count()));
  state->set_buffered_ms(static_cast<std::uint64_t>(audio.duration_of(s.buffered_bytes).count()));
  state->set_closed(s.closed);
  reply.result(std::move(result));
}

}  // namespace avspeech
