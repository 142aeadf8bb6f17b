#!/usr/bin/python3
"""The worked examples of docs/protocol.md, measured on a real avspeechd.

    protocol_examples.py --daemon build/server/daemon/avspeechd --check docs/protocol.md
    protocol_examples.py --daemon build/server/daemon/avspeechd --write docs/protocol.md

Starts a fresh avspeechd on the virtual sink, runs the sessions the examples show (a
display and a control client over JSON lines, a late joiner, pause / resume / stop, a
stream), and renders each example block of the page, the ones between
`<!-- generated: NAME -->` and `<!-- end: NAME -->`. --write puts them in the page. --check
fails when a block of the page differs from this run in anything that does not depend on
timing: sample positions, phonemes, words, utterance ids, byte counts. Numbers that do
(server times, clock stamps, the positions of periodic and pause anchors) are shown as
measured on the day in the page's own generated note, and may differ."""
import argparse
import datetime
import json
import os
import re
import signal
import socket
import shutil
import subprocess
import sys
import tempfile
import textwrap
import threading
import time

TIMED_OPEN, TIMED_CLOSE = "\x01", "\x02"
# Keys whose values are instants or depend on when something happened.
TIMED_KEYS = {"serverTimeNs", "clientSendNs", "serverReceiveNs", "serverSendNs", "unspokenBytes", "connections",
              "rateMillihertz",  # the audio clock's measured rate, which moves with the load
              "lifeSeed"}  # drawn at each start (not timing, but no more the same twice)
# A timeline chunk's line, whose cut between chunks depends on timing (what synthesis had
# made when it was sent): checked item by item against the whole timeline, not as a line.
ITEMS_OPEN, ITEMS_CLOSE = "\x03", "\x04"


def timed(value):
    """A number that depends on timing: shown as measured, not checked."""
    return TIMED_OPEN + str(value) + TIMED_CLOSE


TEXT_OPEN, TEXT_CLOSE = "\x05", "\x06"


def timed_text(text):
    """Words that depend on timing (a list whose length does): shown as measured, not checked."""
    return TEXT_OPEN + text + TEXT_CLOSE


def plain(text):
    for mark in (TIMED_OPEN, TIMED_CLOSE, ITEMS_OPEN, ITEMS_CLOSE, TEXT_OPEN, TEXT_CLOSE):
        text = text.replace(mark, "")
    return text


# Timed counts that can be 0, which protobuf's JSON then leaves out: the field may be absent
# (`unspokenBytes` is 0 when synthesis had taken all of a stream's text by then).
OMITTED_WHEN_ZERO = ("unspokenBytes",)


def pattern(line):
    """A regular expression matching a measured line with any number where it holds a timed
    one, and anything where it holds a timeline chunk (checked by items_of instead)."""
    line = re.sub("\x03[^\x04]*\x04", "\x05\x06", line)

    def regex_of(text):
        pieces = re.split("(\x01[^\x02]*\x02|\x05[^\x06]*\x06)", text)
        return "".join("-?[0-9][-0-9.]*" if p.startswith("\x01") else ".*?" if p.startswith("\x05")
                       else re.escape(p) for p in pieces)
    # (the counts protobuf leaves out at 0 are gone from both sides already: _without_omissible)
    return re.compile(regex_of(line) + r"\Z")


def _without_omissible(line):
    """A line without the timed counts that protobuf's JSON leaves out at 0, on the page (where
    the field shows a count) and in this run (where it may be absent) alike: a run whose engine
    had spoken a stream's text sooner says nothing of it."""
    for key in OMITTED_WHEN_ZERO:
        value = '"%s":"(?:\x01[^\x02]*\x02|[^"]*)"' % key
        line = re.sub("," + value, "", line)
        line = re.sub(value + ",?", "", line)
    return line


def _without_chunks(lines):
    """The lines but timeline chunks: how many chunks there are, and where they fall among the
    anchors, depends on timing (their items are checked by items_of)."""
    return [line for line in lines if not line.lstrip(ITEMS_OPEN).startswith('S: {"timeline"')]


ITEM = re.compile(r'[{][^{}]*"(?:start|position)":"[0-9]+"[^{}]*[}]')


def items_of(text):
    """The timeline items (phonemes, visemes, words, marks) written in a block's chunk lines."""
    found = []
    for line in text.splitlines():
        if line.startswith('S: {"timeline"'):
            found += [json.loads(m) for m in ITEM.findall(line)]
    return found


