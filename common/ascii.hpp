#pragma once
// ASCII letter case for names the protocol, the data files and the configs compare (voice and
// language names, emotions, header names, abbreviations): locale-independent, so a program
// whose C locale was set (eSpeak NG, SDL, a user's LC_ALL) compares them the same; other
// bytes, UTF-8 included, pass unchanged.
#include <string>
#include <string_view>

namespace avspeech {

constexpr char ascii_lowercase(char c) { return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c; }

inline std::string ascii_lowercase(std::string_view text) {
  std::string out(text);
  for (char& c : out) c = ascii_lowercase(c);
  return out;
}

}  // namespace avspeech
