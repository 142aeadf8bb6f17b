#pragma once
// The face's expression (SetExpression): what every display shows. Sent to the displays
// when it changes, and to each one when it joins.
#include "common/time.hpp"
#include "server/service/clients.hpp"

namespace avspeech {

class FaceExpression {
 public:
  explicit FaceExpression(Clients& clients) : clients_(clients) { current_.set_emotion(v1::EMOTION_NEUTRAL); }

  const v1::Expression& current() const { return current_; }
  // Takes effect `now`: stamped with it and broadcast.
  void set(const v1::Expression& expression, ServerTime now) {
    current_ = expression;
    current_.set_server_time_ns(to_ns(now));
    v1::Envelope e;
    *e.mutable_expression() = current_;
    clients_.broadcast_to_displays(e);
  }

 private:
  Clients& clients_;
  v1::Expression current_;
};

}  // namespace avspeech
