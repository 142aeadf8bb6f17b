"""A feeder that sends text to avspeechd as a chat model's answer arrives: token by token,
20-60 tokens a second, tokens of 1-8 characters cut like word pieces, fragments that
sometimes hold two tokens and sometimes half of one (even half of a UTF-8 character), and
now and then a stall of 0.5-3 s. The schedule is drawn up front from a seeded random
generator, so that a run can be repeated; StreamFeeder then plays it over one control
connection (OpenStream, AppendStream for each fragment, CloseStream), stamping each
fragment with time.monotonic_ns() (CLOCK_MONOTONIC, the server's steady clock) just before
it is written.

Stop-and-wait: a fragment goes out once it is due and the previous one was answered, so
that a fragment refused with QUEUE_FULL (the stream's buffer is full) is sent again, in
order, RETRY_S later. run_feeders() plays any number of feeders on one thread."""
import random
import select
import time

import avspeech_client as av

RETRY_S = 0.2  # after QUEUE_FULL


class Shape:
    """How the feeder sends: the issue's chat model by default."""

    def __init__(self, tokens_per_s=(20.0, 60.0), stall_every_tokens=60, stall_s=(0.5, 3.0), merge_share=0.12,
                 split_share=0.08, stalls_after_byte=0):
        self.tokens_per_s = tokens_per_s      # one rate per stream, drawn in this range
        self.stall_every_tokens = stall_every_tokens  # on average; 0 = never
        self.stall_s = stall_s
        self.merge_share = merge_share        # fragments that carry the next token too
        self.split_share = split_share        # tokens sent in two fragments
        self.stalls_after_byte = stalls_after_byte  # no stall before this byte of the text


def tokens(text, rng):
    """Word pieces: a word with its leading space, cut into pieces of 1-8 characters (short
    words whole); punctuation alone."""
    out, word = [], ""
    for ch in text:
        if ch.isalnum() or ch in "'’-" and word.strip():
            word += ch
            continue
        if word:
            out += _pieces(word, rng)
            word = ""
        if ch.isspace():
            word = ch
        else:
            out.append(ch)
    if word:
        out += _pieces(word, rng)
    return out


def _pieces(word, rng):
    if len(word) <= rng.randint(5, 8):
        return [word]
    pieces = []
    while word:
        n = min(len(word), rng.randint(2, 8))
        pieces.append(word[:n])
        word = word[n:]
    return pieces


class Fragment:
    __slots__ = ("at_s", "data", "end")

    def __init__(self, at_s, data, end):
        self.at_s = at_s  # seconds after the stream was opened
        self.data = data  # UTF-8 bytes
        self.end = end    # byte offset in the whole text just after this fragment


def schedule(text, rng, shape):
    """The fragments of `text` and when each is due. Returns (fragments, tokens per second)."""
    rate = rng.uniform(*shape.tokens_per_s)
    pieces = [t.encode("utf-8") for t in tokens(text, rng)]
    fragments, at, end, i = [], 0.0, 0, 0
    while i < len(pieces):
        data = pieces[i]
        i += 1
        if i < len(pieces) and rng.random() < shape.merge_share:
            data += pieces[i]
            i += 1
        at += rng.uniform(0.5, 1.5) / rate
        if shape.stall_every_tokens and end >= shape.stalls_after_byte and rng.random() < 1.0 / shape.stall_every_tokens:
            at += rng.uniform(*shape.stall_s)
        if len(data) > 1 and rng.random() < shape.split_share:
            cut = rng.randint(1, len(data) - 1)  # anywhere: the server takes half a character
            fragments.append(Fragment(at, data[:cut], end + cut))
            at += rng.uniform(0.0, 0.005)
            data, end = data[cut:], end + cut
        end += len(data)
        fragments.append(Fragment(at, data, end))
    return fragments, rate


