"""The suite's stream step: streamed speech (issue 13), text arriving as a chat model sends
it (token_feeder.py), in five parts:

  latency  first sentence complete -> its first sample at the DAC, against a plain Speak of
           the same sentence (stream_latency.py), over a real avspeechd;
  gaps     the silence at each punctuation boundary of a streamed text against the same
           text in one call, measured on the samples (avspeech_stream_gaps, at the engine);
  sync     the sync step's measurement (headless displays against the virtual DAC's truth)
           with the utterance coming from a stream, stalls included;
  load     avspeechd's CPU and memory with 20 streams queued behind each other
           (stream_load.py);
  rates    stalls (silence at the DAC beyond the same text's pause in one call), inside a
           phrase and at a phrase boundary apart, and first sound over token rates from 2
           to 60 a second, the shipped rules against the start rule alone (no phrase rule),
           at the engine (avspeech_stream_gaps --stalls).

Its rows for the targets table, its report section and its plot are in stream_report.py."""
import json
import os
import subprocess

import avspeech_client as av
import plots
import stream_latency
import stream_load
import stream_report
import stream_server
import sync_analysis
import sync_run
import token_feeder

SYNC_DISPLAYS = [("stream-loopback", "loopback", 1.0), ("stream-jitter-proxy", "proxy", 3.0)]
SYNC_TITLES = {"stream-loopback": "streamed, loopback",
               "stream-jitter-proxy": "streamed, behind a proxy delaying each direction by 0-20 ms"}
SEED = 13
RATE_ANSWERS = 6  # per rate and policy: about two minutes of speech


def _answers(source):
    with open(os.path.join(source, "bench", "stream", "answers.txt"), encoding="utf-8") as f:
        return [line.strip() for line in f if line.strip() and not line.startswith("#")]


def _summary(values):
    values = [v for v in values if v is not None]
    pct = lambda p: sync_analysis.percentile(values, p)
    return {"n": len(values), "p50": pct(50), "p90": pct(90), "p99": pct(99),
            "min": min(values) if values else float("nan"), "max": max(values) if values else float("nan")}


# --- part 1 -------------------------------------------------------------------------------

def _latency(binaries, out, answers, runs, log):
    log("stream: latency, %d streams and as many plain Speaks of their first sentence" % runs)
    with stream_server.Server(binaries, os.path.join(out, "stream"), "latency", latency_ms=20) as server:
        results = stream_latency.run(server, answers, runs, SEED, log)
    spoke_clause_first = [r for r in results if r["terminator_ms"] < 0]
    kept = [r for r in results if r["terminator_ms"] >= 0]
    figures = {
        "runs": len(results), "sink_latency_ms": 20, "spoke_clause_first": len(spoke_clause_first),
        "stream_ms": _summary([r["terminator_ms"] for r in kept]),
        "after_terminator_ms": _summary([r["after_terminator_ms"] for r in kept]),
        "speak_ms": _summary([r["speak_ms"] for r in kept]),
        "difference_ms": _summary([r["terminator_ms"] - r["speak_ms"] for r in kept]),
        "same_fragment_share": sum(1 for r in kept if r["same_fragment"]) / len(kept) if kept else float("nan"),
        "tokens_per_s": _summary([r["tokens_per_s"] for r in results]),
        "feed_s": _summary([r["feed_s"] for r in results]),
    }
    series = os.path.join(out, "stream", "latency.dat")
    with open(series, "w") as f:
        f.write("# stream_ms (terminator fragment)\tafter_terminator_ms\tspeak_ms\n")
        for r in kept:
            f.write("%.3f\t%s\t%.3f\n" % (r["terminator_ms"], "%.3f" % r["after_terminator_ms"]
                                          if r["after_terminator_ms"] is not None else "NaN", r["speak_ms"]))
    figures["series"] = series
    log("  stream: first sentence heard p50 %.1f  p99 %.1f ms after its terminator was sent; plain Speak p50 %.1f  "
        "p99 %.1f ms; difference p50 %+.1f ms" % (figures["stream_ms"]["p50"], figures["stream_ms"]["p99"],
                                                   figures["speak_ms"]["p50"], figures["speak_ms"]["p99"],
                                                   figures["difference_ms"]["p50"]))
    return figures


# --- part 2 -------------------------------------------------------------------------------

def _write_schedule(path, fragments):
    with open(path, "w") as f:
        f.write("# at_s\tfragment (UTF-8, hex)\n")
        for fragment in fragments:
            f.write("%.4f\t%s\n" % (fragment.at_s, fragment.data.hex()))


