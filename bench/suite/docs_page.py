"""The current benchmark page, docs/benchmarks.md: the latest figures of every step beside
their targets, each with the machine and the date it was measured on.

docs/benchmarks/figures.json keeps each step's latest figures with its machine, date, load
and commit, so that a run of some steps (--only) replaces those steps and keeps the others;
their plots are copied into docs/benchmarks/current/. The page is made from that file
alone: `python3 bench/suite/docs_page.py` redraws it without measuring anything."""
import argparse
import json
import os
import shutil
import subprocess
import sys
import textwrap

HERE = os.path.dirname(os.path.abspath(__file__))
for folder in ("stream", "soak", "sync", "fleet"):  # what report's sections import
    sys.path.insert(0, os.path.join(HERE, "..", folder))
import report  # noqa: E402

PAGE = os.path.join("docs", "benchmarks.md")
STORE = os.path.join("docs", "benchmarks", "figures.json")
PLOTS = os.path.join("docs", "benchmarks", "current")
# Timing figures are marked as affected when less than this share of the CPUs was idle in
# the half second before their step began; for entries measured before that was recorded, when
# the 1-minute load average per CPU reached BUSY_LOAD_PER_CPU.
BUSY_IDLE_BELOW = 0.75
BUSY_LOAD_PER_CPU = 0.5


def _commit(source):
    def git(*args):
        done = subprocess.run(["git", "-C", source] + list(args), stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                              text=True)
        return done.stdout.strip() if done.returncode == 0 else ""
    commit = git("rev-parse", "--short", "HEAD") or "unknown"
    return commit + ("+changes" if git("status", "--porcelain", "--untracked-files=no") else "")


def _move_plots(value, plots_dir):
    """The step's figures with each plot copied into plots_dir and named relative to docs/
    (plots_dir None: left where they are)."""
    if isinstance(value, dict):
        return {k: _move_plots(v, plots_dir) for k, v in value.items()}
    if isinstance(value, list):
        return [_move_plots(v, plots_dir) for v in value]
    if plots_dir and isinstance(value, str) and value.endswith(".png") and os.path.isabs(value) \
            and os.path.exists(value):
        os.makedirs(plots_dir, exist_ok=True)
        shutil.copyfile(value, os.path.join(plots_dir, os.path.basename(value)))
        return os.path.join("benchmarks", "current", os.path.basename(value))
    if plots_dir and isinstance(value, str) and os.path.isabs(value):
        return os.path.basename(value)  # the run's own files (data, logs) stay in its --out
    return value


def _docs_paths(value, docs):
    """Plot names relative to docs/ made absolute again, for the report's sections."""
    if isinstance(value, dict):
        return {k: _docs_paths(v, docs) for k, v in value.items()}
    if isinstance(value, list):
        return [_docs_paths(v, docs) for v in value]
    if isinstance(value, str) and value.startswith("benchmarks/current/") and value.endswith(".png"):
        return os.path.join(docs, value)
    return value


def _busy(entry):
    if entry.get("idle_before") is not None:
        return entry["idle_before"] < BUSY_IDLE_BELOW
    try:
        loads = [float(entry[k].split()[0]) for k in ("load_start", "load_end")]
    except (KeyError, ValueError, IndexError, AttributeError):
        return False
    return max(loads) >= BUSY_LOAD_PER_CPU * (entry["machine"].get("nproc") or 1)


def take_steps(store, figures, commit, note, plots_dir):
    """Puts a run's steps into the store, replacing the same steps' earlier figures."""
    machine = {k: v for k, v in figures["machine"].items() if not k.startswith("load_average")}
    for name, step in figures["steps"].items():
        store["steps"][name] = {
            "date": figures.get("step_started", {}).get(name, figures["machine"]["date"]),
            "seconds": figures["seconds"].get(name),
            "load_start": figures.get("step_load", {}).get(name, [figures["machine"]["load_average_start"]])[0],
            "load_end": figures.get("step_load", {}).get(name, [None, figures["machine"].get("load_average_end")])[1],
            "idle_before": figures.get("step_idle", {}).get(name),
            "machine": machine, "commit": commit, "note": note,
            "figures": _move_plots(step, plots_dir),
        }
        store.get("failures", {}).pop(name, None)
    for name, error in figures.get("errors", {}).items():
        store.setdefault("failures", {})[name] = {
            "date": figures.get("step_started", {}).get(name, figures["machine"]["date"]), "error": error,
            "commit": commit}


def update(figures, source, note=""):
    """Takes a (non-smoke) run's steps into docs/benchmarks/figures.json and rewrites the page."""
    store_path = os.path.join(source, STORE)
    store = {"steps": {}}
    if os.path.exists(store_path):
        with open(store_path) as f:
            store = json.load(f)
    take_steps(store, figures, _commit(source), note, os.path.join(source, PLOTS))
    with open(store_path, "w") as f:
        json.dump(store, f, indent=1, sort_keys=True, default=str)
        f.write("\n")
    write_page(source)


def _cell(text):
    """A table cell's text: a '|' in it (|offset|) must not end the cell."""
    return str(text).replace("|", "\\|")


def _paragraph(text):
    return textwrap.fill(text, 92, break_long_words=False, break_on_hyphens=False)


