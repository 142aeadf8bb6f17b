"""The suite's any_voice step: lip sync for audio eSpeak NG did not make (issue 24),
measured by bench/any_voice/any_voice_measure.py: festival speaks the tuning and held-out
sentences, `avspeech render --audio` finds their phonemes with the transcript and without,
and the timelines are compared with festival's phones, moved onto the sound. Its rows for
the targets table, its report section and its plots live here, so that the suite's shared
files only call them."""
import os
import subprocess
import sys

import plots

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "any_voice"))

TARGET_P50_MS, TARGET_P90_MS = 15.0, 40.0
TARGET_CLASS_RIGHT = 0.75
TARGET_BILABIALS_PP = 0.90
HEADLINE = "held-out"
MODE_TITLES = {"transcript": "with transcript", "no-transcript": "without transcript",
               "live": "without transcript, live look-ahead"}
CLASS_SHORT = {"stops": "stops", "fricatives/affricates": "fricatives", "nasals": "nasals",
               "vowels/diphthongs": "vowels", "liquids/glides": "liquids", "pauses": "pauses"}


def run(args, binaries, out, source, log):
    import any_voice_measure as measure
    directory = os.path.join(out, "any_voice")
    log("any_voice: festival's voices through avspeech render --audio, with the transcript and without")
    figures = measure.run(binaries.cli, binaries.data_dir,
                          os.path.join(args.build_dir, "bench", "acoustic", "avspeech_acoustic_check"), source,
                          directory, smoke=args.smoke, log=log)
    modes = figures["modes"]
    for mode, m in modes.items():
        if m["failed"]:
            log("  %s: %d of %d renders failed, e.g. %s" % (mode, m["failed"], m["failed"] + m["renders"],
                                                            m["failures"][0]))
    if all(m["renders"] == 0 for m in modes.values()):
        raise RuntimeError("avspeech render --audio failed on every utterance: " + "; ".join(
            m["failures"][0] for m in modes.values() if m["failures"]))
    for v, f in figures["festival_vs_sound"].items():
        stops = f["classes"].get("stop closure", {})
        log("  truth %s: %d of %d festival boundaries moved onto the sound; stop closures: festival − sound p50 "
            "%s ms" % (v, f["moved"], f["boundaries"], _num(stops.get("signed_p50_ms"), "%+.1f")))
    for name in list(figures["voices"]) + list(figures["sets"]):
        group = figures["voices"].get(name) or figures["sets"][name]
        b = group.get("boundaries")
        if b:
            log("  %-8s with transcript: |start − truth| p50 %s p90 %s ms (%d of %d phones paired)" % (
                name, _num(b["abs_p50_ms"]), _num(b["abs_p90_ms"]), b["n"], b["truth_n"]))
        for mode in measure.MODES:
            m = group.get(mode)
            if m:
                log("  %-8s %-18s viseme class right %s of %d frames, p b m showing PP %s of %d" % (
                    name, MODE_TITLES[mode], _share(m["class_right_share"]), m["frames"],
                    _share(m["bilabials_pp_share"]), m["bilabials"]))
    for mode, m in modes.items():
        if m["renders"]:
            log("  %-18s CPU %.3f s per audio s (real-time factor %.1f), %d renders" % (
                MODE_TITLES[mode], m["cpu_per_audio_s"], m["rtf_audio_per_cpu"], m["renders"]))
    figures["plot_errors"] = os.path.join(out, "any-voice-boundary-errors.png")
    figures["plot_classes"] = os.path.join(out, "any-voice-viseme-classes.png")
    figures["plot_truth"] = os.path.join(out, "any-voice-truth.png")
    if any(g.get("boundaries") for g in figures["sets"].values()):
        _plot_errors(figures["plot_errors"], figures)
    else:
        figures.pop("plot_errors")
    _plot_classes(figures["plot_classes"], figures)
    _plot_truth(figures["plot_truth"], directory, figures)
    return figures


def _num(value, fmt="%.1f"):
    return "n/a" if value is None else fmt % value


def _share(value):
    return "n/a" if value is None else "%.1f %%" % (100 * value)


