// The browser display: the same face as avspeech-display, from the same C++ compiled to
// WebAssembly (client/web/), drawn into a full-window canvas. This file is only the page's
// transport and glue: it carries the protocol's JSON messages into the module (clock
// exchanges, anchors, timeline chunks, expressions) and, on every animation frame, asks the
// module for the frame seen at that instant of performance.now() and puts its pixels on the
// canvas. Every rule (the clock estimate, the timeline's late-join rules, motion, expression,
// drawing) is the module's.
//
// URL parameters: face (default "default"), motion (default "coarticulation"), token,
// name, captions=0|1, lipreading=0|1, status=0|1, latency_ms (how long after it is drawn a
// frame is seen; default one frame), scale (canvas pixels per CSS pixel; default the
// device's, at most 2). Keys as on the native display: c captions, l lip reading,
// s status, f full screen.
import { endpointUrl } from "./protocol.js";
import createFaceModule from "./avspeech_face.js";

const params = new URLSearchParams(location.search);
const flag = (name, otherwise) => (params.has(name) ? params.get(name) !== "0" : otherwise);
const shown = { captions: flag("captions", true), lipreading: flag("lipreading", false), status: flag("status", true) };
const canvas = document.getElementById("face");
const context = canvas.getContext("2d");
const notice = document.getElementById("notice");

// What the page exposes to its tests and the benchmark (window.avspeech).
const page = {
  ready: false,
  error: "",
  connected: false,
  frames: 0,
  frameLog: null,        // an array of --frame-log lines while logging
  frameTimesMs: [],      // time the module took per frame (pose and paint), while logging
  startFrameLog() { this.frameLog = []; this.frameTimesMs = []; },
  takeFrameLog() { const log = this.frameLog || []; this.frameLog = null; return { lines: log, frameTimesMs: this.frameTimesMs }; },
  poseOf: null,          // test hook: (pose parameters) -> RGBA of a face painted for them
};
window.avspeech = page;

function showNotice(text) {
  notice.textContent = text;
  notice.hidden = !text;
}

