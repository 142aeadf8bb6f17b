#!/usr/bin/python3
"""The command line of the avspeech Python client (the library is avspeech_client.py).

  /usr/bin/python3 avspeech_cli.py --server 127.0.0.1:5710 speak "Hello there."

opens a display connection run by the display engine (avspeech_display.Display: the one C++
core of every display, loaded from libavspeech_engine.so) and a control connection (sends
Speak), and prints JSON lines: each timeline chunk as it arrives and each phoneme at the
moment the engine's view says it is being heard. Exit status: 0 when the
utterance has been heard to its end, 1 when the server refused or cancelled it, 2 for a
usage error, 3 when the server could not be reached or stopped answering, 130 on Ctrl-C.

  /usr/bin/python3 avspeech_cli.py --server 127.0.0.1:5710 calibrate [--clicks N] [--interval-ms N]

queues calibration clicks (Connection.calibrate) and prints their utterance's events
until they have been heard, with the same exit statuses.

  /usr/bin/python3 avspeech_cli.py say "Hello there." [--words]
  some-chat-tool | /usr/bin/python3 avspeech_cli.py say --stream [--voice de]

speaks a text, or standard input as it arrives as one streamed utterance
(StreamedSpeech), on a control connection alone, and prints the utterance's events.
"""

import argparse
import collections
import importlib
import json
import os
import select
import signal
import sys
import time

import avspeech_client as av
import avspeech_engine
from avspeech_client import DEFAULT_PORT, Connection, ProtocolError, ServerError
from avspeech_display import Display
from avspeech_engine import Engine, EngineError

# The generated protocol module (avspeech.v1.protocol_pb2) and protobuf's JSON mapping, once
# main() has loaded them.
pb = None
json_format = None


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
        print("avspeech_cli: the server refused: %s" % e.message, file=sys.stderr)
        return 1
    except ProtocolError as e:
        print_json(event="error", code="CONNECTION", message=str(e))
        print("avspeech_cli: %s" % e, file=sys.stderr)
        return 3
    except EngineError as e:
        print_json(event="error", code="ENGINE", message=str(e))
        print("avspeech_cli: the display engine failed: %s" % e, file=sys.stderr)
        return 1
    except Failure as e:
        print_json(event="error", message=str(e), **e.fields)
        print("avspeech_cli: %s" % e, file=sys.stderr)
        return e.status


def ended_badly(event):
    """The Failure for an utterance that was CANCELLED or FAILED."""
    name = pb.UtteranceEvent.Kind.Name(event.kind)
    return Failure("utterance %d %s%s" % (event.utterance, name.lower(), ": " + event.message if event.message else ""),
                   1, utterance=event.utterance, kind=name)