def _machine_text(m):
    return "%s CPUs (%s), %s GiB, %s, %s, eSpeak NG %s" % (m["nproc"], m["cpu_model"], m["memory_gib"], m["os"],
                                                            m["kernel"], m["espeak_ng"])


def page(store, docs):
    steps = store["steps"]
    order = [name for name in report.STEP_ORDER if name in steps] + sorted(set(steps) - set(report.STEP_ORDER))
    machines = sorted({_machine_text(steps[n]["machine"]) for n in order})
    lines = ["# Benchmarks: the current figures", "",
             "<!-- Written by bench/suite/docs_page.py from docs/benchmarks/figures.json: do not edit by hand.\n"
             "     bash bench/run-suite.sh rewrites both. -->", "",
             "The latest figure of every target, each beside its target and with the date and machine it was "
             "measured on. `bash bench/run-suite.sh` measures them and rewrites this page (`--only STEP` replaces "
             "that step's figures and keeps the others'; `--smoke` and `--no-docs` leave it alone). How each step "
             "measures: [benchmarks/method.md](benchmarks/method.md). Earlier figures, with the reasoning behind "
             "each change: [benchmarks/archive/](benchmarks/archive/).", "",
             "Benchmarks measure; they never fail because a target is missed. The tests assert behaviour and run "
             "the suite only in its smoke mode, to check that every step still works.", ""]
    if len(machines) == 1:
        lines += ["Machine: %s." % machines[0], ""]
    busy = [n for n in order if _busy(steps[n])]
    if busy:
        lines += ["**The machine was shared with other work while %s ran** (less than 75 %% of the CPUs idle in the "
                  "half second before the step or, where that is not recorded, a load average at or above half the CPUs; "
                  "below): their timing figures (latencies, time per frame, CPU shares) are higher than on a quiet "
                  "machine; sample positions, counts and the sound's figures are not affected." % (
                      ", ".join("`%s`" % n for n in busy)), ""]
    for n, failure in sorted(store.get("failures", {}).items()):
        lines += ["**Step `%s` could not be measured on %s** (commit %s): %s.%s" % (
            n, failure["date"], failure["commit"], failure["error"],
            " The figures below are from its last run that worked." if n in steps else ""), ""]
    missing = [n for n in report.STEP_ORDER if n not in steps and n != "soak"]
    if missing:
        lines += ["Not measured since this page began (their last figures are in the archive): %s." % (
            ", ".join("`%s`" % n for n in missing)), ""]
    lines += ["| step | measured | CPUs idle just before | load average, start → end | commit | seconds | note |",
              "|---|---|---:|---|---|---:|---|"]
    for n in order:
        e = steps[n]
        idle = e.get("idle_before")
        lines.append("| `%s` | %s | %s | %s → %s | %s | %s | %s |" % (
            n, e["date"], "" if idle is None else "%.0f %%" % (100 * idle), e["load_start"], e["load_end"], e["commit"],
            "%.0f" % e["seconds"] if e.get("seconds") is not None else "", e.get("note", "")))
    if len(machines) > 1:
        lines += ["", "Machines: " + "; ".join("%s: %s" % (", ".join("`%s`" % n for n in order if _machine_text(
            steps[n]["machine"]) == m), m) for m in machines) + "."]
    lines += ["", "## Targets", "", "| step | target | measured | wanted | | measured on |",
              "|---|---|---:|---:|---|---|"]
    for n in order:
        for what, measured, wanted, ok in report.checks({"steps": {n: steps[n]["figures"]}}):
            lines.append("| `%s` | %s | %s | %s | %s | %s |" % (n, _cell(what), _cell(measured), _cell(wanted),
                                                                "met" if ok else "**missed**", steps[n]["date"]))
    lines.append("")
    figures = {n: _docs_paths(steps[n]["figures"], docs) for n in order}
    return "\n".join(_wrapped(lines + report.sections(figures, docs))) + "\n"


def _wrapped(lines):
    """Prose lines wrapped at 92 characters; tables, headings, images and code as they are."""
    out, code = [], False
    for line in lines:
        for part in line.split("\n"):
            if part.startswith("```"):
                code = not code
            prose = not code and part and not part.startswith(("|", "#", "!", "<", "```", " ", "-", "*   "))
            out += [_paragraph(part)] if prose and len(part) > 92 else [part]
    return out


def write_page(source):
    with open(os.path.join(source, STORE)) as f:
        store = json.load(f)
    docs = os.path.join(source, "docs")
    with open(os.path.join(source, PAGE), "w") as f:
        f.write(page(store, docs))


def main():
    parser = argparse.ArgumentParser(description="Redraws docs/benchmarks.md from docs/benchmarks/figures.json, "
                                                 "or (--run) writes the page one run's figures.json would give.")
    parser.add_argument("--run", metavar="FIGURES_JSON", help="a run's figures.json (the suite's --out)")
    parser.add_argument("--page", metavar="FILE", help="with --run: where to write that page")
    args = parser.parse_args()
    source = os.path.normpath(os.path.join(HERE, "..", ".."))
    if not args.run:
        write_page(source)
        return
    with open(args.run) as f:
        figures = json.load(f)
    store = {"steps": {}}
    take_steps(store, figures, _commit(source), "", None)
    with open(args.page, "w") as f:
        f.write(page(store, os.path.dirname(os.path.abspath(args.page))))


if __name__ == "__main__":
    main()
