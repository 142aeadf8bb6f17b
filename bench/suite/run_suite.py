#!/usr/bin/python3
"""The measurement suite: sync error, latency, synthesis throughput, rendering, many
displays and a picture of the speech. Writes report.md, figures.json and PNG plots into
--out. Started by bench/run-suite.sh, which installs and builds first.

It is a benchmark: it prints figures and compares them with the targets; a missed target
does not fail it. It exits non-zero only when a measurement could not be made."""
import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(SOURCE, "bench", "sync"))
sys.path.insert(0, os.path.join(SOURCE, "bench", "soak"))
sys.path.insert(0, os.path.join(SOURCE, "bench", "fleet"))
sys.path.insert(0, os.path.join(SOURCE, "bench", "stream"))
sys.path.insert(0, os.path.join(SOURCE, "client", "python"))

import acoustic_step  # noqa: E402
import any_voice_step  # noqa: E402
import docs_page  # noqa: E402
import machine  # noqa: E402
import plots  # noqa: E402
import report  # noqa: E402
import fleet_run  # noqa: E402
import life_step  # noqa: E402
import live_source  # noqa: E402
import soak_step  # noqa: E402
import stream_step  # noqa: E402
import sync_analysis  # noqa: E402
import sync_run  # noqa: E402

SMOKE_TEXT = "Hello there. Is this face in sync with the sound?"
PICTURE_SENTENCE = "Maybe five thin cats chose a huge bowl of cheese?"

# (name, kind, target p99 in ms, the session it runs in)
SYNC_DISPLAYS = [
    ("loopback", "loopback", 1.0, "main"),
    ("time-namespace", "namespace", 1.0, "main"),
    ("jitter-proxy", "proxy", 3.0, "main"),
    ("drift-150ppm", "loopback", 1.0, "drift"),
    ("browser-640x480", "browser", 1.0, "main"),
    ("browser-1920x1080", "browser-1080", 1.0, "main"),
    # (a session of its own: beside the other browsers, three chromiums on two cores slowed
    # each other's frames)
    ("browser-photo-1920x1080", "browser-photo-1080", 1.0, "photo"),
    # A live voice captured from a PulseAudio source (avspeechd --input-device), not speech
    ("live-loopback", "loopback", 1.0, "live"),
    ("live-browser-640x480", "browser", 1.0, "live"),
    # The same voice sent as a WAV file with its transcript (avspeech say --audio)
    ("file-loopback", "loopback", 1.0, "file"),
    ("file-browser-640x480", "browser", 1.0, "file"),
]
SYNC_TITLES = {
    "loopback": "loopback",
    "time-namespace": "monotonic clock offset by +1000 s (time namespace)",
    "jitter-proxy": "behind a proxy delaying each direction by 0-20 ms",
    "drift-150ppm": "loopback, the sink's clock drifting +150 ppm",
    "browser-640x480": "headless chromium, 640×480 (performance.now() to 5 µs, cross-origin isolated)",
    "browser-1920x1080": "headless chromium, 1920×1080",
    "browser-photo-1920x1080": "headless chromium, 1920×1080, the photo face (?face=photo)",
    "live-loopback": "loopback, a live voice captured from a PulseAudio source (--input-device)",
    "live-browser-640x480": "headless chromium, 640×480, the same live voice",
    "file-loopback": "loopback, the same voice as a WAV file with its transcript (say --audio)",
    "file-browser-640x480": "headless chromium, 640×480, the same WAV file",
}
# The voice of the live and file sessions: festival's (a synthesizer that is not the server's).
LIVE_TEXT = ("Good morning, and welcome. The doctor will see you in a few minutes. "
             "Please take a seat by the window, and help yourself to a cup of tea.")


def log(text):
    print(text, flush=True)


def run_json(command, json_path, step_log):
    """Runs a benchmark program that writes --json; its own output goes to step_log."""
    with open(step_log, "w") as out:
        done = subprocess.run(command + ["--json", json_path], stdout=out, stderr=subprocess.STDOUT)
    if done.returncode != 0:
        raise RuntimeError("%s exited with %d (see %s)" % (os.path.basename(command[0]), done.returncode, step_log))
    with open(json_path) as f:
        return json.load(f)


