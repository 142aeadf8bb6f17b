"""PNG plots for the report, drawn by gnuplot (package gnuplot-nox) from the data files the
suite wrote. Each function writes a gnuplot script next to its PNG (so a plot can be
re-drawn or changed by hand) and runs it."""
import os
import subprocess

TERMINAL = "set terminal pngcairo size 1200,%d font 'DejaVu Sans,10'"


def _run(script_path, script):
    with open(script_path, "w") as f:
        f.write(script)
    done = subprocess.run(["gnuplot", script_path], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if done.returncode != 0:
        raise RuntimeError("gnuplot failed on %s: %s" % (script_path, done.stdout[-1500:]))


def _quote(path):
    return "'" + path.replace("'", "''") + "'"


def _range(series, at_least):
    """The y range that shows every point of a "seconds error" file and ±at_least."""
    low, high = -at_least, at_least
    with open(series) as f:
        for line in f:
            value = float(line.split()[1])
            low, high = min(low, value * 1.05), max(high, value * 1.05)
    return low, high


def sync_error_over_time(png, displays):
    """displays: list of (title, series file of "seconds error_ms", target_ms)."""
    rows = len(displays)
    lines = [TERMINAL % (260 * rows), "set output %s" % _quote(png),
             "set multiplot layout %d,1 title 'Sync error of every frame (display position - position at the DAC)'" % rows,
             "set grid", "set ylabel 'error (ms)'", "set key top right"]
    for title, series, target in displays:
        lines += ["set title %s" % _quote(title), "set xlabel 'seconds since the first sample was heard'",
                  "set yrange [%g:%g]" % _range(series, target * 1.5),
                  "plot %s using 1:2 with points pt 7 ps 0.3 lc rgb '#1f77b4' title 'frame', "
                  "%g with lines dt 2 lc rgb '#d62728' title 'target', -%g with lines dt 2 lc rgb '#d62728' notitle"
                  % (_quote(series), target, target)]
    lines.append("unset multiplot")
    _run(png[:-4] + ".gp", "\n".join(lines) + "\n")


def sync_error_histogram(png, displays, bin_ms=1000.0 / 22050):
    """One histogram per display, overlaid, of the signed error; one bin per audio sample
    (errors are whole samples)."""
    reach = max(max(abs(v) for v in _range(series, 1.0)) for _, series, _ in displays)
    plots = ", ".join("%s using (bin($2)):(1.0) smooth frequency with boxes title %s" % (_quote(series), _quote(title))
                      for title, series, _ in displays)
    script = "\n".join([
        TERMINAL % 600, "set output %s" % _quote(png),
        "set title 'Sync error histogram (one bin per sample, %.4f ms)'" % bin_ms, "set grid",
        "set xlabel 'error (ms): display position - position at the DAC'", "set ylabel 'frames'",
        "set style fill transparent solid 0.45 noborder", "set boxwidth %g absolute" % bin_ms,
        "bin_width = %g" % bin_ms, "bin(x) = bin_width * floor(x / bin_width + 0.5)",
        "set xrange [-%g:%g]" % (reach, reach), "set logscale y", "set yrange [0.8:*]", "plot " + plots]) + "\n"
    _run(png[:-4] + ".gp", script)


def start_offsets_histogram(png, offsets_dat, title, bin_ms=0.005):
    """offsets_dat: one signed offset in ms per line."""
    script = "\n".join([
        TERMINAL % 500, "set output %s" % _quote(png), "set title %s" % _quote(title), "set grid",
        "set xlabel 'offset (ms)'", "set ylabel 'kiosks'", "set style fill solid 0.6 noborder",
        "set boxwidth %g absolute" % bin_ms, "bin_width = %g" % bin_ms, "bin(x) = bin_width * floor(x / bin_width + 0.5)",
        "plot %s using (bin($1)):(1.0) smooth frequency with boxes lc rgb '#1f77b4' notitle" % _quote(offsets_dat)]) + "\n"
    _run(png[:-4] + ".gp", script)


def speech_picture(png, waveform_dat, phonemes_tsv, visemes_tsv, poses_tsv, title):
    """Waveform, phoneme and viseme tracks and the mouth's opening, on one time axis.

    waveform_dat: sox's .dat output ("time amplitude", ';' comments); phonemes_tsv and
    visemes_tsv: "start end label" lines in seconds; poses_tsv: avspeech render --poses
    (time first; jaw, lip_closure and spread columns found by name)."""
    with open(poses_tsv) as f:
        header = f.readline().lstrip("# ").rstrip("\n").split("\t")
    jaw = header.index("jaw") + 1
    closure = header.index("lip_closure") + 1
    spread = header.index("spread") + 1
    script = "\n".join([
        TERMINAL % 900, "set output %s" % _quote(png), "set encoding utf8", "set datafile commentschars '#;'",
        "set datafile separator whitespace",
        "set multiplot layout 3,1 title %s" % _quote(title),
        "set grid x", "set lmargin 12", "set rmargin 4",
        "stats %s using 1 nooutput" % _quote(waveform_dat), "set xrange [STATS_min:STATS_max]",
        "set title 'waveform (as played)'", "set ylabel 'amplitude'", "set yrange [-1:1]", "unset key",
        "plot %s using 1:2 with lines lc rgb '#444444'" % _quote(waveform_dat),
        "set title 'phonemes (above) and visemes (below) from the timeline'", "set ylabel ''",
        "set yrange [0:2]", "unset ytics",
        "plot %s using 1:(1.1):(0):(0.8) with vectors nohead lc rgb '#bbbbbb', "
        "'' using (($1+$2)/2):(1.5):3 with labels font ',9', "
        "%s using 1:(0.1):(0):(0.8) with vectors nohead lc rgb '#bbbbbb', "
        "'' using (($1+$2)/2):(0.5):3 with labels font ',9' tc rgb '#1f77b4'" % (_quote(phonemes_tsv),
                                                                                 _quote(visemes_tsv)),
        "set ytics", "set key top right",
        "set title 'the mouth the face draws (pose parameters, 0 = rest, 1 = most)'", "set ylabel 'pose'",
        "set yrange [*<0:1<*]", "set xlabel 'seconds'",
        "plot %s using 1:%d with lines lw 2 title 'jaw opening', '' using 1:%d with lines lw 2 title 'lip closure', "
        "'' using 1:%d with lines lw 1 title 'lip spread'" % (_quote(poses_tsv), jaw, closure, spread),
        "unset multiplot"]) + "\n"
    _run(png[:-4] + ".gp", script)


def exists(path):
    return os.path.isfile(path) and os.path.getsize(path) > 0
