#pragma once
// PocketSphinx decoders made once and lent out again. Making one loads the acoustic model and
// rewrites the phone loop's n-grams, 60-130 ms here; every utterance of audio without a
// transcript would wait that long before its finder could start, and a live voice would be
// heard that much later. The engine thread borrows a decoder per utterance and gives it back at
// the utterance's end, reset to how a new one starts, so that an utterance's phones do not
// depend on the ones before it.
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "common/speech_engine/listen/pocketsphinx_decoder.hpp"

namespace avspeech {

class DecoderPool {
 public:
  using Make = std::function<std::unique_ptr<PocketsphinxDecoder>()>;

  DecoderPool() = default;
  ~DecoderPool();  // waits for a decoder still being prepared
  DecoderPool(const DecoderPool&) = delete;
  DecoderPool& operator=(const DecoderPool&) = delete;

  // A decoder made with the configuration `key` names: one given back before, or a new one from
  // `make` (which may throw).
  std::unique_ptr<PocketsphinxDecoder> borrow(const std::string& key, const Make& make);
  // Takes back a decoder that is between utterances, reset to how a new one starts; beyond
  // kIdlePerKey idle ones it is freed instead.
  void give_back(const std::string& key, std::unique_ptr<PocketsphinxDecoder> decoder);
  // Makes one now, on a thread of its own, so that the first borrow need not wait (the server
  // does this when a live capture will need one). A failure is left for borrow to report.
  void prepare(const std::string& key, Make make);

  static constexpr std::size_t kIdlePerKey = 2;

 private:
  std::mutex mutex_;
  std::multimap<std::string, std::unique_ptr<PocketsphinxDecoder>> idle_;
  std::vector<std::thread> preparing_;
};

}  // namespace avspeech