class SpeakCommand:
    """Speaks one text and reports what is heard, as JSON lines on stdout. What is heard when
    (the clock estimate, the anchors, the timeline's rules) is the display engine's, through
    avspeech_display.Display: this class asks its view and prints it."""

    def __init__(self, args):
        self.args = args
        self.host, self.port = args.host, args.port
        self.pending_chunks = []  # chunk lines that arrived before we knew our utterance
        self.utterance = None     # ours, once the Speak request was accepted
        self.request_id = 1
        self.timeline = None      # the engine's timeline of ours (a dict), taken again as chunks come
        self.visemes_of = {}      # phoneme index -> its viseme names, from that timeline
        self.next_phoneme = 0     # index of the next phoneme of ours to print
        self.finished_event = None  # local ns when FINISHED arrived
        self.ended_at = None      # server ns of our 'ended' anchor
        self.anchors = collections.deque(maxlen=64)  # those received, for the Result naming ours
        self.wake_ups = []        # server ns of anchors received, to wake when they take effect
        self.last_progress = time.monotonic()
        self.display = self.control = None
        self.view = None          # the engine's view at the last look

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
        engine = Engine({"name": self.args.name + " (display)", "token": self.args.token}, self.args.engine)
        self.display = Display(self.host, self.port, engine=engine, timeout=self.args.timeout)
        welcome = self.display.wait_welcome(self.args.timeout)
        self.sync_clock()
        print_json(event="connected", server=welcome.get("serverName", ""), sample_rate=welcome.get("sampleRate", 0),
                   **self.clock_fields())
        self.control = Connection(self.host, self.port, self.args.timeout, "control")
        self.control.hello(pb.ROLE_CONTROL, self.args.name + " (control)", self.args.token, self.args.timeout)
        self.send_speak()
        return self.loop()

    def look(self):
        """The engine's view now."""
        self.view = self.display.view()
        return self.view

    def clock_fields(self):
        clock = self.view["clock"]
        return dict(offset_ms=ms(clock["offset_ns"]), rtt_ms=ms(clock["round_trip_ns"]),
                    error_bound_ms=ms(clock["error_bound_ns"]))

    def sync_clock(self):
        """Until the engine's clock estimate is ready, before anything is spoken."""
        deadline = time.monotonic() + self.args.timeout
        while not self.look()["clock"]["ready"]:
            if time.monotonic() > deadline:
                raise ProtocolError("display: the clock estimate was not ready within %.1f s" % self.args.timeout)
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
            view = self.look() if self.display else None
            if self.control and self.utterance and view and heard_utterance(view) == self.utterance \
                    and view["state"] == "PLAYBACK_PLAYING":
                e = pb.Envelope()
                e.request.id = self.request_id + 1
                e.request.stop.SetInParent()
                self.control.send(e)
        except (ProtocolError, OSError):
            pass

    # -- the event loop -------------------------------------------------------------------

    def loop(self):
        while True:
            if self.report_heard():
                timeline = self.timeline or {}
                rate = timeline.get("sample_rate") or 1
                print_json(event="finished", utterance=self.utterance,
                           duration_ms=round(timeline.get("covered_end", 0) * 1000.0 / rate, 3),
                           phonemes=self.next_phoneme, **self.clock_fields())
                return 0
            if time.monotonic() - self.last_progress > self.args.timeout:
                raise Failure("nothing happened for %.1f s (no timeline, anchor or event)" % self.args.timeout, 3)
            self.pump(self.wait_seconds())

    def pump(self, timeout):
        """Waits up to `timeout` s for either connection (less when the engine has a message to
        send sooner), and handles what arrived."""
        connections = [c for c in (self.display, self.control) if c]
        ready = [c for c in connections if (c.has_news() if c is self.display else c.has_pending())]
        if not ready:
            due = self.display.due_in()
            wait = timeout if due is None else min(timeout, due)
            ready, _, _ = select.select(connections, [], [], max(0.0, wait))
        for news in self.display.pump(0.0):
            self.on_display(news)
        if self.control in ready:
            for _, envelope in self.control.receive(0.0):
                self.on_control(envelope)

    def wait_seconds(self):
        """How long the loop may sleep: until the next phoneme of ours is due (by the position's
        pace in the view), the next anchor takes effect, or 50 ms, whichever is first."""
        view = self.view
        now_server = view["clock"]["server_ns"]
        wake = now_server + 50_000_000
        phonemes = self.timeline["phonemes"] if self.timeline else []
        if heard_utterance(view) == self.utterance and view["state"] == "PLAYBACK_PLAYING" \
                and self.next_phoneme < len(phonemes) and self.timeline.get("sample_rate"):
            ahead = phonemes[self.next_phoneme].get("start", 0) - view["position"]
            wake = min(wake, now_server + int(max(0.0, ahead) * 1e9 / self.timeline["sample_rate"]))
        self.wake_ups = [t for t in self.wake_ups if t > now_server]
        if self.wake_ups:
            wake = min(wake, min(self.wake_ups))
        if self.ended_at is not None:
            wake = min(wake, self.ended_at)
        return max(0.0, (wake - now_server) / 1e9)

    def on_display(self, news):
        if "timeline" in news:
            self.on_timeline(news["timeline"], news["outcome"])
        elif "message" in news:
            envelope = json_format.ParseDict(news["message"], pb.Envelope(), ignore_unknown_fields=True)
            kind = envelope.WhichOneof("message")
            if kind == "anchor":
                self.on_anchor(envelope.anchor)
            elif kind == "error":
                raise server_sent("display", envelope.error)
            # expressions need nothing here
        # the welcome was taken before anything was spoken

    def on_control(self, envelope):
        kind = envelope.WhichOneof("message")
        if kind == "result":
            self.on_result(envelope.result)
        elif kind == "utterance_event":
            self.on_event(envelope.utterance_event)
        elif kind == "error":
            raise server_sent("control", envelope.error)

    def on_timeline(self, chunk, outcome):
        if outcome not in ("started", "extended"):
            return  # a repeat, a gap or a misfit: nothing new
        self.last_progress = time.monotonic()
        utterance = int(chunk.get("utterance", 0))
        rate = int(chunk.get("sampleRate", 0)) or 1
        begin, end = int(chunk.get("begin", 0)), int(chunk.get("end", 0))
        line = dict(event="timeline", utterance=utterance, begin=begin, end=end,
                    begin_ms=round(begin * 1000.0 / rate, 3), end_ms=round(end * 1000.0 / rate, 3),
                    phonemes=len(chunk.get("phonemes", [])), visemes=len(chunk.get("visemes", [])),
                    words=len(chunk.get("words", [])), final=bool(chunk.get("final", False)))
        if self.utterance is None:
            self.pending_chunks.append(line)  # printed once we know whether it is ours
        elif utterance == self.utterance:
            print_json(**line)
            self.take_timeline()

    def take_timeline(self):
        """The engine's timeline of our utterance, as it knows it now."""
        self.timeline = self.display.engine.timeline(self.utterance)
        self.visemes_of = {}
        for v in (self.timeline or {}).get("visemes", []):
            self.visemes_of.setdefault(v.get("phoneme", 0), []).append(v.get("viseme", "sil"))

    def on_anchor(self, anchor):
        self.anchors.append(anchor)
        self.wake_ups.append(anchor.server_time_ns)
        self.last_progress = time.monotonic()  # the server is playing (maybe others' speech first)
        if self.utterance is not None and anchor.utterance == self.utterance:
            self.report_anchor(anchor)

    def report_anchor(self, anchor):
        """Prints one of our anchors. Anchors come on the display connection and may beat the
        Result that names our utterance; those are reported when the Result arrives."""
        print_json(event="anchor", utterance=anchor.utterance, reason=pb.AnchorReason.Name(anchor.reason),
                   state=pb.PlaybackState.Name(anchor.state), position=anchor.position,
                   server_time_ns=anchor.server_time_ns, rate_mhz=anchor.rate_millihertz,
                   ahead_ms=ms(anchor.server_time_ns - self.look()["clock"]["server_ns"]))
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
        self.take_timeline()
        for anchor in list(self.anchors):
            if anchor.utterance == self.utterance:
                self.report_anchor(anchor)

    def on_event(self, event):
        if self.utterance is None or event.utterance != self.utterance:
            return  # (the Result naming our utterance always comes first on this connection)
        self.last_progress = time.monotonic()
        if event.kind == pb.UtteranceEvent.FINISHED:
            self.finished_event = time.monotonic_ns()
        elif event.kind in (pb.UtteranceEvent.CANCELLED, pb.UtteranceEvent.FAILED):
            raise ended_badly(event)

    def report_heard(self):
        """Prints every phoneme of ours that the engine says has been heard by now. True once
        the utterance has been heard to its end."""
        view = self.look()
        now_server = view["clock"]["server_ns"]
        if self.timeline and heard_utterance(view) == self.utterance:
            position = view["position"]
            rate = self.timeline["sample_rate"]
            phonemes = self.timeline["phonemes"]
            while self.next_phoneme < len(phonemes):
                i = self.next_phoneme
                p = phonemes[i]
                start = p.get("start", 0)
                if position < start:
                    break
                visemes = self.visemes_of.get(i, [])
                ipa = p.get("ipa", "")
                print_json(event="phoneme", utterance=self.utterance, index=i, ipa=ipa, pause=not ipa,
                           viseme=visemes[0] if visemes else None, visemes=visemes,
                           start=start, start_ms=round(start * 1000.0 / rate, 3),
                           duration_ms=round(p.get("duration", 0) * 1000.0 / rate, 3),
                           closure_ms=round(p.get("closure", 0) * 1000.0 / rate, 3),
                           position=int(position), position_ms=round(position * 1000.0 / rate, 3),
                           late_ms=round((position - start) * 1000.0 / rate, 3),
                           server_time_ns=now_server, state=view["state"], **self.clock_fields())
                self.next_phoneme += 1
        if self.ended_at is not None and now_server >= self.ended_at:
            return True  # its last sample has been heard
        # FINISHED without an 'ended' anchor (nothing was heard, or the display missed it):
        # give the anchor a moment to arrive, then finish.
        if self.finished_event is not None and self.ended_at is None:
            return time.monotonic_ns() - self.finished_event > 1_000_000_000
        return False