def step_sync(args, binaries, out):
    text = SMOKE_TEXT if args.smoke else open(os.path.join(SOURCE, "bench", "sync", "sync-text.txt")).read().strip()
    namespaces = sync_run.time_namespaces_work()
    # The browser displays need the WebAssembly face, which a build without emscripten (or
    # with -DAVSPEECH_WEB_FACE=OFF) does not have.
    face_built = os.path.exists(os.path.join(args.build_dir, "web", "avspeech_face.wasm"))
    if not face_built:
        log("sync: no browser displays: %s/web/avspeech_face.wasm was not built" % args.build_dir)
    figures = {"displays": {}, "sessions": {}, "time_namespaces": namespaces, "browser_face_built": face_built}
    for session_name, drift in (("main", 0.0), ("drift", 150.0), ("photo", 0.0), ("live", 0.0), ("file", 0.0)):
        wanted = [(n, k) for n, k, _, s in SYNC_DISPLAYS
                  if s == session_name and (k != "namespace" or namespaces) and (not k.startswith("browser") or face_built)]
        if not wanted:  # (the photo session without the WebAssembly face)
            continue
        if session_name in ("live", "file") and args.smoke:  # (CI's smoke run: festival and PulseAudio, 30 s more)
            continue
        directory = os.path.join(out, "sync", session_name)
        log("sync: session '%s' (%s)" % (session_name, ", ".join(n for n, _ in wanted)))
        # (festival's voice beside the session's directory, which the session empties first)
        live, extra = None, {}
        if session_name == "live":
            live = live_source.LiveSource(directory + "-voice", LIVE_TEXT)
            extra = dict(speaker=live.speaker(tail_s=2.5), server_args=["--input-device", "pulse"],
                         server_env=live.server_env())
        elif session_name == "file":
            extra = dict(speaker=live_source.file_speaker(live_source.festival_wav(directory + "-voice", LIVE_TEXT),
                                                          LIVE_TEXT))
        try:
            figures["sessions"][session_name] = sync_run.run_session(
                binaries, directory, wanted, text, drift_ppm=drift, settle_s=2.0 if args.smoke else 3.0, log=log,
                **extra)
        finally:
            if live:
                live.close()
        truth = sync_analysis.Truth(os.path.join(directory, "truth.jsonl"))
        timelines = sync_analysis.Timelines(os.path.join(directory, "timelines.jsonl"))
        for entry in figures["sessions"][session_name]["displays"]:
            name = entry["name"]
            target = next(t for n, _, t, _ in SYNC_DISPLAYS if n == name)
            series = os.path.join(out, "sync-error-%s.dat" % name)
            result = sync_analysis.analyse_display(os.path.join(directory, "frames-%s.jsonl" % name),
                                                   entry["local_minus_true_ns"], truth, timelines, target, series)
            result.update({"title": SYNC_TITLES[name], "series": series})
            if "browser_info" in entry:
                with open(entry["browser_info"]) as f:
                    info = json.load(f)
                times = info["frame_times_ms"]
                result["browser"] = {"canvas": info["canvas"], "cross_origin_isolated": info["cross_origin_isolated"],
                                     "frames": len(times), "frame_p50_ms": sync_analysis.percentile(times, 50),
                                     "frame_p99_ms": sync_analysis.percentile(times, 99),
                                     "page_errors": info["page_errors"]}
                log("  %-15s WebAssembly pose + paint per frame at %dx%d: p50 %.2f  p99 %.2f ms (%d frames)"
                    % (name, info["canvas"][0], info["canvas"][1], result["browser"]["frame_p50_ms"],
                       result["browser"]["frame_p99_ms"], len(times)))
            figures["displays"][name] = result
            log("  %-15s %5d frames  |error| p50 %.3f  p99 %.3f  max %.3f ms  viseme equal %.1f %%  over %g ms: %d"
                % (name, result["frames_playing"], result["p50_ms"], result["p99_ms"], result["max_ms"],
                   100 * result["viseme_equal_share"], target, result["frames_over_target"]))
    if not namespaces:
        log("  time namespaces are not available here (unshare -T failed): that display was not run")
    shown = [(SYNC_TITLES[n], d["series"], d["target_ms"]) for n, d in figures["displays"].items()]
    figures["plot_over_time"] = os.path.join(out, "sync-error-over-time.png")
    figures["plot_histogram"] = os.path.join(out, "sync-error-histogram.png")
    plots.sync_error_over_time(figures["plot_over_time"], shown)
    plots.sync_error_histogram(figures["plot_histogram"], shown)
    return figures


