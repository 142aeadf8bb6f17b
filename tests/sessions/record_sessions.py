#!/usr/bin/python3
"""Records real display sessions against avspeechd (virtual sink) into JSON-lines files, which
tests/test_recorded_sessions.cpp, check_sessions.mjs and check_sessions.py replay into the
display engine from its three hosts (README.md here says what is in them).

  /usr/bin/python3 tests/sessions/record_sessions.py --build build [--only NAME]... [--out tests/sessions]

Each session starts its own server on a free loopback port, connects a display (this
script, with the Python library: it records every message the display connection receives
and when, and keeps the clock exchange going as a display does) and a control connection
that speaks, pauses, stops or restarts the server at chosen moments. At the end the server's
--truth-log (what its virtual DAC played when) goes into the file too.
"""
import argparse
import datetime
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "client", "python"))
import avspeech_client as av  # noqa: E402
from google.protobuf import json_format  # noqa: E402

LONG = "The quick brown fox jumps over the lazy dog, and then it runs far away into the woods."
SHORT = "Is it? Yes."


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    """One avspeechd process; its truth log is read when it stops."""

    def __init__(self, build, port, directory, run):
        self.truth_path = os.path.join(directory, "truth-%d.jsonl" % run)
        self.process = subprocess.Popen(
            [os.path.join(build, "server", "daemon", "avspeechd"), "--listen", "127.0.0.1:%d" % port,
             "--output", "virtual", "--virtual-latency-ms", "50", "--truth-log", self.truth_path,
             "--log-level", "warning"])
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
                return
            except OSError:
                time.sleep(0.05)
        raise RuntimeError("avspeechd did not start listening on %d" % port)

    def stop(self):
        self.process.send_signal(signal.SIGTERM)
        self.process.wait(10)
        with open(self.truth_path) as f:
            header = json.loads(f.readline())
            runs = [json.loads(line) for line in f if line.strip()]
        return {"truth": header, "runs": runs}


class Recorder:
    """The display connection: every message received, with its time, and connection events."""

    def __init__(self, port, out):
        self.port, self.out = port, out
        self.connection = None
        self.next_clock_ns = None
        self.clock_sent = 0

    def line(self, received_ns, **fields):
        fields = dict(receivedNs=str(received_ns), **fields)
        self.out.write(json.dumps(fields, ensure_ascii=False, separators=(",", ":")) + "\n")

    def connect(self):
        try:
            self.connection = av.Connection("127.0.0.1", self.port, timeout=2, name="display")
        except av.ProtocolError:
            return False
        self.line(time.monotonic_ns(), connection="connected")
        hello = av.pb.Envelope()
        hello.hello.protocol_version = av.PROTOCOL_VERSION
        hello.hello.role = av.pb.ROLE_DISPLAY
        hello.hello.client_name = "session recorder"
        self.connection.send(hello)
        self.clock_sent = 0
        self.send_clock_request()
        return True

    def send_clock_request(self):
        e = av.pb.Envelope()
        e.clock_request.client_send_ns = time.monotonic_ns()
        self.connection.send(e)
        self.clock_sent += 1
        # A burst of 8, 30 ms apart, then one a second (the display's cadence).
        self.next_clock_ns = time.monotonic_ns() + (30_000_000 if self.clock_sent < 8 else 1_000_000_000)

    def pump(self, timeout):
        """Records what arrives within `timeout` s; False once the connection is lost."""
        if self.connection is None:
            return False
        if time.monotonic_ns() >= self.next_clock_ns:
            self.send_clock_request()
        try:
            for received_ns, envelope in self.connection.receive(timeout):
                self.line(received_ns, envelope=json_format.MessageToDict(envelope))
        except av.ProtocolError:
            self.line(time.monotonic_ns(), connection="closed")
            self.connection.close()
            self.connection = None
            return False
        return True


class Control:
    """The control connection: requests, and the events of its utterances."""

    def __init__(self, port):
        self.connection = av.Connection("127.0.0.1", port, timeout=5, name="control")
        self.connection.hello(av.pb.ROLE_CONTROL, "session recorder control")
        self.next_id = 1
        self.events = []  # (utterance, kind name, local ns)
        self.utterances = {}  # request id -> utterance

    def request(self, fill):
        e = av.pb.Envelope()
        e.request.id = self.next_id
        self.next_id += 1
        fill(e.request)
        self.connection.send(e)
        return e.request.id

    def speak(self, text):
        return self.request(lambda r: setattr(r.speak, "text", text))

    def simple(self, name):
        return self.request(lambda r: getattr(r, name).SetInParent())

    def pump(self):
        for _, envelope in self.connection.receive(0.0):
            kind = envelope.WhichOneof("message")
            if kind == "result" and envelope.result.WhichOneof("payload") == "speak":
                self.utterances[envelope.result.request_id] = envelope.result.speak.utterance
            elif kind == "utterance_event":
                e = envelope.utterance_event
                self.events.append((e.utterance, av.pb.UtteranceEvent.Kind.Name(e.kind), time.monotonic_ns()))

    def event_time(self, request_id, kind):
        utterance = self.utterances.get(request_id)
        for u, k, at in self.events:
            if u == utterance and k == kind:
                return at
        return None

    def close(self):
        self.connection.close()


