#!/usr/bin/python3
"""Replays the recorded sessions (tests/sessions/*.jsonl) into the display engine as the
Python client hosts it (client/python/avspeech_engine.py: libavspeech_engine.so through
ctypes, each message the JSON line it came as, with its receive stamp) and checks it against
what the rules and the sound say; the other hosts of the same engine are checked against the
same files by tests/test_recorded_sessions.cpp.

  /usr/bin/python3 tests/sessions/check_sessions.py [--engine LIBRARY] [SESSION.jsonl]...

(--engine: the library's path; default $AVSPEECH_ENGINE_LIBRARY, else the build tree's.)

1. The stream as recorded: the server promises (docs/protocol.md section 7) that an
   utterance's first chunk after a welcome begins at 0 and that every later one begins
   where the one before ended; so by the rules (section 7.1) the first is started and every
   other extended.
2. The sound: at instants every 50 ms through what the server's virtual DAC played (its
   truth log), while the display was connected, the model, fed what had arrived by then,
   must hear the utterance that played, at the position that played, within the sync target
   (edits.json: 1 ms), with its timeline known that far (the engine's view at that server
   instant, by the anchor and timeline rules alone).
3. The edits (edits.json): one utterance's chunks changed (replayed, dropped, merged, a
   whole timeline again...) and the outcome of each chunk fed as the rules state it.
Prints one line per check and exits 1 if any failed."""
import argparse
import copy
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "client", "python"))
from avspeech_engine import Engine  # noqa: E402

# The engine's library (None: avspeech_engine finds it), set by main().
library = None

failures = 0


def check(ok, what):
    global failures
    if not ok:
        failures += 1
    print(("ok   " if ok else "FAIL ") + what)


def load(path):
    """The session: its header, the display's stream [(received_ns, kind, envelope)] (kind
    "connected", "closed" or "message", the envelope a dict in protobuf's JSON form), and the
    truth of each server run."""
    with open(path) as f:
        lines = [json.loads(line) for line in f if line.strip()]
    header, stream, truths = lines[0], [], []
    for line in lines[1:]:
        if "truth" in line:
            truths.append(line)
        elif "envelope" in line:
            stream.append((int(line["receivedNs"]), "message", line["envelope"]))
        elif line.get("connection") in ("connected", "closed"):
            stream.append((int(line["receivedNs"]), line["connection"], None))
    return header, stream, truths


def number(fields, key):
    """A field of protobuf's JSON form as an int: 64-bit ones come as strings, defaults absent."""
    return int(fields.get(key, 0))


def as_line(envelope):
    """The JSON line the server would have sent for `envelope` (without its newline)."""
    return json.dumps(envelope, ensure_ascii=False, separators=(",", ":"))


def new_engine():
    return Engine({}, library)


def feed(engine, received_ns, kind, envelope):
    """One item of a stream into the engine: the outcome if it was a timeline chunk, else None."""
    if kind == "connected":
        engine.connected(received_ns)
    elif kind == "closed":
        engine.disconnected(received_ns)
    else:
        engine.receive(as_line(envelope), received_ns)
        return engine.last_chunk_outcome()
    return None


def replay(stream, on_outcome=None, until_ns=None, engine=None, start=0):
    """Feeds the stream from `start` to the engine; returns (engine, next index)."""
    engine = engine or new_engine()
    i = start
    while i < len(stream) and (until_ns is None or stream[i][0] <= until_ns):
        received_ns, kind, envelope = stream[i]
        outcome = feed(engine, received_ns, kind, envelope)
        if outcome is not None and on_outcome:
            on_outcome(envelope["timeline"], outcome)
        i += 1
    return engine, i


