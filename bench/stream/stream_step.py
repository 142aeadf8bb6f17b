"""The suite's stream step: streamed speech (issue 13), text arriving as a chat model sends
it (token_feeder.py), in four parts:

  latency  first sentence complete -> its first sample at the DAC, against a plain Speak of
           the same sentence (stream_latency.py), over a real avspeechd;
  gaps     the silence at each punctuation boundary of a streamed text against the same
           text in one call, measured on the samples (avspeech_stream_gaps, at the engine);
  sync     the sync step's measurement (headless displays against the virtual DAC's truth)
           with the utterance coming from a stream, stalls included;
  load     avspeechd's CPU and memory with 20 streams queued behind each other
           (stream_load.py).

Its rows for the targets table, its report section and its plots live here too, so that the
suite's shared files only call them."""
import json
import os
import subprocess

import avspeech_client as av
import plots
import stream_latency
import stream_load
import stream_server
import sync_analysis
import sync_run
import token_feeder

LATENCY_TARGET_MS = 10.0   # beyond the same sentence as a plain Speak
GAP_TARGET_MS = 5.0        # |stream pause - one-call pause| at a boundary
SYNC_DISPLAYS = [("stream-loopback", "loopback", 1.0), ("stream-jitter-proxy", "proxy", 3.0)]
SYNC_TITLES = {"stream-loopback": "streamed, loopback",
               "stream-jitter-proxy": "streamed, behind a proxy delaying each direction by 0-20 ms"}
SEED = 13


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

def _write_case(directory, label, text, shape, index):
    fragments, _ = token_feeder.schedule(text, token_feeder.rng_for(SEED + 3, index), shape)
    text_path, schedule_path = (os.path.join(directory, "%s.%s" % (label, e)) for e in ("txt", "schedule"))
    with open(text_path, "wb") as f:
        f.write(text.encode("utf-8"))
    with open(schedule_path, "w") as f:
        f.write("# at_s\tfragment (UTF-8, hex)\n")
        for fragment in fragments:
            f.write("%.4f\t%s\n" % (fragment.at_s, fragment.data.hex()))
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


# --- the step -----------------------------------------------------------------------------

def run(args, binaries, out, source, log):
    av.load_protocol(binaries.generated)
    answers = _answers(source)
    figures = {"parts": {}, "errors": {}}
    parts = [("latency", lambda: _latency(binaries, out, answers, 3 if args.smoke else 40, log)),
             ("gaps", lambda: _gaps(args.build_dir, out, answers, args.smoke, log)),
             ("sync", lambda: _sync(binaries, out, answers, args.smoke, log)),
             ("load", lambda: _load(binaries, out, answers, args.smoke, log))]
    for name, part in parts:
        try:
            figures["parts"][name] = part()
        except Exception as e:  # one part failing leaves the others' figures
            figures["errors"][name] = "%s: %s" % (type(e).__name__, e)
            log("  stream %s FAILED: %s" % (name, e))
    if "latency" in figures["parts"] and "gaps" in figures["parts"]:
        figures["plot"] = os.path.join(out, "stream-latency-gaps.png")
        _plot(figures["plot"], figures["parts"]["latency"]["series"], figures["parts"]["gaps"]["series"])
    if figures["errors"] and not figures["parts"]:
        raise RuntimeError("; ".join("%s: %s" % kv for kv in figures["errors"].items()))
    return figures


def checks(stream):
    """Rows (what, measured, target, met) for the targets table."""
    if not stream:
        return []
    parts, rows = stream["parts"], []
    latency = parts.get("latency")
    if latency:
        for key, label in (("p50", "p50"), ("p99", "p99")):
            extra = latency["stream_ms"][key] - latency["speak_ms"][key]
            rows.append(("stream: first sentence heard, %s, beyond a plain Speak of it (%s vs %s)" % (
                label, _ms(latency["stream_ms"][key]), _ms(latency["speak_ms"][key])), "%+.1f ms" % extra,
                         "≤ %g ms" % LATENCY_TARGET_MS, extra <= LATENCY_TARGET_MS))
    gaps = parts.get("gaps")
    if gaps:
        k = gaps["scenarios"]["fast"]["sentence"]
        for key, which in (("abs_stream_minus_a_ms", "before"), ("abs_stream_minus_b_ms", "after")):
            p90 = k[key]["p90"]
            rows.append(("stream: |pause − one call's| at sentence ends, text faster than speech, p90 (n %d), the "
                         "call %s the stream" % (k["n"], which), _ms(p90), "≤ %g ms" % GAP_TARGET_MS,
                         p90 <= GAP_TARGET_MS))
    sync = parts.get("sync")
    if sync:
        for name, d in sync["displays"].items():
            rows.append(("stream: sync p99, %s" % d["title"], _ms(d["p99_ms"], 3), "≤ %g ms" % d["target_ms"],
                         d["p99_ms"] <= d["target_ms"]))
    return rows


