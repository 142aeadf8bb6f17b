#pragma once
// A ClientLink that keeps what the service sends it, for tests of the speech service and
// its request handlers without sockets (server/net/client_link.hpp).
#include <cstdint>
#include <string>
#include <vector>

#include "common/framing.hpp"
#include "server/net/client_link.hpp"

namespace avspeech::test {

class FakeClientLink final : public ClientLink {
 public:
  explicit FakeClientLink(std::uint64_t id, std::string address = "192.0.2.1") : id_(id), address_(std::move(address)) {}

  std::uint64_t link_id() const override { return id_; }
  std::string peer() const override { return address_ + ":" + std::to_string(40000 + id_); }
  std::string address() const override { return address_; }
  bool is_loopback() const override { return false; }
  void send(const v1::Envelope& message) override { received.push_back(message); }
  void send(const EncodedMessage& message) override {
    // Decoded from the very frame a session would write.
    FrameDecoder decoder(FrameDecoder::kMaxLimit);
    decoder.feed(*message.frame(WireFormat::binary));
    v1::Envelope decoded;
    if (decoder.next(decoded).kind == FrameDecoder::Result::Kind::message) received.push_back(decoded);
    ++broadcasts;
  }
  void send_uncounted(const v1::Envelope& message) override {
    received.push_back(message);
    ++uncounted;
  }
  void admit() override { admitted = true; }
  void close_after_flush() override { closing = true; }

  // What arrived, in order, and how (broadcast: encoded once for many; uncounted: a join bundle).
  std::vector<v1::Envelope> received;
  std::size_t broadcasts = 0;
  std::size_t uncounted = 0;
  bool admitted = false;
  bool closing = false;

  // The Results and Errors that name request `id`.
  std::vector<v1::Envelope> answers_to(std::uint64_t id) const {
    std::vector<v1::Envelope> out;
    for (const auto& m : received)
      if ((m.has_result() && m.result().request_id() == id) || (m.has_error() && m.error().request_id() == id))
        out.push_back(m);
    return out;
  }
  // The utterance events about `utterance`, in order.
  std::vector<v1::UtteranceEvent> events_of(std::uint64_t utterance) const {
    std::vector<v1::UtteranceEvent> out;
    for (const auto& m : received)
      if (m.has_utterance_event() && m.utterance_event().utterance() == utterance) out.push_back(m.utterance_event());
    return out;
  }

 private:
  std::uint64_t id_;
  std::string address_;
};

}  // namespace avspeech::test
