#pragma once
// The server's Status (Welcome, GetStatus): what plays now and how much waits, the face's
// expression, the connections and the audio output.
#include "common/speech_engine/audio/audio_sink.hpp"
#include "server/service/clients.hpp"
#include "server/service/face_expression.hpp"
#include "server/service/utterances.hpp"

namespace avspeech {

class StatusReport {
 public:
  StatusReport(AudioSink& sink, const Utterances& utterances, const FaceExpression& expression,
               const FaceLookDirection& look, const Clients& clients)
      : sink_(sink), utterances_(utterances), expression_(expression), look_(look), clients_(clients) {}

  v1::Status now() const;

 private:
  AudioSink& sink_;
  const Utterances& utterances_;
  const FaceExpression& expression_;
  const FaceLookDirection& look_;
  const Clients& clients_;
};

}  // namespace avspeech
