#!/usr/bin/env bash
# The main job on a fresh Debian 12 machine: installs what avspeech needs, builds it, and
# speaks a sample text, printing each phoneme and viseme as it becomes audible.
# Without a sound card it plays into the virtual audio sink and says so in its log.
#   deploy/run-demo.sh ["text to speak"] [avspeech speak options...]
set -euo pipefail
cd "$(dirname "$0")/.."

text="${1:-First, a few practice questions. Is this working? Yes, the face will follow the voice.}"
shift || true

bash deploy/install-deps.sh
cmake -S . -B build -DAVSPEECH_WERROR=ON >/dev/null
cmake --build build -j"$(nproc)" --target avspeech
exec build/client/cli/avspeech speak "$text" "$@"
