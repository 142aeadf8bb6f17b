#include "tests/support/festival_speech.hpp"

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "common/speech_engine/listen/wav_reader.hpp"

namespace avspeech::test {
namespace {

std::string quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

std::vector<FestivalPhone> read_segments(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  std::vector<FestivalPhone> phones;
  double previous_end = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    double end = 0;
    int unused = 0;
    FestivalPhone phone;
    if (!(fields >> end >> unused >> phone.phone)) throw std::runtime_error("festival segments: bad line \"" + line + "\"");
    phone.start_s = previous_end;
    phone.end_s = previous_end = end;
    phones.push_back(phone);
  }
  if (phones.empty()) throw std::runtime_error("festival segments: none in " + file.string());
  return phones;
}

}  // namespace

FestivalSpeech festival_say(const std::string& text, const std::string& voice, const std::filesystem::path& dir,
                            const std::string& name) {
  std::filesystem::create_directories(dir);
  const std::filesystem::path text_file = dir / (name + ".txt"), prefix = dir / name;
  std::ofstream(text_file) << text;
  const std::string command = "bash " + quoted(std::filesystem::path(AVSPEECH_TEST_SCRIPTS_DIR) / "festival_say.sh") +
                              " " + quoted(text_file) + " " + voice + " " + quoted(prefix);
  if (std::system(command.c_str()) != 0) throw std::runtime_error("festival failed: " + command);
  FestivalSpeech speech;
  speech.wav = prefix.string() + ".wav";
  std::ifstream wav(speech.wav, std::ios::binary);
  const WavHeader header = read_wav_header(wav);
  if (header.format.encoding != PcmFormat::Encoding::s16le || header.format.channels != 1)
    throw std::runtime_error("festival wrote other than 16-bit mono: " + speech.wav.string());
  speech.format = header.format;
  const std::string bytes((std::istreambuf_iterator<char>(wav)), std::istreambuf_iterator<char>());
  speech.samples.resize(bytes.size() / 2);
  for (std::size_t i = 0; i < speech.samples.size(); ++i)
    speech.samples[i] = static_cast<std::int16_t>(static_cast<unsigned char>(bytes[2 * i]) |
                                                  static_cast<unsigned char>(bytes[2 * i + 1]) << 8);
  speech.phones = read_segments(prefix.string() + ".segs");
  return speech;
}

}  // namespace avspeech::test