def _write_case(directory, label, text, shape, index):
    fragments, _ = token_feeder.schedule(text, token_feeder.rng_for(SEED + 3, index), shape)
    text_path, schedule_path = (os.path.join(directory, "%s.%s" % (label, e)) for e in ("txt", "schedule"))
    with open(text_path, "wb") as f:
        f.write(text.encode("utf-8"))
    _write_schedule(schedule_path, fragments)
    stalls = sum(1 for a, b in zip(fragments, fragments[1:]) if b.at_s - a.at_s >= shape.stall_s[0])
    return ["--case", label, text_path, schedule_path], stalls


def _is_sentence_end(punctuation):
    return punctuation[-1] in ".!?\u2026"


def _gap_figures(rows):
    """Pauses in the samples (a: one call before the stream, b: after it), and apart from
    them the DAC's waits for samples (the text stalled while the sound ran out)."""
    waits = [r["waited"] for r in rows if r["waited"] > 0]
    return {"n": len(rows), "one_call_ms": _summary([r["one_a"] for r in rows]),
            "stream_minus_a_ms": _summary([r["stream"] - r["one_a"] for r in rows]),
            "abs_stream_minus_a_ms": _summary([abs(r["stream"] - r["one_a"]) for r in rows]),
            "abs_stream_minus_b_ms": _summary([abs(r["stream"] - r["one_b"]) for r in rows]),
            "abs_b_minus_a_ms": _summary([abs(r["one_b"] - r["one_a"]) for r in rows]),
            "boundaries_waited": len(waits), "waited_max_ms": max(waits) if waits else 0.0}


def _gaps(build_dir, out, answers, smoke, log):
    directory = os.path.join(out, "stream", "gaps")
    os.makedirs(directory, exist_ok=True)
    scenarios = {"fast": token_feeder.Shape(stall_every_tokens=0), "stalls": token_feeder.Shape(stall_every_tokens=25)}
    texts = [". ".join(answers[0].split(". ")[:2]) + "."] if smoke else answers
    command = [os.path.join(build_dir, "bench", "stream", "avspeech_stream_gaps")]
    stalls = {}
    for name, shape in scenarios.items():
        stalls[name] = 0
        for i, text in enumerate(texts):
            arguments, n = _write_case(directory, "%s-%d" % (name, i + 1), text, shape, i)
            command += arguments
            stalls[name] += n
    log("stream: gaps at the engine, %d answers fed fast and %d with stalls (%d stalls of 0.5-3 s)" % (
        len(texts), len(texts), stalls["stalls"]))
    tsv, json_path = os.path.join(directory, "gaps.tsv"), os.path.join(directory, "gaps.json")
    with open(os.path.join(directory, "gaps.log"), "w") as step_log:
        done = subprocess.run(command + ["--tsv", tsv, "--json", json_path], stdout=step_log,
                              stderr=subprocess.STDOUT)
    if done.returncode != 0:
        raise RuntimeError("avspeech_stream_gaps exited with %d (see %s)" % (done.returncode, step_log.name))
    with open(json_path) as f:
        figures = json.load(f)
    rows = []
    with open(tsv) as f:
        for line in f:
            if line.startswith("#"):
                continue
            label, word, punctuation, a, s, waited, b = line.rstrip("\n").split("\t")
            rows.append({"scenario": label.split("-")[0], "case": label, "punctuation": punctuation,
                         "one_a": float(a), "stream": float(s), "waited": float(waited), "one_b": float(b)})
    figures["stalls"] = stalls
    figures["scenarios"] = {}
    for name in scenarios:
        mine = [r for r in rows if r["scenario"] == name]
        kinds = {"sentence": [r for r in mine if _is_sentence_end(r["punctuation"])],
                 "clause": [r for r in mine if not _is_sentence_end(r["punctuation"])]}
        figures["scenarios"][name] = {kind: _gap_figures(these) for kind, these in kinds.items()}
        k = figures["scenarios"][name]["sentence"]
        log("  %-6s sentence boundaries %3d: |stream - one call before| p50 %.1f  p90 %.1f  max %.1f ms, "
            "|stream - one call after| p90 %.1f ms; |one call after - before| p90 %.1f ms; the DAC waited at %d" % (
                name, k["n"], k["abs_stream_minus_a_ms"]["p50"], k["abs_stream_minus_a_ms"]["p90"],
                k["abs_stream_minus_a_ms"]["max"], k["abs_stream_minus_b_ms"]["p90"], k["abs_b_minus_a_ms"]["p90"],
                k["boundaries_waited"]))
    series = os.path.join(directory, "differences.dat")
    with open(series, "w") as f:
        f.write("# index\tstream - one call before (ms)\tone call after - before (ms)\tscenario\tkind\n")
        for i, r in enumerate(rows):
            kind = "sentence" if _is_sentence_end(r["punctuation"]) else "clause"
            f.write("%d\t%.2f\t%.2f\t%s\t%s\n" % (i, r["stream"] - r["one_a"], r["one_b"] - r["one_a"], r["scenario"], kind))
    figures["series"] = series
    figures["rows"] = len(rows)
    return figures