def is_prose(block):
    return not block.startswith("```")


def wrapped(block):
    """A prose block as the page writes it: lines of at most 92 characters (a code block as it is)."""
    if not is_prose(block):
        return block
    out, code = [], False
    for paragraph in block.splitlines():
        if paragraph.startswith("```"):
            code = not code
        if code or paragraph.startswith("```"):
            out.append(paragraph)
            continue
        indent = re.match(r" *(- )?", paragraph).group(0)
        out += textwrap.wrap(paragraph, 92, initial_indent="", subsequent_indent=" " * len(indent),
                             break_long_words=False, break_on_hyphens=False) or [""]
    return "\n".join(out) + "\n"


def _unwrapped(block):
    """A prose block's lines joined again: where a line breaks depends on the widths of its times."""
    paragraphs = re.split(r"\n(?=- |  - |\n)", block.strip("\n"))
    return "\n".join(re.sub(r"\n +", " ", re.sub(r"\n(?! )", " ", p)) for p in paragraphs)


def differences(doc, measured, timeline_items):
    """What in a block of the page does not match this run: its lines are matched as a set
    (the order of messages on different connections, or of a reply among messages queued
    before it, depends on timing), and the items its timeline chunks show must be items of
    the timelines this run received."""
    wrong = []
    if is_prose(measured):
        doc, measured = _unwrapped(doc), _unwrapped(measured)
    doc_lines = [_without_omissible(l) for l in _without_chunks(doc.splitlines())]
    measured_lines = [_without_omissible(l) for l in _without_chunks(measured.splitlines())]
    if len(doc_lines) != len(measured_lines):
        wrong.append("the page has %d lines, this run %d" % (len(doc_lines), len(measured_lines)))
    left = list(doc_lines)
    for line in measured_lines:
        p = pattern(line)
        match = next((d for d in left if p.match(d)), None)
        if match is None:
            wrong.append("no line of the page is, beyond its times: " + plain(line))
        else:
            left.remove(match)
    wrong += ["this run has no line like the page's: " + d for d in left]
    known = [json.dumps(i, sort_keys=True) for i in timeline_items]
    for item in items_of(doc):
        if json.dumps(item, sort_keys=True) not in known:
            wrong.append("no timeline of this run has the item " + json.dumps(item, ensure_ascii=False))
    return wrong


# --- rendering a received JSON line the way the page shows it --------------------------------

ELIDED = object()


def render(value, cut=None, key=None, parent=None):
    """Compact JSON as the server writes it, with the numbers that depend on timing marked.
    cut maps a list's key to the indices of it to show (the others become "…"), or to
    ELIDED to replace the whole key by "…"."""
    cut = cut or {}
    if isinstance(value, dict):
        parts, last_elided = [], False
        for k, v in value.items():
            rule = cut.get(k)
            if rule is ELIDED:
                if not last_elided:
                    parts.append("…")
                last_elided = True
                continue
            last_elided = False
            parts.append(json.dumps(k) + ":" + render(v, cut, k, value))
        return "{" + ",".join(parts) + "}"
    if isinstance(value, list):
        rule = cut.get(key)
        shown = sorted(set(i % len(value) for i in rule(value))) if (rule and value) else range(len(value))
        parts, previous = [], -1
        for i in shown:
            if i != previous + 1:
                parts.append("…")
            parts.append(render(value[i], cut, None, value))
            previous = i
        if value and previous != len(value) - 1:
            parts.append("…")
        return "[" + ",".join(parts) + "]"
    text = json.dumps(value, ensure_ascii=False)
    if key in TIMED_KEYS or (key == "position" and parent is not None and "rateMillihertz" in parent
                             and parent.get("reason") not in ("ANCHOR_ENDED",)):
        # An anchor's position is when it was issued, but for ENDED: the utterance's length.
        return text.replace(str(value), timed(value)) if isinstance(value, str) else timed(text)
    return text


def first_and_last(items):
    return [0, -1]


def first_only(items):
    return [0]


def first_few(items):
    return [0, 1, 2, -1]


def first_last_and(ipa):
    return lambda items: [0, -1] + [i for i, p in enumerate(items) if p.get("ipa") == ipa]


def first_last_and_phoneme(index):
    return lambda items: [0, -1] + [i for i, v in enumerate(items) if v.get("phoneme") == index]


# --- a JSON-lines connection whose lines, sent and received, are kept in order -------------------

