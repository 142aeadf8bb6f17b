#!/usr/bin/env bash
# ctest-labels: python
# The Python binding of the display engine (client/python/avspeech_engine.py): every function
# it binds is declared in the engine's header with as many parameters; and the engine, loaded
# through it, queues its Hello in the JSON form, keeps a message too long for the buffer,
# refuses a line that is no Envelope and stays usable, refuses a bad configuration with its
# message, draws frames of the asked size, and the binding refuses numbers that ctypes would
# wrap.
set -euo pipefail
source "$AVSPEECH_SOURCE_DIR/tests/scripts/python-host.sh"
python_host - "$AVSPEECH_SOURCE_DIR" "$AVSPEECH_ENGINE_LIBRARY" <<'EOF'
import json
import os
import re
import sys

source, library = sys.argv[1], sys.argv[2]
sys.path.insert(0, os.path.join(source, "client", "python"))
import avspeech_engine as ae  # noqa: E402

failures = 0


def check(ok, what):
    global failures
    failures += not ok
    print(("ok   " if ok else "FAIL ") + what)


# 1. The binding against the header: each bound function declared, with as many parameters.
with open(os.path.join(source, "client", "engine", "avspeech_engine.h")) as f:
    header = re.sub(r"/\*.*?\*/", "", f.read(), flags=re.S)
declared = {name: [] if params.strip() in ("", "void") else params.split(",")
            for name, params in re.findall(r"\b(avs_engine_\w+)\s*\(([^)]*)\)\s*;", header)}
for name, (_, argtypes) in sorted(ae._SIGNATURES.items()):
    check(name in declared and len(declared[name]) == len(argtypes),
          "%s: bound with %d parameters, declared with %s" % (name, len(argtypes),
                                                             len(declared[name]) if name in declared else "none"))

# 2. The engine through the binding.
engine = ae.Engine({"name": "binding test"}, library)
check(engine.error() == "", "a fresh engine has no error")
engine.connected(1_000_000_000)
hello = engine.take_outgoing(1_000_000_000, capacity=1)  # too small: kept, then asked again
check(hello is not None and hello.startswith(b"{") and "hello" in json.loads(hello),
      "after connected the first message out is the Hello, in JSON: %r" % (hello[:80] if hello else hello))
check(engine.receive(b"not json", 1_000_000_001) is False and engine.error() != "",
      "a line that is no Envelope is refused, with a reason: %r" % engine.error())
check(engine.timeline(1) is None, "no timeline of an utterance never heard of")
view = engine.view(1_000_000_002)
check(isinstance(view, dict) and "clock" in view and "position" in view, "the view is a JSON object with a clock")
pixels = engine.frame(1_000_000_003, 64, 48)
check(len(pixels) == 64 * 48 * 4, "a frame of 64 x 48 is %d bytes of RGBA" % len(pixels))
for bad, call in (("an instant past int64", lambda: engine.view(1 << 63)),
                  ("an instant before int64", lambda: engine.connected(-(1 << 63) - 1)),
                  ("a frame of 0 pixels", lambda: engine.frame(0, 0, 10)),
                  ("an utterance past uint64", lambda: engine.timeline(1 << 64))):
    try:
        call()
        check(False, "%s is refused" % bad)
    except ValueError as e:
        check(True, "%s is refused: %s" % (bad, e))
engine.close()
try:
    engine.view(0)
    check(False, "a closed engine refuses calls")
except ae.EngineError:
    check(True, "a closed engine refuses calls")
try:
    ae.Engine({"kept_utterances": "many"}, library)
    check(False, "a bad configuration is refused")
except ae.EngineError as e:
    check(str(e) != "", "a bad configuration is refused with the engine's message: %s" % e)

sys.exit(1 if failures else 0)
EOF
