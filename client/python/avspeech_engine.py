"""The avspeech display engine from Python, through ctypes.

The engine (client/engine/avspeech_engine.h, the shared library libavspeech_engine.so) is the
one C++ core that every display runs: the protocol client (hello, refusal, the clock exchange
and its schedule), the timeline's late-join rules, the display model, motion, expression,
captions and the drawn face. This module only moves values across the C interface: it has no
rule of its own. The engine has no socket, thread or clock; the host (avspeech_display.py)
moves the bytes and says what time it is, as integer nanoseconds of time.monotonic_ns().

    engine = Engine({"name": "my display"})
    engine.connected(time.monotonic_ns())
    while (message := engine.take_outgoing(time.monotonic_ns())) is not None:
        send(message + b"\\n")
    engine.receive(line, received_ns)          # each JSON line that arrives
    view = engine.view(time.monotonic_ns())    # what is heard and shown now, as a dict

The library is found at $AVSPEECH_ENGINE_LIBRARY if set, else in the default build tree
(../../build/client/engine from this file), else where the package installs it (PREFIX/lib,
or its multiarch or lib64 form, from PREFIX/share/avspeech/python), else by the dynamic
loader's own search."""

import ctypes
import json
import os
import sysconfig

LIBRARY_FILE = "libavspeech_engine.so"
LIBRARY_VARIABLE = "AVSPEECH_ENGINE_LIBRARY"

INT64_MIN, INT64_MAX = -(1 << 63), (1 << 63) - 1
UINT64_MAX = (1 << 64) - 1

# What an outgoing message may grow to before take_outgoing() gives up (the server's own
# limit on a message is 2 MiB; the engine only sends the Hello, clock requests and requests).
MAX_OUTGOING_BYTES = 16 * 1024 * 1024


class EngineError(Exception):
    """The engine could not be loaded, refused its configuration, or a call failed: the
    engine's own message."""


def library_candidates():
    """The paths where the library is looked for, in order."""
    override = os.environ.get(LIBRARY_VARIABLE)
    if override:
        return [override]
    here = os.path.dirname(os.path.abspath(__file__))
    candidates = [os.path.join(here, "..", "..", "build", "client", "engine", LIBRARY_FILE)]
    # Installed: this file is PREFIX/share/avspeech/python/avspeech_engine.py and the library
    # PREFIX/LIBDIR/libavspeech_engine.so, LIBDIR as GNUInstallDirs chose it.
    prefix = os.path.join(here, "..", "..", "..")
    multiarch = sysconfig.get_config_var("MULTIARCH")
    for libdir in ["lib"] + ([os.path.join("lib", multiarch)] if multiarch else []) + ["lib64"]:
        candidates.append(os.path.join(prefix, libdir, LIBRARY_FILE))
    return [os.path.normpath(c) for c in candidates]


def find_library():
    """The first candidate that exists, else the bare file name (for the dynamic loader's
    search), unless $AVSPEECH_ENGINE_LIBRARY names a file that is not there."""
    candidates = library_candidates()
    for path in candidates:
        if os.path.isfile(path):
            return path
    if os.environ.get(LIBRARY_VARIABLE):
        raise EngineError("no engine library at %s (set by %s)" % (candidates[0], LIBRARY_VARIABLE))
    return LIBRARY_FILE


# The C interface, function by function: (restype, argtypes).
_c = ctypes
_SIGNATURES = {
    "avs_engine_create": (_c.c_void_p, [_c.c_char_p]),
    "avs_engine_destroy": (None, [_c.c_void_p]),
    "avs_engine_error": (_c.c_char_p, [_c.c_void_p]),
    "avs_engine_connected": (None, [_c.c_void_p, _c.c_int64]),
    "avs_engine_disconnected": (None, [_c.c_void_p, _c.c_int64]),
    "avs_engine_receive": (_c.c_int, [_c.c_void_p, _c.c_char_p, _c.c_size_t, _c.c_int64]),
    "avs_engine_take_outgoing": (_c.c_size_t, [_c.c_void_p, _c.c_int64, _c.c_void_p, _c.c_size_t]),
    "avs_engine_next_wake_ns": (_c.c_int64, [_c.c_void_p]),
    "avs_engine_request": (_c.c_uint64, [_c.c_void_p, _c.c_char_p]),
    "avs_engine_next_event": (_c.c_char_p, [_c.c_void_p]),
    "avs_engine_view_json": (_c.c_char_p, [_c.c_void_p, _c.c_int64]),
    "avs_engine_view_at_server_json": (_c.c_char_p, [_c.c_void_p, _c.c_int64]),
    "avs_engine_set_frame_rate": (None, [_c.c_void_p, _c.c_double]),
    "avs_engine_frame": (_c.c_void_p, [_c.c_void_p, _c.c_int64, _c.c_int, _c.c_int]),
    "avs_engine_paint_pose": (_c.c_void_p, [_c.c_void_p, _c.POINTER(_c.c_double), _c.c_size_t, _c.c_int, _c.c_int]),
    "avs_engine_pose_names": (_c.c_char_p, [_c.c_void_p]),
    "avs_engine_frame_log_line": (_c.c_char_p, [_c.c_void_p, _c.c_int64]),
    "avs_engine_last_chunk_outcome": (_c.c_char_p, [_c.c_void_p]),
    "avs_engine_timeline_json": (_c.c_char_p, [_c.c_void_p, _c.c_uint64]),
}

