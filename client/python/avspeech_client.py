#!/usr/bin/python3
"""A small Python client for the avspeech speech server (avspeechd).

It is both a library and a command-line program. It needs only the standard library
and the Python code that protoc generates from proto/avspeech/v1/*.proto (the build
writes it to BUILD/client/python/generated/avspeech/v1/*_pb2.py).

Library parts (see README.md for the protocol they implement):

  Connection      one TCP connection: Hello / Welcome, then Envelopes in and out,
                  varint-length-delimited protobuf, read without blocking.
  ClockEstimator  NTP-style four-timestamp exchanges; maps this machine's
                  time.monotonic_ns() to the server's clock.
  Timeline        the phonemes and visemes of one utterance, built from TimelineChunk
                  messages; finds the phoneme at an audio position by bisection.
  AnchorTracker   the audio clock's recent anchors; gives the audio position (which
                  sample of which utterance is heard) at a server time.

Command line:

  /usr/bin/python3 avspeech_client.py --server 127.0.0.1:5710 speak "Hello there."

opens a display connection (timeline, anchors, clock) and a control connection (sends
Speak), and prints JSON lines: each timeline chunk as it arrives and each phoneme at the
moment this client's own clock estimate says it is being heard. Exit status: 0 when the
utterance has been heard to its end, 1 when the server refused or cancelled it, 2 for a
usage error, 3 when the server could not be reached or stopped answering, 130 on Ctrl-C.

  /usr/bin/python3 avspeech_client.py --server 127.0.0.1:5710 calibrate [--clicks N] [--interval-ms N]

queues calibration clicks (Connection.calibrate) and prints their utterance's events
until they have been heard, with the same exit statuses.
"""

import argparse
import bisect
import collections
import importlib
import json
import os
import select
import signal
import socket
import sys
import time

PROTOCOL_VERSION = 1
DEFAULT_PORT = 5710

# The generated modules, set by load_protocol().
pb = None  # avspeech.v1.protocol_pb2
tl = None  # avspeech.v1.timeline_pb2


# ---------------------------------------------------------------------------------------
# Generated code


def default_generated_dir():
    """Where the generated code is unless told otherwise: $AVSPEECH_PYTHON_GENERATED, else
    the default build tree (../../build/client/python/generated from this file)."""
    env = os.environ.get("AVSPEECH_PYTHON_GENERATED")
    if env:
        return env
    here = os.path.dirname(os.path.abspath(__file__))
    return os.path.normpath(os.path.join(here, "..", "..", "build", "client", "python", "generated"))


def load_protocol(generated_dir=None):
    """Imports the generated protocol modules from `generated_dir` (a directory that holds
    avspeech/v1/protocol_pb2.py). Raises ImportError with a clear message if it cannot."""
    global pb, tl
    if pb is not None:
        return
    directory = generated_dir or default_generated_dir()
    if not os.path.isfile(os.path.join(directory, "avspeech", "v1", "protocol_pb2.py")):
        raise ImportError(
            "no generated protocol code in %s (build the avspeech_python_proto target, then pass "
            "--generated BUILD/client/python/generated or set AVSPEECH_PYTHON_GENERATED)" % directory)
    try:
        importlib.import_module("google.protobuf")  # checked first, for a clearer message
    except ImportError as e:
        raise ImportError("%s cannot import google.protobuf (%s): on Debian, install python3-protobuf "
                          "and run this with /usr/bin/python3" % (sys.executable, e)) from e
    if directory not in sys.path:
        sys.path.insert(0, directory)
    tl = importlib.import_module("avspeech.v1.timeline_pb2")
    pb = importlib.import_module("avspeech.v1.protocol_pb2")


# ---------------------------------------------------------------------------------------
# Framing: each message is a base-128 varint length followed by that many bytes.

MAX_MESSAGE_BYTES = 64 * 1024 * 1024


def encode_varint(value):
    """The protobuf base-128 varint of a non-negative integer."""
    out = bytearray()
    while True:
        byte = value & 0x7F
        value >>= 7
        if value:
            out.append(byte | 0x80)
        else:
            out.append(byte)
            return bytes(out)


def decode_varint(buffer, offset=0):
    """(value, offset after it) for the varint at `offset`, or None if the buffer ends
    first. Raises ProtocolError for a varint longer than 10 bytes."""
    value = shift = 0
    for i in range(offset, min(len(buffer), offset + 10)):
        byte = buffer[i]
        value |= (byte & 0x7F) << shift
        if not byte & 0x80:
            return value, i + 1
        shift += 7
    if len(buffer) - offset >= 10:
        raise ProtocolError("malformed length prefix (a varint longer than 10 bytes)")
    return None