def checks(any_voice):
    """Rows (what, measured, target, met) for the targets table: the held-out set's."""
    if not any_voice:
        return []
    s = any_voice["sets"].get(HEADLINE, {})
    voices = ", ".join(s.get("voices", []))
    rows = []
    b = s.get("boundaries")
    for p, target in (("p50", TARGET_P50_MS), ("p90", TARGET_P90_MS)):
        value = b["abs_%s_ms" % p] if b else None
        what = "any voice, with transcript: |phoneme start − truth| %s, held-out" % p
        if p == "p50":
            what += " (%s%s)" % (voices, "; %d of %d phones paired" % (b["n"], b["truth_n"]) if b else "")
        rows.append((what, _num(value) + " ms" if value is not None else "not measured", "≤ %g ms" % target,
                     value is not None and value <= target))
    # Without the transcript: at the default look-ahead, and at the live capture's shorter one.
    for mode in ("no-transcript", "live"):
        m = s.get(mode)
        title = MODE_TITLES[mode] + (" (%d ms)" % any_voice["live_look_ahead_ms"] if mode == "live" else "")
        value = m["class_right_share"] if m else None
        rows.append(("any voice, %s: viseme class right, 10 ms frames, held-out (%s)" % (title, voices),
                     _share(value) if value is not None else "not measured", "≥ %g %%" % (100 * TARGET_CLASS_RIGHT),
                     value is not None and value >= TARGET_CLASS_RIGHT))
        value = m["bilabials_pp_share"] if m else None
        rows.append(("any voice, %s: true p b m showing PP, held-out%s" % (
            title, " (n %d)" % m["bilabials"] if m else ""), _share(value) if value is not None else "not measured",
                     "≥ %g %%" % (100 * TARGET_BILABIALS_PP), value is not None and value >= TARGET_BILABIALS_PP))
    # The lips against the sound itself, as the acoustic step judges eSpeak NG's: all voices.
    for mode, title in MODE_TITLES.items():
        lips = any_voice["modes"].get(mode, {}).get("lips")
        if lips:
            rows.append(("any voice, %s: lips shut on a sounding vowel (all voices, the acoustic check)" % title,
                         "%d of %d frames" % (lips["shut_on_vowel"], lips["vowel_frames"]), "0",
                         lips["shut_on_vowel"] == 0))
    return rows


def _stop_closures(any_voice):
    """How far from the sound festival's stop closures are, in words."""
    p50 = [f["classes"]["stop closure"]["signed_p50_ms"] for f in any_voice["festival_vs_sound"].values()
           if f["classes"].get("stop closure", {}).get("signed_p50_ms") is not None]
    if not p50:
        return "table below"
    return ("table below: festival's stop closures start a median %.0f–%.0f ms %s the sound before them stops "
            "sounding" % (min(abs(x) for x in p50), max(abs(x) for x in p50),
                          "before" if sum(p50) < 0 else "after"))


def _groups(any_voice):
    """(name, set, figures) rows: each voice, then each set pooled."""
    rows = [(v, f["set"], f) for v, f in any_voice["voices"].items()]
    for name, f in any_voice["sets"].items():
        if len(f["voices"]) > 1:
            rows.append(("%s (%s)" % (name, " + ".join(f["voices"])), name, f))
    return rows


