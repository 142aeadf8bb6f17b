#!/usr/bin/env bash
# ctest-labels: unit;wasm
# The recorded sessions (tests/sessions/) through the display engine compiled to WebAssembly,
# as the browser runs it (client/web/'s build for node, driven through data/web/engine.js):
# tests/sessions/check_sessions.mjs makes the checks tests/test_recorded_sessions.cpp makes
# natively. The face comes from a real avspeechd, as the page gets it (GET /face/default).
# Skipped (exit 4) where the WebAssembly engine was not built (no emscripten).
set -euo pipefail
module="$AVSPEECH_BUILD_DIR/web-node/avspeech_engine_node.js"
[ -f "$module" ] || { echo "SKIP: the WebAssembly engine was not built (emscripten missing?)"; exit 4; }
out=$(mktemp -d /tmp/avspeech-sessions-wasm.XXXXXX)
server=""
cleanup() {
  [ -n "$server" ] && kill "$server" 2>/dev/null || true
  wait 2>/dev/null || true
  rm -rf "$out"
}
trap cleanup EXIT
"$AVSPEECH_DAEMON" --output virtual --listen 127.0.0.1:0 --web-listen 127.0.0.1:0 --port-file "$out/ports" \
  --log-level warning > "$out/server.log" 2>&1 &
server=$!
for _ in $(seq 200); do [ -s "$out/ports" ] && grep -q '^web ' "$out/ports" && break; sleep 0.05; done
web_port=$(sed -n 's/^web //p' "$out/ports")
[ -n "$web_port" ] || { cat "$out/server.log"; echo "FAIL: avspeechd did not start"; exit 1; }
/usr/bin/python3 -c "import sys, urllib.request; sys.stdout.write(urllib.request.urlopen(sys.argv[1]).read().decode())" \
  "http://127.0.0.1:$web_port/face/default" > "$out/face.txt"
kill "$server"; wait "$server" 2>/dev/null || true; server=""
# emscripten 3.1.6 loads its .wasm with fetch() when node has one; node's needs a URL.
node --no-experimental-fetch "$AVSPEECH_SOURCE_DIR/tests/sessions/check_sessions.mjs" "$module" "$out/face.txt"
