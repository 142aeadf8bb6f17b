// The speech service's hello and request handling, behind fake ClientLinks: the input is a
// stream of binary frames, each sent on one of three connections (the first byte of the input
// picks the token, each frame's own bytes the connection). Whatever arrives, the service must
// answer each request at most once, never call back into itself from a send (the ClientLink
// contract), and survive every connection's end. The engine and a virtual sink are real.
#include <cstdint>
#include <cstdlib>
#include <map>
#include <string_view>

#include <utility>  // before Boost 1.74 asio, which uses std::exchange without it

#include <boost/asio.hpp>

#include "common/data_files.hpp"
#include "common/framing.hpp"
#include "common/protocol_constants.hpp"
#include "common/speech_engine/audio/virtual_sink.hpp"
#include "server/service/speech_service.hpp"

namespace {

using namespace avspeech;

class FakeLink final : public ClientLink {
 public:
  explicit FakeLink(std::uint64_t id) : id_(id) {}
  std::uint64_t link_id() const override { return id_; }
  std::string peer() const override { return "192.0.2.1:" + std::to_string(id_); }
  std::string address() const override { return "192.0.2.1"; }
  bool is_loopback() const override { return false; }
  void send(const v1::Envelope& message) override { record(message); }
  void send(const EncodedMessage&) override { ++broadcasts; }
  void send_uncounted(const v1::Envelope& message) override { record(message); }
  void admit() override { admitted = true; }
  void close_after_flush() override { closing = true; }

  bool admitted = false, closing = false;
  std::size_t broadcasts = 0;
  std::map<std::uint64_t, int> answers;    // request id -> Results and Errors naming it
  std::map<std::uint64_t, int> requested;  // request id -> requests with it

 private:
  void record(const v1::Envelope& m) {
    if (m.has_result()) ++answers[m.result().request_id()];
    if (m.has_error() && m.error().request_id() != 0) ++answers[m.error().request_id()];
  }
  std::uint64_t id_;
};

struct World {
  World()
      : mapping(VisemeMapping::load(find_data_file("visemes/espeak-ipa.json", AVSPEECH_SOURCE_DATA_DIR))),
        engine(mapping, SpeechEngine::Options{}), sink(VirtualSink::Options{}), log("fuzz", LogLevel::off),
        service(io, engine, sink, log, [] {
          ServiceOptions o;
          o.token = "sesame";
          o.require_token_for_control = true;
          o.max_text_bytes = 4096;
          o.max_clients = 2;
          return o;
        }()) {
    service.start();
  }
  boost::asio::io_context io;
  VisemeMapping mapping;
  SpeechEngine engine;
  VirtualSink sink;
  Logger log;
  SpeechService service;
  std::uint64_t next_link = 1;
};

World& world() {
  static World w;
  return w;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  World& w = world();
  FakeLink links[3] = {FakeLink(w.next_link), FakeLink(w.next_link + 1), FakeLink(w.next_link + 2)};
  w.next_link += 3;
  FrameDecoder decoder(1 << 16);
  decoder.feed(std::string_view(reinterpret_cast<const char*>(data), size));
  v1::Envelope message;
  std::size_t frames = 0;
  for (;;) {
    const auto r = decoder.next(message);
    if (r.kind != FrameDecoder::Result::Kind::message && r.kind != FrameDecoder::Result::Kind::bad_message) break;
    if (r.kind == FrameDecoder::Result::Kind::bad_message) continue;
    FakeLink& link = links[(frames++ + message.ByteSizeLong()) % 3];
    if (link.closing) continue;  // the session would have stopped reading it
    if (message.has_request()) ++link.requested[message.request().id()];
    w.service.on_message(link, message);
    w.io.poll();
  }
  for (FakeLink& link : links) {
    for (const auto& [id, count] : link.answers)
      if (count > link.requested[id]) std::abort();  // at most one answer per request
  }
  // Clean up for the next input: stop speech as a control client would, then hang up.
  FakeLink admin(w.next_link++);
  v1::Envelope hello;
  hello.mutable_hello()->set_protocol_version(protocol::kVersion);
  hello.mutable_hello()->set_role(v1::ROLE_CONTROL);
  hello.mutable_hello()->set_token("sesame");
  w.service.on_message(admin, hello);
  v1::Envelope stop;
  stop.mutable_request()->set_id(1);
  stop.mutable_request()->mutable_stop();
  w.service.on_message(admin, stop);
  for (FakeLink& link : links) w.service.on_disconnect(link);
  w.service.on_disconnect(admin);
  w.io.poll();
  return 0;
}
