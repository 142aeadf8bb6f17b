#pragma once
// One kind of request (docs/protocol.md section 7). The speech service finds the handler by
// the request's action, checks that the client may ask for it, and hands it the request with
// the Reply through which it answers exactly once (a Result, or an Error).
//
// A handler is given what it acts on when it is made, and nothing more, so that a test can
// make it alone and drive it with fake ClientLinks (tests/support/fake_client_link.hpp). One
// that keeps state per client (the streams a client has open, issue 13) keeps it by the
// client's id, and lets it go, or finishes it, in on_client_gone.
#include <vector>

#include "avspeech/v1/protocol.pb.h"
#include "server/service/clients.hpp"
#include "server/service/reply.hpp"

namespace avspeech {

class RequestHandler {
 public:
  // Who may send a request (the service answers anyone else with ERROR_UNAUTHORIZED).
  enum class Permission {
    anyone,       // displays too: status, voices, events
    control,      // control clients
    calibration,  // control clients, and displays that presented the control token
  };

  virtual ~RequestHandler() = default;
  // The Request.action cases it answers; one handler may take several (pause and resume).
  virtual std::vector<v1::Request::ActionCase> actions() const = 0;
  virtual Permission permission() const = 0;
  virtual void handle(ServiceClient& client, const v1::Request& request, Reply& reply) = 0;
  // The client's connection has ended (its record goes after this returns).
  virtual void on_client_gone(const ServiceClient& /*client*/) {}
  // The service is stopping: timers end, nothing more is sent.
  virtual void stop() {}
};

}  // namespace avspeech
