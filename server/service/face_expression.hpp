#pragma once
// What every display shows beyond the timelines, set by control clients: the face's
// expression (SetExpression) and where it looks (Look). Sent to the displays when it
// changes, and to each one when it joins.
#include "common/time.hpp"
#include "server/service/clients.hpp"

namespace avspeech {

// `Field` is the envelope's member the setting travels in.
template <typename Message, Message* (v1::Envelope::*Field)()>
class DisplaySetting {
 public:
  DisplaySetting(Clients& clients, Message initial) : clients_(clients), current_(std::move(initial)) {}

  const Message& current() const { return current_; }
  // The setting as an envelope, for a display that joins.
  v1::Envelope envelope() const {
    v1::Envelope e;
    *(e.*Field)() = current_;
    return e;
  }
  // Takes effect `now`: stamped with it and broadcast.
  void set(const Message& message, ServerTime now) {
    current_ = message;
    current_.set_server_time_ns(to_ns(now));
    clients_.broadcast_to_displays(envelope());
  }

 private:
  Clients& clients_;
  Message current_;
};

class FaceExpression : public DisplaySetting<v1::Expression, &v1::Envelope::mutable_expression> {
 public:
  explicit FaceExpression(Clients& clients) : DisplaySetting(clients, neutral()) {}

 private:
  static v1::Expression neutral() {
    v1::Expression e;
    e.set_emotion(v1::EMOTION_NEUTRAL);
    return e;
  }
};

using FaceLookDirection = DisplaySetting<v1::Look, &v1::Envelope::mutable_look>;

}  // namespace avspeech