class Connection:
    def __init__(self, port, transcript=None):
        self.sock = socket.create_connection(("127.0.0.1", port))
        self.lines = transcript if transcript is not None else []
        self.received = []
        self.lock = threading.Condition()
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def _read(self):
        buffer = b""
        while True:
            try:
                data = self.sock.recv(65536)
            except OSError:
                data = b""
            if not data:
                with self.lock:
                    self.received.append(None)
                    self.lock.notify_all()
                return
            buffer += data
            while b"\n" in buffer:
                line, buffer = buffer.split(b"\n", 1)
                message = json.loads(line.decode("utf-8"))
                with self.lock:
                    self.received.append(message)
                    self.lines.append(("S", message))
                    self.lock.notify_all()

    def send_raw(self, line):
        with self.lock:
            self.lines.append(("C", line))
        self.sock.sendall(line.encode() + b"\n")

    def send_together(self, *messages):
        """Messages written in one write, as a shell's printf does."""
        with self.lock:
            self.lines += [("C", m) for m in messages]
        self.sock.sendall(b"".join(json.dumps(m, ensure_ascii=False, separators=(",", ":")).encode() + b"\n"
                                   for m in messages))

    def send(self, message):
        with self.lock:
            self.lines.append(("C", message))
        self.sock.sendall(json.dumps(message, ensure_ascii=False, separators=(",", ":")).encode() + b"\n")

    def wait_for(self, predicate, seconds=20):
        """The first received message (oldest first) for which predicate holds."""
        deadline = time.monotonic() + seconds
        with self.lock:
            while True:
                for m in self.received:
                    if m is not None and predicate(m):
                        return m
                if None in self.received:
                    raise RuntimeError("the server closed the connection")
                left = deadline - time.monotonic()
                if left <= 0:
                    raise RuntimeError("timed out waiting in %r" % self.lines[-3:])
                self.lock.wait(left)

    def close(self):
        self.sock.close()


def hello(role, name):
    return {"hello": {"protocolVersion": 1, "role": role, "clientName": name}}


def request(rid, **action):
    return {"request": dict(id=str(rid), **action)}


def event(kind, utterance=None):
    return lambda m: ("utteranceEvent" in m and m["utteranceEvent"]["kind"] == kind
                      and (utterance is None or m["utteranceEvent"]["utterance"] == str(utterance)))


def result(rid):
    return lambda m: ("result" in m and m["result"]["requestId"] == str(rid)) or \
                     ("error" in m and m["error"].get("requestId") == str(rid))


def anchor(reason, utterance=None):
    return lambda m: ("anchor" in m and m["anchor"].get("reason", "ANCHOR_PERIODIC") == reason
                      and (utterance is None or m["anchor"].get("utterance", "0") == str(utterance)))


# --- the sessions -------------------------------------------------------------------------------

FIRST_TEXT = "First, a few practice questions."
LATE_TEXT = ("The quick brown fox jumps over the lazy dog. Is the face in sync with the sound? It is, on every "
             "frame, however late the frame is drawn and whatever the network does.")
QUEUED_TEXT = "So it is."
# After the STARTED anchor of utterance 2, between its first and second periodic anchor.
JOIN_AFTER_S = 1.5


