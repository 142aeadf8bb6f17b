// The browser display: the same face as avspeech-display, from the same C++ display engine
// compiled to WebAssembly (client/engine/, client/web/), drawn into a full-window canvas.
// This file is only the page's host for the engine: a socket (in a worker, so that messages
// are stamped as they arrive) hands each message to the engine with its stamp and sends what
// the engine has to send; on every animation frame the engine gives the face seen at that
// instant of performance.now(), and the overlay's text, which this page draws as it is
// given. Every rule (the protocol, the clock estimate, the timeline's late-join rules,
// motion, expression, drawing, the caption's words and spaces) is the engine's.
//
// URL parameters: face (default "default"; "photo" the photograph's face), motion (default "coarticulation"), token,
// name, captions=0|1, lipreading=0|1 (also keeps the head steady), still=0|1 (the face's
// life off: no head motion or gaze, blinks on the rest schedule), status=0|1, latency_ms (how long after it is drawn a
// frame is seen; default one frame), scale (canvas pixels per CSS pixel; default the
// device's, at most 2). Keys as on the native display: c captions, l lip reading,
// s status, f full screen.
import { endpointUrl, nowNs } from "./protocol.js";
import { loadEngine } from "./engine.js";
import createFaceModule from "./avspeech_face.js";

const params = new URLSearchParams(location.search);
const flag = (name, otherwise) => (params.has(name) ? params.get(name) !== "0" : otherwise);
const shown = { captions: flag("captions", true), lipreading: flag("lipreading", false), status: flag("status", true) };
const canvas = document.getElementById("face");
const context = canvas.getContext("2d");
const notice = document.getElementById("notice");
const NEVER = (1n << 63n) - 1n;  // avs_engine_next_wake_ns: nothing scheduled

