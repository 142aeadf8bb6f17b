// The client core on its own, without sockets: the display model's rules for timelines
// (start, continue, late-join bundle, overlap, repeat, final, gap), its views that outlive
// later chunks, and the protocol state machine's hello, clock exchange (warm-up, matching
// replies by t1), answers and refusals, fed byte by byte.
// ctest-labels: unit
#include <catch2/catch.hpp>

#include <limits>

#include "client/core/display_model.hpp"
#include "client/core/overlay_text.hpp"
#include "client/core/model_messages.hpp"
#include "client/core/protocol_client.hpp"
#include "common/framing.hpp"
#include "common/protocol_constants.hpp"
#include "common/timeline_proto.hpp"

using namespace avspeech;

namespace {

// A chunk of `n` 100-sample phonemes starting at `begin`, each its own viseme.
TimelineChunk chunk(SampleIndex begin, int n, bool final = false, std::uint32_t first_index = 0) {
  TimelineChunk c;
  c.begin = begin;
  c.end = begin + 100 * n;
  c.final = final;
  for (int i = 0; i < n; ++i) {
    const SampleIndex start = begin + 100 * i;
    c.phonemes.push_back({"a", start, 100});
    c.visemes.push_back({Viseme::aa, start, 100, first_index + static_cast<std::uint32_t>(i)});
  }
  return c;
}

TimelineChunk joined(const TimelineChunk& a, const TimelineChunk& b) {
  TimelineChunk whole = a;
  extend(whole, b);
  return whole;
}

}  // namespace

TEST_CASE("display model: the timeline rules") {
  DisplayModel model(2);
  model.on_connected();
  CHECK(model.add_timeline(1, 22050, chunk(0, 3)) == ChunkOutcome::started);
  CHECK(model.add_timeline(1, 22050, chunk(300, 2, false, 3)) == ChunkOutcome::extended);
  CHECK(model.timeline(1)->covered_end() == 500);

  SECTION("a repeat of what is known changes nothing") {
    CHECK(model.add_timeline(1, 22050, chunk(300, 2, false, 3)) == ChunkOutcome::repeated);
    CHECK(model.add_timeline(1, 22050, joined(chunk(0, 3), chunk(300, 2, false, 3))) == ChunkOutcome::repeated);
    CHECK(model.timeline(1)->phonemes().size() == 5);
  }
  SECTION("a late joiner's whole timeline that reaches further takes what lies beyond") {
    const TimelineChunk whole = joined(joined(chunk(0, 3), chunk(300, 2, false, 3)), chunk(500, 2, false, 5));
    CHECK(model.add_timeline(1, 22050, whole) == ChunkOutcome::extended);
    CHECK(model.timeline(1)->covered_end() == 700);
    CHECK(model.timeline(1)->phonemes().size() == 7);
    CHECK(model.timeline(1)->phonemes()[5].start == 500);
  }
  SECTION("an empty final chunk at the known end closes the timeline; after the final one, nothing more") {
    TimelineChunk last;
    last.begin = last.end = 500;
    last.final = true;
    last.marks = {{"done", 500}};
    CHECK(model.add_timeline(1, 22050, last) == ChunkOutcome::extended);
    CHECK(model.timeline(1)->finished());
    CHECK(model.timeline(1)->marks().size() == 1);
    CHECK(model.add_timeline(1, 22050, last) == ChunkOutcome::repeated);
    CHECK(model.add_timeline(1, 22050, chunk(500, 1, true, 5)) == ChunkOutcome::invalid);
    CHECK(model.timeline(1)->covered_end() == 500);
  }
  SECTION("a chunk overlapping the known end contributes only what lies beyond it") {
    CHECK(model.add_timeline(1, 22050, joined(chunk(300, 2, false, 3), chunk(500, 1, true, 5))) ==
          ChunkOutcome::extended);
    CHECK(model.timeline(1)->covered_end() == 600);
    CHECK(model.timeline(1)->finished());
    CHECK(model.timeline(1)->phonemes().size() == 6);
  }
  SECTION("a chunk after a gap is ignored, keeping what is known") {
    CHECK(model.add_timeline(1, 22050, chunk(600, 1, false, 6)) == ChunkOutcome::gap);
    CHECK(model.timeline(1)->covered_end() == 500);
  }
  SECTION("an utterance first seen mid-way waits for a chunk from its start") {
    CHECK(model.add_timeline(2, 22050, chunk(400, 1)) == ChunkOutcome::gap);
    CHECK(model.timeline(2) == nullptr);
  }
  SECTION("only the newest utterances are kept") {
    CHECK(model.add_timeline(2, 22050, chunk(0, 1)) == ChunkOutcome::started);
    CHECK(model.add_timeline(3, 22050, chunk(0, 1)) == ChunkOutcome::started);
    CHECK(model.timeline(1) == nullptr);
    CHECK(model.timeline(3) != nullptr);
  }
  SECTION("a chunk that does not fit the model is refused") {
    TimelineChunk bad = chunk(500, 2, false, 5);
    std::swap(bad.phonemes[0], bad.phonemes[1]);
    CHECK(model.add_timeline(1, 22050, bad) == ChunkOutcome::invalid);
    CHECK(model.add_timeline(1, 0, chunk(500, 1)) == ChunkOutcome::invalid);
    CHECK(model.timeline(1)->covered_end() == 500);
  }
  SECTION("a new server (welcome) forgets the old one's utterances and anchors") {
    model.on_connected();
    CHECK(model.timeline(1) == nullptr);
  }
}

