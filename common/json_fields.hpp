#pragma once
// Checked values out of a JSON configuration (nlohmann-json), for the files and config
// objects that carry tunables: each error names the configuration and the key, so that a
// misspelt or out-of-range value is reported, never silently taken.
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace avspeech {

class JsonFields {
 public:
  explicit JsonFields(std::string what) : what_(std::move(what)) {}

  [[noreturn]] void bad(const std::string& key, const std::string& why) const {
    throw std::invalid_argument(what_ + " \"" + key + "\": " + why);
  }
  std::string text(const nlohmann::json& v, const std::string& key) const {
    if (!v.is_string()) bad(key, "expected a string");
    return v.get<std::string>();
  }
  bool boolean(const nlohmann::json& v, const std::string& key) const {
    if (!v.is_boolean()) bad(key, "expected true or false");
    return v.get<bool>();
  }
  double number(const nlohmann::json& v, const std::string& key, double low, double high) const {
    if (!v.is_number()) bad(key, "expected a number");
    const double d = v.get<double>();
    if (!(d >= low && d <= high)) bad(key, "expected " + std::to_string(low) + " to " + std::to_string(high));
    return d;
  }
  // A whole count (or a duration in its unit) within [low, high].
  template <typename T>
  T count(const nlohmann::json& v, const std::string& key, double low, double high) const {
    const double d = number(v, key, low, high);
    if (d != static_cast<double>(static_cast<long long>(d))) bad(key, "expected a whole number");
    return static_cast<T>(d);
  }

 private:
  std::string what_;
};

}  // namespace avspeech
