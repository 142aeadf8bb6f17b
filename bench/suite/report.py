"""The suite's report: Markdown with every figure beside its target, the machine and the
date, and the plots. Built only from figures.json's content (what was measured)."""
import math
import os

import acoustic_step
import any_voice_step
import life_step
import soak_step
import stream_report


# The order of the steps' sections.
STEP_ORDER = ["sync", "engine", "render", "many_displays", "soak", "fleet", "picture", "acoustic", "stream", "life",
              "any_voice"]


def _ms(value, digits=3):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "n/a"
    return "%.*f ms" % (digits, value)


def _met(ok):
    return "met" if ok else "**missed**"


def _image(path, out, alt):
    return "![%s](%s)" % (alt, os.path.relpath(path, out))


def checks(figures):
    """(what, measured, target, met) for every target the issue names."""
    steps = figures["steps"]
    rows = []
    sync = steps.get("sync")
    if sync:
        for name, d in sync["displays"].items():
            rows.append(("sync p99, %s" % d["title"], _ms(d["p99_ms"]), "≤ %g ms" % d["target_ms"],
                         d["p99_ms"] <= d["target_ms"]))
            if "browser" not in d:  # browsers draw at their own pace, with no stalls made for the test
                rows.append(("frames after a stall over the target, %s" % name, str(d["frames_over_target"]), "0",
                             d["frames_over_target"] == 0))
            elif d["browser"]["canvas"] == [1920, 1080]:
                p50 = d["browser"]["frame_p50_ms"]
                photo = "photo" in name  # issue 23's target for the photo face
                rows.append(("browser frame p50 (WebAssembly pose + paint), 1920×1080%s" % (", photo face" if photo else ""),
                             _ms(p50), "≤ 8 ms" if photo else "≤ 4 ms", p50 <= (8.0 if photo else 4.0)))
    engine = steps.get("engine")
    if engine:
        for key, label in (("sentence", "one sentence"), ("long", "5,000-word text")):
            case = engine["latency"].get(key)
            if case:
                p50 = case["first_sample_to_sink_ms"]["p50"]
                rows.append(("request → first sample p50, %s" % label, _ms(p50), "≤ 5 ms", p50 <= 5.0))
        rtf = engine["rtf"]
        rows.append(("engine overhead over raw libespeak-ng (CPU)", "%+.1f %%" % rtf["overhead_cpu_percent"], "≤ 10 %",
                     rtf["overhead_cpu_percent"] <= 10.0))
        if "overhead_cpu_without_prosody_percent" in rtf:
            rows.append(("engine overhead over raw libespeak-ng (CPU), without its prosody track",
                         "%+.1f %%" % rtf["overhead_cpu_without_prosody_percent"], "≤ 10 %",
                         rtf["overhead_cpu_without_prosody_percent"] <= 10.0))
    render = steps.get("render")
    if render:
        # The face that lives (issue 22) may cost at most 10 % over the still face before it
        # moved: 0.28 ms at 640×480, 0.98 ms at 1920×1080.
        moving_limit_ms = {(640, 480): 0.28 * 1.1, (1920, 1080): 0.98 * 1.1}
        for r in render.get("results", []):
            p50 = r["render_ms"]["p50"]
            size = (r.get("width"), r.get("height"))
            if size == (640, 480):
                rows.append(("render p50 640×480, %s" % r["motion"], _ms(p50), "≤ 2 ms", p50 <= 2.0))
            if r.get("motion") == "coarticulation" and size in moving_limit_ms:
                limit = moving_limit_ms[size]
                rows.append(("render p50 %d×%d, the head moving (coarticulation)" % size, _ms(p50),
                             "≤ %.3f ms" % limit, p50 <= limit))
            if size == (1920, 1080) and r.get("motion") == "photo":  # issue 23
                rows.append(("render p50 1920×1080, photo", _ms(p50), "≤ 5 ms", p50 <= 5.0))
    many = steps.get("many_displays")
    if many:
        displays = many["config"]["displays"]
        # The benchmark's own verdict: measured at the sending end by its packet capture when it
        # saw every first chunk, otherwise by the displays' receive stamps (an upper bound).
        first = next(t for t in many["targets"] if t["key"] == "first_chunk_max_ms")
        rows.append(("%d TCP displays: %s" % (displays, first["name"].replace("every display has the ", "")),
                     _ms(first["value"], 1), "≤ 20 ms", first["met"]))
        clock_p99 = many["clock"]["abs_error_us"]["p99"] / 1000
        rows.append(("%d TCP displays: clock error p99" % displays, _ms(clock_p99), "≤ 1 ms", clock_p99 <= 1.0))
        memory = many["server"]["vm_hwm_kb"] / 1024
        rows.append(("server peak memory with %d displays" % displays, "%.1f MB" % memory, "≤ 64 MB", memory <= 64.0))
    fleet = steps.get("fleet")
    if fleet:
        worst = fleet["start_at"]["abs_offset_ms"]["max"]
        rows.append(("%d kiosks, startAt: latest start − the time asked for" % fleet["kiosks"], _ms(worst),
                     "≤ 5 ms", worst <= 5.0))
    return (rows + acoustic_step.checks(steps.get("acoustic")) + stream_report.checks(steps.get("stream")) +
            life_step.checks(steps.get("life")) + any_voice_step.checks(steps.get("any_voice")))


