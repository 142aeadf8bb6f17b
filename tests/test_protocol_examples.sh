#!/usr/bin/env bash
# ctest-labels: server;docs
# The worked examples of docs/protocol.md (section 6's arithmetic, the transcripts of section
# 13, the first phoneme's sample in sections 3 and 14) come from a fresh avspeechd: this runs
# the sessions they show and fails when the page differs from them in anything that does not
# depend on timing (sample positions, phonemes, words, ids, byte counts). To regenerate the
# page after a change that moves them:
#   tests/scripts/protocol_examples.py --daemon build/server/daemon/avspeechd \
#     --python-generated build/client/python/generated --write docs/protocol.md
set -euo pipefail
generated="$AVSPEECH_BUILD_DIR/client/python/generated"
[ -d "$generated" ] || { echo "FAIL: $generated was not built (avspeech_python_proto)"; exit 1; }
exec /usr/bin/python3 "$AVSPEECH_SOURCE_DIR/tests/scripts/protocol_examples.py" --daemon "$AVSPEECH_DAEMON" \
  --data-dir "$AVSPEECH_SOURCE_DIR/data" --python-generated "$generated" --check "$AVSPEECH_SOURCE_DIR/docs/protocol.md"
