"""The suite's soak step (`bench/run-suite.sh --only soak`; not run by default, nor in CI):
runs avspeech_soak for --soak-minutes with --soak-displays displays, plots the server's
memory, descriptors and CPU over time with gnuplot, and writes the report's section,
which says whether anything grew."""
import json
import os
import subprocess

TERMINAL = "set terminal pngcairo size 1200,900 font 'DejaVu Sans,10'"


def run(args, binaries, out, log):
    minutes = 0.5 if args.smoke else args.soak_minutes
    log("soak: avspeech_soak, %d displays for %g min" % (args.soak_displays, minutes))
    json_path, series = os.path.join(out, "soak.json"), os.path.join(out, "soak.dat")
    command = [os.path.join(args.build_dir, "bench", "soak", "avspeech_soak"), "--daemon", binaries.daemon,
               "--displays", str(args.soak_displays), "--minutes", str(minutes), "--json", json_path,
               "--series", series, "--sample-s", "1" if minutes < 5 else "10"]
    with open(os.path.join(out, "soak.log"), "w") as step_log:
        done = subprocess.run(command, stdout=step_log, stderr=subprocess.STDOUT)
    if done.returncode != 0:
        raise RuntimeError("avspeech_soak exited with %d (see soak.log)" % done.returncode)
    with open(json_path) as f:
        figures = json.loads(f.read())
    figures["series"] = series
    figures["png"] = os.path.join(out, "soak.png")
    plot(figures["png"], series, "avspeechd under a %g-minute soak with %d displays" % (minutes, args.soak_displays))
    log("  %s: rss %.1f -> %.1f MiB, descriptors %g -> %g, cpu %.1f -> %.1f %%"
        % (figures["verdict"], figures["rss_base_mb"], figures["rss_end_mb"], figures["descriptors_base"],
           figures["descriptors_end"], figures["cpu_base_percent"], figures["cpu_end_percent"]))
    return figures


def plot(png, series, title):
    q = "'" + series.replace("'", "''") + "'"
    script = "\n".join([
        TERMINAL, "set output '%s'" % png.replace("'", "''"), "set multiplot layout 3,1 title '%s'" % title,
        "set grid", "set xlabel 'minutes'", "unset key",
        "set title 'resident memory'", "set ylabel 'MiB'", "set yrange [0:*]",
        "plot %s using ($1/60):2 with linespoints pt 7 ps 0.3 lc rgb '#1f77b4'" % q,
        "set title 'open descriptors'", "set ylabel 'descriptors'",
        "plot %s using ($1/60):3 with linespoints pt 7 ps 0.3 lc rgb '#2ca02c'" % q,
        "set title 'CPU (percent of one core, over each sample interval)'", "set ylabel '%'",
        "plot %s using ($1/60):4 with linespoints pt 7 ps 0.3 lc rgb '#d62728'" % q,
        "unset multiplot"]) + "\n"
    script_path = png[:-4] + ".gp"
    with open(script_path, "w") as f:
        f.write(script)
    done = subprocess.run(["gnuplot", script_path], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if done.returncode != 0:
        raise RuntimeError("gnuplot failed on %s: %s" % (script_path, done.stdout[-1500:]))


def section(soak, out):
    return ["## 7. Soak", "",
            "%d light displays connected throughout, a new display connecting every second and staying 3 s "
            "(%d reconnections), a control client speaking one sentence after another with word events "
            "(%d utterances), and a hostile mix: %d displays asking for the voices and never reading, %d garbage "
            "connections, %d idle sockets, %d frames begun and never finished, %d wrong tokens; %.1f minutes, "
            "%d samples. Displays lost: %d%s." % (
                soak["displays"], soak["reconnections"], soak["utterances"], soak["hostile_non_readers"],
                soak["hostile_garbage"], soak["hostile_idle"], soak["hostile_half_frames"],
                soak["hostile_wrong_tokens"], soak["minutes"], soak["samples"], soak["displays_lost"],
                (" (first: %s)" % soak["first_loss"]) if soak["displays_lost"] else ""), "",
            "| | 10-30 % into the run (median) | last 20 % (median) |", "|---|---:|---:|",
            "| resident memory | %.1f MiB | %.1f MiB (peak %.1f) |" % (soak["rss_base_mb"], soak["rss_end_mb"],
                                                                     soak["rss_peak_mb"]),
            "| open descriptors | %g | %g |" % (soak["descriptors_base"], soak["descriptors_end"]),
            "| CPU, %% of one core | %.1f | %.1f |" % (soak["cpu_base_percent"], soak["cpu_end_percent"]), "",
            "Verdict: **%s**. avspeechd %s." % (soak["verdict"], soak["daemon_exit"]), "",
            "![soak](%s)" % os.path.relpath(soak["png"], out), ""]
