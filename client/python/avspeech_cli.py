#!/usr/bin/python3
"""The command line of the avspeech Python client (the library is avspeech_client.py).

  /usr/bin/python3 avspeech_cli.py --server 127.0.0.1:5710 speak "Hello there."

opens a display connection (timeline, anchors, clock) and a control connection (sends
Speak), and prints JSON lines: each timeline chunk as it arrives and each phoneme at the
moment this client's own clock estimate says it is being heard. Exit status: 0 when the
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
import json
import os
import select
import signal
import sys
import time

import avspeech_client as av
from avspeech_client import DEFAULT_PORT, AnchorTracker, Connection, DisplayModel, ProtocolError, ServerError

# The generated protocol module (avspeech.v1.protocol_pb2), once main() has loaded it.
pb = None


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
    """Speaks one text and reports what is heard, as JSON lines on stdout."""

    def __init__(self, args):
        self.args = args
        self.host, self.port = args.host, args.port
        self.model = DisplayModel()  # the display's rules: clock, anchors, timelines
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
        self.model.on_connected()
        sample_rate = self.display.welcome.sample_rate
        self.sync_clock()
        print_json(event="connected", server=self.display.welcome.server_name, sample_rate=sample_rate,
                   offset_ms=ms(self.model.clock.offset_ns()), rtt_ms=ms(self.model.clock.round_trip_ns()),
                   exchanges=self.model.clock.count)
        self.control = Connection(self.host, self.port, self.args.timeout, "control")
        self.control.hello(pb.ROLE_CONTROL, self.args.name + " (control)", self.args.token, self.args.timeout)
        self.send_speak()
        return self.loop()

    def sync_clock(self):
        """The burst of exchanges, before anything is spoken."""
        deadline = time.monotonic() + self.args.timeout
        while self.model.clock.count < self.model.clock.burst:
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
            anchor = self.model.anchors.at(self.model.clock.server_now())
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
                timeline = self.model.timelines.get(self.utterance)
                print_json(event="finished", utterance=self.utterance,
                           duration_ms=round(timeline.ms(timeline.end), 3) if timeline else 0,
                           phonemes=self.next_phoneme, offset_ms=ms(self.model.clock.offset_ns()),
                           rtt_ms=ms(self.model.clock.round_trip_ns()), exchanges=self.model.clock.count)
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
        due = self.clock_replied + self.model.clock.next_interval_ns() - time.monotonic_ns()
        return max(0.0, due / 1e9)

    def maybe_send_clock_request(self):
        now = time.monotonic_ns()
        if self.clock_sent is not None and now - self.clock_sent < 2_000_000_000:
            return  # one outstanding at a time; a reply lost for 2 s is given up
        if now < self.clock_replied + self.model.clock.next_interval_ns():
            return
        e = pb.Envelope()
        self.clock_sent = time.monotonic_ns()
        e.clock_request.client_send_ns = self.clock_sent
        self.display.send(e)

    def wait_seconds(self):
        """How long the loop may sleep: until the next phoneme of ours is due, the next
        anchor takes effect, or 50 ms, whichever is first."""
        now_server = self.model.clock.server_now()
        wake = now_server + 50_000_000
        timeline = self.model.timelines.get(self.utterance)
        anchor = self.model.anchors.at(now_server)
        if timeline and anchor and anchor.utterance == self.utterance and self.next_phoneme < len(timeline.phonemes):
            due = AnchorTracker.time_of(anchor, timeline.phonemes[self.next_phoneme].start)
            if due is not None:
                wake = min(wake, due)
        upcoming = self.model.anchors.next_after(now_server)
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
            self.model.clock.add(r.client_send_ns, r.server_receive_ns, r.server_send_ns, received_ns)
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
        if self.model.add_timeline(chunk) not in (av.STARTED, av.EXTENDED):
            return  # a repeat, a gap or a misfit: nothing new
        timeline = self.model.timelines[chunk.utterance]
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
        self.model.anchors.add(anchor)
        self.last_progress = time.monotonic()  # the server is playing (maybe others' speech first)
        if self.utterance is not None and anchor.utterance == self.utterance:
            self.report_anchor(anchor)

    def report_anchor(self, anchor):
        """Prints one of our anchors. Anchors come on the display connection and may beat the
        Result that names our utterance; those are reported when the Result arrives."""
        print_json(event="anchor", utterance=anchor.utterance, reason=pb.AnchorReason.Name(anchor.reason),
                   state=pb.PlaybackState.Name(anchor.state), position=anchor.position,
                   server_time_ns=anchor.server_time_ns, rate_mhz=anchor.rate_millihertz,
                   ahead_ms=ms(anchor.server_time_ns - self.model.clock.server_now()))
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
        for anchor in self.model.anchors.all():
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
        """Prints every phoneme of ours that the audio clock has reached by now (server time
        from our own clock estimate). True once the utterance has been heard to its end."""
        now_server = self.model.clock.server_now()
        anchor = self.model.anchors.at(now_server)
        timeline = self.model.timelines.get(self.utterance)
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
                           server_time_ns=now_server, offset_ms=ms(self.model.clock.offset_ns()),
                           rtt_ms=ms(self.model.clock.round_trip_ns()), anchor=pb.AnchorReason.Name(anchor.reason))
                self.next_phoneme += 1
        if self.ended_at is not None and now_server >= self.ended_at:
            return True  # its last sample has been heard
        # FINISHED without an 'ended' anchor (nothing was heard, or the display missed it):
        # give the anchor a moment to arrive, then finish.
        if self.finished_event is not None and self.ended_at is None:
            return time.monotonic_ns() - self.finished_event > 1_000_000_000
        return False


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
                    "and each phoneme when this client's clock says it is heard.")
    parser.add_argument("--server", default="127.0.0.1:%d" % DEFAULT_PORT, metavar="HOST:PORT",
                        help="the server (default 127.0.0.1:%d)" % DEFAULT_PORT)
    parser.add_argument("--token", default=os.environ.get("AVSPEECH_TOKEN", ""),
                        help="access token (default $AVSPEECH_TOKEN)")
    parser.add_argument("--generated", metavar="DIR",
                        help="directory of the generated protocol code (default $AVSPEECH_PYTHON_GENERATED, "
                             "else ../../build/client/python/generated from this file)")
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
    global pb
    pb = av.pb
    signal.signal(signal.SIGTERM, _stop_on_sigterm)
    if args.command == "speak":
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