def server_sent(connection, error):
    """The Failure for an Error the server sent on `connection` ("display" or "control")."""
    e = ServerError(error)
    return Failure("%s connection: the server sent %s: %s" % (connection, e.code, e.message),
                   1, code=e.code, request_id=e.request_id, connection=connection)


def heard_utterance(view):
    """The utterance a view says is heard (0: none)."""
    return int(view.get("utterance") or 0)


# ---------------------------------------------------------------------------------------
# Commands on a control connection alone: "calibrate" and "say"


def print_accepted(accepted):
    print_json(event="accepted", utterance=accepted.utterance, queue_position=accepted.queue_position)


def print_event(event):
    """One UtteranceEvent as a JSON line: started, word, mark, finished, cancelled, failed."""
    fields = dict(event=pb.UtteranceEvent.Kind.Name(event.kind).lower(), utterance=event.utterance,
                  server_time_ns=event.server_time_ns)
    if event.kind == pb.UtteranceEvent.WORD:
        fields.update(word=event.word, position=event.position)
    elif event.kind == pb.UtteranceEvent.MARK:
        fields.update(mark=event.mark, position=event.position)
    elif event.message:
        fields.update(message=event.message)
    print_json(**fields)


def await_end(control, utterance, patience=None):
    """Prints the utterance's events until it has been heard (0) or was cancelled or failed
    (raises Failure); gives up after `patience` seconds without news of it (None: never, as
    long as the connection lives: speech may last minutes between STARTED and FINISHED)."""
    last_news = time.monotonic()
    while patience is None or time.monotonic() - last_news < patience:
        for _, envelope in control.receive(0.1 if patience else 1.0):
            event = envelope.utterance_event
            if envelope.WhichOneof("message") != "utterance_event" or event.utterance != utterance:
                continue
            last_news = time.monotonic()
            print_event(event)
            if event.kind == pb.UtteranceEvent.FINISHED:
                return 0
            if event.kind in (pb.UtteranceEvent.CANCELLED, pb.UtteranceEvent.FAILED):
                raise ended_badly(event)
    raise Failure("no news of utterance %d for %.1f s" % (utterance, patience), 3)