class StreamFeeder:
    """One stream over its own control connection. Events of its utterance are kept in
    `events` (kind name -> server_time_ns, first of each kind)."""

    def __init__(self, connection, fragments, open_fields=None, close=True, request_base=1):
        self.connection = connection
        self.fragments = fragments
        self.open_fields = open_fields or {}
        self.close = close
        self.next_id = request_base
        self.utterance = None
        self.opened_ns = None
        self.sent_ns = [None] * len(fragments)  # each fragment's (last) send time
        self.refusals = 0                       # QUEUE_FULL answers, resent
        self.events = {}
        self.error = None
        self._index = 0          # the next fragment to send
        self._waiting = None     # request id of the answer awaited
        self._retry_at = 0.0
        self._closed_sent = False

    def start(self):
        e = av.pb.Envelope()
        e.request.id = self._take_id()
        e.request.open_stream.SetInParent()
        for name, value in self.open_fields.items():
            setattr(e.request.open_stream, name, value)
        self.opened_ns = time.monotonic_ns()
        self.connection.send(e)
        self._waiting = e.request.id

    def _take_id(self):
        self.next_id += 1
        return self.next_id

    def finished(self):
        """Spoken to the end, cancelled, failed, or the feeder hit an error."""
        return self.error is not None or any(k in self.events for k in ("FINISHED", "CANCELLED", "FAILED"))

    def sending(self):
        return self.error is None and not self._closed_sent and "CANCELLED" not in self.events

    def due_in_s(self, now_ns):
        """Seconds until the next send is due; None while an answer is awaited or all is sent."""
        if self._waiting is not None or not self.sending() or self.utterance is None:
            return None
        if self._index < len(self.fragments):
            due = self.opened_ns / 1e9 + self.fragments[self._index].at_s
            return max(due, self._retry_at) - now_ns / 1e9
        return 0.0 if self.close else None

    def send_due(self):
        e = av.pb.Envelope()
        e.request.id = self._take_id()
        if self._index < len(self.fragments):
            e.request.append_stream.stream = self.utterance
            e.request.append_stream.utf8 = self.fragments[self._index].data
            self.sent_ns[self._index] = time.monotonic_ns()
        else:
            e.request.close_stream.stream = self.utterance
            self._closed_sent = True
        self.connection.send(e)
        self._waiting = e.request.id

    def on_message(self, envelope):
        kind = envelope.WhichOneof("message")
        if kind == "utterance_event" and envelope.utterance_event.utterance == self.utterance:
            name = av.pb.UtteranceEvent.Kind.Name(envelope.utterance_event.kind)
            self.events.setdefault(name, envelope.utterance_event.server_time_ns)
        elif kind == "result" and envelope.result.request_id == self._waiting:
            self._waiting = None
            if envelope.result.WhichOneof("payload") == "stream":
                self.utterance = envelope.result.stream.utterance
            elif self._index < len(self.fragments):
                self._index += 1
        elif kind == "error" and envelope.error.request_id == self._waiting:
            self._waiting = None
            if envelope.error.code == av.pb.ERROR_QUEUE_FULL and self.utterance is not None:
                self.refusals += 1
                self._retry_at = time.monotonic() + RETRY_S
            elif "CANCELLED" not in self.events:  # appends after a Stop are refused, rightly
                self.error = "%s: %s" % (av.pb.ErrorCode.Name(envelope.error.code), envelope.error.message)


def run_feeders(feeders, until, timeout_s):
    """Plays every feeder (each on its own connection) until until() holds, all are
    finished, or timeout_s passes. Returns False on the timeout."""
    deadline = time.monotonic() + timeout_s
    by_fd = {f.connection.fileno(): f for f in feeders}
    while not until() and not all(f.finished() for f in feeders):
        now_ns = time.monotonic_ns()
        if now_ns / 1e9 > deadline:
            return False
        waits = []
        for f in feeders:
            due = f.due_in_s(now_ns)
            if due is not None and due <= 0:
                f.send_due()
            elif due is not None:
                waits.append(due)
        pending = [f for f in feeders if f.connection.has_pending()]
        wait = 0.0 if pending else min(waits + [0.05])
        readable, _, _ = select.select(list(by_fd), [], [], max(wait, 0.0))
        for f in {by_fd[fd] for fd in readable} | set(pending):
            for _, envelope in f.connection.receive(0.0):
                f.on_message(envelope)
    return True


def rng_for(seed, index):
    return random.Random(seed * 1_000_003 + index)
