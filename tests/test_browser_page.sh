#!/usr/bin/env bash
# ctest-labels: web;browser
# The browser display in Debian's headless chromium (tests/web/check_display.mjs, driven by
# playwright-core), served by a real avspeechd on the virtual sink:
#   - the page loads cross-origin isolated, connects over WebSocket and draws the face;
#   - while the server speaks, every frame the page drew is judged against what the virtual
#     DAC really played at the instant the frame was for (its --truth-log), as the
#     benchmark does for native displays, and against the timeline (the viseme heard);
#   - it paints the native renderer's frames for the same poses, the photo face's too (?face=photo,
#     its picture from the server's GET /face/photo/image);
#   - the face maker (/face-maker) places landmarks on a photograph, lets them be dragged,
#     previews the face and saves a face file, which then speaks;
#   - the captions it draws are the native display's for the same frames
#     (tests/web/captions_against_native.py), the spaces around the word heard included;
#   - the control page speaks (queued, started, finished) and sets the expression;
#   - it comes back by itself after the server restarts;
#   - a display refused for a wrong token says so on the page.
set -euo pipefail
web="$AVSPEECH_SOURCE_DIR/tests/web"
fail=0
[ -f "$AVSPEECH_BUILD_DIR/web/avspeech_face.wasm" ] ||
  { echo "FAIL: the WebAssembly face was not built (emscripten missing? see deploy/install-deps.sh)"; exit 1; }
[ -d "$web/node_modules/playwright-core" ] ||
  { echo "FAIL: tests/web/node_modules is missing: run deploy/install-deps.sh (npm ci there)"; exit 1; }
[ -x /usr/bin/chromium ] || { echo "FAIL: /usr/bin/chromium is missing: run deploy/install-deps.sh"; exit 1; }

out=$(mktemp -d /tmp/avspeech-browser.XXXXXX)
server=""
recorder=""
json_recorder=""
cleanup() {
  [ -n "$recorder" ] && kill "$recorder" 2>/dev/null || true
  [ -n "$json_recorder" ] && kill "$json_recorder" 2>/dev/null || true
  [ -n "$server" ] && kill "$server" 2>/dev/null || true
  wait 2>/dev/null || true
  rm -rf "$out"
}
trap cleanup EXIT

# start_server TCP_PORT WEB_PORT [extra options]: sets $server, $tcp_port, $web_port.
start_server() {
  rm -f "$out/ports"
  "$AVSPEECH_DAEMON" --output virtual --listen "127.0.0.1:$1" --web-listen "127.0.0.1:$2" --port-file "$out/ports" \
    --log-level warning "${@:3}" >> "$out/server.log" 2>&1 &
  server=$!
  for _ in $(seq 200); do [ -s "$out/ports" ] && break; sleep 0.05; done
  [ -s "$out/ports" ] || { cat "$out/server.log"; echo "FAIL: avspeechd did not start"; exit 1; }
  tcp_port=$(head -1 "$out/ports")
  web_port=$(sed -n 's/^web //p' "$out/ports")
}
stop_server() {
  kill -TERM "$server"
  wait "$server" || { echo "FAIL: avspeechd exited with status $?"; fail=1; }
  server=""
}

echo "Hello there. Can you read my lips? Watch the mouth closely, please." > "$out/text.txt"

# 1. Speech, the frame log against the DAC, and the native frames.
"$AVSPEECH_CLI" render --text "$(cat "$out/text.txt")" --frames "$out/native" --poses "$out/poses.tsv" \
  --width 320 --height 240 --fps 10 > /dev/null 2>&1 || { echo "FAIL: avspeech render"; exit 1; }
start_server 0 0 --truth-log "$out/truth.jsonl"
/usr/bin/python3 "$AVSPEECH_SOURCE_DIR/bench/sync/record_timelines.py" --server "127.0.0.1:$tcp_port" \
  --out "$out/timelines.jsonl" --generated "$AVSPEECH_BUILD_DIR/client/python/generated" >> "$out/server.log" 2>&1 &
recorder=$!
/usr/bin/python3 "$web/record_json_timelines.py" "$tcp_port" "$out/timelines-json.jsonl" >> "$out/server.log" 2>&1 &
json_recorder=$!
node "$web/check_display.mjs" --phase speak --web-port "$web_port" --tcp-port "$tcp_port" --cli "$AVSPEECH_CLI" \
  --text-file "$out/text.txt" --out "$out" --native-frames "$out/native" --native-poses "$out/poses.tsv" || fail=1