def control_connection(args):
    control = Connection(args.host, args.port, args.timeout, "control")
    control.hello(pb.ROLE_CONTROL, args.name, args.token, args.timeout)
    return control


class CalibrateCommand:
    """Queues calibration clicks on a control connection and reports the clicks' utterance
    events, as JSON lines, until they have been heard (FINISHED) or were cancelled."""

    def __init__(self, args):
        self.args = args

    def run(self):
        return reported(self.calibrate)

    def calibrate(self):
        a = self.args
        with control_connection(a) as control:
            accepted = control.calibrate(1, a.clicks, a.interval_ms, a.interrupt, a.timeout)
            print_accepted(accepted)
            # The clicks themselves last about clicks x interval: news may be that far apart.
            return await_end(control, accepted.utterance, a.timeout + a.clicks * a.interval_ms / 1000)


# os.read() takes at most this much of standard input for one fragment: a chat tool writes a
# few bytes at a time, and bigger reads only happen after the server made us wait.
STDIN_READ_BYTES = 4096


def stdin_fragments(speech, control, fd):
    """Standard input as it arrives: each os.read() is one fragment (bytes, split anywhere, even
    inside a character), never waiting for a line or the end. The utterance's events are
    taken (printed) while the input keeps us waiting."""
    while True:
        ready = [control] if control.has_pending() else select.select([fd, control], [], [])[0]
        if control in ready:
            speech.handle(control.receive(0.0))
        if fd in ready:
            data = os.read(fd, STDIN_READ_BYTES)
            if not data:
                return
            yield data


