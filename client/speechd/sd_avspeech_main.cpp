// sd_avspeech: speech-dispatcher's output module for avspeech. speech-dispatcher starts it
// with its configuration file and speaks the output-module protocol on its standard input
// and output; the module logs on standard error (docs/speech-dispatcher.md).
#include <csignal>
#include <iostream>

#include <unistd.h>

#include "client/speechd/output_module.hpp"
#include "client/speechd/pipe_lines.hpp"

int main(int argc, char** argv) {
  using namespace avspeech;
  std::optional<speechd::ModuleOptions> options;
  try {
    options = speechd::read_module_options(argc, argv);
    if (!options) return 0;
  } catch (const std::exception& e) {
    std::cerr << "sd_avspeech: " << e.what() << "\n";
    return 1;  // speech-dispatcher: "internal error in output module"
  }
  const auto level = parse_log_level(options->log_level);
  Logger log("sd_avspeech", level.value_or(LogLevel::info));
  if (!level) log.warn("unknown log-level \"" + printable(options->log_level, 40) + "\"; using info");
  std::signal(SIGPIPE, SIG_IGN);  // a gone reader is an error code, not a death

  boost::asio::io_context io;
  // Lines as long as the longest message, and room for the SSML around it.
  speechd::PipeLines pipes(io, STDIN_FILENO, STDOUT_FILENO, options->max_message_bytes + 65536);
  bool quitting = false;
  const auto quit = [&] {
    quitting = true;
    pipes.when_written([&] { io.stop(); });
  };
  speechd::OutputModule module(io, *options, [&](std::string_view text) { pipes.write(text); }, quit, log);
  pipes.read([&](std::string_view line) { if (!quitting) module.on_line(line); },
             [&](const std::string& why) {
               if (quitting) return;
               log.info("speech-dispatcher's input closed (" + why + "); exiting");
               module.on_input_closed();
               quit();
             });
  module.start();
  io.run();
  return 0;
}
