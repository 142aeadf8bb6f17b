#!/usr/bin/env bash
# ctest-labels: bench
# The soak step's report section, which only an hour-long (or --soak-minutes) run reaches and
# the smoke run never does, is made from a set of figures shaped like a soak's: it must
# format every line (a stray "% o" in a table row once crashed it after a 10-minute soak).
set -euo pipefail
cd "$AVSPEECH_SOURCE_DIR"
/usr/bin/python3 - <<'PY'
import sys
sys.path.insert(0, "bench/soak")
import soak_step

figures = {"displays": 200, "reconnections": 3590, "utterances": 420, "hostile_non_readers": 4,
           "hostile_garbage": 60, "hostile_idle": 8, "hostile_half_frames": 30, "hostile_wrong_tokens": 20,
           "minutes": 60.0, "samples": 720, "displays_lost": 0, "first_loss": "",
           "rss_base_mb": 21.8, "rss_end_mb": 21.8, "rss_peak_mb": 22.4, "descriptors_base": 247,
           "descriptors_end": 246, "cpu_base_percent": 1.9, "cpu_end_percent": 2.1, "verdict": "nothing grew",
           "daemon_exit": "exited 0", "png": "/tmp/out/soak.png"}
lines = soak_step.section(figures, "/tmp/out")
text = "\n".join(lines)
assert "| CPU, % of one core | 1.9 | 2.1 |" in text, text
assert "Verdict: **nothing grew**" in text, text
print("soak report: %d lines" % len(lines))
PY