class ProtocolError(Exception):
    """The connection broke the protocol, closed, or timed out."""


class ServerError(Exception):
    """The server answered with an Error message."""

    def __init__(self, error):
        self.code = pb.ErrorCode.Name(error.code) if error.code in pb.ErrorCode.values() else str(error.code)
        self.message = error.message
        self.request_id = error.request_id
        super().__init__("%s: %s" % (self.code, self.message))


# ---------------------------------------------------------------------------------------
# Connection


class Connection:
    """One connection to avspeechd. Usage:

        c = Connection("127.0.0.1", 5710)
        welcome = c.hello(pb.ROLE_DISPLAY, "my display")
        c.send(envelope)
        for received_ns, envelope in c.receive(timeout=0.1): ...

    receive() reads whatever has arrived (waiting at most `timeout` seconds for the first
    bytes) and returns every complete Envelope with the local time.monotonic_ns() at which
    its bytes were read, which a ClockReply needs as its t4. Several connections can be
    waited on at once with select() on their fileno()."""

    def __init__(self, host, port, timeout=5.0, name="connection"):
        self.name = name
        self.welcome = None
        self._buffer = bytearray()  # bytes received, not yet a whole message
        self._pending = []          # messages read but not yet returned by receive()
        self._closed = False
        try:
            self._socket = socket.create_connection((host, port), timeout=timeout)
        except OSError as e:
            raise ProtocolError("cannot connect to %s:%s: %s" % (host, port, e.strerror or e)) from e
        self._socket.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._socket.settimeout(timeout)  # for sends; receives go through select()

    def fileno(self):
        return self._socket.fileno()

    def close(self):
        if not self._closed:
            self._closed = True
            self._socket.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def send(self, envelope):
        """Sends one Envelope, framed."""
        data = envelope.SerializeToString()
        try:
            self._socket.sendall(encode_varint(len(data)) + data)
        except OSError as e:
            raise ProtocolError("%s: send failed: %s" % (self.name, e)) from e

    def hello(self, role, client_name, token="", timeout=5.0):
        """Sends Hello and waits for Welcome, which it returns. Messages that arrive with the
        Welcome (a display's Expression, timelines and anchors) are kept for receive().
        Raises ServerError if the server refuses."""
        e = pb.Envelope()
        e.hello.protocol_version = PROTOCOL_VERSION
        e.hello.role = role
        e.hello.client_name = client_name
        e.hello.token = token or ""
        self.send(e)
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise ProtocolError("%s: no welcome from the server within %.1f s" % (self.name, timeout))
            for received_ns, message in self._read(left):
                if self.welcome is None:
                    kind = message.WhichOneof("message")
                    if kind == "error":
                        raise ServerError(message.error)
                    if kind != "welcome":
                        raise ProtocolError("%s: expected a welcome, got %s" % (self.name, kind))
                    self.welcome = message.welcome
                else:
                    self._pending.append((received_ns, message))
            if self.welcome is not None:
                return self.welcome

    def calibrate(self, request_id, clicks=0, interval_ms=0, interrupt=False, timeout=5.0):
        """Asks for calibration clicks (docs/protocol.md, section 8.1; 0 means the server's
        default) and waits for the answer: returns its SpeakAccepted (the clicks' utterance and
        queue position). Other messages that arrive meanwhile are kept for receive(). Raises
        ServerError if the server refuses."""
        e = pb.Envelope()
        e.request.id = request_id
        e.request.calibrate.clicks = clicks
        e.request.calibrate.interval_ms = interval_ms
        e.request.calibrate.interrupt = interrupt
        self.send(e)
        return self._await_answer(request_id, timeout).calibrate

    def _await_answer(self, request_id, timeout):
        """The Result answering `request_id`, keeping everything else for receive()."""
        deadline = time.monotonic() + timeout
        kept = []
        try:
            while True:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise ProtocolError("%s: no answer to request %d within %.1f s" % (self.name, request_id, timeout))
                batch = self.receive(left)
                for i, (_, message) in enumerate(batch):
                    kind = message.WhichOneof("message")
                    answer = (kind == "result" and message.result.request_id == request_id) or \
                             (kind == "error" and message.error.request_id == request_id)
                    if answer:
                        kept += batch[:i] + batch[i + 1:]
                        if kind == "error":
                            raise ServerError(message.error)
                        return message.result
                kept += batch
        finally:
            self._pending = kept + self._pending

    def has_pending(self):
        """True if receive() has messages to return without reading the socket."""
        return bool(self._pending)

    def receive(self, timeout=0.0):
        """The Envelopes that have arrived, as (local receive ns, Envelope) pairs, waiting up to
        `timeout` seconds if none has. Raises ProtocolError when the server closes."""
        if self._pending:
            out, self._pending = self._pending, []
            return out + self._read(0.0)
        return self._read(timeout)

    def _read(self, timeout):
        """One recv() (if anything arrives within `timeout` s) and the whole messages it completes."""
        if self._closed:
            raise ProtocolError("%s: connection closed" % self.name)
        readable, _, _ = select.select([self._socket], [], [], max(timeout, 0.0))
        if not readable:
            return []
        try:
            data = self._socket.recv(1 << 16)
        except OSError as e:
            raise ProtocolError("%s: receive failed: %s" % (self.name, e)) from e
        received_ns = time.monotonic_ns()  # t4 for clock replies: before anything else
        if not data:
            self.close()
            raise ProtocolError("%s: the server closed the connection" % self.name)
        self._buffer += data
        out = []
        while True:
            head = decode_varint(self._buffer)
            if head is None:
                break
            length, start = head
            if length > MAX_MESSAGE_BYTES:
                raise ProtocolError("%s: message of %d bytes is over the limit" % (self.name, length))
            if len(self._buffer) < start + length:
                break
            envelope = pb.Envelope()
            try:
                envelope.ParseFromString(bytes(self._buffer[start:start + length]))
            except Exception as e:  # google.protobuf.message.DecodeError
                raise ProtocolError("%s: unparsable message: %s" % (self.name, e)) from e
            del self._buffer[:start + length]
            out.append((received_ns, envelope))
        return out


