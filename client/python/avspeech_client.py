"""A small Python library for the avspeech speech server (avspeechd).

It needs only the standard library and the Python code that protoc generates from
proto/avspeech/v1/*.proto (the build writes it to
BUILD/client/python/generated/avspeech/v1/*_pb2.py). The command-line program built on it
is avspeech_cli.py.

  Connection      one TCP connection: Hello / Welcome, then Envelopes in and out,
                  varint-length-delimited protobuf, read without blocking.
  ClockEstimator  NTP-style four-timestamp exchanges; maps this machine's
                  time.monotonic_ns() to the server's clock.
  Timeline        the phonemes and visemes of one utterance, built from TimelineChunk
                  messages; finds the phoneme at an audio position by bisection.
  AnchorTracker   the audio clock's recent anchors; gives the audio position (which
                  sample of which utterance is heard) at a server time.

See README.md for the protocol they implement. load_protocol() first imports the generated
code (the module globals pb and tl).
"""

import bisect
import collections
import importlib
import os
import select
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
