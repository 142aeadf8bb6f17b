#!/usr/bin/env bash
# The README's pictures, made with the project's own programs: one avspeechd on the
# virtual sink speaks a sentence; the native display (headless) saves the face 1.5 s into
# it (--snapshot: the face alone), a second one the photo face (--face photo), and the browser display (Debian's headless chromium
# through the tests' playwright-core, deploy/install-browser-tests.sh) is saved as it shows
# about the same instant, with its captions and status line. Needs avspeechd, avspeech-display, avspeech and the WebAssembly
# face built in BUILD_DIR (default build/).
#   bash docs/images/make-images.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}
images=docs/images
text="Maybe five thin cats chose a huge bowl of cheese?"
tmp=$(mktemp -d /tmp/avspeech-images.XXXXXX)
pids=()
trap 'for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$tmp"' EXIT
[ -f "$build/web/avspeech_face.wasm" ] || { echo "$build/web/avspeech_face.wasm was not built"; exit 1; }

"$build/server/daemon/avspeechd" --output virtual --listen 127.0.0.1:0 --web-listen 127.0.0.1:0 \
  --port-file "$tmp/port" > "$tmp/server.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do grep -q '^web ' "$tmp/port" 2>/dev/null && break; sleep 0.1; done
port=$(head -n1 "$tmp/port")
web=$(sed -n 's/^web //p' "$tmp/port")

"$build/client/display/avspeech-display" --headless --server "127.0.0.1:$port" \
  --width 480 --height 360 --snapshot "1500=$tmp/face.png" --duration 20 > "$tmp/display.log" 2>&1 &
pids+=($!)
"$build/client/display/avspeech-display" --headless --server "127.0.0.1:$port" --face photo \
  --width 480 --height 360 --snapshot "1500=$tmp/photo.png" --duration 20 > "$tmp/photo-display.log" 2>&1 &
pids+=($!)
node "$images/browser_shot.mjs" --url "http://127.0.0.1:$web/" --out "$tmp/browser.png" --at-ms 1500 \
  --width 480 --height 360 --ready "$tmp/browser-ready" > "$tmp/browser.log" 2>&1 &
browser=$!
for _ in $(seq 600); do [ -f "$tmp/browser-ready" ] || ! kill -0 "$browser" 2>/dev/null && break; sleep 0.1; done
[ -f "$tmp/browser-ready" ] || { cat "$tmp/browser.log"; exit 1; }
sleep 2  # the native display too is connected and past its clock burst
"$build/client/cli/avspeech" say "$text" --server "127.0.0.1:$port" --wait > /dev/null
wait "$browser" || { cat "$tmp/browser.log"; exit 1; }
for _ in $(seq 50); do [ -s "$tmp/face.png" ] && break; sleep 0.1; done
[ -s "$tmp/face.png" ] || { cat "$tmp/display.log"; exit 1; }
for _ in $(seq 50); do [ -s "$tmp/photo.png" ] && break; sleep 0.1; done
[ -s "$tmp/photo.png" ] || { cat "$tmp/photo-display.log"; exit 1; }
cp "$tmp/face.png" "$images/face.png"
cp "$tmp/photo.png" "$images/photo.png"
cp "$tmp/browser.png" "$images/browser.png"
ls -l "$images"/*.png
