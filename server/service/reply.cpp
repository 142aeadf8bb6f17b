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

void send_error(ClientLink& link, v1::ErrorCode code, const std::string& message, std::uint64_t request_id) {
  v1::Envelope e;
  e.mutable_error()->set_code(code);
  e.mutable_error()->set_message(message);
  e.mutable_error()->set_request_id(request_id);
  link.send(e);
}

}  // namespace avspeech
