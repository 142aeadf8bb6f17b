"""A display connection to avspeechd, run by the display engine (avspeech_engine.py).

The engine holds every rule of a display (the hello, the clock exchange and its schedule, the
timeline's late-join rules, what is heard at an instant); this module is its transport: one
TCP connection in the protocol's JSON-lines form (docs/protocol.md 2.2; the engine's Hello,
whose first byte is "{", chooses it). It sends what the engine asks to send when it asks,
and feeds each line it reads with the instant its bytes arrived: the kernel's receive stamp
(SO_TIMESTAMPNS) mapped onto time.monotonic_ns(), else the instant the read returned.

    display = Display("127.0.0.1", 5710, {"name": "my display"})
    welcome = display.wait_welcome()
    while True:
        for news in display.pump(0.02):  # engine events, and {"timeline", "outcome"} per chunk
            ...
        view = display.view()            # what is heard now: utterance, position, phoneme...
"""

import json
import select
import socket
import struct
import sys
import time

from avspeech_client import ProtocolError, ServerError, open_socket
from avspeech_engine import Engine

# The longest line read from the server before the connection is given up as broken.
MAX_LINE_BYTES = 64 * 1024 * 1024

# SO_TIMESTAMPNS, which Python's socket module does not name: 35 on Linux for 64-bit time_t
# (struct timespec of two 64-bit fields). Elsewhere the read's own stamp is used.
_SO_TIMESTAMPNS = 35
_TIMESPEC = struct.Struct("@qq")
_KERNEL_STAMPS = sys.platform.startswith("linux") and struct.calcsize("@l") == 8


def _enable_kernel_stamps(sock):
    if not _KERNEL_STAMPS:
        return False
    try:
        sock.setsockopt(socket.SOL_SOCKET, _SO_TIMESTAMPNS, 1)
        return True
    except OSError:
        return False


class Display:
    """One display connection run by an Engine (made from `config` unless `engine` is given;
    see avspeech_engine.h for the configuration). The engine's Hello goes out at once.
    pump() moves bytes both ways and returns the news; view() is what is heard and shown at an
    instant. Several can be waited on with select() on fileno()."""

    def __init__(self, host, port, config=None, engine=None, timeout=5.0, name="display"):
        self.name = name
        self.engine = engine or Engine(config)
        self.welcome = None      # the Welcome (protobuf JSON, a dict) once it came
        self.refusals = 0        # messages the engine refused (the last reason: last_refusal)
        self.last_refusal = ""
        self._buffer = bytearray()
        self._news = []          # news read but not yet returned by pump()
        self._closed = False
        self._socket = open_socket(host, port, timeout)
        self._stamped = _enable_kernel_stamps(self._socket)
        self.engine.connected(time.monotonic_ns())
        self.flush()

    def fileno(self):
        return self._socket.fileno()

    def close(self):
        if not self._closed:
            self._closed = True
            self.engine.disconnected(time.monotonic_ns())
            self._socket.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def view(self, local_ns=None):
        """The engine's view at local instant `local_ns` (default now): see Engine.view."""
        return self.engine.view(time.monotonic_ns() if local_ns is None else local_ns)

    # -- sending ---------------------------------------------------------------------------

    def flush(self):
        """Sends every message the engine has due now, each stamped as it goes out."""
        while not self._closed:
            message = self.engine.take_outgoing(time.monotonic_ns())
            if message is None:
                return
            try:
                self._socket.sendall(message + b"\n")
            except OSError as e:
                self._lost("send failed: %s" % e)

    def due_in(self):
        """Seconds until the engine next has something to send (0 if now), None if never."""
        wake = self.engine.next_wake_ns()
        return None if wake is None else max(0.0, (wake - time.monotonic_ns()) / 1e9)

    # -- receiving -------------------------------------------------------------------------

    def has_news(self):
        return bool(self._news)

    def pump(self, timeout=0.0):
        """Waits up to `timeout` seconds (less if the engine has something to send sooner) for
        bytes, feeds the lines they complete to the engine, sends what is due, and returns the
        news in order: the engine's events ({"welcome"}, {"message": Envelope}) and, for each
        timeline chunk, {"timeline": TimelineChunk, "outcome": what the rules made of it}.
        Raises ServerError when the server refused the hello, ProtocolError when the
        connection is lost."""
        self.flush()
        if not self._news:
            due = self.due_in()
            wait = timeout if due is None else min(timeout, due)
            self._read(max(0.0, wait))
            self.flush()
        news, self._news = self._news, []
        return news

    def wait_welcome(self, timeout=5.0):
        """Pumps until the server welcomes us: returns the Welcome (a dict); what came with it
        is kept for the next pump(). Raises ServerError if the hello was refused."""
        deadline = time.monotonic() + timeout
        while self.welcome is None:
            left = deadline - time.monotonic()
            if left <= 0:
                raise ProtocolError("%s: no welcome from the server within %.1f s" % (self.name, timeout))
            self._news.extend(self.pump(left))
        return self.welcome

    def _lost(self, why):
        self._closed = True
        self.engine.disconnected(time.monotonic_ns())
        self._socket.close()
        raise ProtocolError("%s: %s" % (self.name, why))

    def _receive(self):
        """One read: (bytes, arrival ns), the kernel's stamp where there is one."""
        if self._stamped:
            data, ancillary, _, _ = self._socket.recvmsg(1 << 16, socket.CMSG_SPACE(_TIMESPEC.size))
            read_ns = time.monotonic_ns()
            for level, kind, payload in ancillary:
                if level == socket.SOL_SOCKET and kind == _SO_TIMESTAMPNS and len(payload) >= _TIMESPEC.size:
                    seconds, nanoseconds = _TIMESPEC.unpack_from(payload)
                    # Wall-clock time: mapped onto the monotonic clock by a pair of readings taken now.
                    realtime_minus_monotonic = time.time_ns() - time.monotonic_ns()
                    return data, min(read_ns, seconds * 1_000_000_000 + nanoseconds - realtime_minus_monotonic)
            return data, read_ns
        data = self._socket.recv(1 << 16)
        return data, time.monotonic_ns()

    def _read(self, timeout):
        if self._closed:
            raise ProtocolError("%s: connection closed" % self.name)
        readable, _, _ = select.select([self._socket], [], [], timeout)
        if not readable:
            return
        try:
            data, received_ns = self._receive()
        except OSError as e:
            self._lost("receive failed: %s" % e)
        if not data:
            self._lost("the server closed the connection")
        self._buffer += data
        start = 0
        while True:
            end = self._buffer.find(b"\n", start)
            if end < 0:
                break
            line = bytes(self._buffer[start:end]).rstrip(b"\r")
            start = end + 1
            if line.strip():
                self._feed(line, received_ns)
        del self._buffer[:start]
        if len(self._buffer) > MAX_LINE_BYTES:
            self._lost("a line of more than %d bytes" % MAX_LINE_BYTES)

    def _feed(self, line, received_ns):
        if not self.engine.receive(line, received_ns):
            self.refusals += 1
            self.last_refusal = self.engine.error()
        outcome = self.engine.last_chunk_outcome()
        for event in self.engine.events():
            if "refused" in event:
                raise ServerError(event["refused"])
            if "welcome" in event:
                self.welcome = event["welcome"]
            self._news.append(event)
        if outcome is not None:
            # (An outcome is only this line's if the line is a chunk: one that is not even JSON
            # may leave the last chunk's outcome in place.)
            try:
                chunk = json.loads(line).get("timeline")
            except (ValueError, AttributeError):
                chunk = None
            if isinstance(chunk, dict):
                self._news.append({"timeline": chunk, "outcome": outcome})