def check_stream(name, stream):
    seen = {}  # utterance -> known end, since the last welcome
    wrong = []
    count = [0]

    def expect(chunk, outcome):
        count[0] += 1
        utterance, begin, end = number(chunk, "utterance"), number(chunk, "begin"), number(chunk, "end")
        promised = "started" if utterance not in seen else "extended"
        if utterance not in seen and begin != 0:
            wrong.append("utterance %d's first chunk begins at %d" % (utterance, begin))
        if utterance in seen and begin != seen[utterance]:
            wrong.append("utterance %d: a chunk begins at %d, not %d" % (utterance, begin, seen[utterance]))
        if outcome != promised:
            wrong.append("utterance %d [%d, %d): %s, the rules say %s" % (utterance, begin, end, outcome, promised))
        seen[utterance] = end

    engine = new_engine()
    for item in stream:
        if item[1] == "message" and "welcome" in item[2]:
            seen.clear()
        replay([item], expect, engine=engine)
    check(not wrong and count[0] > 0, "%s: %d chunks as recorded, each started or extended as the rules say%s"
          % (name, count[0], "".join("\n     " + w for w in wrong[:5])))


def connected_spans(stream):
    """[(from, to)] local times during which the display was welcomed."""
    spans, since = [], None
    for received_ns, kind, envelope in stream:
        if kind == "closed":
            if since is not None:
                spans.append((since, received_ns))
            since = None
        elif kind == "message" and "welcome" in envelope:
            since = received_ns
    if since is not None:
        spans.append((since, float("inf")))
    return spans


def truth_instants(truth, step_ns=50_000_000, margin_ns=2_000_000):
    """(server ns, utterance, position) every step_ns through what the virtual DAC played, away
    from the runs' edges (where the anchor that starts or ends a run takes effect)."""
    header = truth["truth"]
    fps = header["frames_per_second"]
    origin = header["start_ns"] + header["latency_ns"]
    for run in truth["runs"]:
        if run["utterance"] == 0:
            continue
        begin = origin + run["device_frame"] * 1e9 / fps
        end = origin + (run["device_frame"] + run["frames"]) * 1e9 / fps
        t = begin + margin_ns
        while t < end - margin_ns:
            frame = (t - origin) * fps / 1e9
            yield int(t), run["utterance"], run["position"] + frame - run["device_frame"]
            t += step_ns


def check_sound(name, stream, truths, tolerance_ms):
    spans = connected_spans(stream)
    instants = sorted(i for truth in truths for i in truth_instants(truth)
                      if any(a < i[0] < b for a, b in spans))
    tolerance = None
    engine, next_message = new_engine(), 0
    wrong, worst = [], 0.0
    for t, utterance, position in instants:
        engine, next_message = replay(stream, until_ns=t, engine=engine, start=next_message)
        heard = engine.view_at_server(t)
        heard_utterance, heard_position = int(heard.get("utterance") or 0), heard["position"]
        timeline = engine.timeline(heard_utterance) if heard_utterance else None
        rate = heard.get("sample_rate") or (timeline or {}).get("sample_rate") or 22050
        tolerance = tolerance_ms * rate / 1000
        off = abs(heard_position - position)
        worst = max(worst, off if heard_utterance == utterance else float("inf"))
        known = timeline is not None and (timeline["finished"] or timeline["covered_end"] > position)
        if heard_utterance != utterance or off > tolerance or heard["state"] != "PLAYBACK_PLAYING" or not known:
            wrong.append("at %d: heard utterance %d at %.1f (%s, timeline %s), played %d at %.1f"
                         % (t, heard_utterance, heard_position, heard["state"],
                            "known" if known else "missing", utterance, position))
    check(instants and not wrong, "%s: %d instants of the sound heard as played (worst %.2f samples, within %s)%s"
          % (name, len(instants), worst, "%.1f" % tolerance if tolerance else "-",
             "".join("\n     " + w for w in wrong[:5])))


def utterance_chunks(stream):
    """Each utterance's chunks within one connection, as received, by (connection's welcome,
    utterance)."""
    chunks, welcome = {}, None
    for received_ns, kind, envelope in stream:
        if kind != "message":
            continue
        if "welcome" in envelope:
            welcome = (received_ns, as_line(envelope))
        elif "timeline" in envelope:
            chunks.setdefault((welcome, number(envelope["timeline"], "utterance")), []).append(envelope["timeline"])
    return chunks


def merged(chunks):
    """The chunks as one, as protobuf's MergeFrom makes it: lists appended, a field set in a
    later chunk wins; its begin is the first one's."""
    out = copy.deepcopy(chunks[0])
    for c in chunks[1:]:
        for key, value in c.items():
            out[key] = out.get(key, []) + copy.deepcopy(value) if isinstance(value, list) else value
    out.pop("begin", None)
    if number(chunks[0], "begin"):
        out["begin"] = chunks[0]["begin"]
    return out