# --- part 3 -------------------------------------------------------------------------------

def _stream_speaker(shape, seed):
    def speak(binaries, address, text):
        host, port = address.rsplit(":", 1)
        with av.Connection(host, int(port), name="bench stream sync") as connection:
            connection.hello(av.pb.ROLE_CONTROL, "bench stream sync")
            fragments, _ = token_feeder.schedule(text, token_feeder.rng_for(seed, 0), shape)
            feeder = token_feeder.StreamFeeder(connection, fragments)
            feeder.start()
            token_feeder.run_feeders([feeder], lambda: False, 600)
            if feeder.error or "FINISHED" not in feeder.events:
                raise RuntimeError("the streamed utterance did not finish: %s %s" % (feeder.error, feeder.events))
    return speak


def _sync(binaries, out, answers, smoke, log):
    text = answers[0].split(". ")[0] + ". " + answers[1].split(". ")[0] + "." if smoke else " ".join(answers[:2])
    shape = token_feeder.Shape(stall_every_tokens=30)
    fragments, _ = token_feeder.schedule(text, token_feeder.rng_for(SEED + 5, 0), shape)
    stalls = sum(1 for a, b in zip(fragments, fragments[1:]) if b.at_s - a.at_s >= shape.stall_s[0])
    directory = os.path.join(out, "stream", "sync")
    log("stream: sync, %d characters streamed (%d fragments, %d stalls) to %d displays" % (
        len(text), len(fragments), stalls, len(SYNC_DISPLAYS)))
    session = sync_run.run_session(binaries, directory, [(n, k) for n, k, _ in SYNC_DISPLAYS], text,
                                   settle_s=2.0 if smoke else 3.0, log=log, speaker=_stream_speaker(shape, SEED + 5))
    truth = sync_analysis.Truth(os.path.join(directory, "truth.jsonl"))
    timelines = sync_analysis.Timelines(os.path.join(directory, "timelines.jsonl"))
    figures = {"session": session, "stalls": stalls, "fragments": len(fragments), "displays": {}}
    for entry in session["displays"]:
        name = entry["name"]
        target = next(t for n, _, t in SYNC_DISPLAYS if n == name)
        series = os.path.join(out, "sync-error-%s.dat" % name)
        result = sync_analysis.analyse_display(os.path.join(directory, "frames-%s.jsonl" % name),
                                               entry["local_minus_true_ns"], truth, timelines, target, series)
        result.update({"title": SYNC_TITLES[name], "series": series})
        figures["displays"][name] = result
        log("  %-20s %5d frames  |error| p50 %.3f  p99 %.3f  max %.3f ms" % (
            name, result["frames_playing"], result["p50_ms"], result["p99_ms"], result["max_ms"]))
    figures["plot"] = os.path.join(out, "stream-sync-error.png")
    plots.sync_error_over_time(figures["plot"], [(d["title"], d["series"], d["target_ms"])
                                                 for d in figures["displays"].values()])
    return figures


# --- part 4 -------------------------------------------------------------------------------

def _load(binaries, out, answers, smoke, log):
    streams, window_s = (3, 4.0) if smoke else (20, 45.0)
    log("stream: load, %d control clients streaming at once, %.0f s" % (streams, window_s))
    with stream_server.Server(binaries, os.path.join(out, "stream"), "load") as server:
        figures = stream_load.run(server, answers, streams, window_s, SEED, os.path.join(out, "stream", "load.dat"),
                                  log)
    log("  avspeechd: %.1f %% of a core while %d feeders sent (%s), %s %% after; VmRSS max %.1f MB, VmHWM %.1f MB" % (
        figures["cpu_percent_feeding"], streams,
        "%.1f s" % figures["feeding_s"] if figures["feeding_s"] is not None else "all of the window",
        "%.1f" % figures["cpu_percent_after_feeding"] if figures["cpu_percent_after_feeding"] is not None else "n/a",
        figures["vm_rss_max_kb"] / 1024, figures["vm_hwm_kb"] / 1024))
    return figures


# --- part 5 -------------------------------------------------------------------------------

