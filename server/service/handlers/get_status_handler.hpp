#pragma once
// GetStatus: what plays, what waits, the expression, the connections, the audio output.
#include "server/service/request_handler.hpp"
#include "server/service/status_report.hpp"

namespace avspeech {

class GetStatusHandler final : public RequestHandler {
 public:
  explicit GetStatusHandler(const StatusReport& status) : status_(status) {}

  std::vector<v1::Request::ActionCase> actions() const override { return {v1::Request::kGetStatus}; }
  Permission permission() const override { return Permission::anyone; }
  void handle(ServiceClient& client, const v1::Request& request, Reply& reply) override;

 private:
  const StatusReport& status_;
};

}  // namespace avspeech
