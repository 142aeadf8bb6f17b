#include "server/service/handlers/speak_handler.hpp"

namespace avspeech {

void SpeakHandler::handle(ServiceClient&, const v1::Request& request, Reply& reply) {
  const v1::Speak& s = request.speak();
  if (s.text().size() > max_text_bytes_)
    return reply.error(v1::ERROR_INVALID_ARGUMENT, "text is " + std::to_string(s.text().size()) +
                                                       " bytes; the limit is " + std::to_string(max_text_bytes_));
  SpeechRequest r;
  r.text = s.text();
  r.ssml = s.ssml();
  r.voice = s.voice().empty() ? default_voice_ : s.voice();
  if (s.has_rate()) r.rate_wpm = s.rate();
  if (s.has_pitch()) r.pitch = s.pitch();
  if (s.has_volume()) r.volume = s.volume();
  const auto start = s.has_start_at_server_ns() ? std::optional(s.start_at_server_ns()) : std::nullopt;
  if (auto accepted = queue_.enqueue(reply, std::move(r), s.interrupt(), start)) {
    v1::Result result;
    *result.mutable_speak() = *accepted;
    reply.result(std::move(result));
  }
}

}  // namespace avspeech
