#include "server/service/handlers/pause_resume_handler.hpp"

namespace avspeech {

void PauseResumeHandler::handle(ServiceClient&, const v1::Request& request, Reply& reply) {
  sink_.set_paused(request.has_pause());
  reply.done();
}

}  // namespace avspeech
