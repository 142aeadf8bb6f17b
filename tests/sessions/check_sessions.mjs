// The display engine compiled to WebAssembly (client/web/, the browser's engine, built for
// node) against the recorded sessions, through the page's own wrapper of its C interface
// (data/web/engine.js): the same checks as tests/test_recorded_sessions.cpp makes natively,
// from the same files:
// 1. the stream as recorded: an utterance's first chunk after a welcome begins at 0 and is
//    started, every later one begins where the last ended and is extended;
// 2. the sound: every 50 ms through what was played while the display was connected, the
//    engine, fed what had arrived by then, hears the utterance that played at the position
//    that played, within the sync target, with its timeline known that far;
// 3. the edits of edits.json, with the outcome of every chunk as the rules state it.
//
//   node --no-experimental-fetch check_sessions.mjs ENGINE_MODULE.js FACE_TEXT_FILE
import { readFileSync, readdirSync } from "node:fs";
import { createRequire } from "node:module";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";
import { loadEngine } from "../../data/web/engine.js";

const here = dirname(fileURLToPath(import.meta.url));
const createModule = createRequire(import.meta.url)(process.argv[2]);
const face = readFileSync(process.argv[3], "utf8");
const edits = JSON.parse(readFileSync(join(here, "edits.json"), "utf8"));
const failures = [];
const check = (ok, what) => { if (!ok) failures.push(what); return ok; };
const n = (v) => Number(v || 0);  // int64 fields are strings in the JSON mapping; absent is 0

function load(file) {
  const rows = readFileSync(file, "utf8").split("\n").filter((l) => l.trim()).map((l) => JSON.parse(l));
  const session = { name: rows[0].session, stream: [], truths: [] };
  for (const row of rows.slice(1)) {
    if (row.truth) session.truths.push(row);
    else if (row.envelope) session.stream.push({ at: BigInt(row.receivedNs), message: row.envelope });
    else if (row.connection === "closed") session.stream.push({ at: BigInt(row.receivedNs), message: null });
  }
  return session;
}

async function engineFor() {
  const engine = await loadEngine(createModule, { face });
  engine.connected(0n);
  return engine;
}

// One received message into the engine, as a display's link hands it; the timeline outcome.
function feed(engine, { at, message }) {
  if (!message) {
    engine.disconnected(at);
    return null;
  }
  engine.receive(JSON.stringify(message), at);
  return message.timeline ? engine.lastChunkOutcome() : null;
}

function merged(chunks, from, to) {
  const out = structuredClone(chunks[from]);
  for (let i = from + 1; i <= to; i++)
    for (const [key, value] of Object.entries(chunks[i]))
      out[key] = Array.isArray(value) ? [...(out[key] || []), ...value] : value;  // as protobuf's MergeFrom
  out.begin = chunks[from].begin;
  return out;
}

// The chunks an edits.json token stands for, with their recorded index (null: a made one).
function expand(token, chunks, notFinal) {
  if (token === "whole") return [[null, merged(chunks, 0, chunks.length - 1)]];
  const last = chunks[chunks.length - 1];
  if (token === "empty final")
    return [[null, { utterance: chunks[0].utterance, sampleRate: chunks[0].sampleRate, begin: last.end, end: last.end,
                     final: true }]];
  if (token.includes("+")) {
    const [a, b] = token.split("+").map(Number);
    return [[null, merged(chunks, a, b)]];
  }
  const first = Number(token.replace("-", ""));
  const end = token.endsWith("-") ? chunks.length - 1 : first;
  const out = [];
  for (let i = first; i <= end; i++) {
    const c = structuredClone(chunks[i]);
    if (notFinal) delete c.final;
    out.push([i, c]);
  }
  return out;
}

const stateOf = (timeline) => {
  if (timeline) delete timeline.words;
  return JSON.stringify(timeline);
};