_loaded = {}  # path -> CDLL, so that every Engine of a process shares one copy


def load_library(path=None):
    """The engine's library (at `path`, else find_library()) with every function's C types
    declared. Raises EngineError if it cannot be loaded or lacks a function."""
    path = path or find_library()
    if os.sep in path:
        path = os.path.abspath(path)
    if path in _loaded:
        return _loaded[path]
    try:
        library = ctypes.CDLL(path)
    except OSError as e:
        raise EngineError("cannot load %s: %s (looked in %s; build the avspeech_engine_shared target, or set %s "
                          "to the library's path)" % (path, e, ", ".join(library_candidates()), LIBRARY_VARIABLE)) from e
    for name, (restype, argtypes) in _SIGNATURES.items():
        try:
            function = getattr(library, name)
        except AttributeError as e:
            raise EngineError("%s has no %s: not the engine this module was written for" % (path, name)) from e
        function.restype, function.argtypes = restype, argtypes
    _loaded[path] = library
    return library


def _int64(value, what):
    """`value` as an int64 for the C side; ValueError beyond its range (ctypes would wrap)."""
    value = int(value)
    if not INT64_MIN <= value <= INT64_MAX:
        raise ValueError("%s %d is outside the range of an int64" % (what, value))
    return value


def _dimension(value, what):
    value = int(value)
    if not 0 < value <= 1 << 15:
        raise ValueError("%s %d is not a frame size in pixels (1..32768)" % (what, value))
    return value


def _text(pointer):
    return pointer.decode("utf-8") if pointer else ""


