#pragma once
// Options from the command line and from a config file with the same names (`name = value`
// lines, `#` comments), as avspeechd and avspeech-display read them: the command line wins;
// options marked composing (repeatable ones) collect values from both.
#include <string>

#include <boost/program_options.hpp>

namespace avspeech {

// Parses argv and then, if it names one with `--<config_option>`, that file, into `values`.
// Returns false when `--help` was given (nothing is checked or notified then); otherwise
// notifies the options' variables. Throws boost::program_options::error on bad options,
// values or an unreadable file.
bool read_options(int argc, char** argv, const boost::program_options::options_description& options,
                  boost::program_options::variables_map& values, const std::string& config_option = "config");

}  // namespace avspeech