class Run:
    """Everything the examples need, from one fresh server."""

    def __init__(self, daemon, data_dir):
        self.directory = tempfile.mkdtemp(prefix="avspeech-protocol-examples.")
        port_file = os.path.join(self.directory, "port")
        self.log = open(os.path.join(self.directory, "avspeechd.log"), "w")
        command = [daemon, "--output", "virtual", "--listen", "127.0.0.1:0", "--web-listen", "none",
                   "--port-file", port_file]
        if data_dir:
            command += ["--data-dir", data_dir]
        self.server = subprocess.Popen(command, stdout=self.log, stderr=subprocess.STDOUT)
        for _ in range(200):
            if os.path.exists(port_file) and open(port_file).read().strip():
                break
            if self.server.poll() is not None:
                raise RuntimeError("avspeechd exited: see %s" % self.log.name)
            time.sleep(0.05)
        self.port = int(open(port_file).read().split()[0])
        self.date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")

    def all_lines(self):
        """What the displays received, as (direction, message)."""
        return [(d, m) for d, m in self.display_lines + self.later_display_lines + self.joiner_lines
                + self.repeat_lines if d == "S"]

    def stop(self):
        self.server.terminate()
        self.server.wait(10)
        self.log.close()
        shutil.rmtree(self.directory, ignore_errors=True)

    def first_sessions(self):
        """13.2 and 13.3: a display, then 0.7 s later a control client that speaks."""
        time.sleep(3)  # a few anchors of the idle server, for the join bundle
        self.display = Connection(self.port)
        self.display.send_together(hello("ROLE_DISPLAY", "doc-display"),
                                   {"clockRequest": {"clientSendNs": str(time.monotonic_ns())}})
        self.display.wait_for(lambda m: "clockReply" in m)
        time.sleep(0.7)
        self.control = Connection(self.port)
        self.control.send_together(hello("ROLE_CONTROL", "doc-control"), request(1, subscribe={"words": True}),
                                   request(2, speak={"text": FIRST_TEXT}))
        self.control.wait_for(event("FINISHED", 1))
        ended = self.display.wait_for(anchor("ANCHOR_ENDED", 1))
        # Two periodic anchors of the idle server after it.
        index = self.display.received.index(ended)
        for _ in range(40):
            if len([m for m in self.display.received[index:] if m and "anchor" in m]) >= 3:
                break
            time.sleep(0.1)
        self.display_lines = list(self.display.lines)
        self.control_lines = list(self.control.lines)

    def later_sessions(self):
        """13.4 and the pause, resume and stop answers: an expression, a long utterance with a
        queued one behind it, a display joining 1.2 s into it."""
        self.display.lines.clear()
        self.control.lines.clear()
        self.control.send(request(10, setExpression={"emotion": "EMOTION_HAPPY", "intensityPercent": 80}))
        self.control.send(request(11, speak={"text": LATE_TEXT}))
        self.control.send(request(12, speak={"text": QUEUED_TEXT}))
        self.control.wait_for(event("STARTED", 2))
        self.u2_started_at = time.monotonic()
        time.sleep(JOIN_AFTER_S)
        self.joiner = Connection(self.port)
        self.joiner.send(hello("ROLE_DISPLAY", "late-joiner"))
        self.joiner.wait_for(anchor("ANCHOR_STARTED", 2))
        time.sleep(0.4)
        self.control.send(request(13, pause={}))
        self.control.wait_for(result(13))
        self.control.send(request(14, getStatus={}))
        self.control.wait_for(result(14))
        time.sleep(0.5)
        self.control.send(request(15, resume={}))
        self.control.wait_for(result(15))
        time.sleep(0.8)
        # Utterance 2 is long enough that utterance 3 is still waiting for synthesis now (its
        # synthesis ending as it is stopped can leave it without a final event: a race in the
        # server that this page does not show).
        self.control.send(request(16, stop={}))
        self.control.wait_for(event("CANCELLED", 2))
        self.control.wait_for(event("CANCELLED", 3))
        self.display.wait_for(anchor("ANCHOR_STOPPED", 2))
        self.joiner_lines = list(self.joiner.lines)
        self.later_display_lines = list(self.display.lines)
        self.later_control_lines = list(self.control.lines)
        self.joiner.close()
        # Answers that refuse.
        self.control.lines.clear()
        for message in (request(2, listVoices={}), request(4, speak={"text": ""}), request(3)):
            self.control.send(message)
            self.control.wait_for(result(message["request"]["id"]))
        self.control.send_raw("{nonsense")
        self.control.wait_for(lambda m: "error" in m and "requestId" not in m["error"])
        self.refusal_lines = list(self.control.lines)
        self.control.close()

    def stream_session(self):
        """13.6: a stream in JSON lines."""
        c = Connection(self.port)
        c.send(hello("ROLE_CONTROL", "nc"))
        c.wait_for(lambda m: "welcome" in m)
        c.send({"request": {"id": 1, "subscribe": {}}})
        c.wait_for(result(1))
        c.send({"request": {"id": 2, "openStream": {}}})
        utterance = c.wait_for(result(2))["result"]["stream"]["utterance"]
        for rid, text in ((3, "Hello from a "), (4, "shell. How are")):
            c.send({"request": {"id": rid, "appendStream": {"text": text}}})
            c.wait_for(result(rid))
        c.send({"request": {"id": 5, "closeStream": {"text": " you?"}}})
        c.wait_for(event("FINISHED", utterance))
        self.stream_lines = list(c.lines)
        self.stream_utterance = utterance
        c.close()

    def binary_session(self, page, generated):
        """13.5: the page's own Python example, run as it stands."""
        code = re.search(r"### 13\.5 .*?```python\n(.*?)```", open(page, encoding="utf-8").read(), re.S).group(1)
        directory = os.path.join(self.directory, "binary")
        os.makedirs(os.path.join(directory, "build", "client", "python"))
        os.symlink(os.path.abspath(generated), os.path.join(directory, "build", "client", "python", "generated"))
        with open(os.path.join(directory, "binary_example.py"), "w") as f:
            f.write(code)
        done = subprocess.run(["/usr/bin/python3", "binary_example.py", "127.0.0.1", str(self.port)], cwd=directory,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=60)
        if done.returncode != 0:
            raise RuntimeError("the example of 13.5 failed:\n" + done.stdout)
        self.binary_output = done.stdout.splitlines()

    def repeat_session(self):
        """Section 14: the first text again, late in the server's life."""
        d = Connection(self.port)
        d.send(hello("ROLE_DISPLAY", "repeat"))
        d.wait_for(lambda m: "welcome" in m)
        c = Connection(self.port)
        c.send(hello("ROLE_CONTROL", "repeat"))
        c.send(request(1, speak={"text": FIRST_TEXT}))
        self.repeat_utterance = c.wait_for(result(1))["result"]["speak"]["utterance"]
        d.wait_for(lambda m: "timeline" in m and m["timeline"]["utterance"] == self.repeat_utterance)
        self.repeat_lines = list(d.lines)
        c.send(request(2, stop={}))
        c.wait_for(result(2))
        c.close()
        d.close()

    def shell_session(self):
        """13.1: one line from a shell script (what it prints before nc exits)."""
        c = Connection(self.port)
        c.send(hello("ROLE_CONTROL", "backup.sh"))
        c.send(request(1, speak={"text": "The backup has finished."}))
        c.wait_for(result(1))
        self.shell_lines = [(d, m) for d, m in c.lines if d == "S"]
        c.close()