class Engine:
    """One display engine: one connection's protocol state, model and face. Not thread-safe
    (as the engine): one thread calls it, or callers serialise. Use as a context manager, or
    close() it; a closed engine raises EngineError on every call."""

    def __init__(self, config=None, library=None):
        """`config`: the engine's configuration (a dict, or its JSON text), see
        avspeech_engine.h: face, motion, role, name, token, kept_utterances, clock.
        `library`: the library's path (default find_library()). Raises EngineError if the
        engine refuses the configuration."""
        self._lib = load_library(library)
        text = config if isinstance(config, str) else json.dumps(config or {})
        self._handle = self._lib.avs_engine_create(text.encode("utf-8"))
        if not self._handle:
            raise EngineError("avs_engine_create returned no engine")
        problem = self.error()
        if problem:
            self.close()
            raise EngineError("the engine refused its configuration: %s" % problem)

    def close(self):
        if self._handle:
            self._lib.avs_engine_destroy(self._handle)
            self._handle = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        if getattr(self, "_handle", None):
            self.close()

    def _engine(self):
        if not self._handle:
            raise EngineError("the engine is closed")
        return self._handle

    def _failed(self, what):
        return EngineError("%s: %s" % (what, self.error() or "failed"))

    def error(self):
        """The last error's message, "" when there is none."""
        return _text(self._lib.avs_engine_error(self._engine()))

    # -- the connection ------------------------------------------------------------------

    def connected(self, local_ns):
        """The transport is up: the engine queues its Hello (and the first clock exchange)."""
        self._lib.avs_engine_connected(self._engine(), _int64(local_ns, "local_ns"))

    def disconnected(self, local_ns):
        """The transport is down: nothing is heard, the face rests."""
        self._lib.avs_engine_disconnected(self._engine(), _int64(local_ns, "local_ns"))

    def receive(self, message, received_ns):
        """One whole message (a JSON line without its newline, bytes or str) as received at
        local `received_ns`. True if taken; False if refused (not JSON, not an Envelope, a
        refusal of the hello...), with the reason in error()."""
        data = message.encode("utf-8") if isinstance(message, str) else bytes(message)
        return self._lib.avs_engine_receive(self._engine(), data, len(data), _int64(received_ns, "received_ns")) == 0

    def take_outgoing(self, now_ns, capacity=4096):
        """The next message to send now (bytes, JSON without the newline), or None when nothing
        is due. A clock request in it is stamped `now_ns`: send it straight away, before asking
        for the next."""
        now = _int64(now_ns, "now_ns")
        while True:
            buffer = ctypes.create_string_buffer(capacity)
            length = self._lib.avs_engine_take_outgoing(self._engine(), now, buffer, capacity)
            if length == 0:
                return None
            if length <= capacity:
                return buffer.raw[:length]
            if length > MAX_OUTGOING_BYTES:
                raise EngineError("an outgoing message of %d bytes is over the limit of %d" %
                                  (length, MAX_OUTGOING_BYTES))
            capacity = length  # kept by the engine: ask again with room for it

    def next_wake_ns(self):
        """The local instant at which take_outgoing() next has something, or None if nothing
        is scheduled."""
        wake = self._lib.avs_engine_next_wake_ns(self._engine())
        return None if wake == INT64_MAX else wake

    def request(self, request):
        """Queues a request (a dict or JSON text of the Request without its id, e.g.
        {"calibrate": {"clicks": 3}}) with a fresh id, which it returns; its answer comes as an
        event. Raises EngineError if the engine refuses it."""
        text = request if isinstance(request, str) else json.dumps(request)
        request_id = self._lib.avs_engine_request(self._engine(), text.encode("utf-8"))
        if request_id == 0:
            raise self._failed("request refused")
        return request_id

    def next_event(self):
        """The oldest piece of news as a dict ({"welcome": ...}, {"refused": Error} or
        {"message": Envelope}, in protobuf's JSON form), or None when there is none."""
        text = _text(self._lib.avs_engine_next_event(self._engine()))
        return json.loads(text) if text else None

    def events(self):
        """Every piece of news waiting, oldest first."""
        out = []
        while True:
            event = self.next_event()
            if event is None:
                return out
            out.append(event)

    # -- what is heard and shown -----------------------------------------------------------

    def _json(self, pointer, what):
        if pointer is None:
            raise self._failed(what)
        return json.loads(pointer.decode("utf-8"))

    def view(self, local_ns):
        """The state at local instant `local_ns`, as a dict: connection, clock, utterance,
        position, state, sample_rate, phoneme, viseme, word, expression, pose, overlay."""
        return self._json(self._lib.avs_engine_view_json(self._engine(), _int64(local_ns, "local_ns")), "view")

    def view_at_server(self, server_ns):
        """The same at a server instant by the anchor and timeline rules alone (no clock)."""
        return self._json(self._lib.avs_engine_view_at_server_json(self._engine(), _int64(server_ns, "server_ns")),
                          "view at server")

    def set_frame_rate(self, fps):
        """The frames-per-second figure the overlay's status line shows."""
        self._lib.avs_engine_set_frame_rate(self._engine(), float(fps))

    def frame(self, local_ns, width, height):
        """The face drawn for local instant `local_ns`: width * height * 4 bytes of RGBA."""
        w, h = _dimension(width, "width"), _dimension(height, "height")
        pixels = self._lib.avs_engine_frame(self._engine(), _int64(local_ns, "local_ns"), w, h)
        if not pixels:
            raise self._failed("frame")
        return ctypes.string_at(pixels, w * h * 4)

    def pose_names(self):
        """The face parameters' names, in pose order."""
        return self._json(self._lib.avs_engine_pose_names(self._engine()), "pose names")

    def paint_pose(self, pose, width, height):
        """The face for `pose` (a value for each of pose_names(), in order), without speech:
        width * height * 4 bytes of RGBA."""
        w, h = _dimension(width, "width"), _dimension(height, "height")
        values = (ctypes.c_double * len(pose))(*[float(v) for v in pose])
        pixels = self._lib.avs_engine_paint_pose(self._engine(), values, len(pose), w, h)
        if not pixels:
            raise self._failed("paint pose")
        return ctypes.string_at(pixels, w * h * 4)

    def frame_log_line(self, local_ns):
        """The frame at `local_ns` as one line of the display's --frame-log (no newline)."""
        line = self._lib.avs_engine_frame_log_line(self._engine(), _int64(local_ns, "local_ns"))
        if line is None:
            raise self._failed("frame log line")
        return _text(line)

    # -- the timelines -------------------------------------------------------------------

    def last_chunk_outcome(self):
        """What became of the last message if it was a timeline chunk ("started", "extended",
        "repeated", "gap", "invalid"), else None."""
        return _text(self._lib.avs_engine_last_chunk_outcome(self._engine())) or None

    def timeline(self, utterance):
        """What the engine knows of `utterance`'s timeline, as a dict (utterance, sample_rate,
        covered_end, finished, phonemes, visemes, words), or None if it knows none."""
        utterance = int(utterance)
        if not 0 <= utterance <= UINT64_MAX:
            raise ValueError("utterance %d is outside the range of a uint64" % utterance)
        return self._json(self._lib.avs_engine_timeline_json(self._engine(), utterance), "timeline")
