#pragma once
#include <string>
#include <vector>

namespace avspeech::cli {

// Each returns the process's exit status: 0 worked, 1 failed, 2 bad usage.
int speak_command(const std::vector<std::string>& args);
int render_command(const std::vector<std::string>& args);
int voices_command(const std::vector<std::string>& args);  // local, or the server's with --server

// Scripting commands against a running avspeechd.
int say_command(const std::vector<std::string>& args);
int stop_command(const std::vector<std::string>& args);
int pause_command(const std::vector<std::string>& args);
int resume_command(const std::vector<std::string>& args);
int status_command(const std::vector<std::string>& args);
int remote_voices_command(const std::vector<std::string>& args);
int expression_command(const std::vector<std::string>& args);
int look_command(const std::vector<std::string>& args);
int clock_command(const std::vector<std::string>& args);
int calibrate_command(const std::vector<std::string>& args);  // clicks for the displays' --calibrate

// Commands for a fleet of kiosks, through their MQTT broker.
int fleet_command(const std::vector<std::string>& args);

}  // namespace avspeech::cli
