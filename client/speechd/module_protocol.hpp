#pragma once
// speech-dispatcher's output-module protocol, the module's side: what speech-dispatcher
// writes on the module's standard input, read line by line into commands, and the reply and
// event lines the module writes back on standard output. The protocol is SSIP-like text with
// LF line ends: a command line, for SPEAK and SET a block of lines up to a line holding only
// "." (a line that starts with "." has one more prepended), and three-digit codes in the
// answers (2xx done, 3xx the request was wrong, 4xx the module failed, 7xx events).
// Reference: speech-dispatcher's manual, "Communication Protocol for Output Modules".
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace avspeech::speechd {

// What a message to speak is: speech-dispatcher's SPEAK, CHAR, KEY and SOUND_ICON.
enum class MessageKind { text, character, key, sound_icon };

using Parameters = std::vector<std::pair<std::string, std::string>>;  // name=value lines, in order

struct InitCommand {};
struct SpeakCommand {
  MessageKind kind = MessageKind::text;
  std::string text;       // SSML for text; one line (a character, a key name, an icon name) otherwise
  bool oversized = false;  // longer than the reader's limit: `text` holds only its start
  std::size_t lines = 0;
};
struct StopCommand {};
struct PauseCommand {};
struct SetCommand { Parameters parameters; bool malformed = false; };       // SET
struct AudioCommand { Parameters parameters; bool malformed = false; };     // AUDIO
struct LogLevelCommand { Parameters parameters; bool malformed = false; };  // LOGLEVEL
struct ListVoicesCommand { std::string language, variant; };              // LIST VOICES [lang [variant]]
struct DebugCommand { bool on = false; std::string file; bool malformed = false; };
struct QuitCommand {};
struct UnknownCommand { std::string line; };

using Command = std::variant<InitCommand, SpeakCommand, StopCommand, PauseCommand, SetCommand, AudioCommand,
                             LogLevelCommand, ListVoicesCommand, DebugCommand, QuitCommand, UnknownCommand>;

// Reads speech-dispatcher's lines. A block command's first line is answered at once (the
// "go on" reply it returns), its command comes with its closing dot.
class CommandReader {
 public:
  struct Step {
    std::optional<std::string> reply;  // to write now, before anything else
    std::optional<Command> command;    // complete
  };

  explicit CommandReader(std::size_t max_text_bytes) : max_text_bytes_(max_text_bytes) {}

  // One line, without its LF.
  Step line(std::string_view line);
  // Inside a block (waiting for its dot).
  bool in_block() const { return block_ != Block::none; }

 private:
  enum class Block { none, speak, set, audio, loglevel };
  Step start_block(Block block, std::string reply, MessageKind kind = MessageKind::text);
  Step block_line(std::string_view line);
  Command finish_block();

  std::size_t max_text_bytes_;
  Block block_ = Block::none;
  SpeakCommand speak_;
  Parameters parameters_;
  bool malformed_ = false;
};

// The lines the module writes, each ending in LF.
namespace reply {
std::string init_ok(std::string_view message);
std::string init_failed(std::string_view message);
inline constexpr std::string_view kSpeaking = "200 OK SPEAKING\n";
inline constexpr std::string_view kCantSpeak = "301 ERROR CANT SPEAK\n";
inline constexpr std::string_view kSettingsReceived = "203 OK SETTINGS RECEIVED\n";
inline constexpr std::string_view kAudioInitialized = "203 OK AUDIO INITIALIZED\n";
inline constexpr std::string_view kLogLevelSet = "203 OK LOGLEVEL SET\n";
inline constexpr std::string_view kBadSyntax = "302 ERROR BAD SYNTAX\n";
inline constexpr std::string_view kBadParameter = "303 ERROR INVALID PARAMETER OR VALUE\n";
inline constexpr std::string_view kCantListVoices = "304 CANT LIST VOICES\n";
inline constexpr std::string_view kUnknownCommand = "300 ERR UNKNOWN COMMAND\n";
inline constexpr std::string_view kQuit = "210 OK QUIT\n";
std::string debugging(bool on);

struct VoiceLine {
  std::string name, language, variant;
};
// "200-name<TAB>language<TAB>variant" per voice, then "200 OK VOICE LIST SENT"; tabs and line
// ends inside the fields become spaces.
std::string voice_list(const std::vector<VoiceLine>& voices);
}  // namespace reply

namespace event {
inline constexpr std::string_view kBegin = "701 BEGIN\n";
inline constexpr std::string_view kEnd = "702 END\n";
inline constexpr std::string_view kStop = "703 STOP\n";
inline constexpr std::string_view kPause = "704 PAUSE\n";
// "700-name" then "700 INDEX MARK"; a line end in the name becomes a space.
std::string index_mark(std::string_view name);
}  // namespace event

}  // namespace avspeech::speechd
