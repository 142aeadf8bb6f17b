#include "server/service/handlers/get_status_handler.hpp"

namespace avspeech {

void GetStatusHandler::handle(ServiceClient&, const v1::Request&, Reply& reply) {
  v1::Result r;
  *r.mutable_status() = status_.now();
  reply.result(std::move(r));
}

}  // namespace avspeech
