#!/usr/bin/env bash
# ctest-labels: python
# The Python client's DisplayModel against the recorded sessions (tests/sessions/), checked
# as tests/test_recorded_sessions.cpp checks the C++ client core against the same files: the
# stream as recorded, the sound as the truth log says it played, and the edits of edits.json.
set -euo pipefail
exec /usr/bin/python3 "$AVSPEECH_SOURCE_DIR/tests/sessions/check_sessions.py" \
  "$AVSPEECH_BUILD_DIR/client/python/generated"
