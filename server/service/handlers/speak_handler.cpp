#include "server/service/handlers/speak_handler.hpp"

#include "server/service/handlers/speech_settings.hpp"

namespace avspeech {

void SpeakHandler::handle(ServiceClient&, const v1::Request& request, Reply& reply) {
  const v1::Speak& s = request.speak();
  if (s.text().size() > max_text_bytes_)
    return reply.error(v1::ERROR_INVALID_ARGUMENT, "text is " + std::to_string(s.text().size()) +
                                                       " bytes; the limit is " + std::to_string(max_text_bytes_));
  SpeechRequest r = speech_settings(s, default_voice_);
  r.text = s.text();
  const auto start = s.has_start_at_server_ns() ? std::optional(s.start_at_server_ns()) : std::nullopt;
  if (auto accepted = queue_.enqueue(reply, std::move(r), s.interrupt(), start)) {
    v1::Result result;
    *result.mutable_speak() = *accepted;
    reply.result(std::move(result));
  }
}

}  // namespace avspeech