class SayCommand:
    """Speaks TEXT, or with --stream standard input as it arrives (as one streamed utterance),
    on a control connection alone, and prints the utterance's events as JSON lines until it
    has been heard."""

    def __init__(self, args):
        self.args = args
        self.speech = {name: getattr(args, name) for name in ("ssml", "voice", "rate", "pitch", "volume", "interrupt")}

    def run(self):
        return reported(self.say)

    def say(self):
        with control_connection(self.args) as control:
            return self.stream(control) if self.args.stream else self.speak(control)

    def speak(self, control):
        if self.args.words:
            control.ask(pb.Request(subscribe=pb.Subscribe(words=True)), self.args.timeout)
        request = pb.Request(speak=pb.Speak(text=self.args.text, **{k: v for k, v in self.speech.items() if v is not None}))
        accepted = control.ask(request, self.args.timeout).speak
        print_accepted(accepted)
        return await_end(control, accepted.utterance)

    def stream(self, control):
        speech = av.StreamedSpeech(control, words=self.args.words, on_accepted=print_accepted, on_event=print_event,
                                   timeout=self.args.timeout, **self.speech)
        try:
            speech.run(stdin_fragments(speech, control, sys.stdin.fileno()), wait=False)
        except av.UtteranceEnded as e:
            raise ended_badly(e.event)
        print_json(event="closed", utterance=speech.utterance, received_bytes=speech.state.received_bytes,
                   retries=speech.retries)
        return 0 if speech.ending is not None else await_end(control, speech.utterance)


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
        prog="avspeech_cli.py",
        description="Python client for avspeechd: speaks a text and prints, as JSON lines, its timeline "
                    "and each phoneme when the display engine says it is heard.")
    parser.add_argument("--server", default="127.0.0.1:%d" % DEFAULT_PORT, metavar="HOST:PORT",
                        help="the server (default 127.0.0.1:%d)" % DEFAULT_PORT)
    parser.add_argument("--token", default=os.environ.get("AVSPEECH_TOKEN", ""),
                        help="access token (default $AVSPEECH_TOKEN)")
    parser.add_argument("--generated", metavar="DIR",
                        help="directory of the generated protocol code (default $AVSPEECH_PYTHON_GENERATED, "
                             "else ../../build/client/python/generated from this file)")
    parser.add_argument("--engine", metavar="FILE",
                        help="the display engine's library, for speak (default $%s, else the build tree's, else the "
                             "installed one)" % avspeech_engine.LIBRARY_VARIABLE)
    parser.add_argument("--name", default="avspeech_cli.py", help="client name sent in Hello")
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
    say = commands.add_parser("say", help="speak TEXT, or standard input as it arrives (--stream), and print the "
                                          "utterance's events until it has been heard")
    say.add_argument("text", nargs="?", default="", help="the text (not with --stream)")
    say.add_argument("--stream", action="store_true",
                     help="speak standard input as it arrives, as one utterance (some-chat-tool | ... say --stream)")
    say.add_argument("--voice", help="voice name or language (default: the server's)")
    say.add_argument("--rate", type=int, help="words per minute (80..449)")
    say.add_argument("--pitch", type=int, help="0..100")
    say.add_argument("--volume", type=int, help="0..200")
    say.add_argument("--ssml", action="store_true", help="the text is SSML")
    say.add_argument("--interrupt", action="store_true", help="stop what is playing first")
    say.add_argument("--words", action="store_true", help="also print an event for every word heard")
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
        av.load_protocol(args.generated)
    except ImportError as e:
        print("avspeech_cli: %s" % e, file=sys.stderr)
        return 2
    global pb, json_format
    pb = av.pb
    json_format = importlib.import_module("google.protobuf.json_format")
    signal.signal(signal.SIGTERM, _stop_on_sigterm)
    if args.command == "speak":
        try:
            avspeech_engine.load_library(args.engine)
        except EngineError as e:
            print("avspeech_cli: %s" % e, file=sys.stderr)
            return 2
        return SpeakCommand(args).run()
    if args.command == "calibrate":
        return CalibrateCommand(args).run()
    if args.command == "say":
        if bool(args.text) == args.stream:
            parser.error("say takes TEXT or --stream (standard input), one of the two")
        return SayCommand(args).run()
    return 2


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        sys.exit(130)
