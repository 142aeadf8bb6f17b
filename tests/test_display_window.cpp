// avspeech-display in a real window, under Xvfb (a real X server without a screen): it
// opens its window, connects, and draws the face there frame after frame until --duration
// ends. What is on the X server's screen is read from the framebuffer Xvfb keeps in a file.
// ctest-labels: display
// Under LeakSanitizer, the X server's GL driver (Mesa, which SDL loads and unloads) leaves
// allocations that LSan can only attribute to an "<unknown module>"; leaks in our own code
// are covered by the headless display tests, which run with leak detection on.
// ctest-env: ASAN_OPTIONS=detect_leaks=0:halt_on_error=1
// ctest-link: avspeech_face_render
#include <catch2/catch.hpp>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "client/display/face_renderer.hpp"
#include "common/animation/face_model.hpp"
#include "common/data_files.hpp"
#include "tests/support/bounds.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/test_support.hpp"

using namespace avspeech;
using display::Rgba;

namespace {

struct Screenshot {
  int width = 0, height = 0;
  std::vector<Rgba> pixels;
};

// An X window dump (XWD, as Xvfb -fbdir keeps its screens): a header of big-endian 32-bit
// fields (the first its size), the colour map, then the pixels.
Screenshot read_xwd(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  const std::vector<unsigned char> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  auto field = [&](std::size_t i) {
    const unsigned char* p = bytes.data() + 4 * i;
    return std::uint32_t{p[0]} << 24 | std::uint32_t{p[1]} << 16 | std::uint32_t{p[2]} << 8 | p[3];
  };
  REQUIRE(bytes.size() >= 100);
  const std::uint32_t header = field(0), width = field(4), height = field(5), byte_order = field(7);
  const std::uint32_t bits_per_pixel = field(11), bytes_per_line = field(12), colours = field(19);
  const std::uint32_t red = field(14), green = field(15), blue = field(16);
  REQUIRE(bits_per_pixel == 32);
  const std::size_t data = header + 12 * static_cast<std::size_t>(colours);
  REQUIRE(bytes.size() >= data + static_cast<std::size_t>(bytes_per_line) * height);
  auto channel = [](std::uint32_t v, std::uint32_t mask) {
    int shift = 0;
    while (mask && !(mask & 1)) mask >>= 1, ++shift;
    return static_cast<std::uint8_t>((v >> shift) & mask);
  };
  Screenshot s{static_cast<int>(width), static_cast<int>(height), {}};
  for (std::uint32_t y = 0; y < height; ++y)
    for (std::uint32_t x = 0; x < width; ++x) {
      const unsigned char* p = bytes.data() + data + static_cast<std::size_t>(y) * bytes_per_line + 4 * x;
      const std::uint32_t v = byte_order == 0 ? (std::uint32_t{p[3]} << 24 | std::uint32_t{p[2]} << 16 | std::uint32_t{p[1]} << 8 | p[0])
                                              : (std::uint32_t{p[0]} << 24 | std::uint32_t{p[1]} << 16 | std::uint32_t{p[2]} << 8 | p[3]);
      s.pixels.push_back({channel(v, red), channel(v, green), channel(v, blue), 255});
    }
  return s;
}

bool near(Rgba a, Rgba b) { return std::abs(a.r - b.r) <= 4 && std::abs(a.g - b.g) <= 4 && std::abs(a.b - b.b) <= 4; }

}  // namespace

TEST_CASE("the display draws the face in a real window under Xvfb, frame after frame") {
  if (test::run_command("command -v xvfb-run >/dev/null").status != 0)
    test::skip_test("xvfb-run is not installed (deploy/install-deps.sh installs xvfb)");
  test::ServerProcess server;
  const auto dir = std::filesystem::temp_directory_path() / ("avspeech-window-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string log = (dir / "frames.jsonl").string();
  constexpr int kWidth = 400, kHeight = 300;
  // The screen is copied 2 s into the display's 3 s, while its window is up. No session bus:
  // with none named and an X display, SDL's libdbus forks to launch one, and under the
  // sanitizers that fork of a threaded process once spun at full CPU until the watchdog.
  const auto r = test::run_command(
      "DBUS_SESSION_BUS_ADDRESS=unix:path=/nonexistent/avspeech-test-no-bus "
      "xvfb-run -a -s '-screen 0 800x600x24 -fbdir " + dir.string() + "' sh -c '" + std::string(AVSPEECH_DISPLAY) +
      " --server " + server.address() + " --width " + std::to_string(kWidth) + " --height " + std::to_string(kHeight) +
      " --duration 3 --still --status --captions --frame-log " + log + " & sleep 2; cp " + (dir / "Xvfb_screen0").string() + " " +
      (dir / "screen.xwd").string() + "; wait $!' 2>&1");
  INFO(r.out);
  CHECK(r.status == 0);
  CHECK(r.out.find("connected to") != std::string::npos);

  // The window (wherever the X server put it on its black screen) shows the face at rest,
  // as the same face drawn offscreen at the window's size: all of it but the status line at
  // the bottom, and the eyes should they blink (--still: the head and eyes stay where the
  // face at rest has them).
  const Screenshot screen = read_xwd(dir / "screen.xwd");
  int left = screen.width, top = screen.height;
  for (int y = 0; y < screen.height; ++y)
    for (int x = 0; x < screen.width; ++x)
      if (!near(screen.pixels[static_cast<std::size_t>(y) * screen.width + x], {0, 0, 0, 255}))
        left = std::min(left, x), top = std::min(top, y);
  REQUIRE(left + kWidth <= screen.width);
  REQUIRE(top + kHeight <= screen.height);
  const auto face = animation::FaceModel::load(find_data_file("faces/default.json"));
  display::OffscreenFace expected(kWidth, kHeight, display::look_of(face));
  expected.render(face.rest());
  const int above_status = kHeight * 9 / 10;
  long same = 0;
  for (int y = 0; y < above_status; ++y)
    for (int x = 0; x < kWidth; ++x)
      same += near(screen.pixels[static_cast<std::size_t>(top + y) * screen.width + left + x], expected.pixel(x, y));
  const double share = static_cast<double>(same) / (kWidth * above_status);
  std::printf("window at %d,%d: %.2f %% of its pixels above the status line are the face at rest\n", left, top,
              100 * share);
  CHECK(share > 0.98);

  // Frames came all the while, one after another.
  std::ifstream in(log);
  std::vector<std::int64_t> seen;
  const std::regex local(R"("local_ns":(-?[0-9]+))");
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (std::regex_search(line, m, local)) seen.push_back(std::stoll(m[1]));
  }
  // xvfb-run does not wait for its Xvfb to exit, which removes its screen file as it goes: a
  // removal racing it fails ("No such file or directory"), and is tried again.
  for (int attempt = 0; attempt < 50; ++attempt) {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
    if (!ec) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  REQUIRE(seen.size() > 10);
  std::int64_t longest_gap = 0;
  for (std::size_t i = 1; i < seen.size(); ++i) longest_gap = std::max(longest_gap, seen[i] - seen[i - 1]);
  std::printf("window under Xvfb: %zu frames over %.2f s, longest gap %.1f ms\n", seen.size(),
              static_cast<double>(seen.back() - seen.front()) / 1e9, static_cast<double>(longest_gap) / 1e6);
  CHECK(seen.back() - seen.front() > 2'000'000'000);  // from the start of the run to its end
  CHECK(test::below("window under Xvfb: longest frame gap", static_cast<double>(longest_gap) / 1e6, 500.0, "ms"));
}