RATES = [2, 3, 4, 6, 8, 12, 20, 40, 60]
# 2 tokens/s is slower than speech (the phrase rule and its boundary waits), 60 faster.
SMOKE_RATES = [2, 60]
# The policy before the phrase rule: the start rule alone (phrase_bytes 0, piece_cutter.cpp)
# with its own longest hold and its rate over the text's whole history.
POLICIES = [("phrases", None), ("start rule", {"phrase_bytes": 0, "cover_hold_ms": 3000, "rate_window_ms": 0})]
STALL_KINDS = ("inside", "boundary")  # inside a phrase (between two words), at a phrase boundary


def _rules_file(source, directory, name, changes):
    if changes is None:
        return None
    with open(os.path.join(source, "data", "speech", "streaming.json"), encoding="utf-8") as f:
        rules = json.load(f)
    rules.update(changes)
    path = os.path.join(directory, "rules-%s.json" % name.replace(" ", "-"))
    with open(path, "w", encoding="utf-8") as f:
        json.dump(rules, f, indent=2)
    return path


def _rate_cases(directory, texts, rate):
    """Every text fed at `rate` tokens a second, without stalls: (arguments, text bytes a second)."""
    arguments, bytes_per_s = [], []
    for i, text in enumerate(texts):
        shape = token_feeder.Shape(tokens_per_s=(rate, rate), stall_every_tokens=0)
        fragments, _ = token_feeder.schedule(text, token_feeder.rng_for(SEED + 7, i), shape)
        label = "r%g-%d" % (rate, i + 1)
        text_path, schedule_path = (os.path.join(directory, "%s.%s" % (label, e)) for e in ("txt", "schedule"))
        with open(text_path, "wb") as f:
            f.write(text.encode("utf-8"))
        _write_schedule(schedule_path, fragments)
        arguments += ["--case", label, text_path, schedule_path]
        span = fragments[-1].at_s - fragments[0].at_s
        if span > 0:
            bytes_per_s.append((fragments[-1].end - len(fragments[0].data)) / span)
    return arguments, sum(bytes_per_s) / len(bytes_per_s) if bytes_per_s else float("nan")


def _rate_figures(cases, stalls, bytes_per_s):
    minutes = sum(c["stream_ms"] for c in cases) / 60000.0
    durations = [s["stall_ms"] for s in stalls]
    kinds = {}
    for kind in STALL_KINDS:
        mine = [s["stall_ms"] for s in stalls if s["kind"] == kind]
        kinds[kind] = {"stalls": len(mine), "per_minute": len(mine) / minutes if minutes else float("nan"),
                       "max_ms": max(mine) if mine else 0.0, "p50_ms": sync_analysis.percentile(mine, 50)
                       if mine else float("nan")}
    return {"kinds": kinds, "cases": len(cases), "text_bytes_per_s": bytes_per_s, "speech_minutes": minutes,
            "one_call_bytes_per_s": sum(c["text_bytes"] for c in cases) / sum(c["one_call_ms"] / 1000.0 for c in cases),
            "stalls": len(stalls), "stalls_per_minute": len(stalls) / minutes if minutes else float("nan"),
            "stall_ms": _summary(durations), "stalled_ms_per_minute": sum(durations) / minutes if minutes else 0.0,
            "first_sound_ms": _summary([c["first_sound_ms"] for c in cases]),
            "problems": [c["label"] + ": " + c["problems"] for c in cases if c["problems"]]}


