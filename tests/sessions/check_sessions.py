#!/usr/bin/python3
"""Replays the recorded sessions (tests/sessions/*.jsonl) into the Python client's
DisplayModel and checks it against what the rules and the sound say; the C++ client core
is checked against the same files by tests/test_recorded_sessions.cpp.

  /usr/bin/python3 tests/sessions/check_sessions.py GENERATED_DIR [SESSION.jsonl]...

1. The stream as recorded: the server promises (docs/protocol.md section 7) that an
   utterance's first chunk after a welcome begins at 0 and that every later one begins
   where the one before ended; so by the rules (section 7.1) the first is started and every
   other extended.
2. The sound: at instants every 50 ms through what the server's virtual DAC played (its
   truth log), while the display was connected, the model, fed what had arrived by then,
   must hear the utterance that played, at the position that played, within the sync target
   (edits.json: 1 ms), with its timeline known that far.
3. The edits (edits.json): one utterance's chunks changed (replayed, dropped, merged, a
   whole timeline again...) and the outcome of each chunk fed as the rules state it.
Prints one line per check and exits 1 if any failed."""
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "client", "python"))
import avspeech_client as av  # noqa: E402

failures = 0


def check(ok, what):
    global failures
    if not ok:
        failures += 1
    print(("ok   " if ok else "FAIL ") + what)


def load(path):
    """The session: its header, the display's stream [(received_ns, envelope | "closed")], and
    the truth of each server run."""
    from google.protobuf import json_format
    with open(path) as f:
        lines = [json.loads(line) for line in f if line.strip()]
    header, stream, truths = lines[0], [], []
    for line in lines[1:]:
        if "truth" in line:
            truths.append(line)
        elif "envelope" in line:
            stream.append((int(line["receivedNs"]), json_format.ParseDict(line["envelope"], av.pb.Envelope())))
        elif line.get("connection") == "closed":
            stream.append((int(line["receivedNs"]), "closed"))
    return header, stream, truths


def replay(stream, on_outcome=None, until_ns=None, model=None, start=0):
    """Feeds the stream from `start` to the model; returns (model, next index)."""
    model = model or av.DisplayModel()
    i = start
    while i < len(stream) and (until_ns is None or stream[i][0] <= until_ns):
        received_ns, message = stream[i]
        if message == "closed":
            model.on_disconnected()
        else:
            outcome = model.apply(message, received_ns)
            if outcome is not None and on_outcome:
                on_outcome(message.timeline, outcome)
        i += 1
    return model, i


def check_stream(name, stream):
    seen = {}  # utterance -> known end, since the last welcome
    wrong = []
    count = [0]

    def expect(chunk, outcome):
        count[0] += 1
        promised = "started" if chunk.utterance not in seen else "extended"
        if chunk.utterance not in seen and chunk.begin != 0:
            wrong.append("utterance %d's first chunk begins at %d" % (chunk.utterance, chunk.begin))
        if chunk.utterance in seen and chunk.begin != seen[chunk.utterance]:
            wrong.append("utterance %d: a chunk begins at %d, not %d" % (chunk.utterance, chunk.begin,
                                                                        seen[chunk.utterance]))
        if outcome != promised:
            wrong.append("utterance %d [%d, %d): %s, the rules say %s" % (chunk.utterance, chunk.begin, chunk.end,
                                                                         outcome, promised))
        seen[chunk.utterance] = chunk.end

    model = av.DisplayModel()
    for received_ns, message in stream:
        if message != "closed" and message.WhichOneof("message") == "welcome":
            seen.clear()
        replay([(received_ns, message)], expect, model=model)
    check(not wrong and count[0] > 0, "%s: %d chunks as recorded, each started or extended as the rules say%s"
          % (name, count[0], "".join("\n     " + w for w in wrong[:5])))