# --- the timeline, as a display assembles it --------------------------------------------------

def timeline_of(lines, utterance):
    phonemes, visemes, words, sentences, chunks = [], [], [], [], []
    for direction, m in lines:
        if direction == "S" and "timeline" in m and m["timeline"]["utterance"] == str(utterance):
            t = m["timeline"]
            chunks.append((int(t.get("begin", 0)), int(t.get("end", 0)), bool(t.get("final"))))
            phonemes += t.get("phonemes", [])
            visemes += t.get("visemes", [])
            words += t.get("words", [])
            sentences += t.get("sentences", [])
    return {"phonemes": phonemes, "visemes": visemes, "words": words, "sentences": sentences, "chunks": chunks}


def span_at(items, position):
    for item in items:
        start, duration = int(item.get("start", 0)), int(item.get("duration", 0))
        if start <= position < start + duration:
            return item
    return None


# --- the blocks ---------------------------------------------------------------------------------

def transcript(lines, cuts=None, only=None, limit=None):
    out = []
    for direction, m in lines:
        if only and not only(direction, m):
            continue
        cut = cuts(m) if cuts else None
        if direction == "C":
            out.append("C: " + (m if isinstance(m, str) else render(m)))
        elif "timeline" in m:
            out.append(ITEMS_OPEN + "S: " + render(m, cut) + ITEMS_CLOSE)
        else:
            out.append("S: " + render(m, cut))
        if limit and len(out) >= limit:
            break
    return out


def timeline_cut(m):
    if "timeline" not in m:
        return None
    return {"phonemes": first_last_and("æ"), "visemes": first_and_last, "words": None, "f0Hz": first_few,
            "loudnessDb": first_few}


