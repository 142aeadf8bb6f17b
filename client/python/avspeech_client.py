"""A small Python library for the avspeech speech server (avspeechd).

It needs only the standard library and the Python code that protoc generates from
proto/avspeech/v1/*.proto (the build writes it to
BUILD/client/python/generated/avspeech/v1/*_pb2.py). The command-line program built on it
is avspeech_cli.py.

  Connection      one TCP connection: Hello / Welcome, then Envelopes in and out,
                  varint-length-delimited protobuf, read without blocking.
  StreamedSpeech  text that is still arriving (a chat model's tokens), spoken as one
                  utterance: Connection.speak_stream(fragments) and, for asyncio,
                  Connection.speak_stream_async(fragments).

What a display knows (the clock estimate, the timelines, what is heard when) is not worked out
here: the display engine, the same C++ core as every other display's, does it
(avspeech_engine.py loads it, avspeech_display.py runs a display connection on it).

See README.md for the protocol. load_protocol() first imports the generated code (the module
globals pb and tl).
"""

import asyncio
import importlib
import os
import select
import socket
import sys
import time
import wave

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
    """The server answered with an Error message: a pb.Error, or its JSON form (a dict, as the
    display engine passes it on)."""

    def __init__(self, error):
        if isinstance(error, dict):
            self.code = str(error.get("code", "ERROR_UNSPECIFIED"))
            self.message = error.get("message", "")
            self.request_id = int(error.get("requestId", error.get("request_id", 0)))
        else:
            self.code = pb.ErrorCode.Name(error.code) if error.code in pb.ErrorCode.values() else str(error.code)
            self.message = error.message
            self.request_id = error.request_id
        super().__init__("%s: %s" % (self.code, self.message))


# ---------------------------------------------------------------------------------------
# Connection