def _rates(build_dir, out, source, answers, smoke, log):
    """Stalls (inside a phrase, at a phrase boundary) and first sound over token rates from 2
    to 60 a second, the shipped rules against the start rule alone, at the engine (avspeech_stream_gaps); one process per rate and
    policy, run at once (each mostly waits for its feed)."""
    directory = os.path.join(out, "stream", "rates")
    os.makedirs(directory, exist_ok=True)
    rates = SMOKE_RATES if smoke else RATES
    # Smoke: two sentences (13 s at 2 tokens/s), so that after the first hold the speech may
    # wait at a phrase boundary and the stall list's kinds are read.
    texts = [". ".join(answers[0].split(". ")[:2]) + "."] if smoke else answers[:RATE_ANSWERS]
    log("stream: rates, %d answers at each of %s tokens/s, the phrase rule and the start rule alone" % (
        len(texts), "/".join("%g" % r for r in rates)))
    command = os.path.join(build_dir, "bench", "stream", "avspeech_stream_gaps")
    runs = []
    for policy, changes in POLICIES:
        rules = _rules_file(source, directory, policy, changes)
        for rate in rates:
            arguments, bytes_per_s = _rate_cases(directory, texts, rate)
            stem = os.path.join(directory, "%s-%g" % (policy.replace(" ", "-"), rate))
            arguments += ["--json", stem + ".json", "--stalls", stem + ".stalls"] + (["--rules", rules] if rules else [])
            step_log = open(stem + ".log", "w")
            runs.append((policy, rate, bytes_per_s, stem, step_log,
                         subprocess.Popen([command] + arguments, stdout=step_log, stderr=subprocess.STDOUT)))
    figures = {"rates": rates, "texts": len(texts), "policies": [p for p, _ in POLICIES], "by_policy": {}}
    failed = []
    for policy, rate, bytes_per_s, stem, step_log, process in runs:
        code = process.wait()
        step_log.close()
        if code != 0:
            failed.append("%s at %g tokens/s exited with %d (see %s)" % (policy, rate, code, step_log.name))
            continue
        with open(stem + ".json") as f:
            measured = json.load(f)
        cases = measured["cases"]
        figures["stall_min_ms"] = measured["stall_min_ms"]
        stalls = []
        with open(stem + ".stalls") as f:
            for line in f:
                if not line.startswith("#"):
                    label, at_ms, word, silence, one_call, waited, stall, kind = line.rstrip("\n").split("\t")
                    stalls.append({"case": label, "at_ms": float(at_ms), "stall_ms": float(stall),
                                   "waited_ms": float(waited), "kind": kind})
        figures.setdefault("stall_lists", {}).setdefault(policy, {})["%g" % rate] = stalls
        figures["by_policy"].setdefault(policy, {})["%g" % rate] = _rate_figures(cases, stalls, bytes_per_s)
    if failed:
        raise RuntimeError("; ".join(failed))
    series = os.path.join(directory, "rates.dat")
    with open(series, "w") as f:
        f.write("# tokens_per_s" + "".join("\t%s, %s: stalls/min\t%s, %s: longest ms" % (p, k, p, k)
                                           for p in figures["policies"] for k in STALL_KINDS) + "\n")
        for rate in rates:
            row = ["%g" % rate]
            for policy in figures["policies"]:
                for kind in STALL_KINDS:
                    k = figures["by_policy"][policy]["%g" % rate]["kinds"][kind]
                    row += ["%.3f" % k["per_minute"], "%.1f" % k["max_ms"] if k["stalls"] else "NaN"]
            f.write("\t".join(row) + "\n")
    figures["series"] = series
    figures["plot"] = os.path.join(out, "stream-stalls.png")
    stream_report.plot_stalls(figures["plot"], series, figures["policies"], STALL_KINDS)
    for rate in rates:
        a, b = (figures["by_policy"][p]["%g" % rate] for p in figures["policies"])
        said = lambda k: "%5.2f/min, longest %s" % (k["per_minute"], "%.0f ms" % k["max_ms"] if k["stalls"] else "-")
        log("  %4g tokens/s (%5.1f B/s): inside a phrase %s (was %s); at a boundary %s (was %s); first sound p50 "
            "%.0f ms (was %.0f)" % (rate, a["text_bytes_per_s"], said(a["kinds"]["inside"]), said(b["kinds"]["inside"]),
                                    said(a["kinds"]["boundary"]), said(b["kinds"]["boundary"]),
                                    a["first_sound_ms"]["p50"], b["first_sound_ms"]["p50"]))
    return figures


# --- the step -----------------------------------------------------------------------------

def run(args, binaries, out, source, log):
    av.load_protocol(binaries.generated)
    answers = _answers(source)
    figures = {"parts": {}, "errors": {}}
    parts = [("latency", lambda: _latency(binaries, out, answers, 3 if args.smoke else 40, log)),
             ("gaps", lambda: _gaps(args.build_dir, out, answers, args.smoke, log)),
             ("sync", lambda: _sync(binaries, out, answers, args.smoke, log)),
             ("load", lambda: _load(binaries, out, answers, args.smoke, log)),
             ("rates", lambda: _rates(args.build_dir, out, source, answers, args.smoke, log))]
    for name, part in parts:
        try:
            figures["parts"][name] = part()
        except Exception as e:  # one part failing leaves the others' figures
            figures["errors"][name] = "%s: %s" % (type(e).__name__, e)
            log("  stream %s FAILED: %s" % (name, e))
    if "latency" in figures["parts"] and "gaps" in figures["parts"]:
        figures["plot"] = os.path.join(out, "stream-latency-gaps.png")
        stream_report.plot(figures["plot"], figures["parts"]["latency"]["series"], figures["parts"]["gaps"]["series"])
    if figures["errors"] and not figures["parts"]:
        raise RuntimeError("; ".join("%s: %s" % kv for kv in figures["errors"].items()))
    return figures