TEST_CASE("display model: a view keeps its timeline while later chunks arrive") {
  DisplayModel model;
  model.on_connected();
  model.add_clock_sample({1000, 1000, 1000, 1000});  // offset 0
  model.add_anchor({from_ns(0), 7, 0, 22'050'000, PlaybackState::playing, AudioAnchor::Reason::started});
  model.add_timeline(7, 22050, chunk(0, 2));
  const SpeechView held = model.view(local_from_ns(1000));
  REQUIRE(held.timeline);
  CHECK(held.reading.utterance == 7);
  const UtteranceTimeline* before = held.timeline.get();
  model.add_timeline(7, 22050, chunk(200, 2, true, 2));
  // The held view still sees exactly what it saw; a new view sees the extended timeline.
  CHECK(held.timeline->covered_end() == 200);
  CHECK(held.timeline->phonemes().size() == 2);
  const SpeechView fresh = model.view(local_from_ns(1000));
  CHECK(fresh.timeline->covered_end() == 400);
  CHECK(fresh.timeline.get() != before);
  // Nobody holds the old one now: the next chunk of a new utterance extends in place.
  model.add_timeline(8, 22050, chunk(0, 1));
  const UtteranceTimeline* only = model.timeline(8).get();
  model.add_timeline(8, 22050, chunk(100, 1, true, 1));
  CHECK(model.timeline(8).get() == only);
}

