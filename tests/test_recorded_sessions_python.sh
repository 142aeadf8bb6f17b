#!/usr/bin/env bash
# ctest-labels: python
# The display engine as the Python client hosts it (client/python/avspeech_engine.py, the
# library through ctypes) against the recorded sessions (tests/sessions/), checked as
# tests/test_recorded_sessions.cpp checks the engine's other hosts against the same files: the
# stream as recorded, the sound as the truth log says it played, and the edits of edits.json.
set -euo pipefail
source "$AVSPEECH_SOURCE_DIR/tests/scripts/python-host.sh"
python_host "$AVSPEECH_SOURCE_DIR/tests/sessions/check_sessions.py" --engine "$AVSPEECH_ENGINE_LIBRARY"
