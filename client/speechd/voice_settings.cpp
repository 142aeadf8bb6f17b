#include "client/speechd/voice_settings.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>

#include "common/utf8.hpp"
#include "common/ascii.hpp"

namespace avspeech::speechd {

namespace {

std::optional<int> parameter_number(const std::string& value) {
  int n = 0;
  const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), n);
  if (ec != std::errc() || end != value.data() + value.size() || n < -100 || n > 100) return std::nullopt;
  return n;
}


// speech-dispatcher's -100..100 onto [low, high] with 0 at `middle`.
int scaled(int value, int low, int middle, int high) {
  return value < 0 ? middle + (middle - low) * value / 100 : middle + (high - middle) * value / 100;
}

std::string xml_escaped(std::string_view text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string spelled(std::string_view escaped_text) {
  return "<say-as interpret-as=\"characters\">" + std::string(escaped_text) + "</say-as>";
}

// A key name (SSIP KEY: "a", "shift_a", "control_alt_delete", "kp-enter", "double-quote"):
// its parts in order, each one-character part spelled, the others said as words.
std::string key_ssml(std::string_view key) {
  std::string out;
  std::size_t begin = 0;
  while (begin <= key.size()) {
    std::size_t end = key.find('_', begin);
    if (end == std::string_view::npos) end = key.size();
    std::string part(key.substr(begin, end - begin));
    if (utf8::count_code_points(part) == 1) {
      out += spelled(xml_escaped(part));
    } else if (!part.empty()) {
      std::replace(part.begin(), part.end(), '-', ' ');
      out += xml_escaped(part);
    }
    out += ' ';
    begin = end + 1;
  }
  return out;
}

// Spells the text between the tags of SSML, leaving the tags (and so the marks) as they are.
std::string spelled_ssml(std::string_view ssml) {
  std::string out;
  std::size_t i = 0;
  while (i < ssml.size()) {
    if (ssml[i] == '<') {
      const std::size_t close = ssml.find('>', i);
      const std::size_t end = close == std::string_view::npos ? ssml.size() : close + 1;
      out += ssml.substr(i, end - i);
      i = end;
      continue;
    }
    const std::size_t next = std::min(ssml.find('<', i), ssml.size());
    const std::string_view run = ssml.substr(i, next - i);
    if (run.find_first_not_of(" \t\r\n") == std::string_view::npos) out += run;
    else out += spelled(run);
    i = next;
  }
  return out;
}

bool is_null(const std::string& value) { return value == "NULL" || value.empty(); }

}  // namespace

bool VoiceSettings::set(const std::string& name, const std::string& value) {
  const auto number = [&](int& into) {
    const auto n = parameter_number(value);
    if (n) into = *n;
    return n.has_value();
  };
  if (name == "rate") return number(rate_);
  if (name == "pitch") return number(pitch_);
  if (name == "pitch_range") return number(pitch_range_);
  if (name == "volume") return number(volume_);
  if (name == "punctuation_mode") {
    if (value != "none" && value != "some" && value != "most" && value != "all") return false;
    punctuation_ = value;
    return true;
  }
  if (name == "spelling_mode") {
    if (value != "on" && value != "off") return false;
    spelling_ = value == "on";
    return true;
  }
  if (name == "language") {
    language_ = is_null(value) ? "" : value;
    return true;
  }
  if (name == "synthesis_voice") {
    synthesis_voice_ = is_null(value) ? "" : value;
    return true;
  }
  // voice (male1 ... child_female), cap_let_recogn, punctuation_some and others: eSpeak NG
  // through avspeechd offers no control for them.
  return true;
}

std::string VoiceSettings::voice_for(const std::vector<v1::Voice>& voices) const {
  if (!synthesis_voice_.empty()) {
    const std::string wanted = ascii_lowercase(synthesis_voice_);
    for (const auto& v : voices)
      if (ascii_lowercase(v.name()) == wanted || ascii_lowercase(v.identifier()) == wanted) return v.name();
  }
  if (!language_.empty()) {
    // "en-US", then "en": a voice whose language is the one asked for, else its primary tag.
    const std::string wanted = ascii_lowercase(language_);
    const std::string primary = wanted.substr(0, wanted.find('-'));
    for (const std::string& candidate : {wanted, primary})
      for (const auto& v : voices)
        for (const auto& l : v.languages())
          if (ascii_lowercase(l) == candidate) return l;
  }
  return "";  // the server's default voice
}

v1::Speak VoiceSettings::speak(const SpeakCommand& message, const std::vector<v1::Voice>& voices) const {
  v1::Speak s;
  s.set_ssml(true);
  s.set_text(message_ssml(message, spelling_));
  s.set_voice(voice_for(voices));
  s.set_rate(scaled(rate_, options_.min_rate_wpm, options_.normal_rate_wpm, options_.max_rate_wpm));
  s.set_pitch(scaled(pitch_, 0, 50, 100));
  s.set_pitch_range(scaled(pitch_range_, 0, 50, 100));
  s.set_volume(scaled(volume_, 0, 100, 200));
  if (punctuation_ == "all") {
    s.set_punctuation(v1::PUNCTUATION_ALL);
  } else if (punctuation_ == "some" || punctuation_ == "most") {
    s.set_punctuation(v1::PUNCTUATION_SOME);
    s.set_punctuation_characters(punctuation_ == "some" ? options_.punctuation_some : options_.punctuation_most);
  }
  return s;
}

std::vector<reply::VoiceLine> voice_lines(const std::vector<v1::Voice>& voices, const ListVoicesCommand& wanted) {
  std::vector<reply::VoiceLine> lines;
  if (!wanted.variant.empty() && wanted.variant != "none") return lines;  // eSpeak NG's variants are not offered
  const std::string want = ascii_lowercase(wanted.language);
  for (const auto& v : voices) {
    const std::string language = v.languages().empty() ? "" : v.languages(0);
    const std::string have = ascii_lowercase(language);
    if (want.empty() || have == want || have.substr(0, have.find('-')) == want) lines.push_back({v.name(), language, ""});
  }
  return lines;
}

std::string message_ssml(const SpeakCommand& message, bool spell) {
  switch (message.kind) {
    case MessageKind::text: return spell ? spelled_ssml(message.text) : message.text;
    case MessageKind::character:
      // speech-dispatcher sends a space as the word "space".
      return "<speak>" + (message.text == "space" ? std::string("space") : spelled(xml_escaped(message.text))) +
             "</speak>";
    case MessageKind::key: return "<speak>" + key_ssml(message.text) + "</speak>";
    case MessageKind::sound_icon: {
      // No sound icons here: the icon's name is said instead.
      std::string name = message.text;
      std::replace(name.begin(), name.end(), '_', ' ');
      std::replace(name.begin(), name.end(), '-', ' ');
      return "<speak>" + xml_escaped(name) + "</speak>";
    }
  }
  return message.text;
}

}  // namespace avspeech::speechd
