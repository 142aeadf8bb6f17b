"""The stream step's rows for the targets table, its report section and its plot, from
the figures stream_step.run() returned (see stream_step.py for what each part measures)."""
import os

import plots

LATENCY_TARGET_MS = 10.0   # beyond the same sentence as a plain Speak
GAP_TARGET_MS = 5.0        # |stream pause - one-call pause| at a boundary
# A wait between two words of a phrase is heard as a hesitation: at most one a minute, none
# of 300 ms or more, at every rate. Text at least as fast as speech can be spoken without a
# stall of either kind of 300 ms or more; slower text cannot, and its silence belongs at the
# phrase boundaries, where speech pauses anyway.
STALLS_PER_MINUTE_TARGET = 1.0
STALL_TARGET_MS = 300.0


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
    rates = parts.get("rates")
    if rates:
        rows += _rate_checks(rates)
    sync = parts.get("sync")
    if sync:
        for name, d in sync["displays"].items():
            rows.append(("stream: sync p99, %s" % d["title"], _ms(d["p99_ms"], 3), "≤ %g ms" % d["target_ms"],
                         d["p99_ms"] <= d["target_ms"]))
    return rows


def _rate_checks(rates):
    mine = rates["by_policy"][rates["policies"][0]]
    at = lambda rate: mine["%g" % rate]
    inside = lambda rate: at(rate)["kinds"]["inside"]
    worst = max(rates["rates"], key=lambda r: inside(r)["per_minute"])
    rows = [("stream: waits inside a phrase per minute, worst of %g–%g tokens/s (%g tokens/s, %d in %.1f min)" % (
                 rates["rates"][0], rates["rates"][-1], worst, inside(worst)["stalls"], at(worst)["speech_minutes"]),
             "%.2f" % inside(worst)["per_minute"], "≤ %g" % STALLS_PER_MINUTE_TARGET,
             inside(worst)["per_minute"] <= STALLS_PER_MINUTE_TARGET)]
    longest = max(rates["rates"], key=lambda r: inside(r)["max_ms"])
    rows.append(("stream: longest wait inside a phrase, every rate (%g tokens/s)" % longest,
                 _ms(inside(longest)["max_ms"], 0), "< %g ms" % STALL_TARGET_MS,
                 inside(longest)["max_ms"] < STALL_TARGET_MS))
    keep_up = [r for r in rates["rates"] if at(r)["text_bytes_per_s"] >= at(r)["one_call_bytes_per_s"]]
    if keep_up:
        stall_max = lambda r: max(k["max_ms"] for k in at(r)["kinds"].values())
        longest = max(keep_up, key=stall_max)
        rows.append(("stream: longest stall of either kind, text at least as fast as speech (%g–%g tokens/s; "
                     "%g tokens/s)" % (keep_up[0], keep_up[-1], longest), _ms(stall_max(longest), 0),
                     "< %g ms" % STALL_TARGET_MS, stall_max(longest) < STALL_TARGET_MS))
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
    rates = parts.get("rates")
    if rates:
        lines += _rates_section(rates, out)
    if "plot" in stream:
        lines += ["![stream latency and pauses](%s)" % os.path.relpath(stream["plot"], out), ""]
    return lines


def _rates_section(rates, out):
    new, old = rates["policies"]
    lines = ["### Stalls and first sound at every token rate", "",
             "At the engine, as *Pauses between pieces* (avspeech_stream_gaps): %d answers at each rate, fed at that "
             "one rate without stalls (tokens and fragments as above), under the rules of data/speech/streaming.json "
             "(*%s*) and under the start rule alone (*%s*: the same rules with `phrase_bytes` 0, `cover_hold_ms` 3000 and "
             "`rate_window_ms` 0, as before the phrase rule), one process per "
             "rate and policy, run at once. A *stall* is a wait of the imagined DAC that made the silence there (the "
             "silent run it fell in, with every wait in it) longer than the same place's pause in one call of the "
             "text by %g ms or more; its duration is that excess. *Inside*: between two words with no punctuation "
             "(a hesitation); *boundary*: at a sentence or clause end (a pause made longer). Per minute of the "
             "stream's sound (its samples and its waits). *First sound*: the first fragment appended → the first "
             "sample heard." % (rates["texts"], new, old, rates["stall_min_ms"]), "",
             "| tokens/s | text B/s | speech B/s | minutes | inside /min: %s | %s | inside, longest: %s | %s "
             "| boundary /min: %s | %s | boundary, longest: %s | %s | silent s/min: %s | %s | first sound p50: %s "
             "| %s | cost |" % ((new, old) * 6),
             "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    longest = lambda k: _ms(k["max_ms"], 0) if k["stalls"] else "–"
    for rate in rates["rates"]:
        a, b = rates["by_policy"][new]["%g" % rate], rates["by_policy"][old]["%g" % rate]
        ai, bi, ab, bb = a["kinds"]["inside"], b["kinds"]["inside"], a["kinds"]["boundary"], b["kinds"]["boundary"]
        lines.append("| %g | %.1f | %.1f | %.1f | %.2f | %.2f | %s | %s | %.2f | %.2f | %s | %s | %.2f | %.2f | %s | %s "
                     "| %+d ms |" % (
                         rate, a["text_bytes_per_s"], a["one_call_bytes_per_s"], a["speech_minutes"], ai["per_minute"],
                         bi["per_minute"], longest(ai), longest(bi), ab["per_minute"], bb["per_minute"], longest(ab),
                         longest(bb), a["stalled_ms_per_minute"] / 1000, b["stalled_ms_per_minute"] / 1000,
                         _ms(a["first_sound_ms"]["p50"], 0), _ms(b["first_sound_ms"]["p50"], 0),
                         round(a["first_sound_ms"]["p50"] - b["first_sound_ms"]["p50"])))
    problems = [p for policy in rates["by_policy"].values() for r in policy.values() for p in r["problems"]]
    lines += ["", "Problems: %s." % ("; ".join(problems) if problems else "none"), "",
              "![stalls against token rate](%s)" % os.path.relpath(rates["plot"], out), ""]
    return lines


def plot_stalls(png, rates_dat, policies, kinds):
    """Per policy and kind of stall, its rate (left) and its longest (right) against the token rate."""
    q = plots._quote
    curves = [(i, j, policy, kind) for i, policy in enumerate(policies) for j, kind in enumerate(kinds)]
    plot = lambda offset: ", ".join(
        "%s using 1:%d with linespoints lw 2 dt %d pt %d title %s" % (
            "''" if n else q(rates_dat), 2 + 2 * (i * len(kinds) + j) + offset, 1 + 2 * i, 7 - 2 * j,
            q("%s: %s" % (policy, kind)))
        for n, (i, j, policy, kind) in enumerate(curves))
    script = "\n".join([
        plots.TERMINAL % 450, "set output %s" % q(png), "set encoding utf8", "set multiplot layout 1,2",
        "set grid", "set logscale x", "set xlabel 'tokens per second (log)'", "set key top right",
        "set title 'Stalls per minute of speech (inside a phrase / at a boundary)'", "set ylabel 'stalls per minute'",
        "set yrange [0:*]", "plot " + plot(0),
        "set title 'Longest stall (silence beyond the one-call pause)'", "set ylabel 'ms'",
        "plot " + plot(1) + ", %g with lines dt 3 lc rgb '#d62728' title '%g ms'" % (STALL_TARGET_MS, STALL_TARGET_MS),
        "unset multiplot"]) + "\n"
    plots._run(png[:-4] + ".gp", script)


def plot(png, latency_dat, differences_dat):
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
