#pragma once
// ListVoices: the engine's installed voices.
#include <vector>

#include "server/service/request_handler.hpp"
#include "common/speech_engine/synthesis/speech_request.hpp"

namespace avspeech {

class ListVoicesHandler final : public RequestHandler {
 public:
  explicit ListVoicesHandler(const std::vector<VoiceInfo>& voices) : voices_(voices) {}

  std::vector<v1::Request::ActionCase> actions() const override { return {v1::Request::kListVoices}; }
  Permission permission() const override { return Permission::anyone; }
  void handle(ServiceClient& client, const v1::Request& request, Reply& reply) override;

 private:
  const std::vector<VoiceInfo>& voices_;
};

}  // namespace avspeech
