#!/usr/bin/python3
import ctypes, json, sys
# The browser's captions against the native display's for the same frames (run by
# tests/test_browser_page.sh): the display engine natively, through libavspeech_engine.so,
# fed the timelines the server sent, held by an anchor at each logged frame's utterance and
# position; its caption runs are what the native display draws (text_overlay.cpp draws them
# as given).
engine_library, out = sys.argv[1], sys.argv[2]
lib = ctypes.CDLL(engine_library)
lib.avs_engine_create.restype = ctypes.c_void_p
lib.avs_engine_create.argtypes = [ctypes.c_char_p]
lib.avs_engine_error.restype = ctypes.c_char_p
lib.avs_engine_error.argtypes = [ctypes.c_void_p]
lib.avs_engine_receive.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_size_t, ctypes.c_int64]
lib.avs_engine_view_at_server_json.restype = ctypes.c_char_p
lib.avs_engine_view_at_server_json.argtypes = [ctypes.c_void_p, ctypes.c_int64]
engine = lib.avs_engine_create(b"{}")
if lib.avs_engine_error(engine):
    sys.exit("FAIL the engine: " + lib.avs_engine_error(engine).decode())


def receive(message):
    data = message.encode() if isinstance(message, str) else message
    if lib.avs_engine_receive(engine, data, len(data), 0) != 0:
        sys.exit("FAIL the engine refused a message: " + lib.avs_engine_error(engine).decode())


for line in open(out + "/timelines-json.jsonl", "rb"):
    receive(line.rstrip(b"\n"))
frames = [json.loads(l) for l in open(out + "/browser-frames.jsonl") if l.strip()]
drawn = json.load(open(out + "/browser-captions.json"))
compared, differing, shown = 0, 0, []
for k, (frame, browser) in enumerate(zip(frames, drawn)):
    if frame["state"] != "playing":
        continue
    receive(json.dumps({"anchor": {"serverTimeNs": str(k + 1), "utterance": str(frame["utterance"]),
                                   "position": str(frame["position"]), "state": "PLAYBACK_PAUSED"}}))
    native = json.loads(lib.avs_engine_view_at_server_json(engine, k + 1))["overlay"]["caption"]
    if not (len(native) == 3 and native[1]["highlighted"]):
        continue  # only frames whose word heard has words on both sides
    compared += 1
    if browser != native:
        differing += 1
        if len(shown) < 3:
            shown.append("browser %s, native %s" % (json.dumps(browser), json.dumps(native)))
print("captions with the word heard inside its sentence: %d frames compared, %d differ" % (compared, differing))
for s in shown:
    print("   " + s)
ok = compared >= 5 and differing == 0
print(("ok   " if ok else "FAIL ") + "the browser's captions are the native display's for the same frames, spaces kept")
sys.exit(0 if ok else 1)
