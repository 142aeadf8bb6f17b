"""Part 1 of the stream step: how soon a streamed answer's first sentence is heard.

Each run opens a stream on an idle avspeechd (virtual sink) and feeds it an answer as a chat
model would (token_feeder.py), with no stall before the first sentence is whole (a stall
there would let the server speak a clause first: a different measurement). Latency = the
first sample at the DAC (STARTED's server_time_ns) - the moment the fragment that completed
the first sentence was written. Which fragment completed it: the server (piece_cutter.cpp)
takes ". ! ?" as a sentence end as soon as it arrives, when nothing follows it yet or a
space does; so it is the fragment holding the terminator. The fragment holding the
character after it is timed too, for a server that would wait for it; the two differ when
the terminator ends its fragment.

Baseline, in the same server, alternating with the streams: the first sentence alone as a
plain Speak, from the request written to STARTED. Each utterance is stopped once STARTED
has arrived (its first sentence is all that is measured), and the next run starts after
its CANCELLED."""
import re

import avspeech_client as av
import stream_server
import token_feeder

SENTENCE_END = re.compile(r"[.!?\u2026](?=\s|$)")


def first_sentence(text):
    """(the first sentence, the byte offset of its terminator in the UTF-8 text)."""
    end = SENTENCE_END.search(text).end()
    return text[:end], len(text[:end].encode("utf-8")) - 1


def fragment_holding(fragments, byte):
    return next(i for i, f in enumerate(fragments) if f.end > byte)


class Ids:
    def __init__(self):
        self.value = 0

    def take(self, count=1):
        self.value += count
        return self.value


def _stop(connection, ids, utterance):
    stream_server.request(connection, ids.take(), lambda r: r.stop.SetInParent())
    stream_server.wait_event(connection, utterance, ("CANCELLED", "FINISHED", "FAILED"))


def stream_run(connection, ids, text, rng):
    sentence, terminator = first_sentence(text)
    shape = token_feeder.Shape(stalls_after_byte=terminator + 2)
    fragments, rate = token_feeder.schedule(text, rng, shape)
    feeder = token_feeder.StreamFeeder(connection, fragments, request_base=ids.take(100_000))
    holding = fragment_holding(fragments, terminator)
    after = fragment_holding(fragments, terminator + 1)
    feeder.start()
    # Fed on until the character after the terminator has been sent too (it may come after STARTED).
    heard = lambda: "STARTED" in feeder.events and feeder.sent_ns[after] is not None
    if not token_feeder.run_feeders([feeder], heard, 30):
        raise RuntimeError("a stream was not heard within 30 s")
    if feeder.error:
        raise RuntimeError("the feeder failed: %s" % feeder.error)
    if "STARTED" not in feeder.events:
        raise RuntimeError("stream %s ended without STARTED: %s" % (feeder.utterance, feeder.events))
    started = feeder.events["STARTED"]
    _stop(connection, ids, feeder.utterance)
    return {"sentence": sentence, "tokens_per_s": rate, "fragments_before": holding + 1,
            "terminator_ms": (started - feeder.sent_ns[holding]) / 1e6,
            "after_terminator_ms": (started - feeder.sent_ns[after]) / 1e6,
            "same_fragment": holding == after, "feed_s": (feeder.sent_ns[holding] - feeder.opened_ns) / 1e9}


def speak_run(connection, ids, sentence):
    request_id = ids.take()
    sent = stream_server.request(connection, request_id, lambda r: setattr(r.speak, "text", sentence))
    utterance = stream_server.wait_result(connection, request_id).speak.utterance
    _, started = stream_server.wait_event(connection, utterance, ("STARTED",))
    _stop(connection, ids, utterance)
    return (started - sent) / 1e6


def run(server, answers, runs, seed, log):
    connection = server.connect("bench stream latency")
    ids = Ids()
    with connection:
        speak_run(connection, ids, "Warming up.")  # eSpeak NG's first call in a process is its own
        results = []
        for i in range(runs):
            text = answers[i % len(answers)]
            run = stream_run(connection, ids, text, token_feeder.rng_for(seed, i))
            run["speak_ms"] = speak_run(connection, ids, run["sentence"])
            results.append(run)
    return results