def step_engine(args, binaries, out):
    log("latency and throughput: avspeech_bench")
    command = [os.path.join(args.build_dir, "bench", "engine", "avspeech_bench")]
    if args.smoke:
        command += ["--rtf-processes", "1", "--rtf-calls", "1", "--requests", "5", "--warmup-requests", "1",
                    "--long-words", "500", "--cli-runs", "2"]
    return run_json(command, os.path.join(out, "engine.json"), os.path.join(out, "engine.log"))


def step_render(args, binaries, out):
    log("rendering: avspeech_render_bench")
    command = [os.path.join(args.build_dir, "bench", "render", "avspeech_render_bench"), "--data-dir", binaries.data_dir]
    if args.smoke:
        command += ["--frames", "20"]
    return run_json(command, os.path.join(out, "render.json"), os.path.join(out, "render.log"))


def step_many(args, binaries, out):
    log("many displays: avspeech_many_displays")
    command = [os.path.join(args.build_dir, "bench", "many_displays", "avspeech_many_displays"), "--daemon",
               binaries.daemon, "--websocket-displays", str(min(args.websocket_displays, 5) if args.smoke
                                                            else args.websocket_displays)]
    if args.smoke:
        command += ["--displays", "20", "--utterances", "1"]
    return run_json(command, os.path.join(out, "many-displays.json"), os.path.join(out, "many-displays.log"))


def _write_spans(path, spans, rate):
    with open(path, "w") as f:
        for label, start, duration in spans:
            f.write("%.5f\t%.5f\t%s\n" % (start / rate, (start + duration) / rate, label or "_"))