TEST_CASE("display model: what is heard, from the clock and the anchors") {
  DisplayModel model;
  CHECK_FALSE(model.view(local_from_ns(5)).clock_ready);
  model.on_connected();
  // The server's clock is 1 s ahead of this client's; the exchange took 2 us each way.
  model.add_clock_sample({10'000, 1'000'012'000, 1'000'013'000, 15'000});
  model.add_anchor({from_ns(1'000'000'000), 3, 100, 22'050'000, PlaybackState::playing, AudioAnchor::Reason::started});
  model.add_timeline(3, 22050, chunk(0, 50));
  // 0.1 s after the anchor: 100 + 2205 samples in.
  const SpeechView v = model.view(local_from_ns(100'012'500));
  REQUIRE(v.clock_ready);
  CHECK(v.offset_ns == 1'000'000'000);
  CHECK(v.reading.utterance == 3);
  CHECK(v.reading.position == Approx(2305).margin(0.5));
  CHECK(v.timeline->phoneme_index_at(2305) == 23u);
  CHECK(model.heard_at(from_ns(1'100'000'000)).reading.utterance == 3);  // by the rules alone
  CHECK(model.heard_at(from_ns(999'999'999)).reading.utterance == 0);    // before the anchor
  model.on_disconnected();
  CHECK(model.view(local_from_ns(100'012'500)).reading.utterance == 0);  // no anchors: nothing is heard, the face rests
}

TEST_CASE("display model: how far the clock moved since it settled, whatever the clocks' epochs") {
  DisplayModel model;
  model.on_connected();
  // A browser page's clock: the server's is 1,506.584 s ahead of it (the page's age).
  constexpr std::int64_t kApart = 1'506'584'103'000;
  CHECK(display::overlay_text({}, model.view(local_from_ns(5)), 60).status.find("clock settling") != std::string::npos);
  for (std::int64_t t = 1'000'000; t < 9'000'000; t += 1'000'000)
    model.add_clock_sample({t, t + kApart + 20'000, t + kApart + 21'000, t + 41'000});
  SpeechView v = model.view(local_from_ns(9'500'000));
  REQUIRE(v.clock_settled);
  CHECK(v.offset_ns == kApart);
  CHECK(v.offset_moved_ns == 0);
  const std::string status = display::overlay_text({}, v, 60).status;
  INFO(status);
  CHECK(status.find("clock moved +0.000 ms since it settled") != std::string::npos);
  CHECK(status.find("1506") == std::string::npos);  // the clocks' distance means nothing on screen
  // The server's clock jumps 30 ms on (over the estimate's step threshold: it steps).
  for (std::int64_t t = 20'000'000; t < 300'000'000; t += 1'000'000)
    model.add_clock_sample({t, t + kApart + 30'020'000, t + kApart + 30'021'000, t + 41'000});
  v = model.view(local_from_ns(300'000'000));
  CHECK(v.offset_moved_ns == Approx(30'000'000).margin(100'000));
  // A new connection settles anew.
  model.on_connected();
  model.add_clock_sample({400'000'000, 400'000'000 + kApart + 30'020'000, 400'000'000 + kApart + 30'021'000, 400'041'000});
  CHECK(model.view(local_from_ns(400'100'000)).offset_moved_ns == 0);
}

TEST_CASE("display model: on a network too jittery for the settled bound, the clock settles after its first burst") {
  DisplayModel model;
  model.on_connected();
  const int burst = shipped_clock_options().burst_samples;
  REQUIRE(burst > 1);
  // Round trips of 10 ms, 4 ms of them one way more than the other: the bound stays near 5 ms.
  for (int i = 0; i < burst; ++i) {
    const std::int64_t t = (i + 1) * 30'000'000;
    CHECK_FALSE(model.view(local_from_ns(t)).clock_settled);
    model.add_clock_sample({t, t + 7'000'000, t + 7'001'000, t + 10'001'000});
  }
  const SpeechView v = model.view(local_from_ns((burst + 1) * 30'000'000));
  INFO("bound " << v.error_bound_ns << " ns");
  CHECK(v.error_bound_ns > 1'000'000);
  CHECK(v.clock_settled);
  CHECK(v.offset_moved_ns == 0);
}

TEST_CASE("display model: timelines, anchors and expressions from protocol messages") {
  DisplayModel model;
  model.on_connected();
  model.add_clock_sample({0, 0, 0, 0});  // server time = local time
  v1::Envelope e;
  e.mutable_expression()->set_emotion(v1::EMOTION_SAD);
  e.mutable_expression()->set_intensity_percent(250);
  CHECK(apply(model, e));
  CHECK(model.view(local_from_ns(0)).expression.expression == animation::Expression::sad);
  CHECK(model.view(local_from_ns(0)).expression.intensity == 1.0);

  // A timeline chunk goes into the model...
  v1::Envelope timeline;
  *timeline.mutable_timeline() = to_proto(chunk(0, 3), 5, 1000);
  CHECK(apply(model, timeline));
  REQUIRE(model.timeline(5));
  CHECK(model.timeline(5)->covered_end() == 300);
  CHECK(model.timeline(5)->sample_rate() == 1000);
  // ...and so does an anchor: 1 kHz from sample 0 at server time 0, so 0.15 s is sample 150.
  v1::Envelope anchor;
  anchor.mutable_anchor()->set_utterance(5);
  anchor.mutable_anchor()->set_rate_millihertz(1'000'000);
  anchor.mutable_anchor()->set_state(v1::PLAYBACK_PLAYING);
  anchor.mutable_anchor()->set_reason(v1::ANCHOR_STARTED);
  CHECK(apply(model, anchor));
  const SpeechView v = model.view(local_from_ns(150'000'000));
  CHECK(v.reading.utterance == 5);
  CHECK(v.reading.state == PlaybackState::playing);
  CHECK(v.reading.position == Approx(150));
  CHECK(v.timeline == model.timeline(5));
  // A chunk whose values are outside the model (an unknown viseme) is taken and ignored.
  v1::Envelope unknown = timeline;
  unknown.mutable_timeline()->set_utterance(6);
  unknown.mutable_timeline()->mutable_visemes(0)->set_viseme(static_cast<v1::Viseme>(99));
  CHECK(apply(model, unknown));
  CHECK(model.timeline(6) == nullptr);

  v1::Envelope other;
  other.mutable_result()->set_request_id(4);
  CHECK_FALSE(apply(model, other));
}

namespace {

struct Recorder final : ProtocolClient::Listener {
  std::vector<v1::Welcome> welcomes;
  std::vector<v1::Error> refusals;
  std::vector<ClockSample> samples;
  std::vector<v1::Envelope> messages;
  std::chrono::nanoseconds interval{std::chrono::milliseconds(30)};
  void on_welcome(const v1::Welcome& w) override { welcomes.push_back(w); }
  void on_refused(const v1::Error& e) override { refusals.push_back(e); }
  void on_clock_sample(const ClockSample& s) override { samples.push_back(s); }
  void on_message(const v1::Envelope& m) override { messages.push_back(m); }
  std::chrono::nanoseconds next_clock_interval() override { return interval; }
};

std::vector<v1::Envelope> decode(const std::string& bytes, WireFormat format) {
  FrameDecoder decoder(1 << 20);
  decoder.feed(bytes);
  std::vector<v1::Envelope> out;
  v1::Envelope m;
  while (decoder.next(m).kind == FrameDecoder::Result::Kind::message) out.push_back(m);
  CHECK(decoder.format() == format);
  return out;
}

// Feeds `bytes` one byte at a time, as the slowest network would.
bool trickle(ProtocolClient& client, const std::string& bytes, std::int64_t at) {
  for (const char c : bytes)
    if (!client.received(std::string_view(&c, 1), at)) return false;
  return true;
}

}  // namespace

TEST_CASE("protocol client: hello, the clock exchange, answers and other messages, byte by byte") {
  for (const WireFormat format : {WireFormat::binary, WireFormat::json}) {
    Recorder listener;
    ProtocolClient client({v1::ROLE_DISPLAY, "test display", "secret", format, true}, listener);
    client.connected(0);
    // The first write: the hello, with the clock exchange's warm-up. The real request waits
    // for the warm-up's reply (sent behind it, it would queue behind it on a jittery link),
    // then goes in a write of its own, stamped when it is taken.
    const auto first = decode(client.take_output(1'000), format);
    REQUIRE(first.size() == 2);
    CHECK(first[0].hello().protocol_version() == protocol::kVersion);
    CHECK(first[0].hello().role() == v1::ROLE_DISPLAY);
    CHECK(first[0].hello().token() == "secret");
    CHECK(first[1].clock_request().client_send_ns() == 1'000);
    CHECK_FALSE(client.has_output());
    CHECK(client.next_tick_ns() == 1'000 + 1'000'000'000);  // when the warm-up's reply is given up on

    const auto clock_reply = [](std::int64_t t1, std::int64_t t2, std::int64_t t3) {
      v1::Envelope e;
      e.mutable_clock_reply()->set_client_send_ns(t1);
      e.mutable_clock_reply()->set_server_receive_ns(t2);
      e.mutable_clock_reply()->set_server_send_ns(t3);
      return e;
    };
    std::string hello_answers;
    v1::Envelope welcome;
    welcome.mutable_welcome()->set_sample_rate(22050);
    for (const auto& m : {welcome, clock_reply(1'000, 4'000, 4'500)}) append_frame(m, format, hello_answers);
    REQUIRE(trickle(client, hello_answers, 1'400));
    CHECK(client.welcomed());
    CHECK(listener.welcomes.size() == 1);
    CHECK(listener.samples.empty());  // the warm-up's reply is dropped
    REQUIRE(client.has_output());
    const auto second = decode(client.take_output(1'500), format);
    REQUIRE(second.size() == 1);
    CHECK(second[0].clock_request().client_send_ns() == 1'500);  // stamped at take_output()
    CHECK_FALSE(client.has_output());
    CHECK(client.next_tick_ns() == 1'500 + 30'000'000);

    std::string from_server;
    v1::Envelope stranger, anchor;
    stranger.mutable_clock_reply()->set_client_send_ns(7);  // not a request of ours
    anchor.mutable_anchor()->set_utterance(9);
    for (const auto& m : {clock_reply(1'500, 5'000, 6'000), stranger, anchor}) append_frame(m, format, from_server);
    REQUIRE(trickle(client, from_server, 9'000));
    REQUIRE(listener.samples.size() == 1);
    CHECK(listener.samples[0].t1 == 1'500);
    CHECK(listener.samples[0].t4 == 9'000);
    CHECK(listener.samples[0].delay() == 6'500);
    REQUIRE(listener.messages.size() == 2);
    CHECK(listener.messages[0].clock_reply().client_send_ns() == 7);
    CHECK(listener.messages[1].anchor().utterance() == 9);

    // The next exchange comes when the listener's interval says, warmed up again.
    client.tick(1'500 + 29'999'999);
    CHECK_FALSE(client.has_output());
    client.tick(1'500 + 30'000'000);
    CHECK(client.has_output());
    CHECK(decode(client.take_output(31'000'500), format).at(0).clock_request().client_send_ns() == 31'000'500);
    CHECK_FALSE(client.has_output());
    // This warm-up's reply never comes (a flooded client's replies may be dropped): after a
    // second the real request goes anyway.
    client.tick(31'000'500 + 999'999'999);
    CHECK_FALSE(client.has_output());
    client.tick(31'000'500 + 1'000'000'000);
    REQUIRE(client.has_output());
    CHECK(decode(client.take_output(1'031'000'900), format).at(0).clock_request().client_send_ns() == 1'031'000'900);
    CHECK(client.next_tick_ns() == 1'031'000'900 + 30'000'000);

    v1::Request status;
    status.mutable_get_status();
    CHECK(client.request(status) == 1);
    CHECK(client.request(status) == 2);
    CHECK(decode(client.take_output(0), format).at(1).request().id() == 2);
  }
}

TEST_CASE("protocol client: an exchange asked for at once, without a warm-up when told so") {
  Recorder listener;
  ProtocolClient::Options options;
  options.warm_up_clock = false;
  ProtocolClient client(options, listener);
  client.connected(0);
  (void)client.take_output(0);
  CHECK_FALSE(client.has_output());
  client.exchange_clock();
  const auto sent = decode(client.take_output(42), WireFormat::binary);
  REQUIRE(sent.size() == 1);
  CHECK(sent[0].clock_request().client_send_ns() == 42);
  CHECK_FALSE(client.next_tick_ns());  // one exchange, no schedule
}

TEST_CASE("protocol client: a host's instant at the end of the range schedules nothing past it") {
  Recorder listener;
  ProtocolClient client({v1::ROLE_DISPLAY, "test display", "", WireFormat::binary, true}, listener);
  client.connected(0);
  constexpr std::int64_t kLast = std::numeric_limits<std::int64_t>::max();
  (void)client.take_output(kLast);  // the hello and the warm-up
  CHECK(client.next_tick_ns() == kLast);  // the warm-up's give-up instant, saturated
}

TEST_CASE("protocol client: without the handshake, the welcome and errors are messages like any other") {
  Recorder listener;
  ProtocolClient::Options options;
  options.handshake = false;
  ProtocolClient client(options, listener);
  client.connected(0);
  CHECK_FALSE(client.has_output());  // it says no hello of its own
  v1::Envelope error, welcome;
  error.mutable_error()->set_code(v1::ERROR_BAD_MESSAGE);
  welcome.mutable_welcome();
  std::string bytes;
  append_frame(error, WireFormat::binary, bytes);
  append_frame(welcome, WireFormat::binary, bytes);
  CHECK(client.received(bytes, 0));
  REQUIRE(listener.messages.size() == 2);
  CHECK(listener.messages[0].has_error());
  CHECK(listener.messages[1].has_welcome());
  CHECK(client.welcomed());
}

TEST_CASE("protocol client: a refused hello, and a broken stream, stop it") {
  Recorder listener;
  ProtocolClient client({}, listener);
  client.connected(0);
  (void)client.take_output(0);
  CHECK_FALSE(client.has_output());  // a control client keeps no clock unless asked
  v1::Envelope refusal;
  refusal.mutable_error()->set_code(v1::ERROR_UNAUTHORIZED);
  refusal.mutable_error()->set_message("this server needs an access token");
  CHECK_FALSE(client.received(encode_frame(refusal, WireFormat::binary), 0));
  CHECK(listener.refusals.size() == 1);
  CHECK(client.failure().find("access token") != std::string::npos);

  client.connected(0);  // a new connection starts clean
  CHECK(client.failure().empty());
  CHECK_FALSE(client.received(std::string("\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff", 11), 0));
  CHECK(client.failure().find("bad data") != std::string::npos);
}

TEST_CASE("protocol client: on a message transport, one unframed message each way") {
  for (const WireFormat format : {WireFormat::binary, WireFormat::json}) {
    Recorder listener;
    ProtocolClient::Options options;
    options.role = v1::ROLE_DISPLAY;
    options.format = format;
    options.keep_clock = true;
    options.framing = ProtocolClient::Framing::messages;
    ProtocolClient client(options, listener);
    client.connected(0);
    // The hello and the warm-up, each a message of its own; then the real request.
    const auto parse = [&](const std::string& message) {
      v1::Envelope e;
      REQUIRE(FrameDecoder::parse(message, format, e).kind == FrameDecoder::Result::Kind::message);
      return e;
    };
    const auto first = client.take_messages(1'000);
    REQUIRE(first.size() == 2);
    CHECK(parse(first[0]).hello().role() == v1::ROLE_DISPLAY);
    CHECK(parse(first[1]).clock_request().client_send_ns() == 1'000);
    CHECK(client.take_messages(1'200).empty());  // the warm-up's reply first

    v1::Envelope welcome, warm_up_reply, reply;
    warm_up_reply.mutable_clock_reply()->set_client_send_ns(1'000);
    CHECK(client.received_message(encode_message(warm_up_reply, format), format, 1'400));
    const auto second = client.take_messages(1'500);
    REQUIRE(second.size() == 1);
    CHECK(parse(second[0]).clock_request().client_send_ns() == 1'500);
    CHECK_FALSE(client.has_output());

    welcome.mutable_welcome()->set_sample_rate(22050);
    reply.mutable_clock_reply()->set_client_send_ns(1'500);
    reply.mutable_clock_reply()->set_server_receive_ns(5'000);
    reply.mutable_clock_reply()->set_server_send_ns(6'000);
    CHECK(client.received_message(encode_message(welcome, format), format, 8'000));
    CHECK(client.received_message(encode_message(reply, format), format, 9'000));
    CHECK(client.welcomed());
    REQUIRE(listener.samples.size() == 1);
    CHECK(listener.samples[0].t4 == 9'000);

    CHECK_FALSE(client.received_message("\xff\xff", WireFormat::binary, 0));  // not an Envelope
    CHECK(client.failure().find("bad data") != std::string::npos);
  }
}
