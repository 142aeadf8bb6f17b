#!/usr/bin/python3
"""The browser displays' WebAssembly time per frame (pose and paint), alone: one session of
the sync step (bench/sync/sync_run.py) with only its two browser displays (headless chromium
at 640x480 and 1920x1080, bench/web/browser_display.mjs), speaking the sync text, then the
p50 and p99 of what the page measured around each avs_frame() call, over all frames and over
the frames while speech played. The suite's sync step runs the same displays beside four
native ones; this runs them without that load, for before/after comparisons of the painter.

  bench/web/frame_times.py --build-dir build [--out DIR] [--sizes browser,browser-1080] [--text-file F]
"""
import argparse
import json
import os
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(SOURCE, "bench", "sync"))

import sync_analysis  # noqa: E402
import sync_run  # noqa: E402


def load_average():
    with open("/proc/loadavg") as f:
        return " ".join(f.read().split()[:3])


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--build-dir", default=os.path.join(SOURCE, "build"))
    parser.add_argument("--out", default=None, help="the session's directory (default: a temporary one)")
    parser.add_argument("--sizes", default=",".join(sync_run.BROWSER_SIZES),
                        help="browser display kinds, of " + ", ".join(sync_run.BROWSER_SIZES))
    parser.add_argument("--text-file", default=os.path.join(SOURCE, "bench", "sync", "sync-text.txt"))
    args = parser.parse_args()
    out = args.out or tempfile.mkdtemp(prefix="avspeech-frame-times.")
    binaries = sync_run.Binaries(args.build_dir, SOURCE)
    text = open(args.text_file).read().strip()
    kinds = args.sizes.split(",")
    print("load before: %s" % load_average(), flush=True)
    session = sync_run.run_session(binaries, out, [(kind, kind) for kind in kinds], text)
    print("load after:  %s" % load_average())
    for entry in session["displays"]:
        with open(entry["browser_info"]) as f:
            info = json.load(f)
        times = info["frame_times_ms"]
        with open(os.path.join(out, "frames-%s.jsonl" % entry["name"])) as f:
            states = [json.loads(line)["state"] for line in f if line.strip()]
        playing = [t for t, s in zip(times, states) if s == "playing"]
        print("%dx%d: pose + paint per frame p50 %.2f ms, p99 %.2f ms (%d frames); while playing p50 %.2f ms, "
              "p99 %.2f ms (%d frames)%s"
              % (info["canvas"][0], info["canvas"][1], sync_analysis.percentile(times, 50),
                 sync_analysis.percentile(times, 99), len(times), sync_analysis.percentile(playing, 50),
                 sync_analysis.percentile(playing, 99), len(playing),
                 "; page errors: %s" % info["page_errors"] if info["page_errors"] else ""))
    print("session files: %s" % out)


if __name__ == "__main__":
    main()