def step_picture(args, binaries, out):
    log("picture of the speech: \"%s\"" % PICTURE_SENTENCE)
    directory = os.path.join(out, "picture")
    os.makedirs(directory, exist_ok=True)
    wav, timeline, poses = (os.path.join(directory, n) for n in ("speech.wav", "timeline.json", "poses.tsv"))
    subprocess.run([binaries.cli, "render", PICTURE_SENTENCE, "--wav", wav, "--timeline", timeline, "--poses", poses,
                    "--fps", "200", "--data-dir", binaries.data_dir], check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    waveform = os.path.join(directory, "speech.dat")
    subprocess.run(["sox", wav, waveform], check=True)
    with open(timeline) as f:
        chunk = json.load(f)
    rate = chunk["sample_rate"]
    _write_spans(os.path.join(directory, "phonemes.tsv"),
                 [(p.get("ipa", ""), int(p.get("start", 0)), int(p.get("duration", 0))) for p in chunk.get("phonemes", [])],
                 rate)
    _write_spans(os.path.join(directory, "visemes.tsv"),
                 [(v.get("viseme", "sil"), int(v.get("start", 0)), int(v.get("duration", 0)))
                  for v in chunk.get("visemes", [])], rate)
    png = os.path.join(out, "speech-picture.png")
    plots.speech_picture(png, waveform, os.path.join(directory, "phonemes.tsv"), os.path.join(directory, "visemes.tsv"),
                         poses, "\"%s\": sound, timeline and mouth on one time axis" % PICTURE_SENTENCE)
    return {"sentence": PICTURE_SENTENCE, "png": png, "seconds": int(chunk.get("end", 0)) / rate}


def step_fleet(args, binaries, out):
    kiosks, rounds = (5, 1) if args.smoke else (100, 5)
    log("fleet: %d avspeechd kiosks on one Mosquitto broker, %d rounds" % (kiosks, rounds))
    figures = fleet_run.run(binaries.daemon, os.path.join(out, "fleet"), kiosks=kiosks, rounds=rounds, log=log)
    figures["plot"] = os.path.join(out, "fleet-start-offsets.png")
    plots.start_offsets_histogram(figures["plot"], figures["start_at"]["offsets_file"],
                                  "%d kiosks, %d startAt commands: STARTED time − the time asked for" % (kiosks, rounds))
    return figures


STEPS = [("sync", step_sync), ("engine", step_engine), ("render", step_render), ("many_displays", step_many),
         ("fleet", step_fleet), ("picture", step_picture), ("acoustic", lambda a, b, o: acoustic_step.run(a, b, o, SOURCE, log)),
         ("stream", lambda a, b, o: stream_step.run(a, b, o, SOURCE, log)),
         ("life", lambda a, b, o: life_step.run(a, b, o, SOURCE, log)),
         ("any_voice", lambda a, b, o: any_voice_step.run(a, b, o, SOURCE, log))]
# Run only when --only names them (an hour by default).
ON_DEMAND = [("soak", lambda args, binaries, out: soak_step.run(args, binaries, out, log))]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--build-dir", default=os.path.join(SOURCE, "build"))
    parser.add_argument("--out", default=os.path.join(SOURCE, "out", "bench-report"))
    parser.add_argument("--smoke", action="store_true", help="a few seconds per step: checks the suite works")
    parser.add_argument("--only", action="append", choices=[n for n, _ in STEPS + ON_DEMAND],
                        help="run only these steps (soak runs only when named)")
    parser.add_argument("--websocket-displays", type=int, default=100,
                        help="many_displays: WebSocket displays beside the TCP ones (0: none; smoke: at most 5)")
    parser.add_argument("--soak-minutes", type=float, default=60, help="soak: how long (smoke: 0.5)")
    parser.add_argument("--soak-displays", type=int, default=200, help="soak: displays connected throughout")
    parser.add_argument("--no-docs", action="store_true",
                        help="leave docs/benchmarks.md alone (a run that is not --smoke rewrites it otherwise)")
    parser.add_argument("--docs-note", default="", help="a note beside these steps on docs/benchmarks.md")
    args = parser.parse_args()
    args.build_dir = os.path.abspath(args.build_dir)
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    binaries = sync_run.Binaries(args.build_dir, SOURCE)
    figures = {"machine": machine.describe(), "smoke": args.smoke, "steps": {}, "errors": {}, "seconds": {},
               "step_started": {}, "step_load": {}, "step_idle": {}}
    log("avspeech measurement suite%s, %s, %s CPUs (%s), load %s" % (
        " (smoke run)" if args.smoke else "", figures["machine"]["date"], figures["machine"]["nproc"],
        figures["machine"]["cpu_model"], figures["machine"]["load_average_start"]))
    for name, step in STEPS + ON_DEMAND:
        if (args.only or name in dict(ON_DEMAND)) and name not in (args.only or []):
            continue
        figures["step_idle"][name] = machine.idle_share()
        started = time.monotonic()
        figures["step_started"][name] = machine.now()
        load_before = machine.load_average()
        try:
            figures["steps"][name] = step(args, binaries, out)
        except Exception as e:  # a failed step is reported, and the others still run
            figures["errors"][name] = str(e)
            log("  %s FAILED: %s" % (name, e))
        figures["seconds"][name] = round(time.monotonic() - started, 1)
        figures["step_load"][name] = [load_before, machine.load_average()]
    figures["machine"]["load_average_end"] = machine.load_average()
    with open(os.path.join(out, "figures.json"), "w") as f:
        json.dump(figures, f, indent=1, default=str)
    report_path = os.path.join(out, "report.md")
    with open(report_path, "w") as f:
        f.write(report.markdown(figures, out))
    log("report: %s" % report_path)
    if not args.smoke and not args.no_docs and figures["steps"]:
        docs_page.update(figures, SOURCE, args.docs_note)
        log("docs: %s (the steps measured here), %s" % (docs_page.PAGE, docs_page.STORE))
    log(report.summary(figures))
    return 1 if figures["errors"] else 0


if __name__ == "__main__":
    sys.exit(main())
