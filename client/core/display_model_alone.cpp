// The protobuf-free client core on its own, as the browser display will use it: a display
// model fed by hand (a clock sample, an anchor, two timeline chunks, as a page would after
// parsing the protocol's JSON), and frames composed from it at instants of the display's
// clock. Linked with avspeech_display_model alone: if the core needed protobuf, threads or
// sockets this would not link (tests/test_display_model_alone.sh checks what it links and
// runs it). Prints one line per frame and exits 1 if a frame shows the wrong sound.
#include <cstdio>

#include "client/core/display_model.hpp"
#include "client/core/frame_composer.hpp"

using namespace avspeech;

namespace {

// A face without a face file: rest everywhere, the jaw open for the open vowel, and each
// motion tunable at the lowest value a face may give (the core alone reads no data file).
animation::FaceModel plain_face() {
  animation::FaceParts parts;
  parts.name = "plain";
  for (const auto& t : animation::motion_tunable_fields()) parts.tunables.*t.field = t.lowest * t.file_unit;
  for (auto& d : parts.dominance) d = {0.5, 0.5};
  parts.visemes[static_cast<std::size_t>(Viseme::aa)][animation::PoseParam::jaw] = 0.8;
  return animation::FaceModel(std::move(parts), "built in");
}

// [begin, begin + 2205): one phoneme of `ipa` with its viseme (100 ms at 22050 Hz).
TimelineChunk chunk(SampleIndex begin, const char* ipa, Viseme viseme, std::uint32_t index, bool final) {
  TimelineChunk c;
  c.begin = begin;
  c.end = begin + 2205;
  c.final = final;
  c.phonemes = {{ipa, begin, 2205}};
  c.visemes = {{viseme, begin, 2205, index}};
  return c;
}

}  // namespace

int main() {
  DisplayModel model;
  model.on_connected();
  // The server's clock reads 5 s more than this display's; 10 us each way.
  model.add_clock_sample({1'000'000, 5'001'010'000, 5'001'011'000, 1'021'000});
  model.add_anchor({from_ns(6'000'000'000), 1, 0, 22'050'000, PlaybackState::playing, AudioAnchor::Reason::started});
  model.add_timeline(1, 22050, chunk(0, "m", Viseme::PP, 0, false));
  model.add_timeline(1, 22050, chunk(2205, "ɑ", Viseme::aa, 1, true));

  const auto motion = animation::make_motion_model("coarticulation", plain_face());
  const FrameComposer composer(*motion);
  struct Expected {
    std::int64_t local_ms;  // the display's clock: the anchor is at 1000 ms of it
    Viseme viseme;
  };
  const Expected frames[] = {{900, Viseme::sil}, {1050, Viseme::PP}, {1150, Viseme::aa}, {1250, Viseme::sil}};
  int wrong = 0;
  for (const Expected& e : frames) {
    const SpeechView view = model.view(local_from_ns(e.local_ms * 1'000'000));
    const Frame frame = composer.compose(view, 0.5);
    std::printf("local %lld ms: utterance %llu, position %lld, viseme %s, jaw %.3f\n",
                static_cast<long long>(e.local_ms), static_cast<unsigned long long>(frame.utterance),
                static_cast<long long>(frame.position), std::string(viseme_name(frame.viseme)).c_str(),
                frame.pose[animation::PoseParam::jaw]);
    if (frame.viseme != e.viseme) ++wrong;
  }
  if (wrong) std::printf("%d frame(s) showed the wrong viseme\n", wrong);
  return wrong ? 1 : 0;
}
