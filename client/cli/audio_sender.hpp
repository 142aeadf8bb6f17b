#pragma once
// Sends audio to an open audio stream of avspeechd (OpenAudio's utterance), piece by piece,
// as fast as the server takes it: a piece refused because the stream's buffer is full
// (ERROR_QUEUE_FULL) goes again a little later. Then closes the stream and prints the
// utterance's events until it has been heard.
#include <chrono>
#include <cstdint>
#include <vector>

#include "client/cli/audio_input.hpp"
#include "client/net/server_connection.hpp"

namespace avspeech::cli {

// How much audio one AppendAudio carries: 100 ms from a file, 20 ms from a pipe (live audio is
// sent as it comes, so the piece adds its length to the delay).
std::size_t audio_piece_bytes(const AudioInput& input);

// Returns the exit status: 0 FINISHED, 1 refused, cancelled or failed.
int send_audio(ServerConnection& connection, AudioInput& input, std::uint64_t stream,
               const std::vector<v1::Envelope>& early, std::chrono::milliseconds timeout);

}  // namespace avspeech::cli