def summary(figures):
    lines = ["%-62s %14s %10s  %s" % ("target", "measured", "target", "")]
    for what, measured, target, ok in checks(figures):
        lines.append("%-62s %14s %10s  %s" % (what[:62], measured, target, "met" if ok else "MISSED"))
    for step, error in figures["errors"].items():
        lines.append("step %s failed: %s" % (step, error))
    return "\n".join(lines)


def _sync_section(sync, out):
    lines = ["## 1. Sync error", "",
             "A server on the virtual sink and headless displays, each drawing as fast as it can with a random "
             "28–117 ms stall before every frame. Error = the audio position a display used for a frame − the "
             "position at the DAC at the instant the frame is seen (truth: the virtual DAC's own record, "
             "`avspeechd --truth-log`). Every frame follows a stall. " + " ".join(
                 "Session '%s': %s in %.1f s%s%s." % (
                     name, "a live voice (festival's, played into a PulseAudio source that avspeechd captures with "
                     "`--input-device`)" if name == "live" else "the same voice sent as a WAV file with its transcript "
                     "(`avspeech say --audio`)" if name == "file" else "%d characters spoken" % session["text_characters"],
                     session["speech_seconds"],
                     ", the sink's clock drifting %+g ppm" % session["drift_ppm"] if session["drift_ppm"] else "",
                     ", avspeechd using %.1f %% of a core meanwhile" % (100 * session["server_cpu_share"])
                     if "server_cpu_share" in session else "")
                 for name, session in sync["sessions"].items()), "",
             "| display | frames | \\|error\\| p50 | p99 | max | mean (signed) | frames over 1 ms | over the target | "
             "viseme = true viseme |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for d in sync["displays"].values():
        lines.append("| %s | %d | %s | %s | %s | %s | %d | %d (target %g ms) | %.1f %% of %d |" % (
            d["title"], d["frames_playing"], _ms(d["p50_ms"]), _ms(d["p99_ms"]), _ms(d["max_ms"]),
            _ms(d["mean_signed_ms"]), d["frames_over_1ms"], d["frames_over_target"], d["target_ms"],
            100 * d["viseme_equal_share"], d["viseme_frames"]))
    if not sync["time_namespaces"]:
        lines += ["", "Time namespaces were not available on this machine: the offset-clock display did not run."]
    browsers = [(n, d) for n, d in sync["displays"].items() if "browser" in d]
    if browsers:
        lines += ["", "Browser displays: Debian's headless chromium (software rendering) showing avspeechd's page, "
                  "the face drawn by the WebAssembly module, at its own frame rate (no stalls are made). Their clock is "
                  "`performance.now()` (5 µs resolution, the page cross-origin isolated); the truth maps it to the "
                  "server's through the page's time origin. Time the module took per frame (pose and paint, without "
                  "the canvas upload): " + "; ".join(
                      "%d×%d p50 %s, p99 %s (%d frames)" % (d["browser"]["canvas"][0], d["browser"]["canvas"][1],
                                                            _ms(d["browser"]["frame_p50_ms"]),
                                                            _ms(d["browser"]["frame_p99_ms"]), d["browser"]["frames"])
                      for _, d in browsers) + "."]
    lines += ["", "Frames drawn while the DAC played but showing no speech: " + ", ".join(
        "%s %d" % (n, d["frames_still_while_heard"]) for n, d in sync["displays"].items()) + ".", "",
              _image(sync["plot_over_time"], out, "sync error over time"), "",
              _image(sync["plot_histogram"], out, "sync error histogram"), ""]
    return lines


def _engine_section(engine):
    latency, rtf = engine["latency"], engine["rtf"]
    lines = ["## 2. Latency: Speak request → first sample at the sink", "",
             "| text | requests | p50 | p99 | max | first sample at the DAC − latency, p50 | p50 without the prosody track |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    for key in ("sentence", "long"):
        c = latency.get(key)
        if not c:
            continue
        s = c["first_sample_to_sink_ms"]
        bare = c.get("first_sample_to_sink_without_prosody_ms", {}).get("p50")
        lines.append("| %s | %d | %s | %s | %s | %s | %s |" % (
            c["text"], s["n"], _ms(s["p50"]), _ms(s["p99"]), _ms(s["max"]),
            _ms(c["first_sample_at_dac_minus_latency_ms"]["p50"]), "" if bare is None else _ms(bare)))
    cli = latency.get("espeak_ng_command")
    if cli:
        lines.append("| `espeak-ng --stdout`, first byte (same sentence) | %d | %s | %s | %s | |" % (
            cli["first_byte_ms"]["n"], _ms(cli["first_byte_ms"]["p50"]), _ms(cli["first_byte_ms"]["p99"]),
            _ms(cli["first_byte_ms"]["max"])))
    lines += ["", "## 3. Synthesis throughput", "",
              "Real-time factor = seconds of audio per second of CPU, median over %d processes per side, %d words "
              "(%.1f s of audio), pinned to one CPU." % (engine["config"]["rtf_processes"], rtf["paragraph_words"],
                                                         rtf["audio_s"]), "",
              "| side | audio s / CPU s (median) |", "|---|---:|",
              "| raw libespeak-ng | %.1f |" % rtf["raw"]["audio_s_per_cpu_s"]["p50"],
              "| our engine | %.1f |" % rtf["engine"]["audio_s_per_cpu_s"]["p50"]]
    if "engine_without_prosody" in rtf:
        lines.append("| our engine without its prosody track | %.1f |" % rtf["engine_without_prosody"]["audio_s_per_cpu_s"]["p50"])
    lines += ["", "Engine overhead: **%+.1f %%** of CPU (paired median %+.1f %%, fastest calls %+.1f %%)." % (
                  rtf["overhead_cpu_percent"], rtf["overhead_cpu_paired_median_percent"],
                  rtf["overhead_cpu_fastest_call_percent"]), ""]
    if "engine_without_prosody" in rtf:
        lines += ["Without its prosody track (aubio's pitch detection, 100 frames a second): **%+.1f %%**; the "
                  "track costs %.3f %% of a core while speaking." % (rtf["overhead_cpu_without_prosody_percent"],
                                                                     rtf["prosody_core_percent"]), ""]
    return lines


def _render_section(render):
    lines = ["## 4. Rendering", "",
             "Headless (`OffscreenFace`), %d frames per row walking through a fixed %.1f s timeline; anti-aliasing: "
             "%s. Compose = the motion model, the expression layer and the face's life; render = drawing the face into the frame; -still: the face's life off (head and eyes straight ahead, today's drawing before it moved)." % (
                 render["frames"], render["timeline_seconds"], render["antialiasing"]), "",
             "| size | motion | compose p50 | compose p99 | render p50 | render p99 | render max | render CPU p50 |",
             "|---|---|---:|---:|---:|---:|---:|---:|"]
    for r in render["results"]:
        lines.append("| %d×%d | %s | %s | %s | %s | %s | %s | %s |" % (
            r["width"], r["height"], r["motion"], _ms(r["compose_ms"]["p50"]), _ms(r["compose_ms"]["p99"]),
            _ms(r["render_ms"]["p50"]), _ms(r["render_ms"]["p99"]), _ms(r["render_ms"]["max"]),
            _ms(r["render_cpu_ms"]["p50"])))
    return lines + [""]


def _many_section(many):
    config, server = many["config"], many["server"]
    # The TCP displays' figures are at the top level; the WebSocket displays' (when the step ran
    # some) under "websocket", with the same keys: shown side by side.
    groups = [("TCP", config["displays"], many)]
    if many.get("websocket"):
        groups.append(("WebSocket", many["websocket"]["displays"], many["websocket"]))
    described = " and ".join("%d on %s" % (n, name) for name, n, _ in groups)
    lines = ["## 5. Many displays", "",
             "Light display connections, %s (each keeps the display's clock estimate and timeline state), on one "
             "server while it speaks %d utterances; %d of %d displays ready in %.2f s." % (
                 described, config["utterances"], many["connect"]["displays_ready"],
                 sum(n for _, n, _ in groups), many["connect"]["seconds"]), ""]
    if len(groups) > 1:
        lines += ["The WebSocket displays connect among the TCP ones, spread evenly, to the server's web listener "
                  "(`/ws`, binary messages); their receive times are the kernel's stamps as on TCP.", ""]
    lines += ["| figure | " + " | ".join("%s p50 | p99 | max" % name for name, _, _ in groups) + " |",
              "|---|" + "---:|---:|---:|" * len(groups)]
    rows = [("Speak written → the segment with a display's first timeline chunk left (packet capture on lo)",
             lambda g: g["first_chunk"].get("from_speak_sent_ms", {"n": 0}), 1, 2),
            ("Speak written → a display's first timeline chunk (kernel receive stamp; an upper bound)",
             lambda g: g["first_chunk"]["from_speak_ms"], 1, 2),
            ("the same, when the benchmark's one thread read it", lambda g: g["first_chunk"]["from_speak_read_ms"], 1, 2),
            ("first chunk relative to the first sample heard (negative: before)",
             lambda g: g["first_chunk"]["from_started_ms"], 1, 2),
            ("clock estimate \\|error\\|", lambda g: g["clock"]["abs_error_us"], 1000, 3),
            ("the estimator's own bound", lambda g: g["clock"]["bound_us"], 1000, 3)]
    for label, figure, divisor, digits in rows:
        cells = []
        for _, _, g in groups:
            s = figure(g)
            cells += [_ms(s[k] / divisor if s["n"] else None, digits) for k in ("p50", "p99", "max")]
        lines.append("| %s | %s |" % (label, " | ".join(cells)))
    lines.append("")
    for name, _, g in groups:
        first, clock = g["first_chunk"], g["clock"]
        lines.append("%s: chunks missing %d, incomplete timelines %d, displays lost %d; clock readings within their "
                     "bound: %d of %d." % (name, first["missing"], first["incomplete"], first["displays_lost"],
                                           clock["within_bound"], clock["abs_error_us"]["n"]))
    lines += ["", "Server: %.1f %% of one core while speaking (%.2f CPU s in %.1f s); memory VmRSS %.1f MB before the "
              "displays, %.1f MB with them, peak (VmHWM) %.1f MB." % (
                  server["cpu_percent_of_one_core"], server["cpu_s"], server["speaking_s"],
                  server["vm_rss_before_displays_kb"] / 1024, server["vm_rss_with_displays_kb"] / 1024,
                  server["vm_hwm_kb"] / 1024)]
    return lines + [""]


def _fleet_section(fleet, out):
    rt, arrival, at, memory = (fleet["broker_round_trip_ms"], fleet["on_arrival_spread_ms"], fleet["start_at"],
                               fleet["memory_per_kiosk_mb"])
    lines = ["## 6. A fleet on one broker", "",
             "%d avspeechd kiosks on the virtual sink, all on one Mosquitto broker on loopback (%d came online in "
             "%.1f s); %d rounds of one speak command on the fleet topic run on arrival, and one with a startAt %d ms "
             "ahead. Each kiosk's STARTED time is its own audio clock's anchor; all kiosks share this machine's "
             "steady clock, so they compare directly." % (
                 fleet["kiosks"], fleet["kiosks"], fleet["online_after_s"], fleet["rounds"], fleet["lead_ms"]), "",
             "| figure | p50 | p99 | max |", "|---|---:|---:|---:|",
             "| broker round trip (QoS 1 publish → back to its own subscriber) | %s | %s | %s |" % (
                 _ms(rt["p50"]), _ms(rt["p99"]), _ms(rt["max"])),
             "| on arrival: spread of STARTED across the kiosks, per round | %s | | %s |" % (
                 _ms(arrival["p50"], 1), _ms(arrival["max"], 1)),
             "| startAt: spread of STARTED across the kiosks, per round | %s | | %s |" % (
                 _ms(at["spread_ms"]["p50"]), _ms(at["spread_ms"]["max"])),
             "| startAt: \\|STARTED − the time asked for\\|, every kiosk and round | %s | %s | %s |" % (
                 _ms(at["abs_offset_ms"]["p50"]), _ms(at["abs_offset_ms"]["p99"]), _ms(at["abs_offset_ms"]["max"])),
             "", "Memory per kiosk process: RSS p50 %.1f MB (max %.1f MB); PSS p50 %.1f MB, all %d kiosks %.0f MB." % (
                 memory["rss_p50"], memory["rss_max"], memory["pss_p50"], fleet["kiosks"], memory["pss_total"]), "",
             _image(fleet["plot"], out, "startAt offsets"), ""]
    return lines


def markdown(figures, out):
    m = figures["machine"]
    lines = ["# avspeech measurement report%s" % (" (smoke run: figures are not meaningful)" if figures["smoke"] else ""),
             "", "Date: %s. Machine: %s CPUs (%s), %s GiB, %s, %s, eSpeak NG %s. Load average at start %s, at end %s." % (
                 m["date"], m["nproc"], m["cpu_model"], m["memory_gib"], m["os"], m["kernel"], m["espeak_ng"],
                 m["load_average_start"], m.get("load_average_end", "?")),
             "", "Step durations: " + ", ".join("%s %.0f s" % kv for kv in figures["seconds"].items()) + ".", "",
             "## Targets", "", "| target | measured | wanted | |", "|---|---:|---:|---|"]
    for what, measured, target, ok in checks(figures):
        lines.append("| %s | %s | %s | %s |" % (what, measured, target, _met(ok)))
    for step, error in figures["errors"].items():
        lines += ["", "**Step %s could not be measured:** %s" % (step, error)]
    lines.append("")
    return "\n".join(lines + sections(figures["steps"], out)) + "\n"


def sections(steps, out):
    """The section of every step measured, with images relative to out."""
    lines = []
    if "sync" in steps:
        lines += _sync_section(steps["sync"], out)
    if "engine" in steps:
        lines += _engine_section(steps["engine"])
    if "render" in steps:
        lines += _render_section(steps["render"])
    if "many_displays" in steps:
        lines += _many_section(steps["many_displays"])
    if "soak" in steps:
        lines += soak_step.section(steps["soak"], out)
    if "fleet" in steps:
        lines += _fleet_section(steps["fleet"], out)
    if "picture" in steps:
        p = steps["picture"]
        lines += ["## 7. A picture of the speech", "",
                  "\"%s\" (%.2f s): the waveform as played, the phonemes and visemes of its timeline, and the mouth "
                  "the display's own motion model (coarticulation) draws, sampled at 200 frames per second, on one "
                  "time axis." % (p["sentence"], p["seconds"]), "", _image(p["png"], out, "speech picture"), ""]
    if "acoustic" in steps:
        lines += acoustic_step.section(steps["acoustic"], out)
    if "stream" in steps:
        lines += stream_report.section(steps["stream"], out)
    if "life" in steps:
        lines += life_step.section(steps["life"], out)
    if "any_voice" in steps:
        lines += any_voice_step.section(steps["any_voice"], out)
    return lines