def blocks(run):
    b = {}
    first = timeline_of(run.display_lines, 1)
    anchors = [m["anchor"] for d, m in run.display_lines if d == "S" and "anchor" in m]
    started = next(a for a in anchors if a.get("reason") == "ANCHOR_STARTED" and a.get("utterance") == "1")
    ended = next(a for a in anchors if a.get("reason") == "ANCHOR_ENDED" and a.get("utterance") == "1")
    periodic = [a for a in anchors if a.get("utterance") == "1" and "reason" not in a]
    length = int(ended["position"])
    rate = 22050

    b["examples-date"] = ["The transcripts were regenerated on %s by `tests/scripts/protocol_examples.py --write` "
                          "(the test `test_protocol_examples` checks them against a fresh server: every sample "
                          "position, phoneme, word and id must be the same; server times, clock stamps and the "
                          "positions of periodic and pause anchors depend on timing and are as measured that day)."
                          % timed(run.date)]

    # 13.2
    b["control-session"] = ["```"] + transcript(run.control_lines) + ["```"]
    more = [l for l in run.later_control_lines
            if l[0] == "C" and any(k in l[1]["request"] for k in ("pause", "getStatus", "stop"))
            or (l[0] == "S" and ("result" in l[1] and l[1]["result"]["requestId"] in ("13", "14", "16")
                                 or event("CANCELLED")(l[1])))]
    voices_cut = lambda m: {"voices": lambda items: [0, 1]} if "result" in m else None
    b["control-answers"] = ["```"] + transcript(more) + transcript(run.refusal_lines, voices_cut) + ["```"]

    # 13.3: the idle server's anchors before utterance 1 starts (the join bundle's and live ones:
    # how many, and where among the chunks they fall, depends on timing) as the first and a
    # count; after its end, the first two.
    lines, idle, counted, after_end = [], 0, None, None
    for direction, m in run.display_lines:
        a = m.get("anchor") if direction == "S" else None
        if a is not None and a.get("utterance", "0") == "0":
            if after_end is None:
                idle += 1
                if idle > 1:
                    continue
            else:
                after_end += 1
                if after_end > 2:
                    break
        if a is not None and a.get("reason") == "ANCHOR_ENDED":
            after_end = 0
        lines += transcript([(direction, m)], timeline_cut)
        if idle == 1 and counted is None:
            counted = len(lines)
            lines.append(None)
    lines[counted] = ("   … (%s more periodic anchors of the idle server: the join bundle's, up to 8, then live ones)"
                      % timed(idle - 1))
    b["display-session"] = ["```"] + lines + ["```"]
    chunks = ", ".join("`[%d, %d)`" % (c[0], c[1]) for c in first["chunks"])
    kinds = [("anchor" if "anchor" in m else "timeline") for d, m in run.display_lines if d == "S" and (
        m.get("timeline", {}).get("utterance") == "1" or m.get("anchor", {}).get("reason") == "ANCHOR_STARTED")]
    chunks_before_start = "anchor" not in kinds or "timeline" not in kinds[kinds.index("anchor"):]
    step = int(periodic[1]["position"]) - int(periodic[0]["position"]) if len(periodic) > 1 else 0
    spacing = int(periodic[1]["serverTimeNs"]) - int(periodic[0]["serverTimeNs"]) if len(periodic) > 1 else 0
    first_start = int(first["phonemes"][0].get("start", 0))
    b["display-reading"] = [
        "- The timeline of utterance 1 arrived ahead of its sound, %s (how synthesis and sending interleave "
        "decides where chunks are cut and where anchors fall among them), the last one final. The utterance is %d "
        "samples, %.3f s. `\"sentences\":[{}]` is one sentence starting at text offset 0 and sample 0; its first "
        "phoneme starts at sample %d, and before it nothing is heard (rest)." % (
            timed_text("here in %d chunks, %s, %s" % (
                len(first["chunks"]), chunks, "all before its `STARTED` anchor" if chunks_before_start
                else "the `STARTED` anchor (issued the output latency ahead of its time) among them")), length,
                                                               length / rate, first_start),
        "- Periodic anchors during playback are %s s apart and advance by %s samples each: %s ns · 22 050 000 mHz "
        "/ 10¹² = %s." % (timed("%.3f" % (spacing / 1e9)), timed(step), timed(spacing),
                          timed("%.1f" % (spacing * 22050000 / 1e12)))]

    # Section 6's worked example, from the same session.
    s_time = int(started["serverTimeNs"])
    t1 = s_time + 500_000_000
    p1 = (t1 - s_time) * 22050000 // 10**12
    at1 = span_at(first["phonemes"], p1)
    t2 = s_time + 1_000_000_000
    newest = max((a for a in periodic if int(a["serverTimeNs"]) <= t2), key=lambda a: int(a["serverTimeNs"]),
                 default=None)
    exact2 = (t2 - s_time) * 22050000 // 10**12
    at2 = span_at(first["phonemes"], exact2)
    word2 = span_at(first["words"], exact2)
    viseme1 = span_at(first["visemes"], p1)
    viseme2 = span_at(first["visemes"], exact2)

    def describe(p, v):
        name = "`%s`" % p["ipa"] if p.get("ipa") else "a pause"
        return "%s (start %d, duration %d, viseme `%s`)" % (name, int(p.get("start", 0)), int(p.get("duration", 0)),
                                                             v.get("viseme", "sil") if v else "sil")
    text = ["**Worked example**, from the real session in [13.3](#133-a-display-session). The display holds the "
            "`STARTED` anchor (`serverTimeNs` %s, utterance 1, position 0, rate 22050000, `PLAYING`) and the "
            "periodic anchors after it. For the frame at t = %s, half a second later, the newest anchor at or before t is "
            "`STARTED`, so" % (timed(s_time), timed(t1)), "", "```",
            "position = 0 + (%s − %s) · 22050000 / 10¹² = 5·10⁸ · 22050000 / 10¹² = %d" % (timed(t1), timed(s_time),
                                                                                          p1), "```", "",
            "The phoneme with `start ≤ %d < start + duration` is %s%s." % (
                p1, describe(at1, viseme1), "" if at1.get("ipa") else ": the mouth is at rest")]
    if newest is not None:
        q, p_time = int(newest["position"]), int(newest["serverTimeNs"])
        text += ["For the frame at t = %s, a second after `STARTED`, the periodic anchor (%s, position %s) is the "
                 "newest: %s + (%s − %s) · 22050000 / 10¹² = %s, the %d that the `STARTED` anchor gives, to within the "
                 "anchor's rounding to a whole sample; the phoneme there is %s, in the word \"%s\" (start %d). As a "
                 "check, the position the `STARTED` anchor predicts for the periodic anchor's time is (%s − %s) · "
                 "22050000 / 10¹² = %s, and the server sent %s." % (
                     timed(t2), timed(p_time), timed(q), timed(q), timed(t2), timed(p_time),
                     timed("%.1f" % (q + (t2 - p_time) * 22050000 / 1e12)), exact2, describe(at2, viseme2),
                     word2["text"], int(word2.get("start", 0)), timed(p_time), timed(s_time),
                     timed("%.2f" % ((p_time - s_time) * 22050000 / 1e12)), timed(q))]
    b["worked-example"] = text

    # 13.3's other anchors: pause, resume, stop, and the expression.
    other = [(d, m) for d, m in run.later_display_lines if d == "S" and (
        "expression" in m or ("anchor" in m and m["anchor"].get("reason") in
                              ("ANCHOR_PAUSED", "ANCHOR_RESUMED", "ANCHOR_STOPPED")))]
    b["other-anchors"] = ["```"] + transcript(other) + ["```"]

    # 13.4: the join bundle (up to its last anchor): the anchors before utterance 2's as a count,
    # utterance 2's STARTED and the newest one after it.
    bundle, anchors_seen = [], 0
    for direction, m in run.joiner_lines:
        bundle.append((direction, m))
        anchors_seen += "anchor" in m
        if anchors_seen == 8:
            break
    u2 = [(d, m) for d, m in bundle if "anchor" in m and m["anchor"].get("utterance") == "2"]
    older = [(d, m) for d, m in bundle if "anchor" in m and m["anchor"].get("utterance") != "2"]
    joiner_cut = lambda m: ({"phonemes": first_only, "visemes": ELIDED, "words": ELIDED, "prosody": ELIDED}
                            if "timeline" in m else None)
    lines = transcript([(d, m) for d, m in bundle if "anchor" not in m], joiner_cut)
    lines.append("   … (%s older anchors: utterance 1's and the idle server's)" % timed(len(older)))
    lines += transcript(u2[:1] + u2[-1:] if len(u2) > 1 else u2)
    b["late-joiner"] = ["```"] + lines + ["…", "```"]
    joined_second = timeline_of(bundle, 2)
    question = next((s for s in timeline_of(run.later_display_lines, 2)["sentences"] if s.get("question")), {})
    b["late-joiner-reading"] = [
        "Utterance 2 is \"%s\" (its second sentence, a question, starts at text offset %s and sample %s). The "
        "joiner's chunk of it holds everything synthesized so far, from sample 0 (here to sample %s; `final` once "
        "synthesis is complete). Utterance 3 (\"%s\") is queued behind it." % (
            LATE_TEXT, question.get("textBegin", "?"), question.get("start", "?"),
            timed(joined_second["chunks"][0][1] if joined_second["chunks"] else 0), QUEUED_TEXT)]
    b["stopped-note"] = ["(The `STOPPED` anchor's position is the sample of utterance 2 reached when the rest was "
                         "discarded; utterance 3, queued, was never heard.)"]


    # 13.6
    b["stream-json"] = ["```"] + transcript(run.stream_lines) + ["```"]
    b["stream-reading"] = [
        "The stream is utterance %s, heard from its first fragment's sentence on; it took the whole text here since "
        "all of it arrived within a few milliseconds (`unspokenBytes` is what had arrived and was not yet handed to "
        "synthesis when each answer was written)." % run.stream_utterance]

    # 13.1
    b["shell-line"] = ["```"] + transcript(run.shell_lines) + ["```"]
    b["shell-reading"] = ["It returns after about a second, and the speech plays on (here utterance %s: the "
                          "transcripts below come from the same server, started just before)." %
                          next(m["result"]["speak"]["utterance"] for _, m in run.shell_lines if "result" in m)]

    # 13.5
    numbers = re.compile(r"(?<![\w.])(-?[0-9]+)(?![\w.])")
    b["binary-output"] = ["```"] + [numbers.sub(lambda m: m.group(1) if line.startswith("accepted") else timed(m.group(1)),
                                                line) for line in run.binary_output] + ["```"]
    again = int(timeline_of(run.repeat_lines, run.repeat_utterance)["phonemes"][0].get("start", 0))
    b["repeat-first-phoneme"] = [
        "  \"%s\" spoken again, as utterance %s of the server that made the examples of section 13, starts its "
        "first phoneme at sample %d; as utterance 1 it started at %d%s." % (
            FIRST_TEXT, run.repeat_utterance, again, first_start,
            ": the first phoneme does not move" if again == first_start else "")]

    # Section 3: samples before the first phoneme, and section 14's first phoneme of every utterance.
    starts = {u: int(timeline_of(l, u)["phonemes"][0].get("start", 0))
              for u, l in ((1, run.display_lines), (2, run.later_display_lines))}
    b["first-phoneme"] = ["Samples before the first phoneme (here %s) belong to no span: show rest (`sil`)." % (
        " and ".join("%d in utterance %d" % (s, u) for u, s in starts.items()))]
    return b


