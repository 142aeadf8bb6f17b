#pragma once
// Conversion between audio clock anchors and their protobuf form.
#include "avspeech/v1/protocol.pb.h"
#include "common/audio_anchor.hpp"

namespace avspeech {

v1::AudioAnchor to_proto(const AudioAnchor& anchor);
// Values outside the enums become stopped / periodic.
AudioAnchor from_proto(const v1::AudioAnchor& message);

}  // namespace avspeech