def section(any_voice, out):
    """The report's section: boundaries, frames, cost, the truth against the sound, the plots."""
    sets = any_voice["sets"]
    lines = ["## Lip sync for any voice (audio from elsewhere)", "",
             "Speech eSpeak NG did not make, whose phones' times are known: festival (tests/scripts/"
             "festival_say.sh; every sentence of a voice in one festival process, the first one checked byte for "
             "byte against the script's). Tuning set: voice kal (16 kHz) speaking bench/any_voice/texts/%s "
             "(%d sentences); held-out set: voices ked (16 kHz) and slt (32 kHz) speaking texts/%s (%d other "
             "sentences), the headline figures. Each file goes through `avspeech render --audio IN.wav [TRANSCRIPT] "
             "--timeline OUT.json --voice %s` twice: with its sentence as the transcript (eSpeak NG's rendition "
             "aligned onto the audio) and without (phone recognition)." % (
                 sets["tuning"]["texts"], sets["tuning"]["sentences"], sets[HEADLINE]["texts"],
                 sets[HEADLINE]["sentences"], any_voice["voice_option"]), "",
             "The truth: festival's phones (data/visemes/arpabet-ipa.json to IPA), their boundaries moved onto the "
             "sound wherever the acoustic check (bench/acoustic/, as in the acoustic step) finds the change a "
             "boundary stands for (%s); the others stay where festival put them. Visemes: "
             "data/visemes/espeak-ipa.json with the en-us entries first, as common/viseme_mapping.cpp looks them "
             "up." % _stop_closures(any_voice), "",
             "### With the transcript: each phoneme's start against the truth", "",
             "Festival's and eSpeak NG's phone sequences differ (lexicons, schwas), so the two are aligned by edit "
             "distance (same symbol 0, same class 0.5, another class 1.6, a gap 1) and only pairs within one class "
             "are compared; *paired* is their share of the true phones (the first, the leading pause, left out). "
             "Cells: \\|timeline start − true start\\| p50 / p90 in ms (n). Targets: p50 ≤ %g ms, p90 ≤ %g ms." % (
                 TARGET_P50_MS, TARGET_P90_MS), "",
             "| voice | set | paired | all | " + " | ".join(CLASS_SHORT[c] for c in any_voice["phone_classes"]) +
             " | all, against festival's own times |",
             "|---|---|---:|---:|" + "---:|" * len(any_voice["phone_classes"]) + "---:|"]

    def cell(s):
        return "%s / %s (%d)" % (_num(s["abs_p50_ms"]), _num(s["abs_p90_ms"]), s["n"]) if s and s["n"] else "–"

    for name, set_name, f in _groups(any_voice):
        b = f.get("boundaries")
        if not b:
            empty = " | " * len(any_voice["phone_classes"])
            lines.append("| %s | %s | not measured | | %s |" % (name, set_name, empty))
            continue
        lines.append("| %s | %s | %.0f %% of %d | %s | %s | %s |" % (
            name, set_name, 100 * b["matched_share"], b["truth_n"], cell(b),
            " | ".join(cell(b["classes"][c]) for c in any_voice["phone_classes"]), cell(b["against_festival"])))
    lines += ["", "Signed p50 of timeline start − true start (ms; negative: the timeline is early), the bias an "
              "aligner could correct:", "",
              "| voice | all | " + " | ".join(CLASS_SHORT[c] for c in any_voice["phone_classes"]) + " |",
              "|---|---:|" + "---:|" * len(any_voice["phone_classes"])]
    for name, _, f in _groups(any_voice):
        b = f.get("boundaries")
        if b:
            lines.append("| %s | %s | %s |" % (name, _num(b["signed_p50_ms"], "%+.1f"), " | ".join(
                _num(b["classes"][c]["signed_p50_ms"], "%+.1f") for c in any_voice["phone_classes"])))
    lines += ["", "### Both modes: the viseme class of every 10 ms frame", "",
              "From the first true sound's start to the last one's end. *Class right*: the class (bench/any_voice/"
              "viseme-classes.json: %s) of the first viseme of the phoneme the timeline has at the frame's "
              "centre is the class of the first viseme of the true phone there (target ≥ %g %% without the "
              "transcript); *viseme right*: the same viseme; *as drawn*: the timeline's viseme track against the "
              "true phones put through the mapping's segments (a diphthong's second viseme from %s of it on); "
              "*festival's times*: class right against festival's own boundaries, none moved. "
              "*p b m with PP*: true bilabials during which the viseme track shows PP on at least one frame "
              "(target ≥ %g %%). Then the share right per true class." % (
                  ", ".join(any_voice["classes"]), 100 * TARGET_CLASS_RIGHT, "the firstShare",
                  100 * TARGET_BILABIALS_PP), "",
              "| voice | set | mode | frames | class right | viseme right | as drawn | festival's times | p b m with PP | " +
              " | ".join(any_voice["classes"]) + " |",
              "|---|---|---|---:|---:|---:|---:|---:|---:|" + "---:|" * len(any_voice["classes"])]
    for name, set_name, f in _groups(any_voice):
        for mode, title in MODE_TITLES.items():
            m = f.get(mode)
            if not m:
                lines.append("| %s | %s | %s | not measured |%s" % (name, set_name, title,
                                                                     " |" * (5 + len(any_voice["classes"]))))
                continue
            lines.append("| %s | %s | %s | %d | %s | %s | %s | %s | %s of %d | %s |" % (
                name, set_name, title, m["frames"], _share(m["class_right_share"]), _share(m["viseme_right_share"]),
                _share(m["drawn_class_right_share"]), _share(m.get("festival_times_class_right_share")),
                _share(m["bilabials_pp_share"]), m["bilabials"],
                " | ".join(_share(m["class_recall"][c]["right_share"]) for c in any_voice["classes"])))
    lines += ["", "### Cost", "",
              "CPU time (user + system) of each `avspeech render --audio` process, from its own rusage, start-up "
              "included, two at a time; real-time factor = seconds of audio per CPU second. The fit: CPU s = "
              "start-up + slope × audio s over the renders.", "",
              "| mode | renders | audio | CPU s per audio s | real-time factor | wall s per audio s | fit: start-up | "
              "fit: CPU s per audio s | failed |", "|---|---:|---:|---:|---:|---:|---:|---:|---|"]
    for mode in [m for m in MODE_TITLES if m in any_voice["modes"]]:
        m = any_voice["modes"][mode]
        failed = "%d (%s)" % (m["failed"], m["failures"][0]) if m["failed"] else "0"
        if not m["renders"]:
            lines.append("| %s | 0 | | | | | | | %s |" % (MODE_TITLES[mode], failed))
            continue
        lines.append("| %s | %d | %.1f s | %.4f | %.1f | %.4f | %s s | %s | %s |" % (
            MODE_TITLES[mode], m["renders"], m["audio_s"], m["cpu_per_audio_s"], m["rtf_audio_per_cpu"],
            m["wall_per_audio_s"], _num(m["fit_start_cpu_s"], "%.3f"), _num(m["fit_cpu_per_audio_s"], "%.4f"),
            failed))
    lines += ["", "### The lips against the sound", "",
              "Each render's poses (the coarticulation model, 200 frames a second, `render --poses`) against "
              "its audio, by the acoustic step's check (bench/acoustic/): a frame's lips are shut at a lip closure "
              "of 0.8 or more; a vowel sounds while the audio is within 15 dB of its peak. All three voices.", "",
              "| mode | frames on sounding vowels | lips shut on them | bilabials | never fully shut |",
              "|---|---:|---:|---:|---:|"]
    for mode in [m for m in MODE_TITLES if m in any_voice["modes"]]:
        lips = any_voice["modes"][mode].get("lips")
        if lips:
            lines.append("| %s | %d | %d | %d | %d |" % (MODE_TITLES[mode], lips["vowel_frames"],
                                                         lips["shut_on_vowel"], lips["bilabials"],
                                                         lips["never_shut"]))
    measured = sorted({c for f in any_voice["festival_vs_sound"].values() for c in f["classes"]})
    lines += ["", "### The truth: festival's boundaries against the sound", "",
              "Per kind of boundary the acoustic check measures: festival's time − the sound's landmark, p50 (ms), "
              "and how many were moved onto it (not when that would leave a phone under 5 ms). Boundaries it "
              "measures nothing at (after a pause, between two stops or two vowels, or no change found) keep "
              "festival's time.", "",
              "| voice | boundaries | moved | " + " | ".join(measured) + " |",
              "|---|---:|---:|" + "---:|" * len(measured)]
    for v, f in any_voice["festival_vs_sound"].items():
        lines.append("| %s | %d | %d | %s |" % (v, f["boundaries"], f["moved"], " | ".join(
            "%s (%d of %d)" % (_num(f["classes"][c]["signed_p50_ms"], "%+.1f"), f["classes"][c]["moved"],
                               f["classes"][c]["boundaries"]) if c in f["classes"] else "–" for c in measured)))
    lines.append("")
    for key, alt in (("plot_errors", "boundary errors"), ("plot_classes", "viseme classes"),
                     ("plot_truth", "festival against the sound")):
        if any_voice.get(key):
            lines += ["![%s](%s)" % (alt, os.path.relpath(any_voice[key], out)), ""]
    return lines