class Session:
    def __init__(self, build, directory, out):
        self.build, self.directory = build, directory
        self.port = free_port()
        self.runs = 0
        self.server = self.start_server()
        self.truths = []
        self.recorder = Recorder(self.port, out)
        self.control = None

    def start_server(self):
        self.runs += 1
        return Server(self.build, self.port, self.directory, self.runs)

    def pump(self, seconds):
        """Records for `seconds`, keeping the control connection read too."""
        end = time.monotonic() + seconds
        while True:
            left = end - time.monotonic()
            if left <= 0:
                return
            if self.recorder.connection is not None:
                self.recorder.pump(min(left, 0.01))
            else:
                time.sleep(min(left, 0.01))
            if self.control:
                self.control.pump()

    def until(self, condition, limit=20):
        end = time.monotonic() + limit
        while not condition():
            if time.monotonic() > end:
                raise RuntimeError("timed out waiting in the session")
            self.pump(0.01)

    def speaking_after_connect(self, text, queued=None):
        """The display connects; then `text` is spoken (and `queued` after it); returns once it
        has started playing, with its request id."""
        assert self.recorder.connect()
        self.pump(0.5)
        self.control = Control(self.port)
        first = self.control.speak(text)
        if queued:
            self.control.speak(queued)
        self.until(lambda: self.control.event_time(first, "STARTED"))
        return first

    def finish(self):
        if self.control:
            self.control.close()
        if self.recorder.connection:
            self.recorder.connection.close()
        self.truths.append(self.server.stop())
        return self.truths


def late_join(s):
    """A display joins mid-utterance, with a second one queued: the join bundle."""
    s.control = Control(s.port)
    first = s.control.speak(LONG)
    second = s.control.speak(SHORT)
    s.until(lambda: s.control.event_time(first, "STARTED"))
    s.pump(1.5)
    assert s.recorder.connect()
    s.until(lambda: s.control.event_time(second, "FINISHED"))
    s.pump(0.5)


def restart(s):
    """The server restarts mid-utterance; the display reconnects to the new one, which
    numbers its utterances from 1 again."""
    s.speaking_after_connect(LONG)
    s.pump(1.0)
    s.control.close()
    s.control = None
    s.truths.append(s.server.stop())
    s.pump(0.5)
    s.server = s.start_server()
    while not s.recorder.connect():
        s.pump(0.25)
    s.pump(0.5)
    s.control = Control(s.port)
    again = s.control.speak(SHORT + " " + LONG)
    s.until(lambda: s.control.event_time(again, "FINISHED"))
    s.pump(0.5)


def pause_resume(s):
    """Paused 1.2 s into an utterance, resumed 0.8 s later."""
    first = s.speaking_after_connect(LONG)
    s.pump(1.2)
    s.control.simple("pause")
    s.pump(0.8)
    s.control.simple("resume")
    s.until(lambda: s.control.event_time(first, "FINISHED"))
    s.pump(0.5)


def stop(s):
    """Stopped 1.5 s in (the queued one goes too), then a new utterance."""
    s.speaking_after_connect(LONG, SHORT)
    s.pump(1.5)
    s.control.simple("stop")
    s.pump(1.0)
    after = s.control.speak(SHORT)
    s.until(lambda: s.control.event_time(after, "FINISHED"))
    s.pump(0.5)


SESSIONS = {"late-join": late_join, "restart": restart, "pause-resume": pause_resume, "stop": stop}


def record(name, build, out_dir):
    with tempfile.TemporaryDirectory() as directory:
        path = os.path.join(out_dir, name + ".jsonl")
        body = os.path.join(directory, "body.jsonl")
        with open(body, "w") as out:
            s = Session(build, directory, out)
            try:
                SESSIONS[name](s)
            finally:
                truths = s.finish()
        with open(path, "w") as f:
            header = {"session": name, "description": SESSIONS[name].__doc__.strip().replace("\n    ", " "),
                      "recorded": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
                      "by": "tests/sessions/record_sessions.py"}
            f.write(json.dumps(header) + "\n")
            with open(body) as b:
                f.write(b.read())
            for truth in truths:
                f.write(json.dumps(truth, separators=(",", ":")) + "\n")
        print("%s: %d lines" % (path, sum(1 for _ in open(path))))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--build", default=os.path.join(HERE, "..", "..", "build"))
    parser.add_argument("--out", default=HERE)
    parser.add_argument("--only", action="append", choices=sorted(SESSIONS))
    args = parser.parse_args()
    av.load_protocol(os.path.join(args.build, "client", "python", "generated"))
    for name in args.only or sorted(SESSIONS):
        record(name, args.build, args.out)


if __name__ == "__main__":
    main()
