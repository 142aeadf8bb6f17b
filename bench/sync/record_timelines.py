#!/usr/bin/python3
"""Connects to avspeechd as a display and writes every timeline chunk it receives, as one
JSON line per chunk: {"utterance", "sample_rate", "begin", "end", "final",
"visemes": [[name, start, duration], ...]}. The sync analysis takes the viseme at the true
audio position from this record: the server's own timeline, received on a connection of
its own.

  record_timelines.py --server 127.0.0.1:5710 --out timelines.jsonl [--generated DIR]
Runs until SIGTERM (or the server closes)."""
import argparse
import json
import os
import signal
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "client", "python"))
import avspeech_client as av  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--server", required=True)
    parser.add_argument("--out", required=True)
    parser.add_argument("--generated", default=None)
    args = parser.parse_args()
    av.load_protocol(args.generated)
    host, port = args.server.rsplit(":", 1)
    stopping = []
    signal.signal(signal.SIGTERM, lambda *_: stopping.append(True))
    names = {v.number: v.name for v in av.tl.Viseme.DESCRIPTOR.values}
    with av.Connection(host, int(port), name="timeline recorder") as connection, open(args.out, "w") as out:
        connection.hello(av.pb.ROLE_DISPLAY, "bench timeline recorder")
        while not stopping:
            try:
                messages = connection.receive(timeout=0.2)
            except av.ProtocolError:
                break
            for _, envelope in messages:
                if envelope.WhichOneof("message") != "timeline":
                    continue
                chunk = envelope.timeline
                out.write(json.dumps({
                    "utterance": chunk.utterance, "sample_rate": chunk.sample_rate,
                    "begin": chunk.begin, "end": chunk.end, "final": chunk.final,
                    "visemes": [[names[v.viseme], v.start, v.duration] for v in chunk.visemes],
                }) + "\n")
                out.flush()


if __name__ == "__main__":
    main()