async function start() {
  const module = await createFaceModule();
  const api = {
    create: module.cwrap("avs_create", "number", ["string", "string"]),
    ok: module.cwrap("avs_ok", "number", ["number"]),
    error: module.cwrap("avs_error", "string", ["number"]),
    connection: module.cwrap("avs_connection", null, ["number", "number"]),
    clockSample: module.cwrap("avs_clock_sample", null, ["number", "number", "number", "number", "number"]),
    nextClockMs: module.cwrap("avs_next_clock_interval_ms", "number", ["number"]),
    anchor: module.cwrap("avs_anchor", "number", ["number", "number", "number", "number", "number", "string", "string"]),
    chunkBegin: module.cwrap("avs_chunk_begin", null, ["number", "number", "number", "number"]),
    chunkPhoneme: module.cwrap("avs_chunk_phoneme", null, ["number", "string", "number", "number", "number"]),
    chunkViseme: module.cwrap("avs_chunk_viseme", "number", ["number", "string", "number", "number", "number"]),
    chunkWord: module.cwrap("avs_chunk_word", null, ["number", "string", "number", "number", "number", "number"]),
    chunkSentence: module.cwrap("avs_chunk_sentence", null, ["number", "number", "number", "number"]),
    chunkMark: module.cwrap("avs_chunk_mark", null, ["number", "string", "number"]),
    chunkAdd: module.cwrap("avs_chunk_add", "number", ["number", "number", "number"]),
    expression: module.cwrap("avs_expression", "number", ["number", "string", "number"]),
    frame: module.cwrap("avs_frame", "number", ["number", "number", "number", "number"]),
    frameLogLine: module.cwrap("avs_frame_log_line", "string", ["number", "number", "number"]),
    overlayText: module.cwrap("avs_overlay_text", "string", ["number", "number"]),
    paintPose: module.cwrap("avs_paint_pose", "number", ["number", "number", "number", "number"]),
  };

  const faceName = params.get("face") || "default";
  const faceResponse = await fetch("face/" + encodeURIComponent(faceName));
  if (!faceResponse.ok) throw new Error(`face "${faceName}": ${faceResponse.status} ${await faceResponse.text()}`);
  const display = api.create(await faceResponse.text(), params.get("motion") || "coarticulation");
  if (!api.ok(display)) throw new Error(api.error(display));

  let sampleRate = 22050;
  let connectionText = "connecting";
  let clockTimer = null;
  const n = (v) => Number(v || 0);  // int64 fields are strings in the JSON mapping; absent is 0

  // The connection runs in a worker (connection_worker.js), so that clock replies are stamped
  // as they arrive, whatever a frame is doing on this thread.
  const worker = new Worker("connection_worker.js", { type: "module" });
  const sendClockRequest = () => worker.postMessage({ clock: true });
  function scheduleClock() {
    clearTimeout(clockTimer);
    clockTimer = setTimeout(() => { sendClockRequest(); scheduleClock(); }, api.nextClockMs(display));
  }

  function addChunk(chunk) {
    api.chunkBegin(display, n(chunk.begin), n(chunk.end), chunk.final ? 1 : 0);
    for (const p of chunk.phonemes || []) api.chunkPhoneme(display, p.ipa || "", n(p.start), n(p.duration), n(p.closure));
    for (const v of chunk.visemes || []) api.chunkViseme(display, v.viseme || "sil", n(v.start), n(v.duration), n(v.phoneme));
    for (const w of chunk.words || []) api.chunkWord(display, w.text || "", n(w.textBegin), n(w.textLength), n(w.start), n(w.duration));
    for (const s of chunk.sentences || []) api.chunkSentence(display, n(s.textBegin), n(s.start), s.question ? 1 : 0);
    for (const m of chunk.marks || []) api.chunkMark(display, m.name || "", n(m.position));
    return api.chunkAdd(display, n(chunk.utterance), chunk.sampleRate || sampleRate);
  }

  const handlers = {
    onOpen() { api.connection(display, 0); },
    onWelcome(welcome) {
      sampleRate = welcome.sampleRate || sampleRate;
      page.connected = true;
      api.connection(display, 1);
      const expression = welcome.status && welcome.status.expression;
      if (expression) api.expression(display, expression.emotion || "EMOTION_NEUTRAL", n(expression.intensityPercent) / 100);
      sendClockRequest();
      scheduleClock();
    },
    onMessage(envelope, receivedNs) {
      if (envelope.clockReply) {
        const r = envelope.clockReply;
        api.clockSample(display, n(r.clientSendNs), n(r.serverReceiveNs), n(r.serverSendNs), receivedNs);
      } else if (envelope.anchor) {
        const a = envelope.anchor;
        api.anchor(display, n(a.serverTimeNs), n(a.utterance), n(a.position), n(a.rateMillihertz),
                   a.state || "PLAYBACK_STOPPED", a.reason || "ANCHOR_PERIODIC");
      } else if (envelope.timeline) {
        addChunk(envelope.timeline);
      } else if (envelope.expression) {
        const e = envelope.expression;
        api.expression(display, e.emotion || "EMOTION_NEUTRAL", n(e.intensityPercent) / 100);
      }
    },
    onClose() {
      page.connected = false;
      clearTimeout(clockTimer);
      api.connection(display, 2);
    },
    onRefused(error) {
      showNotice("the server refused this display: " + (error.message || error.code) +
                 (error.code === "ERROR_UNAUTHORIZED" ? " (add ?token=... to the address)" : ""));
    },
  };
  worker.onmessage = ({ data }) => {
    if (data.open) handlers.onOpen();
    else if (data.welcome) handlers.onWelcome(data.welcome);
    else if (data.message) handlers.onMessage(data.message, data.receivedNs);
    else if (data.close) handlers.onClose();
    else if (data.state) connectionText = data.text;
    else if (data.refused) handlers.onRefused(data.refused);
  };
  worker.onerror = (e) => { page.error = "connection worker: " + e.message; showNotice(page.error); };
  worker.postMessage({ start: { url: endpointUrl(), role: "ROLE_DISPLAY", name: params.get("name") || "browser display",
                                token: params.get("token") || "", timeOriginMs: performance.timeOrigin } });

  // How long after it is drawn a frame is seen: one refresh by default (drawn now, shown at
  // the next), as on the native display; measured from the animation frames' spacing.
  const latencyMsGiven = params.has("latency_ms") ? Number(params.get("latency_ms")) : null;
  let framePeriodMs = 1000 / 60, lastFrameMs = 0, fps = 0;

  function fit() {
    const scale = params.has("scale") ? Number(params.get("scale")) : Math.min(window.devicePixelRatio || 1, 2);
    const width = Math.max(1, Math.round(canvas.clientWidth * scale));
    const height = Math.max(1, Math.round(canvas.clientHeight * scale));
    if (canvas.width !== width || canvas.height !== height) {
      canvas.width = width;
      canvas.height = height;
    }
  }

  function drawOverlays(lines) {
    const [before, word, after, phoneme, viseme, status] = lines.split("\n");
    const h = canvas.height, w = canvas.width;
    const size = Math.max(12, Math.round(h / 22));
    context.textBaseline = "alphabetic";
    if (shown.captions && (before || word || after)) {
      context.font = `${size}px sans-serif`;
      const parts = [[before, "#ffffff"], [word, "#ffd75e"], [after, "#ffffff"]];
      const total = parts.reduce((sum, [t]) => sum + context.measureText(t).width, 0);
      context.fillStyle = "rgba(0, 0, 0, 0.55)";
      context.fillRect(0, h - size * 2.2, w, size * 2.2);
      let x = Math.max(size / 2, (w - total) / 2);
      for (const [text, colour] of parts) {
        context.fillStyle = colour;
        context.fillText(text, x, h - size * 0.8);
        x += context.measureText(text).width;
      }
    }
    if (shown.lipreading && (phoneme || viseme)) {
      context.font = `bold ${size * 2}px sans-serif`;
      context.fillStyle = "rgba(20, 20, 40, 0.85)";
      context.fillText(`${phoneme || " "}  ${viseme}`, size / 2, size * 2.5);
    }
    if (shown.status) {
      context.font = `${Math.round(size * 0.6)}px monospace`;
      context.fillStyle = "rgba(20, 20, 40, 0.75)";
      // The overlay's status says connected or not; while not, the connection's own words
      // say when it tries again.
      context.fillText(page.connected ? status : `${status}: ${connectionText}`, size / 2, h - size * 2.6);
    }
  }

  function frame() {
    const nowMs = performance.now();
    if (lastFrameMs) framePeriodMs = 0.9 * framePeriodMs + 0.1 * Math.min(nowMs - lastFrameMs, 100);
    if (lastFrameMs) fps = 0.9 * fps + 0.1 * (1000 / Math.max(nowMs - lastFrameMs, 1));
    lastFrameMs = nowMs;
    fit();
    const seenNs = Math.round((nowMs + (latencyMsGiven ?? framePeriodMs)) * 1e6);
    const began = performance.now();
    const pixels = api.frame(display, seenNs, canvas.width, canvas.height);
    const tookMs = performance.now() - began;
    if (pixels) {
      const bytes = new Uint8ClampedArray(module.HEAPU8.buffer, pixels, canvas.width * canvas.height * 4);
      context.putImageData(new ImageData(bytes, canvas.width, canvas.height), 0, 0);
      drawOverlays(api.overlayText(display, fps));
    }
    page.frames++;
    if (page.frameLog) {
      page.frameLog.push(api.frameLogLine(display, seenNs, sampleRate));
      page.frameTimesMs.push(tookMs);
    }
    requestAnimationFrame(frame);
  }

  // A face painted for a given pose at a given size (for the test that compares it with the
  // native renderer's): the RGBA bytes as an array.
  page.poseOf = (pose, width, height) => {
    const values = new Float64Array(pose);
    const at = module._malloc(values.byteLength);
    module.HEAPF64.set(values, at / 8);
    const pixels = api.paintPose(display, at, width, height);
    module._free(at);
    return Array.from(new Uint8Array(module.HEAPU8.buffer, pixels, width * height * 4));
  };

  document.addEventListener("keydown", (e) => {
    if (e.key === "c") shown.captions = !shown.captions;
    else if (e.key === "l") shown.lipreading = !shown.lipreading;
    else if (e.key === "s") shown.status = !shown.status;
    else if (e.key === "f") toggleFullscreen();
  });
  canvas.addEventListener("dblclick", toggleFullscreen);
  keepAwake();
  page.ready = true;
  requestAnimationFrame(frame);
}

function toggleFullscreen() {
  if (document.fullscreenElement) document.exitFullscreen();
  else document.documentElement.requestFullscreen().catch((e) => showNotice("full screen refused: " + e.message));
}

// The Wake Lock API keeps a tablet's screen on; it exists only in a secure context (HTTPS,
// or http://localhost) and is released whenever the page is hidden, so it is asked again.
async function keepAwake() {
  if (!("wakeLock" in navigator)) {
    showNotice(window.isSecureContext
      ? "this browser cannot keep the screen awake: turn screen blanking off in its settings"
      : "keeping the screen awake needs HTTPS (see the kiosk guide) or the device's own screen settings");
    return;
  }
  const ask = async () => {
    try {
      await navigator.wakeLock.request("screen");
    } catch (e) {
      showNotice("the screen may go dark: " + e.message);
    }
  };
  document.addEventListener("visibilitychange", () => { if (document.visibilityState === "visible") ask(); });
  ask();
}

start().catch((e) => {
  page.error = String(e && e.message || e);
  showNotice("the display could not start: " + page.error);
  console.error(e);
});