def expand(token, chunks, not_final):
    """The chunks a token of edits.json stands for, and their indices (None for made ones)."""
    if token == "whole":
        return [(None, merged(chunks))]
    if token == "empty final":
        end = chunks[-1]["end"]
        return [(None, {"utterance": chunks[0]["utterance"], "sampleRate": chunks[0]["sampleRate"],
                        "begin": end, "end": end, "final": True})]
    if "+" in token:
        a, b = (int(x) for x in token.split("+"))
        return [(None, merged(chunks[a:b + 1]))]
    if token.endswith("-"):
        picked = list(enumerate(chunks))[int(token[:-1]):]
    else:
        picked = [(int(token), chunks[int(token)])]
    out = []
    for i, c in picked:
        if not_final:
            c = dict(c)
            c.pop("final", None)
        out.append((i, c))
    return out


def timeline_state(t):
    if t is None:
        return None
    return (t["covered_end"], t["finished"], t["phonemes"], t["visemes"])


def welcomed_engine(welcome):
    """A fresh engine, connected and welcomed as the recorded connection was."""
    received_ns, line = welcome
    engine = new_engine()
    engine.connected(received_ns)
    engine.receive(line, received_ns)
    return engine


def add_chunk(engine, chunk, received_ns):
    engine.receive(as_line({"timeline": chunk}), received_ns)
    return engine.last_chunk_outcome()


def check_edits(name, stream, edits):
    for (welcome, utterance), recorded in sorted(utterance_chunks(stream).items(), key=lambda kv: (kv[0][0][0], kv[0][1])):
        # A queued utterance's joining chunk is empty: the edits are about chunks with items.
        chunks = [c for c in recorded if number(c, "end") > number(c, "begin") or c.get("final")]
        if len(chunks) < 3 or number(chunks[0], "begin") != 0:
            continue
        at = welcome[0]
        plain = welcomed_engine(welcome)
        for c in chunks:
            add_chunk(plain, c, at)
        expected_end = timeline_state(plain.timeline(utterance))
        for edit in edits:
            engine, wrong = welcomed_engine(welcome), []
            for step in edit["feed"]:
                token, outcome = step[0], step[1]
                for index, chunk in expand(token, chunks, "not final" in step[2:]):
                    want = outcome if outcome != "recorded" else ("started" if index == 0 else "extended")
                    got = add_chunk(engine, chunk, at)
                    if got != want:
                        wrong.append("%s [%d, %d): %s, the rules say %s"
                                     % (token, number(chunk, "begin"), number(chunk, "end"), got, want))
            end = timeline_state(engine.timeline(utterance))
            want_end = expected_end
            if edit.get("end") == "none":
                want_end = None
            elif edit.get("end") == "finished":
                want_end = (expected_end[0], True) + expected_end[2:]
            if end != want_end:
                wrong.append("the timeline at the end differs from the unedited one")
            check(not wrong, "%s, utterance %d (%d chunks): %s%s" % (name, utterance, len(chunks), edit["name"],
                                                                     "".join("\n     " + w for w in wrong[:5])))


def main():
    global library
    parser = argparse.ArgumentParser(description="Replays the recorded sessions into the display engine.")
    parser.add_argument("--engine", metavar="LIBRARY", help="the engine's library (default: avspeech_engine finds it)")
    parser.add_argument("sessions", nargs="*", metavar="SESSION.jsonl")
    args = parser.parse_args()
    library = args.engine
    with open(os.path.join(HERE, "edits.json")) as f:
        cases = json.load(f)
    paths = args.sessions or sorted(os.path.join(HERE, p) for p in os.listdir(HERE) if p.endswith(".jsonl"))
    check(paths, "%d recorded sessions" % len(paths))
    for path in paths:
        header, stream, truths = load(path)
        name = header["session"]
        check_stream(name, stream)
        check_sound(name, stream, truths, cases["tolerance_ms"])
        check_edits(name, stream, cases["edits"])
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
