#include "client/speechd/module_protocol.hpp"

#include <sstream>

namespace avspeech::speechd {

namespace {

std::vector<std::string> words_of(std::string_view line) {
  std::istringstream in{std::string(line)};
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

// A field of a reply line: its own separators would split the line.
std::string one_field(std::string_view text, std::string_view separators) {
  std::string out(text);
  for (char& c : out)
    if (separators.find(c) != std::string_view::npos) c = ' ';
  return out;
}

}  // namespace

CommandReader::Step CommandReader::line(std::string_view line) {
  if (in_block()) return block_line(line);
  if (line == "SPEAK") return start_block(Block::speak, "202 OK RECEIVING MESSAGE\n", MessageKind::text);
  if (line == "CHAR") return start_block(Block::speak, "202 OK RECEIVING MESSAGE\n", MessageKind::character);
  if (line == "KEY") return start_block(Block::speak, "202 OK RECEIVING MESSAGE\n", MessageKind::key);
  if (line == "SOUND_ICON") return start_block(Block::speak, "202 OK RECEIVING MESSAGE\n", MessageKind::sound_icon);
  if (line == "SET") return start_block(Block::set, "203 OK RECEIVING SETTINGS\n");
  if (line == "AUDIO") return start_block(Block::audio, "207 OK RECEIVING AUDIO SETTINGS\n");
  if (line == "LOGLEVEL") return start_block(Block::loglevel, "207 OK RECEIVING LOGLEVEL SETTINGS\n");
  if (line == "INIT") return {std::nullopt, InitCommand{}};
  if (line == "STOP") return {std::nullopt, StopCommand{}};
  if (line == "PAUSE") return {std::nullopt, PauseCommand{}};
  if (line == "QUIT") return {std::nullopt, QuitCommand{}};
  const auto words = words_of(line);
  if (words.size() >= 2 && words[0] == "LIST" && words[1] == "VOICES") {
    ListVoicesCommand c;
    if (words.size() > 2) c.language = words[2];
    if (words.size() > 3) c.variant = words[3];
    return {std::nullopt, c};
  }
  if (!words.empty() && words[0] == "DEBUG") {
    DebugCommand c;
    c.on = words.size() > 1 && words[1] == "ON";
    if (c.on && words.size() > 2) c.file = words[2];
    c.malformed = words.size() < 2 || (words[1] != "ON" && words[1] != "OFF") || (c.on && c.file.empty());
    return {std::nullopt, c};
  }
  return {std::nullopt, UnknownCommand{std::string(line)}};
}

CommandReader::Step CommandReader::start_block(Block block, std::string reply, MessageKind kind) {
  block_ = block;
  speak_ = SpeakCommand{kind, {}, false, 0};
  parameters_.clear();
  malformed_ = false;
  return {std::move(reply), std::nullopt};
}

CommandReader::Step CommandReader::block_line(std::string_view line) {
  if (line == ".") return {std::nullopt, finish_block()};
  if (line.starts_with('.')) line.remove_prefix(1);  // the dot prepended to a line that began with one
  if (block_ == Block::speak) {
    if (speak_.lines++ > 0 && !speak_.oversized) speak_.text += '\n';
    if (speak_.text.size() + line.size() > max_text_bytes_) {
      speak_.oversized = true;  // kept reading to the dot, not kept
    } else if (!speak_.oversized) {
      speak_.text += line;
    }
    return {};
  }
  const auto equals = line.find('=');
  if (equals == std::string_view::npos || equals == 0 || equals + 1 == line.size()) {
    malformed_ = true;
  } else {
    parameters_.emplace_back(std::string(line.substr(0, equals)), std::string(line.substr(equals + 1)));
  }
  return {};
}

Command CommandReader::finish_block() {
  const Block block = std::exchange(block_, Block::none);
  switch (block) {
    case Block::speak: return std::move(speak_);
    case Block::set: return SetCommand{std::move(parameters_), malformed_};
    case Block::audio: return AudioCommand{std::move(parameters_), malformed_};
    case Block::loglevel: return LogLevelCommand{std::move(parameters_), malformed_};
    case Block::none: break;
  }
  return UnknownCommand{"."};
}

namespace reply {

std::string init_ok(std::string_view message) { return "299-" + one_field(message, "\n") + "\n299 OK LOADED SUCCESSFULLY\n"; }

std::string init_failed(std::string_view message) {
  return "399-" + one_field(message, "\n") + "\n399 ERR CANT INIT MODULE\n";
}

std::string debugging(bool on) { return on ? "200 OK DEBUGGING ON\n" : "200 OK DEBUGGING OFF\n"; }

std::string voice_list(const std::vector<VoiceLine>& voices) {
  if (voices.empty()) return std::string(kCantListVoices);
  std::string out;
  const auto field = [](const std::string& f) { return f.empty() ? std::string("none") : one_field(f, "\t\n"); };
  for (const auto& v : voices) out += "200-" + field(v.name) + "\t" + field(v.language) + "\t" + field(v.variant) + "\n";
  return out + "200 OK VOICE LIST SENT\n";
}

}  // namespace reply

namespace event {
std::string index_mark(std::string_view name) { return "700-" + one_field(name, "\n") + "\n700 INDEX MARK\n"; }
}  // namespace event

}  // namespace avspeech::speechd