kill "$recorder" "$json_recorder"; wait "$recorder" "$json_recorder" 2>/dev/null || true; recorder=""; json_recorder=""
stop_server
if [ -s "$out/browser-captions.json" ]; then
  /usr/bin/python3 "$web/captions_against_native.py" "$AVSPEECH_BUILD_DIR/client/engine/libavspeech_engine.so" "$out" || fail=1
fi
if [ -s "$out/browser-frames.jsonl" ]; then
  /usr/bin/python3 - "$AVSPEECH_SOURCE_DIR/bench/sync" "$out" <<'EOF' || fail=1
import json, sys, time
sys.path.insert(0, sys.argv[1])
from sync_analysis import Timelines, Truth, analyse_display
out = sys.argv[2]
# The page's clock is performance.now(): chromium's CLOCK_MONOTONIC since the page's time
# origin, which it gives as wall-clock time. So on this machine the page's local time minus
# the server's is (CLOCK_REALTIME - CLOCK_MONOTONIC) - time origin, to a few microseconds.
origin_ns = round(json.load(open(out + "/browser-origin.json"))["time_origin_ms"] * 1e6)
wall_minus_monotonic = time.clock_gettime_ns(time.CLOCK_REALTIME) - time.clock_gettime_ns(time.CLOCK_MONOTONIC)
figures = analyse_display(out + "/browser-frames.jsonl", wall_minus_monotonic - origin_ns, Truth(out + "/truth.jsonl"),
                          Timelines(out + "/timelines.jsonl"), 1.0)
print("browser frames against the DAC: %d playing, |error| p50 %.3f p99 %.3f max %.3f ms, viseme equal %.1f %%" %
      (figures["frames_playing"], figures["p50_ms"], figures["p99_ms"], figures["max_ms"],
       100 * figures["viseme_equal_share"]))
ok = figures["frames_playing"] > 20 and figures["p99_ms"] <= 10 and figures["viseme_equal_share"] >= 0.9
print(("ok   " if ok else "FAIL ") + "the frames follow what the DAC played (p99 within 10 ms, visemes 90 %)")
sys.exit(0 if ok else 1)
EOF
fi

# 1b. The photo face: the page paints the native renderer's photo frames.
"$AVSPEECH_CLI" render --text "Lips that read." --face photo --frames "$out/native-photo" --poses "$out/poses-photo.tsv" \
  --width 320 --height 240 --fps 10 > /dev/null 2>&1 || { echo "FAIL: avspeech render --face photo"; exit 1; }
start_server 0 0
node "$web/check_display.mjs" --phase photo --web-port "$web_port" --out "$out" --native-frames "$out/native-photo" \
  --native-poses "$out/poses-photo.tsv" || fail=1
# The face maker: a face file from a photograph (the shipped one), which then speaks.
photo="$AVSPEECH_SOURCE_DIR/data/faces/photo/astronaut-face.png"
node "$web/check_display.mjs" --phase facemaker --web-port "$web_port" --out "$out" --photo "$photo" || fail=1
stop_server
if [ -s "$out/myface.json" ]; then
  cp "$photo" "$out/"
  if "$AVSPEECH_CLI" render --text "My own face." --face "$out/myface.json" --frames "$out/myface-frames" --fps 5 \
       --width 160 --height 120 > "$out/myface.log" 2>&1 && [ -s "$out/myface-frames/frame-00001.png" ]; then
    echo "ok   the face maker's face file speaks (avspeech render --face FILE)"
  else
    cat "$out/myface.log"; echo "FAIL the face maker's face file does not render"; fail=1
  fi
fi

# 2. The control page speaks and sets the expression.
start_server 0 0
node "$web/check_display.mjs" --phase control --web-port "$web_port" --out "$out" || fail=1
stop_server

# 3. A restart of the server at the same ports: the page comes back by itself.
start_server 0 0
ports=("$tcp_port" "$web_port")
node "$web/check_display.mjs" --phase restart --web-port "$web_port" --out "$out" &
checker=$!
for _ in $(seq 300); do [ -e "$out/restart-ready" ] && break; sleep 0.05; done
stop_server
sleep 1
start_server "${ports[0]}" "${ports[1]}"
wait "$checker" || fail=1
stop_server

# 4. A server that wants the token from displays too: a wrong one is refused, and the page says so.
echo "s3cret-token-for-the-test" > "$out/token"
start_server 0 0 --token-file "$out/token" --displays-without-token false
node "$web/check_display.mjs" --phase token --web-port "$web_port" --out "$out" || fail=1
stop_server

[ $fail = 0 ] && echo "PASS: the browser display works in chromium" || { echo "--- server log"; cat "$out/server.log"; }
exit $fail
