#include "common/speech_engine/listen/phone_table.hpp"

#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace avspeech {

std::string PhoneTable::key(std::string_view phone) {
  std::string upper(phone);
  // ASCII only: ARPAbet names and the noise phones' "+" are ASCII, IPA values are not keys.
  for (char& c : upper)
    if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
  return upper;
}

PhoneTable PhoneTable::load(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("phone table: cannot read " + file.string());
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error("phone table " + file.string() + ": " + e.what());
  }
  const auto phones = j.find("phones");
  const auto silence = j.find("silence");
  if (phones == j.end() || !phones->is_object() || silence == j.end() || !silence->is_array())
    throw std::runtime_error("phone table " + file.string() + ": needs a \"phones\" object and a \"silence\" list");
  PhoneTable table;
  for (const auto& [phone, ipa] : phones->items()) {
    if (!ipa.is_string() || ipa.get<std::string>().empty())
      throw std::runtime_error("phone table " + file.string() + ": " + phone + " needs a non-empty IPA string");
    table.ipa_[key(phone)] = ipa.get<std::string>();
  }
  for (const auto& phone : *silence) {
    if (!phone.is_string()) throw std::runtime_error("phone table " + file.string() + ": silence lists strings");
    table.ipa_[key(phone.get<std::string>())] = "";
  }
  return table;
}

std::optional<std::string> PhoneTable::ipa(std::string_view phone) const {
  const auto it = ipa_.find(key(phone));
  if (it == ipa_.end()) return std::nullopt;
  return it->second;
}

void PhoneTable::set(std::string_view phone, std::string ipa) { ipa_[key(phone)] = std::move(ipa); }

}  // namespace avspeech
