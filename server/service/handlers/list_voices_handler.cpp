#include "server/service/handlers/list_voices_handler.hpp"

namespace avspeech {

void ListVoicesHandler::handle(ServiceClient&, const v1::Request&, Reply& reply) {
  v1::Result r;
  for (const VoiceInfo& v : voices_) {
    auto* out = r.mutable_voices()->add_voices();
    out->set_name(v.name);
    out->set_identifier(v.identifier);
    for (const auto& l : v.languages) out->add_languages(l);
    out->set_gender(std::string(gender_name(v.gender)));
  }
  reply.result(std::move(r));
}

}  // namespace avspeech
