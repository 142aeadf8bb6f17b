// The model's enums and the protocol's, converted name by name: every value of each side
// has its counterpart of the same name, and a value the model does not know is refused or
// falls back as documented, never taken for another.
// ctest-labels: unit
#include <catch2/catch.hpp>

#include <cctype>
#include <string>

#include "common/anchor_proto.hpp"
#include "common/timeline_proto.hpp"

using namespace avspeech;

namespace {
// "ANCHOR_STARTED" -> "started": the proto name without its prefix, lower case.
std::string model_name(const std::string& proto_name, const std::string& prefix) {
  std::string out = proto_name.substr(prefix.size());
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}
}  // namespace

TEST_CASE("every viseme goes to the wire as the one of its name, and back") {
  for (const Viseme v : all_visemes()) {
    INFO(viseme_name(v));
    CHECK(v1::Viseme_Name(to_proto(v)) == viseme_name(v));
    CHECK(from_proto(to_proto(v)) == v);
  }
  CHECK(static_cast<std::size_t>(v1::Viseme_ARRAYSIZE) == kVisemeCount);
  CHECK_FALSE(from_proto(static_cast<v1::Viseme>(kVisemeCount)).has_value());
  v1::TimelineChunk chunk;
  chunk.add_visemes()->set_viseme(static_cast<v1::Viseme>(99));
  CHECK_THROWS_AS(from_proto(chunk), std::invalid_argument);
}

TEST_CASE("every anchor reason and playback state keeps its name on the wire") {
  using Reason = AudioAnchor::Reason;
  for (const Reason r : {Reason::started, Reason::ended, Reason::stopped, Reason::paused, Reason::resumed,
                         Reason::underrun, Reason::recovered, Reason::periodic}) {
    INFO(reason_name(r));
    CHECK(model_name(v1::AnchorReason_Name(to_proto(r)), "ANCHOR_") == reason_name(r));
    CHECK(from_proto(to_proto(r)) == r);
  }
  for (int value = v1::AnchorReason_MIN; value <= v1::AnchorReason_MAX; ++value) {
    const auto proto = static_cast<v1::AnchorReason>(value);
    CHECK(to_proto(from_proto(proto)) == proto);
  }
  for (const PlaybackState s :
       {PlaybackState::stopped, PlaybackState::playing, PlaybackState::paused, PlaybackState::stalled}) {
    INFO(state_name(s));
    CHECK(model_name(v1::PlaybackState_Name(to_proto(s)), "PLAYBACK_") == state_name(s));
    CHECK(from_proto(to_proto(s)) == s);
  }
  for (int value = v1::PlaybackState_MIN; value <= v1::PlaybackState_MAX; ++value) {
    const auto proto = static_cast<v1::PlaybackState>(value);
    CHECK(to_proto(from_proto(proto)) == proto);
  }
}

TEST_CASE("an anchor from a newer peer with values this side does not know reads as periodic and stopped") {
  v1::AudioAnchor m;
  m.set_utterance(4);
  m.set_position(100);
  m.set_reason(static_cast<v1::AnchorReason>(42));
  m.set_state(static_cast<v1::PlaybackState>(42));
  const AudioAnchor a = from_proto(m);
  CHECK(a.utterance == 4);
  CHECK(a.position == 100);
  CHECK(a.reason == AudioAnchor::Reason::periodic);
  CHECK(a.state == PlaybackState::stopped);
}