def _plot_errors(png, figures):
    """The |boundary error| distribution (CDF) per class, held-out set, transcript mode; the
    tuning set's all-class curve dashed."""
    rows = {}
    with open(figures["boundary_errors"], encoding="utf-8") as f:
        for line in f:
            if line.startswith("#"):
                continue
            set_name, _, _, cls, _, error, _ = line.rstrip("\n").split("\t")
            rows.setdefault((set_name, cls), []).append(abs(float(error)))
            rows.setdefault((set_name, "all"), []).append(abs(float(error)))
    series = []
    curves = [(HEADLINE, c, "lw 1.5") for c in figures["phone_classes"]]
    curves += [(HEADLINE, "all", "lw 3 lc rgb 'black'"), ("tuning", "all", "lw 2 dt 2 lc rgb '#777777'")]
    for set_name, cls, style in curves:
        values = sorted(rows.get((set_name, cls), []))
        if not values:
            continue
        path = png[:-4] + "-%s-%s.dat" % (set_name, cls.replace("/", "-"))
        with open(path, "w") as f:
            f.write("0\t0\n")
            for k, v in enumerate(values):
                f.write("%.3f\t%.5f\n" % (v, (k + 1) / len(values)))
        title = "%s, %s (n %d)" % ("held-out" if set_name == HEADLINE else "tuning", cls, len(values))
        series.append("%s using 1:2 with steps %s title %s" % (plots._quote(path), style, plots._quote(title)))
    targets = png[:-4] + "-targets.dat"
    with open(targets, "w") as f:
        f.write("%g\t0.5\tp50 target\n%g\t0.9\tp90 target\n" % (TARGET_P50_MS, TARGET_P90_MS))
    series.append("%s using 1:2 with points pt 9 ps 2 lc rgb '#d62728' title 'targets (p50 ≤ %g ms, p90 ≤ %g ms)'" % (
        plots._quote(targets), TARGET_P50_MS, TARGET_P90_MS))
    script = "\n".join([
        plots.TERMINAL % 600, "set output %s" % plots._quote(png), "set encoding utf8",
        "set title 'With the transcript: |timeline phoneme start − true start|, share of phones within x, by class "
        "(held-out voices %s)'" % " + ".join(figures["sets"][HEADLINE]["voices"]),
        "set grid", "set xlabel '|error| (ms)'", "set ylabel 'share of the paired phones'", "set xrange [0:100]",
        "set yrange [0:1]", "set key bottom right", "plot " + ", ".join(series)]) + "\n"
    plots._run(png[:-4] + ".gp", script)