def open_socket(host, port, timeout):
    """A TCP connection to the server, without Nagle's delay, whose sends time out after
    `timeout` seconds (receives go through select()). Raises ProtocolError if it cannot."""
    try:
        sock = socket.create_connection((host, port), timeout=timeout)
    except OSError as e:
        raise ProtocolError("cannot connect to %s:%s: %s" % (host, port, e.strerror or e)) from e
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    sock.settimeout(timeout)
    return sock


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
        self._last_request_id = 0
        self._socket = open_socket(host, port, timeout)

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

    def next_request_id(self):
        """A request id not used yet by this connection's own calls (1, 2, ...); callers that pick
        their ids themselves should not mix them with these."""
        self._last_request_id += 1
        return self._last_request_id

    def speak(self, text, wait=False, ssml=False, voice="", rate=None, pitch=None, volume=None, interrupt=False,
              start_at_server_ns=None, timeout=5.0, wait_timeout=None):
        """Speaks `text` (SSML if `ssml`) as one utterance; the options are Speak's (rate in words
        per minute, pitch 0..100, volume 0..200, a voice name or language). Returns its
        SpeakAccepted (`utterance`, `queue_position`). With `wait`, returns the FINISHED event
        once the last sample has been heard instead, and raises UtteranceEnded if the utterance
        is cancelled or fails, ProtocolError if it has not ended within `wait_timeout` seconds
        (None: as long as it takes). Raises ServerError if the server refuses. Events of other
        utterances that arrive meanwhile are kept for events() and receive()."""
        options = dict(ssml=ssml, voice=voice, rate=rate, pitch=pitch, volume=volume, interrupt=interrupt,
                       start_at_server_ns=start_at_server_ns)
        request = pb.Request(speak=pb.Speak(text=text, **{k: v for k, v in options.items() if v is not None}))
        accepted = self.ask(request, timeout).speak
        return self._wait_until_heard(accepted.utterance, wait_timeout) if wait else accepted

    def speak_audio(self, audio, transcript="", rate=None, channels=1, encoding="s16le", ssml=False, voice="",
                    interrupt=False, start_at_server_ns=None, wait=True, timeout=5.0, wait_timeout=None,
                    retry_interval=0.1, look_ahead_ms=None):
        """Plays audio from elsewhere (another synthesizer, a recording) through the server, with
        a face that follows it (docs/protocol.md, section 8.3). `audio` is a 16-bit WAV file (a
        path or a binary file object), or, with `rate` given, raw PCM: bytes, or an iterable of
        bytes pieces (sent as they come, so a generator can stream live audio) of `channels`
        interleaved channels in `encoding` ("s16le" or "f32le"). `transcript` (SSML if `ssml`):
        the words spoken, in the language of `voice`; without it the server recognizes phones.
        `look_ahead_ms` (100-2000): how long the server holds the audio back for its phonemes
        before it plays (default: 300 with a transcript, 220 without); shorter is heard sooner.
        Returns the SpeakAccepted, or with `wait` the FINISHED event once the last sample has been
        heard (raising UtteranceEnded, ProtocolError or ServerError as speak() does). A piece the
        server cannot hold yet (ERROR_QUEUE_FULL) is sent again `retry_interval` s later."""
        if rate is None:
            with wave.open(audio, "rb") as w:
                if w.getsampwidth() != 2:
                    raise ValueError("speak_audio: a WAV file of %d-bit samples; give 16-bit ones (or raw PCM with "
                                     "rate=...)" % (8 * w.getsampwidth()))
                rate, channels, encoding = w.getframerate(), w.getnchannels(), "s16le"
                audio = w.readframes(w.getnframes())
        frame = channels * (2 if encoding == "s16le" else 4)
        if isinstance(audio, (bytes, bytearray, memoryview)):
            step = max(frame, rate // 10 * frame)  # 100 ms a piece
            audio = [bytes(audio[i:i + step]) for i in range(0, len(audio), step)]
        audio_format = pb.AudioFormat(sample_rate=rate, channels=channels,
                                      encoding=pb.AudioFormat.F32LE if encoding == "f32le" else pb.AudioFormat.S16LE)
        options = dict(transcript=transcript, ssml=ssml, voice=voice, interrupt=interrupt,
                       start_at_server_ns=start_at_server_ns, look_ahead_ms=look_ahead_ms)
        request = pb.Request(open_audio=pb.OpenAudio(format=audio_format,
                                                     **{k: v for k, v in options.items() if v is not None}))
        accepted = self.ask(request, timeout).audio
        for piece in audio:
            while True:
                try:
                    self.ask(pb.Request(append_audio=pb.AppendAudio(stream=accepted.utterance, pcm=bytes(piece))),
                             timeout)
                    break
                except ServerError as e:
                    if e.code != "ERROR_QUEUE_FULL":
                        raise
                    time.sleep(retry_interval)
        self.ask(pb.Request(close_audio=pb.CloseAudio(stream=accepted.utterance)), timeout)
        return self._wait_until_heard(accepted.utterance, wait_timeout) if wait else accepted

    def _wait_until_heard(self, utterance, wait_timeout):
        """The utterance's FINISHED event; UtteranceEnded if it is cancelled or fails, ProtocolError if
        it has not ended within `wait_timeout` seconds (None: as long as it takes)."""
        deadline = None if wait_timeout is None else time.monotonic() + wait_timeout
        while True:
            left = None if deadline is None else max(deadline - time.monotonic(), 0.0)
            event = self._next_event(left, utterance)
            if event is None:
                raise ProtocolError("%s: utterance %d did not end within %.1f s" % (self.name, utterance, wait_timeout))
            if event.kind == pb.UtteranceEvent.FINISHED:
                return event
            if event.kind in (pb.UtteranceEvent.CANCELLED, pb.UtteranceEvent.FAILED):
                raise UtteranceEnded(event)

    def subscribe(self, words=False, timeout=5.0):
        """From now on this connection receives every utterance's events, whoever asked for it,
        and one WORD event per word heard if `words` (a later call replaces `words`; there is no
        unsubscribe). Read them with events()."""
        self.ask(pb.Request(subscribe=pb.Subscribe(words=words)), timeout)

    def events(self, timeout=None, utterance=None):
        """Yields the UtteranceEvents as they are heard, oldest first: this connection's own
        utterances' STARTED, FINISHED, CANCELLED and FAILED, and after subscribe() every
        utterance's, with MARK and (with words) WORD. With `utterance`, only that one's. Ends
        when `timeout` seconds pass without one (0: what has arrived already, the socket read
        once; None: it waits as long as the connection lasts; a server that goes away raises
        ProtocolError). Everything else read meanwhile is kept for receive()."""
        while True:
            event = self._next_event(timeout, utterance)
            if event is None:
                return
            yield event

    def _next_event(self, timeout, utterance):
        """The next wanted UtteranceEvent within `timeout` s (None: no limit), or None. The socket
        is read at least once, however short the timeout; every other message stays pending, in
        the order it came."""
        deadline = None if timeout is None else time.monotonic() + timeout
        skipped = []  # read, not wanted: back to the pending messages, before what follows them
        try:
            queue, self._pending = self._pending, []
            read_once = False
            while True:
                for i, entry in enumerate(queue):
                    message = entry[1]
                    if message.WhichOneof("message") == "utterance_event" and (
                            utterance is None or message.utterance_event.utterance == utterance):
                        skipped += queue[:i]
                        self._pending = queue[i + 1:] + self._pending
                        return message.utterance_event
                skipped += queue
                left = 1.0 if deadline is None else deadline - time.monotonic()
                if left <= 0 and read_once:
                    return None
                queue = self._read(min(max(left, 0.0), 1.0))
                read_once = True
        finally:
            self._pending = skipped + self._pending

    def speak_stream(self, fragments, wait=True, **options):
        """Speaks an iterable of str or bytes fragments as one utterance (see StreamedSpeech, which
        takes the options); returns the StreamedSpeech, its `ending` the FINISHED event if `wait`."""
        return StreamedSpeech(self, **options).run(fragments, wait)

    async def speak_stream_async(self, fragments, wait=True, **options):
        """speak_stream() for asyncio: `fragments` may be an async iterable (or a plain one)."""
        return await StreamedSpeech(self, **options).run_async(fragments, wait)

    def ask(self, request, timeout=5.0):
        """Sends a pb.Request (an id of 0 gets next_request_id()) and waits for its answer: returns
        the Result. Other messages that arrive meanwhile are kept for receive(). Raises
        ServerError if the server refuses."""
        if not request.id:
            request.id = self.next_request_id()
        e = pb.Envelope()
        e.request.CopyFrom(request)
        self.send(e)
        return self._await_answer(request.id, timeout)

    def calibrate(self, request_id, clicks=0, interval_ms=0, interrupt=False, timeout=5.0):
        """Asks for calibration clicks (docs/protocol.md, section 8.1; 0 means the server's
        default) and waits for the answer: returns its SpeakAccepted (the clicks' utterance and
        queue position). Other messages that arrive meanwhile are kept for receive(). Raises
        ServerError if the server refuses."""
        r = pb.Request(id=request_id)
        r.calibrate.clicks = clicks
        r.calibrate.interval_ms = interval_ms
        r.calibrate.interrupt = interrupt
        return self.ask(r, timeout).calibrate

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
# Streamed speech (docs/protocol.md): OpenStream, AppendStream for each fragment,
# CloseStream; the server speaks the text as it arrives, as one utterance.


class UtteranceEnded(Exception):
    """The utterance was cancelled (stopped, interrupted) or failed: `event` is its UtteranceEvent."""

    def __init__(self, event):
        self.event = event
        self.kind = pb.UtteranceEvent.Kind.Name(event.kind)
        super().__init__("utterance %d %s%s" % (event.utterance, self.kind.lower(),
                                                ": " + event.message if event.message else ""))


_NEXT_FRAGMENT = object()  # a step of StreamedSpeech._steps(): "give me the next fragment"
_NO_MORE = object()        # the answer to it once the fragments have run out


class StreamedSpeech:
    """One streamed utterance on a control connection. run(fragments) (or, in asyncio,
    run_async) sends OpenStream, one AppendStream for each fragment (a str is sent as whole
    characters; bytes as they are, any split of UTF-8 text, even inside a character) and
    CloseStream at the end, then, with `wait`, takes the utterance's events until it has been
    heard. Nothing is lost however fast fragments come: a fragment the server cannot hold yet
    (ERROR_QUEUE_FULL, the stream's unspoken text at its bound) is sent again `retry_interval`
    seconds later. Long fragments go in pieces of at most FRAGMENT_BYTES.

    Options: ssml, voice, rate, pitch, volume, interrupt, start_at_server_ns (as for Speak);
    words (subscribe, so that WORD events come too: the subscription stays for the
    connection); on_accepted(SpeakAccepted) once the stream is open; on_event(UtteranceEvent)
    for each event of the utterance as it is read; timeout (seconds for each answer).

    Afterwards: utterance (its id), queue_position, state (the last StreamState: received_bytes,
    unspoken_bytes, closed), events (the utterance's UtteranceEvents), ending (the FINISHED event,
    once heard), retries (fragments sent again after ERROR_QUEUE_FULL). Raises ServerError when
    the server refuses, UtteranceEnded when the utterance is cancelled or fails, ProtocolError
    when the connection breaks or an answer does not come in time.

    The logic is one generator of steps (_steps) that run() and run_async() drive: a number is
    "receive for up to that many seconds", _NEXT_FRAGMENT asks for a fragment."""

    def __init__(self, connection, ssml=False, voice="", rate=None, pitch=None, volume=None, interrupt=False,
                 start_at_server_ns=None, words=False, on_accepted=None, on_event=None, timeout=5.0,
                 retry_interval=0.05):
        self.connection = connection
        self.speech = dict(ssml=ssml, voice=voice, rate=rate, pitch=pitch, volume=volume, interrupt=interrupt,
                           start_at_server_ns=start_at_server_ns)
        self.words = words
        self.on_accepted, self.on_event = on_accepted, on_event
        self.timeout, self.retry_interval = timeout, retry_interval
        self._open_id = None
        self.utterance = None
        self.queue_position = None
        self.state = None
        self.events = []
        self.ending = None
        self.retries = 0

    def run(self, fragments, wait=True):
        """Streams `fragments` (an iterable of str or bytes) and returns self. Events that come
        while the iterable keeps us waiting are taken when the next fragment goes out."""
        source = iter(fragments)
        steps = self._steps(wait)
        step = _advance(steps, None)
        while step is not None:
            step = _advance(steps, next(source, _NO_MORE) if step is _NEXT_FRAGMENT else self.connection.receive(step))
        return self

    async def run_async(self, fragments, wait=True):
        """run() for asyncio: `fragments` may be an async iterable or a plain one (read on the
        loop, so it should not block). The connection is waited on with the event loop, never
        blocking it, and events are taken as they come, also while the fragments keep us
        waiting."""
        if hasattr(fragments, "__aiter__"):
            source = fragments.__aiter__()

            async def next_fragment():
                try:
                    return await source.__anext__()
                except StopAsyncIteration:
                    return _NO_MORE
        else:
            source = iter(fragments)

            async def next_fragment():
                return next(source, _NO_MORE)
        steps = self._steps(wait)
        step = _advance(steps, None)
        while step is not None:
            if step is _NEXT_FRAGMENT:
                reply = await self._while_taking_events(next_fragment())
            else:
                reply = self.connection.receive(0.0) if await _readable(self.connection, step) else []
            step = _advance(steps, reply)
        return self

    def handle(self, messages):
        """Takes (received_ns, Envelope) pairs read from the connection meanwhile (a program with
        its own loop, as avspeech_cli.py's `say --stream`, calls it): records and reports the
        utterance's events; raises UtteranceEnded if it was cancelled or failed. Returns the
        answers (Results and Errors) among them."""
        answers = []
        for _, message in messages:
            kind = message.WhichOneof("message")
            if kind in ("result", "error"):
                answers.append(message)
                if kind == "result" and message.result.request_id == self._open_id:
                    self.utterance = message.result.stream.utterance  # before the events that follow it
                    self.queue_position = message.result.stream.queue_position
            elif kind == "utterance_event" and message.utterance_event.utterance == self.utterance:
                event = message.utterance_event
                self.events.append(event)
                if self.on_event:
                    self.on_event(event)
                if event.kind == pb.UtteranceEvent.FINISHED:
                    self.ending = event
                elif event.kind in (pb.UtteranceEvent.CANCELLED, pb.UtteranceEvent.FAILED):
                    self.ending = event
                    raise UtteranceEnded(event)
        return answers

    # -- the steps ------------------------------------------------------------------------

    def _steps(self, wait):
        if self.words:
            yield from self._ask(lambda r: setattr(r.subscribe, "words", True))
        accepted = (yield from self._ask(self._open)).stream
        if self.on_accepted:
            self.on_accepted(accepted)
        while True:
            fragment = yield _NEXT_FRAGMENT
            if fragment is _NO_MORE:
                break
            for piece in _pieces(fragment):
                yield from self._append(piece)
        if self.ending is None:  # (finished already: the server ends a stream that gets no text for a while)
            self.state = (yield from self._ask(lambda r: setattr(r.close_stream, "stream", self.utterance))).appended
        while wait and self.ending is None:
            self.handle((yield 1.0))  # as long as it speaks: a dead server closes the connection

    def _open(self, request):
        self._open_id = request.id
        o = request.open_stream
        for name, value in self.speech.items():
            if value is not None:
                setattr(o, name, value)

    def _append(self, fragment):
        def fill(request):
            request.append_stream.stream = self.utterance
            if isinstance(fragment, str):
                request.append_stream.text = fragment
            else:
                request.append_stream.utf8 = bytes(fragment)
        while True:
            try:
                self.state = (yield from self._ask(fill)).appended
                return
            except ServerError as e:
                if e.code != "ERROR_QUEUE_FULL":
                    raise
                self.retries += 1
                yield from self._listen(self.retry_interval)

    def _ask(self, fill):
        """Sends a request (fill(request) sets its action) and receives until its answer: returns
        the Result, raises ServerError for an Error."""
        e = pb.Envelope()
        e.request.id = request_id = self.connection.next_request_id()
        fill(e.request)
        self.connection.send(e)
        deadline = time.monotonic() + self.timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise ProtocolError("%s: no answer to request %d within %.1f s" %
                                    (self.connection.name, request_id, self.timeout))
            for answer in self.handle((yield left)):
                kind = answer.WhichOneof("message")
                if kind == "error" and answer.error.request_id in (request_id, 0):
                    if self.utterance is not None and answer.error.code != pb.ERROR_QUEUE_FULL:
                        # A stopped stream is refused before its CANCELLED event comes (once the
                        # sound has stopped): the event, raised as UtteranceEnded, says why better.
                        yield from self._listen(END_EVENT_GRACE)
                    raise ServerError(answer.error)
                if kind == "result" and answer.result.request_id == request_id:
                    return answer.result

    def _listen(self, seconds):
        """Takes the connection's messages for `seconds`, or until the utterance has ended."""
        until = time.monotonic() + seconds
        while self.ending is None and time.monotonic() < until:
            self.handle((yield until - time.monotonic()))

    async def _while_taking_events(self, awaitable):
        """Awaits `awaitable` (the next fragment), taking the connection's messages meanwhile."""
        task = asyncio.ensure_future(awaitable)
        try:
            while True:
                readable = asyncio.ensure_future(_readable(self.connection))
                await asyncio.wait({task, readable}, return_when=asyncio.FIRST_COMPLETED)
                if readable.done():
                    self.handle(self.connection.receive(0.0))
                else:
                    readable.cancel()
                    await asyncio.gather(readable, return_exceptions=True)  # its reader is removed
                if task.done():
                    return task.result()
        finally:
            if not task.done():
                task.cancel()
                await asyncio.gather(task, return_exceptions=True)


# How long a refused fragment waits for the utterance's end event before the refusal is raised.
END_EVENT_GRACE = 1.0


def _advance(steps, reply):
    """The next step of a StreamedSpeech._steps() generator given `reply` to the last one, or
    None once it is done."""
    try:
        return steps.send(reply)
    except StopIteration:
        return None


# The most one AppendStream carries: no more than the smallest stream buffer and fragment
# limit a server may have (1 KiB), so that a fragment always fits once the stream's unspoken
# text has been spoken. Longer fragments go in pieces (a str of at most 256 characters is at
# most 1 KiB of UTF-8).
FRAGMENT_BYTES = 1024


def _pieces(fragment):
    """`fragment` (str or bytes) in pieces of at most FRAGMENT_BYTES of UTF-8; none if empty."""
    step = FRAGMENT_BYTES // 4 if isinstance(fragment, str) else FRAGMENT_BYTES
    return [fragment[i:i + step] for i in range(0, len(fragment), step)]


async def _readable(connection, timeout=None):
    """True once `connection` has something to read (waited for with the running event loop),
    False after `timeout` seconds."""
    if connection.has_pending():
        return True
    loop = asyncio.get_running_loop()
    ready = asyncio.Event()
    loop.add_reader(connection.fileno(), ready.set)
    try:
        await asyncio.wait_for(ready.wait(), timeout)
        return True
    except asyncio.TimeoutError:
        return False
    finally:
        loop.remove_reader(connection.fileno())
