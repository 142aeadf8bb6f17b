"""The suite's acoustic step: timeline boundaries and the mouth against the audio itself
(bench/acoustic/). For each language it renders a text with `avspeech render --wav
--timeline`, and for en-us the frames of every motion model (--poses, 200 fps); then
avspeech_acoustic_check measures, per class of boundary, |timeline - acoustic landmark|,
and the lips against the loudness. Its rows for the targets table, its report section and
its plot live here too, so that the suite's shared files only call them."""
import json
import os
import subprocess

import plots

LANGUAGES = ["en-us", "en-gb", "de", "fr", "es", "ru"]
MOTION_MODELS = ["step", "linear", "cosine", "spring", "coarticulation"]
TARGET_P50_MS, TARGET_P90_MS = 10.0, 20.0


def _text(source, language, smoke):
    with open(os.path.join(source, "bench", "acoustic", "texts", language + ".txt")) as f:
        text = " ".join(f.read().split())
    return text.split(". ")[0] + "." if smoke else text


def run(args, binaries, out, source, log):
    directory = os.path.join(out, "acoustic")
    os.makedirs(directory, exist_ok=True)
    command = [os.path.join(args.build_dir, "bench", "acoustic", "avspeech_acoustic_check")]
    words = {}
    for language in LANGUAGES:
        text = _text(source, language, args.smoke)
        words[language] = len(text.split())
        wav, timeline = (os.path.join(directory, "%s.%s" % (language, e)) for e in ("wav", "json"))
        render = [binaries.cli, "render", text, "--voice", language, "--wav", wav, "--timeline", timeline,
                  "--data-dir", binaries.data_dir]
        subprocess.run(render, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        command += ["--case", language, wav, timeline]
        if language == "en-us":
            for model in MOTION_MODELS:
                poses = os.path.join(directory, "en-us.%s.tsv" % model)
                subprocess.run(render[:-4] + ["--poses", poses, "--fps", "200", "--motion", model, "--data-dir",
                                              binaries.data_dir], check=True, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)
                command += ["--poses", "en-us", model, poses]
    # The photo face's lips, on its pixels, for the coarticulation model's frames.
    command += ["--photo-face", os.path.join(binaries.data_dir, "faces", "photo.json")]
    log("acoustic: %s (%s words)" % (", ".join(LANGUAGES), ", ".join(str(words[l]) for l in LANGUAGES)))
    json_path, offsets = os.path.join(out, "acoustic.json"), os.path.join(directory, "offsets.tsv")
    with open(os.path.join(out, "acoustic.log"), "w") as step_log:
        subprocess.run(command + ["--json", json_path, "--offsets", offsets], check=True, stdout=step_log,
                       stderr=subprocess.STDOUT)
    with open(json_path) as f:
        figures = json.load(f)
    figures["words"] = words
    for case in figures["cases"]:
        for c in case["classes"]:
            log("  %-6s %-26s n %4d  |offset| p50 %5.1f  p90 %5.1f ms" % (case["label"], c["class"], c["n"],
                                                                         c["abs_p50_ms"], c["abs_p90_ms"]))
        for lips in case["lips"]:
            log("  %-6s lips, %-14s shut on a sounding vowel: %d of %d frames; bilabials never shut: %d of %d" % (
                case["label"], lips["model"], lips["shut_on_vowel"], lips["vowel_frames"], lips["never_shut"],
                lips["bilabials"]))
    figures["plot"] = os.path.join(out, "acoustic-offsets.png")
    _plot(figures["plot"], offsets, [c["class"] for c in figures["cases"][0]["classes"]] if figures["cases"] else [])
    return figures


def _worst(acoustic):
    """Per class: (worst p50, its language, worst p90, its language, n over all languages)."""
    worst = {}
    for case in acoustic["cases"]:
        for c in case["classes"]:
            w = worst.setdefault(c["class"], [-1, "", -1, "", 0])
            if c["abs_p50_ms"] > w[0]:
                w[0], w[1] = c["abs_p50_ms"], case["label"]
            if c["abs_p90_ms"] > w[2]:
                w[2], w[3] = c["abs_p90_ms"], case["label"]
            w[4] += c["n"]
    return worst


def checks(acoustic):
    """Rows (what, measured, target, met) for the targets table."""
    if not acoustic:
        return []
    rows = []
    for name, (p50, p50_at, p90, p90_at, n) in _worst(acoustic).items():
        rows.append(("|timeline − sound| p50, %s (worst language of 6, n %d)" % (name, n),
                     "%.1f ms (%s)" % (p50, p50_at), "≤ %g ms" % TARGET_P50_MS, p50 <= TARGET_P50_MS))
        rows.append(("|timeline − sound| p90, %s" % name, "%.1f ms (%s)" % (p90, p90_at), "≤ %g ms" % TARGET_P90_MS,
                     p90 <= TARGET_P90_MS))
    for case in acoustic["cases"]:
        for lips in case["lips"]:
            rows.append(("lips shut on a sounding vowel, %s, %s" % (lips["model"], case["label"]),
                         "%d of %d frames" % (lips["shut_on_vowel"], lips["vowel_frames"]), "0",
                         lips["shut_on_vowel"] == 0))
            rows.append(("bilabials that never shut, %s" % lips["model"],
                         "%d of %d" % (lips["never_shut"], lips["bilabials"]), "0", lips["never_shut"] == 0))
    return rows


def section(acoustic, out):
    """The report's section: every language and class, the lips, the plot."""
    lines = ["## The timeline against the sound (acoustic check)", "",
             "`avspeech render` per language (%s words); for each boundary the timeline puts between two sounds, "
             "the change it should be, found in the recording alone within a window fixed around it by the two "
             "classes (bench/acoustic/: band levels, or between two voiced sounds the spectrum's shape; a "
             "flat–ramp–flat fit; a rise's and a formant transition's landmark where it starts, a fall's where it "
             "ends). Offset = timeline − landmark; *missed*: no change of that kind (≥ 6 dB in level, ≥ 3 dB RMS in "
             "shape) in the window." % ", ".join(
                 "%s %d" % kv for kv in acoustic["words"].items()), "",
             "| language | boundary | n | missed | signed p50 | \\|offset\\| p50 | p90 | max |",
             "|---|---|---:|---:|---:|---:|---:|---:|"]
    for case in acoustic["cases"]:
        for c in case["classes"]:
            lines.append("| %s | %s | %d | %d | %+.1f ms | %.1f ms | %.1f ms | %.1f ms |" % (
                case["label"], c["class"], c["n"], c["missed"], c["signed_p50_ms"], c["abs_p50_ms"], c["abs_p90_ms"],
                c["abs_max_ms"]))
    lines += ["", "Lips, every motion model on the en-us text at 200 frames per second, judged against the "
              "recording's loudness (a vowel sounds while within 15 dB of its peak; shut = lip_closure ≥ 0.8, fully "
              "shut ≥ 0.95):", "", "| model | frames on sounding vowels | lips shut on them | bilabials | never "
              "fully shut | shut before the sound stopped |", "|---|---:|---:|---:|---:|---:|"]
    for case in acoustic["cases"]:
        for l in case["lips"]:
            lines.append("| %s | %d | %d | %d | %d | %d |" % (l["model"], l["vowel_frames"], l["shut_on_vowel"],
                                                               l["bilabials"], l["never_shut"],
                                                               l["shut_before_silence"]))
    return lines + ["", "![offsets](%s)" % os.path.relpath(acoustic["plot"], out), ""]


def _plot(png, offsets_tsv, classes):
    """Every boundary's offset, by class (x) and language (colour), with the ±10 / ±20 ms bands."""
    index = {name: i for i, name in enumerate(classes)}
    by_language = {}
    with open(offsets_tsv) as f:
        for line in f:
            if line.startswith("#"):
                continue
            label, klass, _, _, offset = line.rstrip("\n").split("\t")
            if klass in index:
                by_language.setdefault(label, []).append((index[klass], float(offset)))
    series = []
    for n, (label, points) in enumerate(sorted(by_language.items())):
        path = png[:-4] + "-%s.dat" % label
        with open(path, "w") as f:
            for i, offset in points:
                f.write("%.3f\t%.3f\n" % (i + (n - 2.5) * 0.1, offset))
        series.append("%s using 1:2 with points pt 7 ps 0.4 title '%s'" % (plots._quote(path), label))
    tics = ", ".join("'%s' %d" % (name.replace("vowel after ", "V after "), i) for i, name in enumerate(classes))
    script = "\n".join([
        plots.TERMINAL % 600, "set output %s" % plots._quote(png), "set encoding utf8",
        "set title 'Timeline boundary - acoustic landmark, every boundary, by class and language'", "set grid y",
        "set ylabel 'offset (ms)'", "set xtics (%s) rotate by -25" % tics, "set xrange [-0.6:%g]" % (len(classes) - 0.4),
        "set yrange [-60:60]", "set key outside right",
        "plot " + ", ".join(series + ["10 with lines dt 2 lc rgb '#2ca02c' title '±10 ms'",
                                      "-10 with lines dt 2 lc rgb '#2ca02c' notitle",
                                      "20 with lines dt 3 lc rgb '#d62728' title '±20 ms'",
                                      "-20 with lines dt 3 lc rgb '#d62728' notitle"])]) + "\n"
    plots._run(png[:-4] + ".gp", script)
