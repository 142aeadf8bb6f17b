#!/usr/bin/env bash
# ctest-labels: unit;wasm
# The client core compiles to WebAssembly, as the browser display's face (client/web) is built: the
# program of the core alone (client/core/display_model_alone.cpp, with the display model,
# the frame composer and common/'s protobuf-free model) built with emscripten's em++ and run
# under node must compose the frames it composes natively. Skipped (exit 4) where emscripten
# or node is not installed.
set -euo pipefail
command -v em++ >/dev/null && command -v node >/dev/null || { echo "SKIP: em++ or node is not installed"; exit 4; }
sources_file="$AVSPEECH_BUILD_DIR/client/core/display_model_alone_sources.txt"  # include folders, then sources
native="$AVSPEECH_BUILD_DIR/client/core/avspeech_display_model_alone"
[ -f "$sources_file" ] && [ -x "$native" ] || { echo "FAIL: configure and build first"; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mapfile -t sources < "$sources_file"
em++ -std=c++20 -O0 -I"$AVSPEECH_SOURCE_DIR" "${sources[@]}" -o "$work/alone.js"
# emscripten 3.1.6 loads its .wasm with fetch() when node has one; node's needs a URL.
node --no-experimental-fetch "$work/alone.js" > "$work/wasm.txt"
"$native" > "$work/native.txt"
cat "$work/wasm.txt"
if ! diff -u "$work/native.txt" "$work/wasm.txt"; then echo "FAIL: the WebAssembly build composed other frames"; exit 1; fi