BLOCK = re.compile(r"<!-- generated: ([\w-]+) -->\n(.*?)<!-- end: \1 -->", re.S)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--daemon", required=True)
    parser.add_argument("--data-dir")
    parser.add_argument("--python-generated", required=True, help="the generated protobuf code (13.5's example)")
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--check", metavar="PAGE")
    mode.add_argument("--write", metavar="PAGE")
    args = parser.parse_args()
    page = args.check or args.write

    # A test runner's timeout (SIGTERM) still stops the server the run started.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit("stopped by SIGTERM"))
    run = Run(args.daemon, args.data_dir)
    try:
        run.first_sessions()
        run.later_sessions()
        run.stream_session()
        run.binary_session(page, args.python_generated)
        run.shell_session()
        run.repeat_session()
    finally:
        run.stop()
    measured = {name: "\n".join(lines) + "\n" for name, lines in blocks(run).items()}

    text = open(page, encoding="utf-8").read()
    found = {m.group(1): m.group(2) for m in BLOCK.finditer(text)}
    missing = sorted(set(measured) - set(found))
    unknown = sorted(set(found) - set(measured))
    if args.write:
        if missing:
            sys.exit("the page has no place for: %s" % ", ".join(missing))
        text = BLOCK.sub(lambda m: "<!-- generated: %s -->\n%s<!-- end: %s -->" % (
            m.group(1), wrapped(plain(measured.get(m.group(1), m.group(2)))), m.group(1)), text)
        with open(page, "w", encoding="utf-8") as f:
            f.write(text)
        print("wrote %d blocks into %s" % (len(measured), page))
        return 0
    failed = False
    for name in missing:
        print("FAIL: %s has no block \"%s\"" % (page, name))
        failed = True
    for name in unknown:
        print("FAIL: %s has a block \"%s\" that nothing measures" % (page, name))
        failed = True
    items = [i for _, m in run.all_lines() if "timeline" in m
             for key in ("phonemes", "visemes", "words", "sentences", "marks") for i in m["timeline"].get(key, [])]
    for name, block in measured.items():
        if name not in found:
            continue
        wrong = differences(found[name], block, items)
        if wrong:
            failed = True
            print("FAIL: block \"%s\" of %s differs from this run beyond its times:" % (name, page))
            for w in wrong:
                print("  " + w)
            print("  (this run's block:)")
            print("".join("  | " + l + "\n" for l in plain(block).splitlines()), end="")
        else:
            print("ok: %s" % name)
    print("server log: %s" % run.log.name)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
