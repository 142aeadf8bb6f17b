#include "server/service/handlers/calibrate_handler.hpp"

namespace avspeech {

void CalibrateHandler::handle(ServiceClient& client, const v1::Request& request, Reply& reply) {
  const v1::Calibrate& c = request.calibrate();
  std::shared_ptr<ClickTrack> track;
  try {
    track = std::make_shared<ClickTrack>(clicks_, c.clicks(), std::chrono::milliseconds(c.interval_ms()),
                                         queue_.sample_rate());
  } catch (const std::invalid_argument& e) {
    return reply.error(v1::ERROR_INVALID_ARGUMENT, e.what());
  }
  const auto start = c.has_start_at_server_ns() ? std::optional(c.start_at_server_ns()) : std::nullopt;
  if (auto accepted = queue_.enqueue(reply, std::move(track), c.interrupt(), start)) {
    log_.info(client.link->peer() + ": calibration clicks queued as utterance " + std::to_string(accepted->utterance()));
    v1::Result result;
    *result.mutable_calibrate() = *accepted;
    reply.result(std::move(result));
  }
}

}  // namespace avspeech
