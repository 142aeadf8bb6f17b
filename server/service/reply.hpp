#pragma once
// The one answer to a request (docs/protocol.md section 7): a Result, or an Error that names
// the request's id.
#include <cstdint>
#include <string>

#include "server/net/client_link.hpp"

namespace avspeech {

class Reply {
 public:
  Reply(ClientLink& link, std::uint64_t request_id) : link_(link), request_id_(request_id) {}

  void result(v1::Result result);  // its request_id is set here
  void done();                     // a Result with Done
  void error(v1::ErrorCode code, const std::string& message);

  ClientLink& link() const { return link_; }
  std::uint64_t request_id() const { return request_id_; }
  // Results and Errors sent so far: exactly one once the request is handled.
  int answers() const { return answers_; }

 private:
  ClientLink& link_;
  std::uint64_t request_id_;
  int answers_ = 0;
};


}  // namespace avspeech
