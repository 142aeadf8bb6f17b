"""The suite's life step: the face's head motion, gaze and blinks (client/core/life/) measured
as the human studies measure people. It renders a paragraph with `avspeech render
--timeline` (the timeline carries the server's prosody track), and avspeech_life_bench
samples the display's own life over it and over two minutes of silence. Its rows for the
targets table, its report section and its plot live here, so that the suite's shared files
only call them. The render step measures the drawing's cost with the head moving and still."""
import json
import os
import subprocess

import plots

PARAGRAPH = ("The library opens at nine. On weekdays it closes in ten minutes, and on Sundays it stays shut. "
             "Would you like me to reserve a table for you? Our staff were mending the roof all week, so the "
             "upper floor is closed until Monday. Thank you for waiting, and enjoy your visit.")
# Human figures (data/faces/default.json's note has the sources).
BLINKS_SPEAKING = (10.5, 32.5)   # per minute, conversation, 95 % of adults (Doughty 2001); mean 26
BLINKS_REST = (8.0, 21.0)        # per minute, silence (Doughty 2001); mean 17
HEAD_SD_DEG = (0.5, 6.0)         # "a few degrees" of standard deviation per axis while speaking
F0_CORRELATION = 0.5             # Yehia et al. 2002 report about 0.7
SYNC_ERROR_MS = 0.1              # about the sync step's p99 for a native display on one machine


