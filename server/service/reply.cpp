#include "server/service/reply.hpp"

namespace avspeech {

void Reply::result(v1::Result result) {
  ++answers_;
  result.set_request_id(request_id_);
  v1::Envelope e;
  *e.mutable_result() = std::move(result);
  link_.send(e);
}

void Reply::done() {
  v1::Result r;
  r.mutable_done();
  result(std::move(r));
}

void Reply::error(v1::ErrorCode code, const std::string& message) {
  ++answers_;
  send_error(link_, code, message, request_id_);
}


}  // namespace avspeech