def _ms(value, digits=1):
    if value is None or value != value:
        return "n/a"
    return "%.*f ms" % (digits, value)


def section(stream, out):
    parts = stream["parts"]
    lines = ["## Streamed speech", "",
             "Text sent as a chat model sends it (bench/stream/token_feeder.py): one rate per stream drawn from 20–60 "
             "tokens/s, tokens of 1–8 characters cut like word pieces, 12 % of fragments carrying two tokens and 8 % "
             "of tokens sent in two fragments (cut anywhere, inside a UTF-8 character too), stalls of 0.5–3 s where "
             "said; answers from bench/stream/answers.txt.", ""]
    for name, error in stream["errors"].items():
        lines += ["**Part %s could not be measured:** %s" % (name, error), ""]
    latency = parts.get("latency")
    if latency:
        s, a, p, d = (latency[k] for k in ("stream_ms", "after_terminator_ms", "speak_ms", "difference_ms"))
        lines += ["### First sentence: complete → first sample at the DAC", "",
                  "%d streams on an idle avspeechd (virtual sink, %d ms output latency, included below), each stopped "
                  "once heard, alternating with a plain Speak of the same first sentence. No stall before the first "
                  "sentence is whole. *Complete* = the fragment holding the sentence's terminator was written "
                  "(CLOCK_MONOTONIC): the server cuts at \". ! ?\" as soon as it arrives, when nothing or a space "
                  "follows, so it need not see the next character; the fragment holding that next character is timed "
                  "too (it is the same fragment in %.0f %% of runs). Runs in which the server spoke a clause before "
                  "the sentence was whole: %d." % (latency["runs"], latency["sink_latency_ms"],
                                                   100 * latency["same_fragment_share"], latency["spoke_clause_first"]),
                  "", "| from … to STARTED (first sample at the DAC) | n | p50 | p90 | p99 | max |",
                  "|---|---:|---:|---:|---:|---:|"]
        for label, x in (("stream: the fragment holding the terminator", s),
                         ("stream: the fragment holding the character after it", a),
                         ("plain Speak of the same sentence: the request", p),
                         ("difference, run by run (stream − Speak)", d)):
            lines.append("| %s | %d | %s | %s | %s | %s |" % (label, x["n"], _ms(x["p50"]), _ms(x["p90"]),
                                                                _ms(x["p99"]), _ms(x["max"])))
        lines += ["", "Tokens per second, per stream: p50 %.0f (%.0f–%.0f); the first sentence took %.2f s to send "
                  "(p50)." % (latency["tokens_per_s"]["p50"], latency["tokens_per_s"]["min"],
                              latency["tokens_per_s"]["max"], latency["feed_s"]["p50"]), ""]
    gaps = parts.get("gaps")
    if gaps:
        lines += ["### Pauses between pieces", "",
                  "At the engine (avspeech_stream_gaps: SpeechEngine::enqueue_stream, the feeder's schedule replayed "
                  "into its TextStream, the audio captured on an imagined DAC paced by the steady clock). Each answer "
                  "is spoken in one call, streamed, and in one call again; at every punctuation boundary the pause is "
                  "the longest silent run (|sample| ≤ %d for ≥ %g ms) from the word before to the word after; apart "
                  "from it, the time the DAC waited for the stream's samples there. eSpeak NG 1.51 differs from call to call "
                  "in a process, so the two one-call runs show how much of a difference is its own. *fast*: no "
                  "stalls (text faster than speech: pieces are whole sentences); *stalls*: a stall every 25 tokens "
                  "on average (%d in all), where the server may cut clauses and the sound may run out." % (
                      gaps["threshold"], gaps["min_ms"], gaps["stalls"]["stalls"]), "",
                  "| feeder | boundary | n | one-call pause p50 | stream − call before: p50 | \\|…\\| p50 | \\|…\\| p90 "
                  "| \\|…\\| max | \\|stream − call after\\| p50 | p90 | max | \\|call after − call before\\| p50 | "
                  "p90 | max | the DAC waited: boundaries | longest wait |",
                  "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for scenario, kinds in gaps["scenarios"].items():
            for kind, k in kinds.items():
                if not k["n"]:
                    continue
                a, b, spread = k["abs_stream_minus_a_ms"], k["abs_stream_minus_b_ms"], k["abs_b_minus_a_ms"]
                lines.append("| %s | %s | %d | %s | %+.1f ms | %s | %s | %s | %s | %s | %s | %s | %s | %s | %d | %s |" % (
                    scenario, kind, k["n"], _ms(k["one_call_ms"]["p50"]), k["stream_minus_a_ms"]["p50"],
                    _ms(a["p50"]), _ms(a["p90"]), _ms(a["max"]), _ms(b["p50"]), _ms(b["p90"]), _ms(b["max"]),
                    _ms(spread["p50"]), _ms(spread["p90"]), _ms(spread["max"]), k["boundaries_waited"],
                    _ms(k["waited_max_ms"])))
        problems = [c for c in gaps["cases"] if c["problems"]]
        lines += ["", "Cases: %d; boundaries matched in all three runs: %d%s." % (
            len(gaps["cases"]), gaps["rows"], "; problems: " + "; ".join("%s: %s" % (c["label"], c["problems"])
                                                                         for c in problems) if problems else ""), ""]
    sync = parts.get("sync")
    if sync:
        session = sync["session"]
        lines += ["### Sync error while the text streams", "",
                  "The sync step's measurement (section 1) with the utterance streamed: %d characters in %d fragments "
                  "with %d stalls, spoken in %.1f s." % (session["text_characters"], sync["fragments"], sync["stalls"],
                                                         session["speech_seconds"]), "",
                  "| display | frames | \\|error\\| p50 | p99 | max | over the target | viseme = true viseme |",
                  "|---|---:|---:|---:|---:|---:|---:|"]
        for d in sync["displays"].values():
            lines.append("| %s | %d | %s | %s | %s | %d (target %g ms) | %.1f %% of %d |" % (
                d["title"], d["frames_playing"], _ms(d["p50_ms"], 3), _ms(d["p99_ms"], 3), _ms(d["max_ms"], 3),
                d["frames_over_target"], d["target_ms"], 100 * d["viseme_equal_share"], d["viseme_frames"]))
        lines += ["", "![stream sync error](%s)" % os.path.relpath(sync["plot"], out), ""]
    load = parts.get("load")
    if load:
        lines += ["### Many streams queued", "",
                  "%d control clients, each with a stream opened in turn (queued behind each other) and fed at once, "
                  "stalls included; %d fragments in all; %.1f s sampled every 0.25 s, then stopped. Accepted %d, "
                  "heard %d, finished %d; fragments refused for a full buffer (resent): %d; feeder errors: %d." % (
                      load["streams"], load["fragments"], load["window_s"], load["accepted"], load["heard"],
                      load["finished"], load["refusals"], len(load["errors"])), "",
                  "| avspeechd | |", "|---|---:|",
                  "| CPU while the feeders sent (%s) | %.1f %% of a core |" % (
                      "%.1f s" % load["feeding_s"] if load["feeding_s"] is not None else "all of the window",
                      load["cpu_percent_feeding"]),
                  "| CPU after (one stream speaking, the rest waiting) | %s |" % (
                      "%.1f %% of a core" % load["cpu_percent_after_feeding"]
                      if load["cpu_percent_after_feeding"] is not None else "n/a"),
                  "| CPU over the window | %.1f %% of a core |" % load["cpu_percent_window"],
                  "| VmRSS idle before the clients | %.1f MB |" % (load["vm_rss_idle_kb"] / 1024),
                  "| VmRSS p50 / max during the window | %.1f / %.1f MB |" % (load["vm_rss_p50_kb"] / 1024,
                                                                            load["vm_rss_max_kb"] / 1024),
                  "| peak (VmHWM) | %.1f MB |" % (load["vm_hwm_kb"] / 1024), ""]
    if "plot" in stream:
        lines += ["![stream latency and pauses](%s)" % os.path.relpath(stream["plot"], out), ""]
    return lines


def _plot(png, latency_dat, differences_dat):
    q = plots._quote
    script = "\n".join([
        plots.TERMINAL % 500, "set output %s" % q(png), "set encoding utf8", "set multiplot layout 1,2",
        "set grid", "set key bottom right",
        "set title 'First sentence: sent -> first sample at the DAC (cumulative)'", "set xlabel 'ms'",
        "set ylabel 'share of runs'", "set yrange [0:1]",
        "plot %s using 1:(1.0) smooth cnorm with steps lw 2 title 'stream (terminator fragment)', "
        "'' using 3:(1.0) smooth cnorm with steps lw 2 title 'plain Speak'" % q(latency_dat),
        "set title 'Pause at each boundary: stream - one call (clipped to ±30 ms)'", "set xlabel 'boundary'",
        "set ylabel 'ms'", "set yrange [-30:30]", "set key top left",
        "plot %s using 1:(strcol(4) eq 'fast' ? $2 : NaN) with points pt 7 ps 0.5 title 'stream - call before, fast', "
        "'' using 1:(strcol(4) eq 'stalls' ? $2 : NaN) with points pt 6 ps 0.5 title 'stream - call before, stalls', "
        "'' using 1:($2 - $3) with points pt 2 ps 0.5 lc rgb '#ff7f0e' title 'stream - call after', "
        "'' using 1:3 with points pt 1 ps 0.5 lc rgb '#888888' title 'call after - call before', "
        "%g with lines dt 2 lc rgb '#d62728' title '±%g ms', -%g with lines dt 2 lc rgb '#d62728' notitle" % (
            q(differences_dat), GAP_TARGET_MS, GAP_TARGET_MS, GAP_TARGET_MS),
        "unset multiplot"]) + "\n"
    plots._run(png[:-4] + ".gp", script)