def connected_spans(stream):
    """[(from, to)] local times during which the display was welcomed."""
    spans, since = [], None
    for received_ns, message in stream:
        if message == "closed":
            if since is not None:
                spans.append((since, received_ns))
            since = None
        elif message.WhichOneof("message") == "welcome":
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
    model, next_message = av.DisplayModel(), 0
    wrong, worst = [], 0.0
    for t, utterance, position in instants:
        model, next_message = replay(stream, until_ns=t, model=model, start=next_message)
        heard = model.heard_at(t)
        rate = heard.timeline.sample_rate if heard.timeline else 22050
        tolerance = tolerance_ms * rate / 1000
        off = abs(heard.position - position)
        worst = max(worst, off if heard.utterance == utterance else float("inf"))
        known = heard.timeline is not None and (heard.timeline.final or heard.timeline.end > position)
        if heard.utterance != utterance or off > tolerance or heard.state != "PLAYBACK_PLAYING" or not known:
            wrong.append("at %d: heard utterance %d at %.1f (%s, timeline %s), played %d at %.1f"
                         % (t, heard.utterance, heard.position, heard.state,
                            "known" if known else "missing", utterance, position))
    check(instants and not wrong, "%s: %d instants of the sound heard as played (worst %.2f samples, within %s)%s"
          % (name, len(instants), worst, "%.1f" % tolerance if tolerance else "-",
             "".join("\n     " + w for w in wrong[:5])))


def utterance_chunks(stream):
    """Each utterance's chunks within one connection, as received (the first welcome's)."""
    chunks, welcomes = {}, 0
    for _, message in stream:
        if message == "closed":
            continue
        kind = message.WhichOneof("message")
        if kind == "welcome":
            welcomes += 1
        elif kind == "timeline":
            chunks.setdefault((welcomes, message.timeline.utterance), []).append(message.timeline)
    return chunks


def merged(chunks):
    out = type(chunks[0])()
    out.CopyFrom(chunks[0])
    for c in chunks[1:]:
        out.MergeFrom(c)  # repeated fields append; begin is put back below
    out.begin = chunks[0].begin
    return out


def expand(token, chunks, not_final):
    """The chunks a token of edits.json stands for, and their indices (None for made ones)."""
    if token == "whole":
        return [(None, merged(chunks))]
    if token == "empty final":
        last = type(chunks[0])()
        last.utterance, last.sample_rate = chunks[0].utterance, chunks[0].sample_rate
        last.begin = last.end = chunks[-1].end
        last.final = True
        return [(None, last)]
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
            copy = type(c)()
            copy.CopyFrom(c)
            copy.final = False
            c = copy
        out.append((i, c))
    return out


def timeline_state(t):
    if t is None:
        return None
    return (t.end, t.final, [(p.ipa, p.start, p.duration, p.closure) for p in t.phonemes],
            [(v.viseme, v.start, v.duration, v.phoneme) for v in t.visemes])


def check_edits(name, stream, edits):
    for (_, utterance), recorded in sorted(utterance_chunks(stream).items()):
        # A queued utterance's joining chunk is empty: the edits are about chunks with items.
        chunks = [c for c in recorded if c.end > c.begin or c.final]
        if len(chunks) < 3 or chunks[0].begin != 0:
            continue
        plain = av.DisplayModel()
        for c in chunks:
            plain.add_timeline(c)
        expected_end = timeline_state(plain.timelines.get(utterance))
        for edit in edits:
            model, wrong = av.DisplayModel(), []
            for step in edit["feed"]:
                token, outcome = step[0], step[1]
                for index, chunk in expand(token, chunks, "not final" in step[2:]):
                    want = outcome if outcome != "recorded" else ("started" if index == 0 else "extended")
                    got = model.add_timeline(chunk)
                    if got != want:
                        wrong.append("%s [%d, %d): %s, the rules say %s" % (token, chunk.begin, chunk.end, got, want))
            end = timeline_state(model.timelines.get(utterance))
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
    av.load_protocol(sys.argv[1])
    with open(os.path.join(HERE, "edits.json")) as f:
        cases = json.load(f)
    paths = sys.argv[2:] or sorted(os.path.join(HERE, p) for p in os.listdir(HERE) if p.endswith(".jsonl"))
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