def _plot_classes(png, figures):
    """Viseme class right and p b m with PP, per voice and set, both modes."""
    dat = png[:-4] + ".dat"
    with open(dat, "w") as f:
        for name, set_name, g in _groups(figures):
            values = []
            for key in ("class_right_share", "bilabials_pp_share"):
                for mode in ("transcript", "no-transcript"):  # the live look-ahead's are in the tables
                    m = g.get(mode)
                    values.append("%.2f" % (100 * m[key]) if m and m[key] is not None else "NaN")
            label = name if "(" in name else "%s (%s)" % (name, set_name)
            f.write("\"%s\"\t%s\n" % (label, "\t".join(values)))
    n = len(_groups(figures))
    common = ["set style data histograms", "set style histogram clustered gap 1", "set style fill solid 0.75 border -1",
              "set boxwidth 0.9", "set yrange [0:100]", "set grid y", "set key outside bottom center horizontal",
              "set xtics nomirror",
              "set xrange [-0.6:%g]" % (n - 0.4)]
    script = "\n".join([
        plots.TERMINAL % 500, "set output %s" % plots._quote(png), "set encoding utf8", "set datafile missing 'NaN'",
        "set multiplot layout 1,2 title 'Audio from elsewhere: the timeline against the truth, per voice (kal: tuning "
        "set; ked, slt: held-out)'"] + common + [
        "set title 'viseme class right, 10 ms frames'", "set ylabel '%'",
        "plot %s using 2:xtic(1) lc rgb '#1f77b4' title 'with transcript', '' using 3 lc rgb '#ff7f0e' "
        "title 'without transcript', %g with lines dt 2 lw 2 lc rgb '#d62728' title 'target (without)', "
        "'' using ($0 - 1.0/6):($2 + 2):(sprintf('%%.0f', $2)) with labels notitle, "
        "'' using ($0 + 1.0/6):($3 + 2):(sprintf('%%.0f', $3)) with labels notitle" % (
            plots._quote(dat), 100 * TARGET_CLASS_RIGHT),
        "set title 'true p b m showing PP'",
        "plot %s using 4:xtic(1) lc rgb '#1f77b4' title 'with transcript', '' using 5 lc rgb '#ff7f0e' "
        "title 'without transcript', %g with lines dt 2 lw 2 lc rgb '#d62728' title 'target (without)', "
        "'' using ($0 - 1.0/6):($4 + 2):(sprintf('%%.0f', $4)) with labels notitle, "
        "'' using ($0 + 1.0/6):($5 + 2):(sprintf('%%.0f', $5)) with labels notitle" % (
            plots._quote(dat), 100 * TARGET_BILABIALS_PP),
        "unset multiplot"]) + "\n"
    plots._run(png[:-4] + ".gp", script)


