#include "common/speech_engine/listen/decoder_pool.hpp"

namespace avspeech {

DecoderPool::~DecoderPool() {
  for (auto& t : preparing_) t.join();
}

std::unique_ptr<PocketsphinxDecoder> DecoderPool::borrow(const std::string& key, const Make& make) {
  {
    const std::lock_guard lock(mutex_);
    if (const auto it = idle_.find(key); it != idle_.end()) {
      auto decoder = std::move(it->second);
      idle_.erase(it);
      return decoder;
    }
  }
  return make();
}

void DecoderPool::give_back(const std::string& key, std::unique_ptr<PocketsphinxDecoder> decoder) {
  if (!decoder || decoder->in_utterance()) return;  // (mid-utterance: not reusable, freed)
  decoder->reset_adaptation();
  const std::lock_guard lock(mutex_);
  if (idle_.count(key) < kIdlePerKey) idle_.emplace(key, std::move(decoder));
}

void DecoderPool::prepare(const std::string& key, Make make) {
  const std::lock_guard lock(mutex_);
  preparing_.emplace_back([this, key, make = std::move(make)] {
    try {
      give_back(key, make());
    } catch (const std::exception&) {
      // borrow() makes one again and reports why it could not
    }
  });
}

}  // namespace avspeech