def run(args, binaries, out, source, log):
    directory = os.path.join(out, "life")
    os.makedirs(directory, exist_ok=True)
    timeline = os.path.join(directory, "paragraph.json")
    text = PARAGRAPH.split(". ")[0] + "." if args.smoke else PARAGRAPH
    subprocess.run([binaries.cli, "render", text, "--timeline", timeline, "--data-dir", binaries.data_dir], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    dat = os.path.join(directory, "pitch.dat")
    json_path = os.path.join(out, "life.json")
    with open(os.path.join(out, "life.log"), "w") as step_log:
        subprocess.run([os.path.join(args.build_dir, "bench", "life", "avspeech_life_bench"), "--timeline", timeline,
                        "--data-dir", binaries.data_dir, "--json", json_path, "--pitch-dat", dat], check=True,
                       stdout=step_log, stderr=subprocess.STDOUT)
    with open(json_path) as f:
        figures = json.load(f)
    figures["text"] = text
    s, r = figures["speaking"], figures["rest"]
    log("life: speaking %.1f s: %.1f blinks/min (%.0f %% in pauses), head SD yaw %.2f pitch %.2f roll %.2f deg, "
        "r(head pitch, F0) %.2f; rest: %.1f blinks/min" % (
            s["seconds"], s["blinks_per_minute"], 100 * s["blinks_in_pauses_share"], s["head_yaw"]["sd_deg"],
            s["head_pitch"]["sd_deg"], s["head_roll"]["sd_deg"], s["head_pitch_f0_correlation"],
            r["blinks_per_minute"]))
    figures["plot"] = os.path.join(out, "life-head-pitch.png")
    _plot(figures["plot"], dat)
    return figures


def _plot(png, dat):
    script = "\n".join([
        plots.TERMINAL % 500, "set output %s" % plots._quote(png),
        "set title 'The head follows the voice: pitch (semitones above 100 Hz) and head pitch (degrees); blinks'",
        "set grid", "set xlabel 'time (s)'", "set ylabel 'semitones, degrees'", "set datafile missing 'NaN'",
        "plot %s using 1:2 with lines lc rgb '#1f77b4' title 'voice pitch (semitones)', "
        "'' using 1:3 with lines lc rgb '#d62728' lw 2 title 'head pitch (deg)', "
        "'' using 1:($5 > 0.05 ? -6 : NaN) with points pt 7 ps 0.4 lc rgb '#2ca02c' title 'eyes closing'" % plots._quote(dat)
    ]) + "\n"
    plots._run(png[:-4] + ".gp", script)


def _two_displays(life, error_ms):
    return min(life["two_displays"], key=lambda d: abs(d["clock_error_ms"] - error_ms))


def checks(life):
    """Rows (what, measured, target, met) for the targets table."""
    if not life:
        return []
    s, r = life["speaking"], life["rest"]
    rows = [("blinks per minute while speaking", "%.1f" % s["blinks_per_minute"], "%g–%g (people)" % BLINKS_SPEAKING,
             BLINKS_SPEAKING[0] <= s["blinks_per_minute"] <= BLINKS_SPEAKING[1]),
            ("blinks per minute at rest", "%.1f" % r["blinks_per_minute"], "%g–%g (people)" % BLINKS_REST,
             BLINKS_REST[0] <= r["blinks_per_minute"] <= BLINKS_REST[1]),
            ("blinks in or within 150 ms of a pause, speaking", "%.0f %%" % (100 * s["blinks_in_pauses_share"]), "most",
             s["blinks_in_pauses_share"] >= 0.5)]
    for axis in ("yaw", "pitch", "roll"):
        sd = s["head_" + axis]["sd_deg"]
        rows.append(("head %s SD while speaking" % axis, "%.2f°" % sd, "a few degrees", HEAD_SD_DEG[0] <= sd <= HEAD_SD_DEG[1]))
    rows.append(("r(head pitch, voice pitch)", "%.2f" % s["head_pitch_f0_correlation"], "≈ 0.7 (people)",
                 s["head_pitch_f0_correlation"] >= F0_CORRELATION))
    d = _two_displays(life, SYNC_ERROR_MS)
    rows.append(("two displays %g ms apart: head, gaze" % d["clock_error_ms"],
                 "%.3f°, %.3f°" % (d["head_max_deg"], d["gaze_max_deg"]), "the same within the clock's error",
                 life["same_instant_identical"] and d["head_max_deg"] < 0.1))
    return rows


def section(life, out):
    s, r = life["speaking"], life["rest"]

    def head(stretch):
        return ", ".join("%s SD %.2f° range %.2f°" % (a, stretch["head_" + a]["sd_deg"], stretch["head_" + a]["range_deg"])
                         for a in ("yaw", "pitch", "roll"))

    lines = ["## The face's life", "",
             "\"%s\" (%.1f s) as `avspeech render --timeline` wrote it, prosody track included, sampled 200 times a "
             "second through the display's own frame composer (avspeech_life_bench, seed %d), and 120 s of silence." % (
                 life["text"], s["seconds"], life["seed"]), "",
             "| | speaking | at rest | people |", "|---|---:|---:|---|",
             "| blinks per minute | %.1f | %.1f | 26 in conversation, 17 at rest (Bentivoglio et al. 1997) |" % (
                 s["blinks_per_minute"], r["blinks_per_minute"]),
             "| blinks in or within 150 ms of a pause | %.0f %% | | they cluster at pauses (Hall 1945) |" % (
                 100 * s["blinks_in_pauses_share"]),
             "| saccade interval p50 (n) | %.2f s (%d) | %.2f s (%d) | fixations of about a second (Lee et al. 2002) |" % (
                 s["saccade_interval_s"]["p50"], s["saccades"], r["saccade_interval_s"]["p50"], r["saccades"]),
             "| r(head pitch, voice pitch) | %.2f | | about 0.7 (Yehia et al. 2002) |" % s["head_pitch_f0_correlation"],
             "| r(head pitch, loudness) | %.2f | | |" % s["head_pitch_loudness_correlation"], "",
             "Head rotation while speaking: %s. At rest: %s." % (head(s), head(r)), "",
             "Two displays of one server whose clocks differ by the error shown: the largest difference of their "
             "poses over the paragraph (with no error at all the poses are equal to the bit: %s):" % (
                 "yes" if life["same_instant_identical"] else "**no**"), "",
             "| clock error | head | gaze | blink (0..1) | jaw (0..1) |", "|---:|---:|---:|---:|---:|"]
    for d in life["two_displays"]:
        lines.append("| %g ms | %.3f° | %.3f° | %.3f | %.3f |" % (d["clock_error_ms"], d["head_max_deg"],
                                                              d["gaze_max_deg"], d["blink_max"], d["jaw_max"]))
    lines += ["", "![head pitch and voice pitch](%s)" % os.path.relpath(life["plot"], out), ""]
    return lines