# ---------------------------------------------------------------------------------------
# Clock


class ClockEstimator:
    """Estimates the server's clock from NTP-style exchanges:
    t1 client send, t2 server receive, t3 server send, t4 client receive (integer ns).

    For each exchange, round trip = (t4 - t1) - (t3 - t2) and offset (server - client) =
    ((t2 - t1) + (t3 - t4)) / 2. Queueing delays only ever lengthen the round trip, and the
    offset's error is at most half of it, so the estimate is the offset of the exchange with
    the smallest round trip among the last `window` exchanges. Drift is not modelled: at one
    exchange a second the chosen sample is at most `window` seconds old.

    Schedule: `burst` exchanges back to back at the start, then one every `interval_ns`."""

    def __init__(self, window=16, burst=8, interval_ns=1_000_000_000):
        self.window = collections.deque(maxlen=window)
        self.burst = burst
        self.interval_ns = interval_ns
        self.count = 0  # exchanges accepted so far
        self._best = None

    def add(self, t1, t2, t3, t4):
        """Adds one exchange; returns False (and ignores it) if its timestamps are inconsistent."""
        delay = (t4 - t1) - (t3 - t2)
        if delay < 0 or t3 < t2:
            return False
        self.window.append((delay, ((t2 - t1) + (t3 - t4)) // 2, t4))
        self.count += 1
        self._best = min(self.window)  # smallest delay; ties go to the earlier sample
        return True

    def ready(self):
        return self._best is not None

    def offset_ns(self):
        """Server time minus client time, ns."""
        return self._best[1] if self._best else 0

    def round_trip_ns(self):
        """The round trip of the exchange the estimate comes from (its error is at most half)."""
        return self._best[0] if self._best else 0

    def to_server(self, local_ns):
        return local_ns + self.offset_ns()

    def to_local(self, server_ns):
        return server_ns - self.offset_ns()

    def server_now(self):
        return self.to_server(time.monotonic_ns())

    def next_interval_ns(self):
        """How long after the last reply to send the next request."""
        return 0 if self.count < self.burst else self.interval_ns


# ---------------------------------------------------------------------------------------
# Timeline


class Timeline:
    """The timeline of one utterance, built from its TimelineChunk messages. Times are integer
    sample indices at `sample_rate`, counted from the utterance's first sample."""

    def __init__(self, utterance, sample_rate):
        self.utterance = utterance
        self.sample_rate = sample_rate
        self.end = 0          # samples covered so far: [0, end)
        self.final = False    # nothing follows `end`
        self.phonemes = []    # tl.Phoneme, in order
        self.visemes = []     # tl.VisemeSpan, in order
        self._starts = []     # phoneme start samples, for bisect
        self._visemes_of = collections.defaultdict(list)  # phoneme index -> viseme names

    def append(self, chunk):
        """Adds a chunk. Chunks follow each other without gaps; a chunk that covers only
        samples already known (a repeat, e.g. the whole timeline sent to a display that joins
        mid-utterance) is ignored. Returns False if it was ignored."""
        if self.end > 0 and chunk.end <= self.end:
            return False
        if chunk.begin > self.end:
            raise ProtocolError("utterance %d: timeline chunk starts at %d, expected %d"
                                % (self.utterance, chunk.begin, self.end))
        # Only what starts at or after `end` is new (all of it, for a chunk that begins there).
        for p in chunk.phonemes:
            if p.start >= self.end:
                self.phonemes.append(p)
                self._starts.append(p.start)
        for v in chunk.visemes:
            if v.start >= self.end:
                self.visemes.append(v)
                self._visemes_of[v.phoneme].append(tl.Viseme.Name(v.viseme))
        self.end = chunk.end
        self.final = chunk.final
        return True

    def phoneme_index_at(self, position):
        """Index of the phoneme that covers sample `position` (the last one starting at or
        before it), or None before the first."""
        i = bisect.bisect_right(self._starts, position) - 1
        return i if i >= 0 else None

    def phoneme_at(self, position):
        i = self.phoneme_index_at(position)
        return None if i is None else self.phonemes[i]

    def viseme_names(self, phoneme_index):
        """The viseme names of phoneme `phoneme_index`, in order (usually one)."""
        return list(self._visemes_of.get(phoneme_index, ()))

    def ms(self, samples):
        return samples * 1000.0 / self.sample_rate


# ---------------------------------------------------------------------------------------
# Audio clock anchors


class AnchorTracker:
    """The audio clock as a client sees it. Each AudioAnchor says: from server time
    server_time_ns on, sample `position` of `utterance` is at the DAC, advancing at
    rate_millihertz / 1000 samples a second while PLAYBACK_PLAYING (frozen otherwise).

    Anchors may be issued for DAC times slightly in the future (the device's output
    latency), so a few recent ones are kept and the one in effect at server time t is the
    newest whose server_time_ns <= t."""

    def __init__(self, keep=8):
        self.keep = keep
        self._anchors = []  # sorted by server_time_ns; equal times keep arrival order
        self._times = []

    def add(self, anchor):
        i = bisect.bisect_right(self._times, anchor.server_time_ns)
        self._times.insert(i, anchor.server_time_ns)
        self._anchors.insert(i, anchor)
        if len(self._anchors) > self.keep:
            del self._anchors[0], self._times[0]

    def all(self):
        """The anchors kept, oldest server time first."""
        return list(self._anchors)

    def at(self, server_ns):
        """The anchor in effect at `server_ns`, or None if none is yet."""
        i = bisect.bisect_right(self._times, server_ns) - 1
        return self._anchors[i] if i >= 0 else None

    def next_after(self, server_ns):
        """The server time of the next anchor to take effect after `server_ns`, or None."""
        i = bisect.bisect_right(self._times, server_ns)
        return self._times[i] if i < len(self._times) else None

    @staticmethod
    def position(anchor, server_ns):
        """The (fractional) sample heard at `server_ns` according to `anchor`."""
        if anchor.state != pb.PLAYBACK_PLAYING:
            return float(anchor.position)
        return anchor.position + (server_ns - anchor.server_time_ns) * anchor.rate_millihertz / 1e12

    @staticmethod
    def reached(anchor, server_ns, sample):
        """Exactly (in integers): has `anchor`'s clock reached `sample` by `server_ns`?"""
        if anchor.state != pb.PLAYBACK_PLAYING:
            return anchor.position >= sample
        return anchor.position * 10**12 + (server_ns - anchor.server_time_ns) * anchor.rate_millihertz \
            >= sample * 10**12

    @staticmethod
    def time_of(anchor, sample):
        """The first server time (ns) at which a playing `anchor`'s clock reaches `sample`."""
        if anchor.state != pb.PLAYBACK_PLAYING or anchor.rate_millihertz <= 0:
            return None
        ahead = (sample - anchor.position) * 10**12
        return anchor.server_time_ns + max(0, -(-ahead // anchor.rate_millihertz))  # ceiling


# ---------------------------------------------------------------------------------------
# The "speak" command


def print_json(**fields):
    sys.stdout.write(json.dumps(fields, ensure_ascii=False, separators=(",", ":")) + "\n")
    sys.stdout.flush()


def ms(ns):
    return round(ns / 1e6, 3)


class Failure(Exception):
    """Ends the command with `status` after printing `message`."""

    def __init__(self, message, status=1, **fields):
        super().__init__(message)
        self.status = status
        self.fields = fields


def reported(command):
    """Runs command() and returns its exit status; the server's refusals, a broken connection
    and failures end it with an "error" line, a message on stderr and status 1 or 3."""
    try:
        return command()
    except ServerError as e:
        print_json(event="error", code=e.code, message=e.message)
        print("avspeech_client: the server refused: %s" % e.message, file=sys.stderr)
        return 1
    except ProtocolError as e:
        print_json(event="error", code="CONNECTION", message=str(e))
        print("avspeech_client: %s" % e, file=sys.stderr)
        return 3
    except Failure as e:
        print_json(event="error", message=str(e), **e.fields)
        print("avspeech_client: %s" % e, file=sys.stderr)
        return e.status


def ended_badly(event):
    """The Failure for an utterance that was CANCELLED or FAILED."""
    name = pb.UtteranceEvent.Kind.Name(event.kind)
    return Failure("utterance %d %s%s" % (event.utterance, name.lower(), ": " + event.message if event.message else ""),
                   1, utterance=event.utterance, kind=name)


class SpeakCommand:
    """Speaks one text and reports what is heard, as JSON lines on stdout."""

    def __init__(self, args):
        self.args = args
        self.host, self.port = args.host, args.port
        self.clock = ClockEstimator()
        self.anchors = AnchorTracker()
        self.timelines = {}       # utterance -> Timeline
        self.pending_chunks = []  # chunk lines that arrived before we knew our utterance
        self.utterance = None     # ours, once the Speak request was accepted
        self.request_id = 1
        self.next_phoneme = 0     # index of the next phoneme of ours to print
        self.finished_event = None  # local ns when FINISHED arrived
        self.ended_at = None      # server ns of our 'ended' anchor
        self.last_progress = time.monotonic()
        self.clock_sent = None    # local ns of the outstanding ClockRequest
        self.clock_replied = 0    # local ns of the last reply
        self.display = self.control = None

    # -- setup --------------------------------------------------------------------------

    def run(self):
        try:
            return reported(self.speak)
        except KeyboardInterrupt:
            self.interrupt()
            return 130
        finally:
            for c in (self.control, self.display):
                if c:
                    c.close()

    def speak(self):
        self.display = Connection(self.host, self.port, self.args.timeout, "display")
        self.display.hello(pb.ROLE_DISPLAY, self.args.name + " (display)", self.args.token, self.args.timeout)
        sample_rate = self.display.welcome.sample_rate
        self.sync_clock()
        print_json(event="connected", server=self.display.welcome.server_name, sample_rate=sample_rate,
                   offset_ms=ms(self.clock.offset_ns()), rtt_ms=ms(self.clock.round_trip_ns()),
                   exchanges=self.clock.count)
        self.control = Connection(self.host, self.port, self.args.timeout, "control")
        self.control.hello(pb.ROLE_CONTROL, self.args.name + " (control)", self.args.token, self.args.timeout)
        self.send_speak()
        return self.loop()

    def sync_clock(self):
        """The burst of exchanges, before anything is spoken."""
        deadline = time.monotonic() + self.args.timeout
        while self.clock.count < self.clock.burst:
            if time.monotonic() > deadline:
                raise ProtocolError("display: no clock replies within %.1f s" % self.args.timeout)
            self.pump(0.05)

    def send_speak(self):
        e = pb.Envelope()
        e.request.id = self.request_id
        s = e.request.speak
        s.text = self.args.text
        s.ssml = self.args.ssml
        if self.args.voice:
            s.voice = self.args.voice
        if self.args.rate is not None:
            s.rate = self.args.rate
        s.interrupt = self.args.interrupt
        self.control.send(e)

    def interrupt(self):
        """Ctrl-C: stop our utterance if it is the one playing (the protocol has no way to
        cancel one utterance, and Stop would also drop what others queued)."""
        print_json(event="interrupted", utterance=self.utterance)
        try:
            anchor = self.anchors.at(self.clock.server_now())
            if self.control and self.utterance and anchor and anchor.utterance == self.utterance \
                    and anchor.state == pb.PLAYBACK_PLAYING:
                e = pb.Envelope()
                e.request.id = self.request_id + 1
                e.request.stop.SetInParent()
                self.control.send(e)
        except (ProtocolError, OSError):
            pass

    # -- the event loop -------------------------------------------------------------------

    def loop(self):
        while True:
            done = self.report_heard()
            if done:
                timeline = self.timelines.get(self.utterance)
                print_json(event="finished", utterance=self.utterance,
                           duration_ms=round(timeline.ms(timeline.end), 3) if timeline else 0,
                           phonemes=self.next_phoneme, offset_ms=ms(self.clock.offset_ns()),
                           rtt_ms=ms(self.clock.round_trip_ns()), exchanges=self.clock.count)
                return 0
            if time.monotonic() - self.last_progress > self.args.timeout:
                raise Failure("nothing happened for %.1f s (no timeline, anchor or event)" % self.args.timeout, 3)
            self.pump(self.wait_seconds())

    def pump(self, timeout):
        """Waits up to `timeout` s for either connection, handles what arrived, and sends a
        ClockRequest when one is due."""
        self.maybe_send_clock_request()
        connections = [c for c in (self.display, self.control) if c]
        ready = [c for c in connections if c.has_pending()]
        if not ready:
            ready, _, _ = select.select(connections, [], [], max(0.0, min(timeout, self.clock_wait())))
        for c in ready:
            for received_ns, envelope in c.receive(0.0):
                self.handle(c, received_ns, envelope)
        self.maybe_send_clock_request()

    def clock_wait(self):
        if self.clock_sent is not None:
            return 1.0
        due = self.clock_replied + self.clock.next_interval_ns() - time.monotonic_ns()
        return max(0.0, due / 1e9)

    def maybe_send_clock_request(self):
        now = time.monotonic_ns()
        if self.clock_sent is not None and now - self.clock_sent < 2_000_000_000:
            return  # one outstanding at a time; a reply lost for 2 s is given up
        if now < self.clock_replied + self.clock.next_interval_ns():
            return
        e = pb.Envelope()
        self.clock_sent = time.monotonic_ns()
        e.clock_request.client_send_ns = self.clock_sent
        self.display.send(e)

    def wait_seconds(self):
        """How long the loop may sleep: until the next phoneme of ours is due, the next
        anchor takes effect, or 50 ms, whichever is first."""
        now_server = self.clock.server_now()
        wake = now_server + 50_000_000
        timeline = self.timelines.get(self.utterance)
        anchor = self.anchors.at(now_server)
        if timeline and anchor and anchor.utterance == self.utterance and self.next_phoneme < len(timeline.phonemes):
            due = AnchorTracker.time_of(anchor, timeline.phonemes[self.next_phoneme].start)
            if due is not None:
                wake = min(wake, due)
        upcoming = self.anchors.next_after(now_server)
        if upcoming is not None:
            wake = min(wake, upcoming)
        if self.ended_at is not None:
            wake = min(wake, self.ended_at)
        return max(0.0, (wake - now_server) / 1e9)

    def handle(self, connection, received_ns, envelope):
        kind = envelope.WhichOneof("message")
        if kind == "clock_reply":
            r = envelope.clock_reply
            if self.clock_sent is not None and r.client_send_ns == self.clock_sent:
                self.clock_sent = None
            self.clock_replied = received_ns
            self.clock.add(r.client_send_ns, r.server_receive_ns, r.server_send_ns, received_ns)
        elif kind == "timeline":
            self.on_timeline(envelope.timeline)
        elif kind == "anchor":
            self.on_anchor(envelope.anchor)
        elif kind == "result":
            self.on_result(envelope.result)
        elif kind == "utterance_event":
            self.on_event(envelope.utterance_event)
        elif kind == "error":
            error = ServerError(envelope.error)
            raise Failure("%s connection: the server sent %s: %s" % (connection.name, error.code, error.message),
                          1, code=error.code, request_id=error.request_id, connection=connection.name)
        # welcome (already handled) and expression need nothing here.

    def on_timeline(self, chunk):
        timeline = self.timelines.get(chunk.utterance)
        if timeline is None:
            timeline = self.timelines[chunk.utterance] = Timeline(chunk.utterance, chunk.sample_rate)
        if not timeline.append(chunk):
            return
        self.last_progress = time.monotonic()
        line = dict(event="timeline", utterance=chunk.utterance, begin=chunk.begin, end=chunk.end,
                    begin_ms=round(timeline.ms(chunk.begin), 3), end_ms=round(timeline.ms(chunk.end), 3),
                    phonemes=len(chunk.phonemes), visemes=len(chunk.visemes), words=len(chunk.words),
                    final=chunk.final)
        if self.utterance is None:
            self.pending_chunks.append(line)  # printed once we know whether it is ours
        elif chunk.utterance == self.utterance:
            print_json(**line)

    def on_anchor(self, anchor):
        self.anchors.add(anchor)
        self.last_progress = time.monotonic()  # the server is playing (maybe others' speech first)
        if self.utterance is not None and anchor.utterance == self.utterance:
            print_json(event="anchor", utterance=anchor.utterance, reason=pb.AnchorReason.Name(anchor.reason),
                       state=pb.PlaybackState.Name(anchor.state), position=anchor.position,
                       server_time_ns=anchor.server_time_ns, rate_mhz=anchor.rate_millihertz,
                       ahead_ms=ms(anchor.server_time_ns - self.clock.server_now()))
            if anchor.reason == pb.ANCHOR_ENDED:
                self.ended_at = anchor.server_time_ns
            elif anchor.reason == pb.ANCHOR_STOPPED:
                raise Failure("utterance %d was stopped" % anchor.utterance, 1, utterance=anchor.utterance)

    def on_result(self, result):
        if result.request_id != self.request_id or result.WhichOneof("payload") != "speak":
            return
        self.utterance = result.speak.utterance
        self.last_progress = time.monotonic()
        print_json(event="accepted", utterance=self.utterance, queue_position=result.speak.queue_position)
        for line in self.pending_chunks:
            if line["utterance"] == self.utterance:
                print_json(**line)
        self.pending_chunks = []
        for anchor in self.anchors.all():
            if anchor.utterance == self.utterance and anchor.reason == pb.ANCHOR_ENDED:
                self.ended_at = anchor.server_time_ns

    def on_event(self, event):
        if self.utterance is None or event.utterance != self.utterance:
            return  # (the Result naming our utterance always comes first on this connection)
        self.last_progress = time.monotonic()
        if event.kind == pb.UtteranceEvent.FINISHED:
            self.finished_event = time.monotonic_ns()
        elif event.kind in (pb.UtteranceEvent.CANCELLED, pb.UtteranceEvent.FAILED):
            raise ended_badly(event)

    def report_heard(self):
        """Prints every phoneme of ours that the audio clock has reached by now (server time
        from our own clock estimate). True once the utterance has been heard to its end."""
        now_server = self.clock.server_now()
        anchor = self.anchors.at(now_server)
        timeline = self.timelines.get(self.utterance)
        if timeline and anchor and anchor.utterance == self.utterance:
            while self.next_phoneme < len(timeline.phonemes):
                i = self.next_phoneme
                p = timeline.phonemes[i]
                if not AnchorTracker.reached(anchor, now_server, p.start):
                    break
                position = AnchorTracker.position(anchor, now_server)
                visemes = timeline.viseme_names(i)
                print_json(event="phoneme", utterance=self.utterance, index=i, ipa=p.ipa, pause=not p.ipa,
                           viseme=visemes[0] if visemes else None, visemes=visemes,
                           start=p.start, start_ms=round(timeline.ms(p.start), 3),
                           duration_ms=round(timeline.ms(p.duration), 3),
                           closure_ms=round(timeline.ms(p.closure), 3),
                           position=int(position), position_ms=round(timeline.ms(position), 3),
                           late_ms=round(timeline.ms(position - p.start), 3),
                           server_time_ns=now_server, offset_ms=ms(self.clock.offset_ns()),
                           rtt_ms=ms(self.clock.round_trip_ns()), anchor=pb.AnchorReason.Name(anchor.reason))
                self.next_phoneme += 1
        if self.ended_at is not None and now_server >= self.ended_at:
            return True  # its last sample has been heard
        # FINISHED without an 'ended' anchor (nothing was heard, or the display missed it):
        # give the anchor a moment to arrive, then finish.
        if self.finished_event is not None and self.ended_at is None:
            return time.monotonic_ns() - self.finished_event > 1_000_000_000
        return False


# ---------------------------------------------------------------------------------------
# The "calibrate" command


class CalibrateCommand:
    """Queues calibration clicks on a control connection and reports the clicks' utterance
    events, as JSON lines, until they have been heard (FINISHED) or were cancelled."""

    def __init__(self, args):
        self.args = args

    def run(self):
        return reported(self.calibrate)

    def calibrate(self):
        a = self.args
        with Connection(a.host, a.port, a.timeout, "control") as control:
            control.hello(pb.ROLE_CONTROL, a.name, a.token, a.timeout)
            accepted = control.calibrate(1, a.clicks, a.interval_ms, a.interrupt, a.timeout)
            print_json(event="accepted", utterance=accepted.utterance, queue_position=accepted.queue_position)
            return self.await_end(control, accepted.utterance)

    def await_end(self, control, utterance):
        # The clicks themselves last about clicks x interval: news may be that far apart.
        patience = self.args.timeout + self.args.clicks * self.args.interval_ms / 1000
        last_news = time.monotonic()
        while time.monotonic() - last_news < patience:
            for _, envelope in control.receive(0.1):
                event = envelope.utterance_event
                if envelope.WhichOneof("message") != "utterance_event" or event.utterance != utterance:
                    continue
                last_news = time.monotonic()
                name = pb.UtteranceEvent.Kind.Name(event.kind)
                print_json(event=name.lower(), utterance=utterance, server_time_ns=event.server_time_ns)
                if event.kind == pb.UtteranceEvent.FINISHED:
                    return 0
                if event.kind in (pb.UtteranceEvent.CANCELLED, pb.UtteranceEvent.FAILED):
                    raise ended_badly(event)
        raise Failure("no news of utterance %d for %.1f s" % (utterance, patience), 3)


# ---------------------------------------------------------------------------------------
# Command line


def parse_server(text):
    host, sep, port = text.rpartition(":")
    if not sep:
        return text, DEFAULT_PORT
    if host.startswith("[") and host.endswith("]"):
        host = host[1:-1]
    try:
        return host or "127.0.0.1", int(port)
    except ValueError:
        raise argparse.ArgumentTypeError("expected HOST:PORT, got %r" % text)


def _stop_on_sigterm(signum, frame):
    raise KeyboardInterrupt  # SIGTERM ends the command as Ctrl-C does


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="avspeech_client.py",
        description="Python client for avspeechd: speaks a text and prints, as JSON lines, its timeline "
                    "and each phoneme when this client's clock says it is heard.")
    parser.add_argument("--server", default="127.0.0.1:%d" % DEFAULT_PORT, metavar="HOST:PORT",
                        help="the server (default 127.0.0.1:%d)" % DEFAULT_PORT)
    parser.add_argument("--token", default=os.environ.get("AVSPEECH_TOKEN", ""),
                        help="access token (default $AVSPEECH_TOKEN)")
    parser.add_argument("--generated", metavar="DIR",
                        help="directory of the generated protocol code (default $AVSPEECH_PYTHON_GENERATED, "
                             "else ../../build/client/python/generated from this file)")
    parser.add_argument("--name", default="avspeech_client.py", help="client name sent in Hello")
    parser.add_argument("--timeout", type=float, default=10.0,
                        help="seconds to wait for the server before giving up (default 10)")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    commands.required = True
    speak = commands.add_parser("speak", help="speak TEXT and report what is heard")
    speak.add_argument("text")
    speak.add_argument("--voice", default="", help="voice name or language (default: the server's)")
    speak.add_argument("--rate", type=int, help="words per minute (80..449)")
    speak.add_argument("--ssml", action="store_true", help="TEXT is SSML")
    speak.add_argument("--interrupt", action="store_true", help="stop what is playing first")
    calibrate = commands.add_parser("calibrate", help="play calibration clicks and wait until they are heard")
    calibrate.add_argument("--clicks", type=int, default=10, help="how many clicks, 1..600 (default 10)")
    calibrate.add_argument("--interval-ms", type=int, default=1000,
                           help="time between clicks, 200..10000 ms (default 1000)")
    calibrate.add_argument("--interrupt", action="store_true", help="stop what is playing first")
    args = parser.parse_args(argv)
    try:
        args.host, args.port = parse_server(args.server)
    except argparse.ArgumentTypeError as e:
        parser.error(str(e))
    try:
        load_protocol(args.generated)
    except ImportError as e:
        print("avspeech_client: %s" % e, file=sys.stderr)
        return 2
    signal.signal(signal.SIGTERM, _stop_on_sigterm)
    if args.command == "speak":
        return SpeakCommand(args).run()
    if args.command == "calibrate":
        return CalibrateCommand(args).run()
    return 2


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        sys.exit(130)
