#!/usr/bin/env bash
# The main job on a fresh Debian 12 machine: installs what avspeech needs, builds it, starts
# the speech server and one display, and speaks a sample text.
#   - Sound: a PortAudio device if one works; without a sound card the server plays into the
#     virtual audio sink and says so in its log.
#   - Picture: a window when there is a screen ($DISPLAY or $WAYLAND_DISPLAY); otherwise the
#     display runs headless and saves a PNG every 2 s into out/demo-frames/ (said below).
#   - Browser: the same face in any browser at http://127.0.0.1:5711/ (printed below; the
#     control page is at /control).
# A second display can join from another terminal or machine:
#   build/client/display/avspeech-display --server HOST:5710
#   deploy/run-demo.sh ["text to speak"]
set -euo pipefail
cd "$(dirname "$0")/.."

text="${1:-First, a few practice questions. Is this working? Yes: the face follows the voice, frame by frame.}"
port="${AVSPEECH_DEMO_PORT:-5710}"
web_port="${AVSPEECH_DEMO_WEB_PORT:-5711}"

bash deploy/install-deps.sh
cmake -S . -B build -DAVSPEECH_WERROR=ON >/dev/null
cmake --build build -j"$(nproc)" --target avspeechd avspeech avspeech-display
# The browser display's WebAssembly face (built when emscripten is installed, as install-deps does).
cmake --build build -j"$(nproc)" --target avspeech_face_wasm 2>/dev/null ||
  echo "run-demo: the browser display's face could not be built; the native display still runs"

pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; }
trap cleanup EXIT

build/server/daemon/avspeechd --listen "127.0.0.1:$port" --web-listen "127.0.0.1:$web_port" &
pids+=($!)
sleep 0.5
echo "run-demo: the browser display: open http://127.0.0.1:$web_port/ (control page: http://127.0.0.1:$web_port/control)"

display_args=(--server "127.0.0.1:$port" --captions --status)
if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ]; then
  echo "run-demo: a window shows the face (q quits, f full screen)"
else
  mkdir -p out/demo-frames
  echo "run-demo: no screen here: the display runs headless and saves a PNG every 2 s into out/demo-frames/"
  display_args+=(--headless --snapshot-every out/demo-frames)
fi
build/client/display/avspeech-display "${display_args[@]}" &
pids+=($!)
sleep 1

build/client/cli/avspeech say "$text" --server "127.0.0.1:$port" --wait
sleep 1
echo "run-demo: done"
