#!/usr/bin/env bash
# ctest-labels: bench
# The measurement suite in its smoke mode: every step (sync sessions through the jitter
# proxy and a time namespace, the engine, render and many-display benchmarks, the picture,
# streamed speech)
# runs for a few seconds and the report comes out whole. It checks that the suite works,
# never what it measures.
set -euo pipefail
if [ ! -x "$AVSPEECH_BUILD_DIR/bench/render/avspeech_render_bench" ]; then
  echo "skipped: the benchmarks are not built here (AVSPEECH_BENCHMARKS=OFF)"
  exit 4
fi
out=$(mktemp -d /tmp/avspeech-bench-smoke.XXXXXX)
trap 'rm -rf "$out"' EXIT

page_before=$(cat "$AVSPEECH_SOURCE_DIR/docs/benchmarks.md" "$AVSPEECH_SOURCE_DIR/docs/benchmarks/figures.json" 2>/dev/null | md5sum)
if ! bash "$AVSPEECH_SOURCE_DIR/bench/run-suite.sh" --no-build --build-dir "$AVSPEECH_BUILD_DIR" --smoke \
     --out "$out" > "$out/suite.log" 2>&1; then
  cat "$out/suite.log"
  echo "FAIL: the smoke run of the suite failed"
  exit 1
fi
cat "$out/suite.log"

fail=0
# Sections are found by title: their numbers change whenever a step is added.
for section in "Targets" "Sync error" "Latency" "Synthesis throughput" "Rendering" "Many displays" \
               "A fleet on one broker" "The timeline against the sound" "A picture of the speech" "Streamed speech"; do
  grep -qE "^## ([0-9]+\. )?$section" "$out/report.md" || { echo "FAIL: report.md has no section \"$section\""; fail=1; }
done
for png in sync-error-over-time.png sync-error-histogram.png speech-picture.png stream-latency-gaps.png \
           stream-sync-error.png stream-stalls.png; do
  if [ "$(head -c 8 "$out/$png" 2>/dev/null | od -An -tx1 | tr -d ' \n')" != "89504e470d0a1a0a" ]; then
    echo "FAIL: $png is missing or not a PNG"; fail=1
  fi
done
# The stream step's stalls over token rates: its table came out, with a row per rate.
grep -q "^### Stalls and first sound at every token rate" "$out/report.md" ||
  { echo "FAIL: report.md has no table of stalls over token rates"; fail=1; }
grep -qE "^\| 60 \| [0-9.]+ \| [0-9.]+ \|" "$out/report.md" ||
  { echo "FAIL: the stalls table has no row for 60 tokens/s"; fail=1; }
# ... with stalls inside a phrase and at a phrase boundary apart, a row at a rate slower
# than speech (2 tokens/s), and the targets rows for both kinds.
grep -qE "^\| tokens/s \|.*\| inside /min: .*\| boundary /min: " "$out/report.md" ||
  { echo "FAIL: the stalls table does not count stalls inside a phrase and at a boundary apart"; fail=1; }
grep -qE "^\| 2 \| [0-9.]+ \| [0-9.]+ \|" "$out/report.md" ||
  { echo "FAIL: the stalls table has no row for 2 tokens/s"; fail=1; }
grep -q "stream: waits inside a phrase per minute" "$out/report.md" &&
  grep -q "stream: longest stall of either kind" "$out/report.md" ||
  { echo "FAIL: the targets table has no rows for stalls inside a phrase and of either kind"; fail=1; }
# Every sync display drew frames while speech played, and each has a figure.
for display in loopback jitter-proxy drift-150ppm; do
  frames=$(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['steps']['sync']['displays'][sys.argv[2]]['frames_playing'])" "$out/figures.json" "$display")
  [ "$frames" -gt 0 ] || { echo "FAIL: display $display drew no frame while speech played"; fail=1; }
done
# Every part of the stream step ran (a part that fails leaves the others' figures).
/usr/bin/python3 -c "import json,sys; e=json.load(open(sys.argv[1]))['steps'].get('stream', {'errors': 'the step failed'})['errors']; print(e) if e else None; sys.exit(1 if e else 0)" \
  "$out/figures.json" || { echo "FAIL: a part of the stream step failed"; fail=1; }
grep -q "| met\|\*\*missed\*\*" "$out/report.md" || { echo "FAIL: no target was compared"; fail=1; }
# The page docs/benchmarks.md would get from these figures (the smoke run leaves the real one
# alone): every step measured has its date and load, and its targets.
/usr/bin/python3 "$AVSPEECH_SOURCE_DIR/bench/suite/docs_page.py" --run "$out/figures.json" --page "$out/page.md" ||
  { echo "FAIL: bench/suite/docs_page.py could not write the page"; fail=1; }
for step in sync engine render many_displays fleet acoustic stream; do
  grep -qE "^\| \`$step\` \| [0-9]{4}-[0-9]{2}-[0-9]{2} " "$out/page.md" ||
    { echo "FAIL: the page has no date and load for step $step"; fail=1; }
done
grep -qE "^\| \`sync\` \| sync p99, .* \| (met|\*\*missed\*\*) \|" "$out/page.md" ||
  { echo "FAIL: the page has no sync target"; fail=1; }
[ "$(cat "$AVSPEECH_SOURCE_DIR/docs/benchmarks.md" "$AVSPEECH_SOURCE_DIR/docs/benchmarks/figures.json" 2>/dev/null |
      md5sum)" = "$page_before" ] || { echo "FAIL: the smoke run changed docs/benchmarks.md"; fail=1; }
[ $fail = 0 ] && echo "PASS: the smoke run wrote a whole report"
exit $fail
