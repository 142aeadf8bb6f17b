#pragma once
// The tests' private PulseAudio (tests/scripts/start-pulseaudio.sh): a null sink, reachable
// through ALSA's pulse plugin and so through PortAudio, for tests of the real audio path.
namespace avspeech::test {

// Starts it unless it runs, and takes over the environment the script prints, so that
// libpulse, ALSA's pulse plugin (PortAudio, here and in the processes started later) and the
// pulse tools all reach it. Skips the test when PulseAudio cannot start here.
void start_private_pulseaudio();

}  // namespace avspeech::test
