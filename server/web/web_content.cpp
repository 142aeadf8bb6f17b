#include "server/web/web_content.hpp"

#include <fstream>
#include <iterator>
#include <stdexcept>

#include "common/animation/face_model.hpp"
#include "common/animation/face_text.hpp"
#include "common/data_files.hpp"

namespace avspeech::web {

void gather_web_content(WebOptions& options, const std::filesystem::path& data_dir, Logger& log) {
  if (options.roots.empty()) options.roots.push_back(find_data_file("web/index.html", data_dir).parent_path());
#ifdef AVSPEECH_BUILD_WEB_DIR
  // Run from the build tree: the face module is built there, not in the source's data/web.
  const std::filesystem::path built = AVSPEECH_BUILD_WEB_DIR;
  std::error_code ec;
  if (std::filesystem::is_regular_file(built / "avspeech_face.wasm", ec)) options.roots.push_back(built);
#endif
  bool found = false;
  for (const auto& root : options.roots) found = found || std::filesystem::is_regular_file(root / "avspeech_face.wasm");
  if (!found)
    log.warn("the browser display's face (avspeech_face.wasm) is in none of the web directories; the page will say so");

  const auto faces = find_data_file("faces/default.json", data_dir).parent_path();
  for (const auto& entry : std::filesystem::directory_iterator(faces)) {
    if (entry.path().extension() != ".json") continue;
    const std::string name = entry.path().stem().string();
    if (!plain_name(name)) continue;
    try {
      const auto face = animation::FaceModel::load(entry.path(), data_dir);
      if (face.photo()) {
        std::ifstream in(face.photo()->image, std::ios::binary);
        if (!in) throw std::runtime_error(name + ": cannot read its picture " + face.photo()->image);
        std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        if (in.bad()) throw std::runtime_error(name + ": cannot read its picture " + face.photo()->image);
        // (the type by the file's first bytes, as the decoder reads it, not by its name)
        const bool png = bytes.starts_with("\x89PNG");
        options.face_images[name] = {std::move(bytes), png ? "image/png" : "image/jpeg"};
      }
      options.faces[name] = animation::face_text(face);
    } catch (const std::exception& e) {
      log.warn(std::string("browser display: face left out: ") + e.what());
    }
  }
}

}  // namespace avspeech::web