// What the page exposes to its tests and the benchmark (window.avspeech).
const page = {
  ready: false,
  error: "",
  connected: false,
  frames: 0,
  frameLog: null,        // an array of --frame-log lines while logging
  lastStatus: null,      // the status line last drawn: {text, width, room} (px)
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

// The page's connection: a socket in a worker whose every message goes to the engine with
// its stamp, and what the engine has to send goes back to it. Returns the socket's own words
// about its state (for the status line while disconnected).
function connect(engine) {
  const connection = { text: "connecting" };
  let wakeTimer = null;
  const worker = new Worker("connection_worker.js", { type: "module" });
  // Sends what the engine has to send now, and comes back when it next will.
  function pump() {
    clearTimeout(wakeTimer);
    for (let text; (text = engine.takeOutgoing(nowNs())) !== null;) worker.postMessage({ send: text });
    const next = engine.nextWakeNs();
    if (next !== NEVER) wakeTimer = setTimeout(pump, Math.max(0, Number(next - nowNs()) / 1e6));
  }
  function takeNews() {
    for (let news; (news = engine.nextEvent()) !== null;) {
      if (news.welcome) {
        page.connected = true;
        worker.postMessage({ connected: "connected to " + (news.welcome.serverName || "avspeechd") });
      } else if (news.refused) {
        const error = news.refused;
        showNotice("the server refused this display: " + (error.message || error.code) +
                   (error.code === "ERROR_UNAUTHORIZED" ? " (add ?token=... to the address)" : ""));
        // Retrying cannot change these.
        if (error.code === "ERROR_UNAUTHORIZED" || error.code === "ERROR_VERSION_MISMATCH") worker.postMessage({ stop: true });
      }
    }
  }
  worker.onmessage = ({ data }) => {
    if (data.open) {
      engine.connected(nowNs());
      pump();
    } else if (data.message !== undefined) {
      if (engine.receive(data.message, data.receivedNs) !== 0) console.debug("avspeech: " + engine.error());
      takeNews();
      pump();
    } else if (data.close) {
      page.connected = false;
      clearTimeout(wakeTimer);
      engine.disconnected(nowNs());
    } else if (data.state) {
      connection.text = data.text;
    }
  };
  worker.onerror = (e) => { page.error = "connection worker: " + e.message; showNotice(page.error); };
  worker.postMessage({ start: { url: endpointUrl(), timeOriginMs: performance.timeOrigin } });
  return connection;
}

function fit() {
  const scale = params.has("scale") ? Number(params.get("scale")) : Math.min(window.devicePixelRatio || 1, 2);
  const width = Math.max(1, Math.round(canvas.clientWidth * scale));
  const height = Math.max(1, Math.round(canvas.clientHeight * scale));
  if (canvas.width !== width || canvas.height !== height) {
    canvas.width = width;
    canvas.height = height;
  }
}

// The overlay as the engine lays it out: the caption's runs one after another, as given.
function drawOverlays({ caption, phoneme, viseme, status }, connectionText) {
  const h = canvas.height, w = canvas.width;
  const size = Math.max(12, Math.round(h / 22));
  context.textBaseline = "alphabetic";
  if (shown.captions && caption.length) {
    context.font = `${size}px sans-serif`;
    const widths = caption.map((run) => context.measureText(run.text).width);
    const total = widths.reduce((sum, width) => sum + width, 0);
    context.fillStyle = "rgba(0, 0, 0, 0.55)";
    context.fillRect(0, h - size * 2.2, w, size * 2.2);
    let x = Math.max(size / 2, (w - total) / 2);
    caption.forEach((run, i) => {
      context.fillStyle = run.highlighted ? "#ffd75e" : "#ffffff";
      context.fillText(run.text, x, h - size * 0.8);
      x += widths[i];
    });
  }
  if (shown.lipreading && (phoneme || viseme)) {
    context.font = `bold ${size * 2}px sans-serif`;
    context.fillStyle = "rgba(20, 20, 40, 0.85)";
    context.fillText(`${phoneme || " "}  ${viseme}`, size / 2, size * 2.5);
  }
  if (shown.status) {
    // The overlay's status says connected or not; while not, the connection's own words
    // say when it tries again. A line too long for the canvas is drawn smaller to fit.
    const text = page.connected ? status : `${status}: ${connectionText}`;
    const room = w - size;
    let statusSize = Math.round(size * 0.6);
    context.font = `${statusSize}px monospace`;
    let width = context.measureText(text).width;
    if (width > room) {
      statusSize = Math.max(6, Math.floor(statusSize * room / width));
      context.font = `${statusSize}px monospace`;
      width = context.measureText(text).width;
    }
    context.fillStyle = "rgba(20, 20, 40, 0.75)";
    context.fillText(text, size / 2, h - size * 2.6);
    page.lastStatus = { text, width, room };
  }
}

async function start() {
  const faceName = params.get("face") || "default";
  const faceResponse = await fetch("face/" + encodeURIComponent(faceName));
  if (!faceResponse.ok) throw new Error(`face "${faceName}": ${faceResponse.status} ${await faceResponse.text()}`);
  const faceText = await faceResponse.text();
  const engine = await loadEngine(createFaceModule, { face: faceText, motion: params.get("motion") || "coarticulation",
                                                    still: flag("still", false),
                                                    name: params.get("name") || "browser display",
                                                    token: params.get("token") || "" });
  // A photo face: its picture, decoded by the engine as the native display decodes it.
  if (/^photo\.image /m.test(faceText)) {
    const image = await fetch("face/" + encodeURIComponent(faceName) + "/image");
    if (!image.ok) throw new Error(`face "${faceName}": its picture: ${image.status}`);
    engine.photo(await image.arrayBuffer());
  }
  const connection = connect(engine);

  // How long after it is drawn a frame is seen: one refresh by default (drawn now, shown at
  // the next), as on the native display; measured from the animation frames' spacing.
  const latencyMsGiven = params.has("latency_ms") ? Number(params.get("latency_ms")) : null;
  let framePeriodMs = 1000 / 60, lastFrameMs = 0, fps = 0, lastSeenNs = 0n;
  function frame() {
    const nowMs = performance.now();
    if (lastFrameMs) framePeriodMs = 0.9 * framePeriodMs + 0.1 * Math.min(nowMs - lastFrameMs, 100);
    if (lastFrameMs) fps = 0.9 * fps + 0.1 * (1000 / Math.max(nowMs - lastFrameMs, 1));
    lastFrameMs = nowMs;
    fit();
    // Never before the last frame's instant: a frame soon after slow ones would otherwise be
    // seen earlier than the one before it (the period's estimate falls faster than time goes).
    let seenNs = BigInt(Math.round((nowMs + (latencyMsGiven ?? framePeriodMs)) * 1e6));
    if (seenNs < lastSeenNs) seenNs = lastSeenNs;
    lastSeenNs = seenNs;
    engine.setFrameRate(fps);
    const began = performance.now();
    engine.setSteadyHead(shown.lipreading);  // lip reading keeps the head steady
    const pixels = engine.frame(seenNs, canvas.width, canvas.height);
    const tookMs = performance.now() - began;
    if (pixels) {
      context.putImageData(new ImageData(pixels, canvas.width, canvas.height), 0, 0);
      drawOverlays(engine.view(seenNs).overlay, connection.text);
    }
    page.frames++;
    if (page.frameLog) {
      page.frameLog.push(engine.frameLogLine(seenNs));
      page.frameTimesMs.push(tookMs);
    }
    requestAnimationFrame(frame);
  }

  // A face painted for a given pose at a given size (for the test that compares it with the
  // native renderer's): the RGBA bytes as an array.
  page.poseOf = (pose, width, height) => Array.from(engine.framePose(pose, width, height));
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