const files = readdirSync(here).filter((f) => f.endsWith(".jsonl")).sort();
check(files.length >= 4, "at least 4 recorded sessions");
for (const file of files) {
  const s = load(join(here, file));

  // 1. The stream as recorded.
  {
    const engine = await engineFor();
    let known = new Map(), chunks = 0;
    for (const r of s.stream) {
      if (r.message && r.message.welcome) known = new Map();
      const outcome = feed(engine, r);
      if (outcome === null) continue;
      chunks++;
      const c = r.message.timeline;
      const begin = known.has(c.utterance) ? known.get(c.utterance) : 0;
      check(n(c.begin) === begin, `${s.name}: utterance ${c.utterance} chunk at ${n(c.begin)}, expected ${begin}`);
      const want = known.has(c.utterance) ? "extended" : "started";
      check(outcome === want, `${s.name}: utterance ${c.utterance} [${n(c.begin)}, ${n(c.end)}) ${outcome}, expected ${want}`);
      known.set(c.utterance, n(c.end));
    }
    check(chunks > 0, `${s.name}: no timeline chunks`);
  }

  // 2. The sound.
  {
    const connected = [];
    let since = null;
    for (const r of s.stream) {
      if (!r.message && since !== null) { connected.push([since, r.at]); since = null; }
      if (r.message && r.message.welcome) since = r.at;
    }
    if (since !== null) connected.push([since, (1n << 62n)]);
    const instants = [];
    for (const { truth, runs } of s.truths) {
      const origin = truth.start_ns + truth.latency_ns;
      for (const run of runs) {
        if (run.utterance === 0) continue;
        const begin = origin + (run.device_frame * 1e9) / truth.frames_per_second;
        const end = origin + ((run.device_frame + run.frames) * 1e9) / truth.frames_per_second;
        for (let t = begin + 2e6; t < end - 2e6; t += 50e6) {
          const at = BigInt(Math.trunc(t));
          if (!connected.some(([a, b]) => a < at && at < b)) continue;
          const frame = ((Number(at) - origin) * truth.frames_per_second) / 1e9;
          instants.push({ at, utterance: run.utterance, position: run.position + frame - run.device_frame });
        }
      }
    }
    instants.sort((a, b) => (a.at < b.at ? -1 : a.at > b.at ? 1 : 0));
    check(instants.length > 0, `${s.name}: no instants`);
    const engine = await engineFor();
    let next = 0, wrong = 0, worst = 0;
    for (const i of instants) {
      while (next < s.stream.length && s.stream[next].at <= i.at) feed(engine, s.stream[next++]);
      const v = engine.viewAtServer(i.at);
      const t = engine.timeline(v.utterance);
      const rate = t ? t.sample_rate : 22050;
      const off = Math.abs(v.position - i.position);
      const known = t && (t.finished || t.covered_end > i.position);
      if (v.utterance === i.utterance) worst = Math.max(worst, off);
      if (!(v.utterance === i.utterance && v.state === "PLAYBACK_PLAYING" && off <= (edits.tolerance_ms * rate) / 1000 && known) &&
          ++wrong <= 5)
        failures.push(`${s.name} at ${i.at}: heard utterance ${v.utterance} at ${v.position}, played ${i.utterance} at ${i.position}`);
    }
    console.log(`${s.name}: ${instants.length} instants, worst ${worst.toFixed(3)} samples, ${wrong} wrong`);
  }

  // 3. The edits.
  const byUtterance = new Map();
  let welcomes = 0;
  for (const r of s.stream) {
    if (!r.message) continue;
    if (r.message.welcome) welcomes++;
    if (r.message.timeline) {
      const key = `${welcomes}/${r.message.timeline.utterance}`;
      if (!byUtterance.has(key)) byUtterance.set(key, []);
      byUtterance.get(key).push(r.message.timeline);
    }
  }
  for (const recorded of byUtterance.values()) {
    const chunks = recorded.filter((c) => n(c.end) > n(c.begin) || c.final);
    if (chunks.length < 3 || n(chunks[0].begin) !== 0) continue;
    const utterance = chunks[0].utterance;
    const plain = await engineFor();
    for (const c of chunks) plain.receive(JSON.stringify({ timeline: c }), 0n);
    const expectedEnd = plain.timeline(utterance);
    for (const edit of edits.edits) {
      const engine = await engineFor();
      for (const [token, outcome, note] of edit.feed)
        for (const [index, chunk] of expand(token, chunks, note === "not final")) {
          const want = outcome !== "recorded" ? outcome : index === 0 ? "started" : "extended";
          engine.receive(JSON.stringify({ timeline: chunk }), 0n);
          const got = engine.lastChunkOutcome();
          check(got === want, `${s.name} utterance ${utterance}, ${edit.name}: ${token} ${got}, expected ${want}`);
        }
      let wantEnd = structuredClone(expectedEnd);
      if (edit.end === "none") wantEnd = null;
      if (edit.end === "finished" && wantEnd) wantEnd.finished = true;
      check(stateOf(engine.timeline(utterance)) === stateOf(wantEnd), `${s.name} utterance ${utterance}, ${edit.name}: the timeline at the end`);
    }
  }
}
for (const f of failures.slice(0, 20)) console.log("FAIL " + f);
console.log(failures.length ? `FAIL: ${failures.length} checks failed` : "PASS: the WebAssembly engine follows the recorded sessions");
process.exit(failures.length ? 1 : 0);
