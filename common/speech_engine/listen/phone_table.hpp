#pragma once
// ARPAbet phones (PocketSphinx's en-us model, festival's US voices) as eSpeak NG's IPA, from
// data/visemes/arpabet-ipa.json, so that the usual viseme mapping (espeak-ipa.json) serves them.
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

namespace avspeech {

class PhoneTable {
 public:
  // Throws std::runtime_error when the file is missing or malformed.
  static PhoneTable load(const std::filesystem::path& file);

  // The phone's IPA, "" for silence and noise phones; nullopt for a phone the table does not
  // know. Case does not matter ("AH", "ah").
  std::optional<std::string> ipa(std::string_view phone) const;

  // Gives `phone` another IPA (a source whose use of a phone differs from the table's, such as
  // the recognizer's AH, which stands for schwa as well).
  void set(std::string_view phone, std::string ipa);

  std::size_t size() const { return ipa_.size(); }

 private:
  static std::string key(std::string_view phone);
  std::unordered_map<std::string, std::string> ipa_;  // upper-case phone -> IPA
};

}  // namespace avspeech