def _plot_truth(png, directory, figures):
    """The first sentence of each voice: its waveform, festival's boundaries and the ones moved
    onto the sound."""
    import any_voice_measure as measure
    panels = []
    for v in figures["voices"]:
        prefix = os.path.join(directory, v, "01")
        segs = measure.read_segs(prefix + ".segs")
        landmarks = measure.read_landmarks(os.path.join(directory, "festival-vs-sound.tsv")).get("%s-01" % v, [])
        starts, _ = measure.correct_truth(segs, landmarks)
        boundaries = png[:-4] + "-%s.tsv" % v
        with open(boundaries, "w", encoding="utf-8") as f:
            for (phone, start, _), moved in zip(segs, starts):
                f.write("%.5f\t%.5f\t%s\n" % (start, moved, phone))
        waveform = png[:-4] + "-%s.dat" % v
        subprocess.run(["sox", prefix + ".wav", "-t", "dat", waveform], check=True)
        # 1.2 s from the middle of the sentence's speech: 20-30 ms must be visible.
        sounds = [(a, b) for p, a, b in segs if p != "pau"]
        middle = (sounds[0][0] + sounds[-1][1]) / 2 if sounds else segs[-1][2] / 2
        panels.append((v, waveform, boundaries, max(0.0, middle - 0.6), middle + 0.6))
    lines = [plots.TERMINAL % (280 * len(panels)), "set output %s" % plots._quote(png), "set encoding utf8",
             "set datafile commentschars ';#'",
             "set multiplot layout %d,1 title %s" % (len(panels), plots._quote(
                 "The truth: festival's phone starts (red) and the same moved onto the sound (green, dashed), the "
                 "middle 1.2 s of the first sentence of each voice")),
             "set grid x", "set yrange [-1:1.25]", "set ylabel 'amplitude'", "unset key", "set lmargin 10"]
    for v, waveform, boundaries, begin, end in panels:
        lines += ["set title %s" % plots._quote("%s: \"%s\"" % (v, _sentence(directory, v))),
                  "set xrange [%g:%g]" % (begin, end), "set xlabel 'seconds'", "set xtics 0.05",
                  "plot %s using 1:2 with lines lc rgb '#555555', %s using 1:(-1):(0):(2) with vectors nohead "
                  "lc rgb '#d62728', '' using 2:(-1):(0):(2) with vectors nohead dt 2 lw 2 lc rgb '#2ca02c', "
                  "'' using 1:(1.12):3 with labels left offset 0.2,0 font ',8'" % (
                      plots._quote(waveform), plots._quote(boundaries))]
    lines.append("unset multiplot")
    plots._run(png[:-4] + ".gp", "\n".join(lines) + "\n")


def _sentence(directory, voice):
    with open(os.path.join(directory, voice, "festival.scm"), encoding="utf-8") as f:
        for line in f:
            if line.startswith("(set! utt (Utterance Text "):
                return line[len("(set! utt (Utterance Text \""):].rsplit("\"))", 1)[0].strip().replace("\\\"", "\"")
    return ""
