"""The spread of the jitter-proxy sync figure: one session with N displays, each behind its
own 0-20 ms jitter proxy (seeds 101 + i), speaking the sync step's text; prints each display's
|error| p50, p99 and max and its signed mean. The suite's `sync` step runs one such display,
whose p99 moves by several tenths of a millisecond from run to run; N of them in one run
show how far, and an A/B of a change to the clock exchange needs them.

  python3 bench/sync/proxy_spread.py [--build-dir build] [--displays 4] [--out DIR]
"""
import argparse
import os
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
import sync_analysis  # noqa: E402
import sync_run  # noqa: E402

TARGET_MS = 3.0  # the suite's target for the jitter-proxy display


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build-dir", default=os.path.join(SOURCE, "build"))
    parser.add_argument("--displays", type=int, default=4)
    parser.add_argument("--out", help="the session's files (default: a new temporary folder)")
    args = parser.parse_args()
    out = args.out or tempfile.mkdtemp(prefix="avspeech-proxy-spread-")
    text = open(os.path.join(HERE, "sync-text.txt")).read().strip()
    binaries = sync_run.Binaries(args.build_dir, SOURCE)
    displays = [("proxy-%d" % i, "proxy") for i in range(args.displays)]
    session = sync_run.run_session(binaries, out, displays, text)
    truth = sync_analysis.Truth(os.path.join(out, "truth.jsonl"))
    timelines = sync_analysis.Timelines(os.path.join(out, "timelines.jsonl"))
    for entry in session["displays"]:
        name = entry["name"]
        r = sync_analysis.analyse_display(os.path.join(out, "frames-%s.jsonl" % name), entry["local_minus_true_ns"],
                                          truth, timelines, TARGET_MS, os.path.join(out, "sync-error-%s.dat" % name))
        print("%-8s %5d frames  |error| p50 %.3f  p99 %.3f  max %.3f ms  signed mean %+.3f ms"
              % (name, r["frames_playing"], r["p50_ms"], r["p99_ms"], r["max_ms"], r["mean_signed_ms"]))
    print("files: %s" % out)


if __name__ == "__main__":
    main()
