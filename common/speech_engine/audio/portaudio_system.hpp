#pragma once
// What the PortAudio sink and the PortAudio capture share: the library's initialisation, the
// list of devices and the lookup of one by name, and quiet while PortAudio probes.
#include <optional>
#include <string>
#include <vector>

namespace avspeech {

// RAII for Pa_Initialize / Pa_Terminate (reference counted by PortAudio itself).
class PortAudioSystem {
 public:
  PortAudioSystem();  // throws if PortAudio cannot initialise
  ~PortAudioSystem();
  PortAudioSystem(const PortAudioSystem&) = delete;
  PortAudioSystem& operator=(const PortAudioSystem&) = delete;

  enum class Direction { output, input };

  struct Device {
    int index;
    std::string name;
    std::string host_api;
    int max_output_channels;
    int max_input_channels;
    double default_sample_rate;
    bool is_default;  // the default device of the direction it was listed for
  };
  std::vector<Device> output_devices() const { return devices(Direction::output); }
  std::vector<Device> input_devices() const { return devices(Direction::input); }
  std::vector<Device> devices(Direction direction) const;

  // The device named `name` exactly, else the first whose name contains it; empty `name`: the
  // default device. Nothing when there is no such device.
  std::optional<Device> find(Direction direction, const std::string& name) const;
};

// PortAudio's ALSA and JACK back ends print their probing of absent devices and servers
// straight to stderr; that noise hides our own log. It is silenced only while PortAudio
// probes (initialises, opens a stream); its error codes still say what failed.
class QuietStderr {
 public:
  QuietStderr();
  ~QuietStderr();
  QuietStderr(const QuietStderr&) = delete;
  QuietStderr& operator=(const QuietStderr&) = delete;

 private:
  int saved_;
};

}  // namespace avspeech
