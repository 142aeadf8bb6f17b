#pragma once
// What the web listener serves, gathered once at start so that no request reads a file on
// the network thread but the page files themselves: where the pages are (the web
// directory, then the WebAssembly face built beside the source tree when running from it),
// and every face of the data directory's faces/ as text (face_text.hpp), which the browser
// display reads because it has no protobuf to read the face file with.
#include <filesystem>

#include "common/log.hpp"
#include "server/web/web_server.hpp"

namespace avspeech::web {

// `options.roots` empty: the data directory's web/ (found as find_data_file does). A face
// file that does not load is logged and left out; the others are served.
void gather_web_content(WebOptions& options, const std::filesystem::path& data_dir, Logger& log);

}  // namespace avspeech::web
