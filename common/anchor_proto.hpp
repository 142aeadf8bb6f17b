#pragma once
// Conversion between audio clock anchors and their protobuf form. Each enum is converted
// name by name: a value added on one side and not the other fails to compile here
// (-Wswitch) rather than arriving as some other value.
#include "avspeech/v1/protocol.pb.h"
#include "common/audio_anchor.hpp"

namespace avspeech {

v1::AudioAnchor to_proto(const AudioAnchor& anchor);
// Values outside the enums become stopped / periodic.
AudioAnchor from_proto(const v1::AudioAnchor& message);

v1::PlaybackState to_proto(PlaybackState state);
PlaybackState from_proto(v1::PlaybackState state);  // unknown values: stopped
v1::AnchorReason to_proto(AudioAnchor::Reason reason);
AudioAnchor::Reason from_proto(v1::AnchorReason reason);  // unknown values: periodic

}  // namespace avspeech
