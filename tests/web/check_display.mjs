// The browser display in a real headless chromium, against a running avspeechd (started by
// tests/test_browser_display.sh): the page loads cross-origin isolated and draws the face;
// while the server speaks, its per-frame log (the --frame-log fields) is written for the
// shell test to judge against the virtual DAC's record; the page redraws the native
// renderer's frames for the same poses; it comes back after the server restarts; a page
// refused for a wrong token says so and stops retrying; the control page speaks and sets
// the expression; the photo face's page paints the native renderer's photo frames; the face
// maker makes a face file from a photograph (--photo FILE).
//
//   node check_display.mjs --phase speak|photo|facemaker|restart|token|control --web-port N --tcp-port N --cli PATH
//                          --out DIR [--native-frames DIR --native-poses FILE]
import { execFile } from "node:child_process";
import { readFileSync, writeFileSync } from "node:fs";
import { promisify } from "node:util";
import { inflateSync } from "node:zlib";
import { launchBrowser, openDisplay, parseArgs } from "./browser.mjs";

const args = parseArgs(process.argv.slice(2));
const run = promisify(execFile);
const failures = [];
const check = (ok, what) => { console.log((ok ? "ok   " : "FAIL ") + what); if (!ok) failures.push(what); };
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const url = (query = "") => `http://127.0.0.1:${args["web-port"]}/${query}`;

// An 8-bit RGBA, non-interlaced PNG (as SDL_image writes them) into its pixels.
function decodePng(bytes) {
  let at = 8, width = 0, height = 0;
  const data = [];
  while (at < bytes.length) {
    const length = bytes.readUInt32BE(at);
    const type = bytes.toString("ascii", at + 4, at + 8);
    const body = bytes.subarray(at + 8, at + 8 + length);
    if (type === "IHDR") {
      width = body.readUInt32BE(0);
      height = body.readUInt32BE(4);
      if (body[8] !== 8 || body[9] !== 6 || body[12] !== 0) throw new Error("not an 8-bit RGBA PNG");
    } else if (type === "IDAT") data.push(body);
    at += 12 + length;
  }
  const raw = inflateSync(Buffer.concat(data));
  const stride = width * 4, out = new Uint8Array(stride * height);
  for (let y = 0; y < height; y++) {
    const filter = raw[y * (stride + 1)];
    const line = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let x = 0; x < stride; x++) {
      const a = x >= 4 ? out[y * stride + x - 4] : 0, b = y ? out[(y - 1) * stride + x] : 0;
      const c = x >= 4 && y ? out[(y - 1) * stride + x - 4] : 0;
      const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
      const predictor = [0, a, b, (a + b) >> 1, pa <= pb && pa <= pc ? a : pb <= pc ? b : c][filter];
      out[y * stride + x] = (line[x] + predictor) & 255;
    }
  }
  return { width, height, pixels: out };
}

// The page paints the poses `avspeech render` drew as the native renderer drew them
// (poses.tsv gives them to 6 digits, so a pixel may differ by a level or two).
async function paintsNativeFrames(page, posesFile, framesDir, outName, what) {
  const lines = readFileSync(posesFile, "utf8").split("\n");
  const rows = lines.filter((l) => l && !l.startsWith("#"));
  // The pose's parameters follow time, phoneme and viseme; then come the same angles in degrees.
  const poseColumns = lines[0].split("\t").filter((n) => !/_deg$|_face_units$/.test(n)).length - 3;
  let compared = 0, differing = 0, worst = 0, total = 0;
  for (const k of [0, Math.floor(rows.length / 3), Math.floor((2 * rows.length) / 3)]) {
    const pose = rows[k].split("\t").slice(3, 3 + poseColumns).map(Number);
    const native = decodePng(readFileSync(`${framesDir}/frame-${String(k).padStart(5, "0")}.png`));
    const browserPixels = await page.evaluate(([p, w, h]) => window.avspeech.poseOf(p, w, h),
                                              [pose, native.width, native.height]);
    for (let i = 0; i < native.pixels.length; i += 4) {
      let d = 0;
      for (let c = 0; c < 4; c++) d = Math.max(d, Math.abs(native.pixels[i + c] - browserPixels[i + c]));
      if (d) differing++;
      worst = Math.max(worst, d);
      total++;
    }
    compared++;
  }
  writeFileSync(`${args.out}/${outName}`, JSON.stringify({ frames: compared, pixels: total, differing, worst }));
  check(compared === 3 && differing / total < 0.002 && worst <= 8,
        `the browser paints the native renderer's ${what} frames: ${differing} of ${total} pixels differ, by at most ${worst} levels`);
}

async function speakPhase(browser) {
  const { page, errors } = await openDisplay(browser, url("?status=1&captions=1"));
  check(await page.evaluate(() => crossOriginIsolated), "the page is cross-origin isolated (performance.now() to 5 us)");
  // The face is drawn: the canvas is not one colour.
  const colours = await page.evaluate(() => {
    const c = document.getElementById("face");
    const data = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    const seen = new Set();
    for (let i = 0; i < data.length; i += 4 * 97) seen.add((data[i] << 16) | (data[i + 1] << 8) | data[i + 2]);
    return seen.size;
  });
  check(colours > 20, `the canvas shows a face (${colours} colours sampled)`);

  await sleep(2000);  // the clock exchange's first burst settled, as for a display that was already watching
  await page.evaluate(() => {
    window.avspeech.startFrameLog();
    // The caption each logged frame drew, as the canvas was asked to draw it: every fillText
    // in the caption's colours (white, the heard word yellow) since the frame before.
    const drawn = { runs: [], frames: [] };
    window.captionsDrawn = drawn.frames;
    const fillText = CanvasRenderingContext2D.prototype.fillText;
    CanvasRenderingContext2D.prototype.fillText = function (text, ...rest) {
      if (this.fillStyle === "#ffffff" || this.fillStyle === "#ffd75e")
        drawn.runs.push({ text, highlighted: this.fillStyle === "#ffd75e" });
      return fillText.call(this, text, ...rest);
    };
    const log = window.avspeech.frameLog, push = log.push.bind(log);
    log.push = (line) => { drawn.frames.push(drawn.runs); drawn.runs = []; return push(line); };
  });
  const text = readFileSync(args["text-file"], "utf8").trim();
  await run(args.cli, ["say", text, "--wait", "--server", `127.0.0.1:${args["tcp-port"]}`]);
  await sleep(500);
  const log = await page.evaluate(() => ({ ...window.avspeech.takeFrameLog(), timeOrigin: performance.timeOrigin,
                                           captions: window.captionsDrawn }));
  writeFileSync(`${args.out}/browser-frames.jsonl`, log.lines.join("\n") + "\n");
  writeFileSync(`${args.out}/browser-captions.json`, JSON.stringify(log.captions));
  writeFileSync(`${args.out}/browser-origin.json`, JSON.stringify({ time_origin_ms: log.timeOrigin }));
  const frames = log.lines.map((l) => JSON.parse(l));
  const playing = frames.filter((f) => f.state === "playing");
  check(playing.length > 20, `frames drawn while speaking: ${playing.length} of ${frames.length}`);
  const fields = ["local_ns", "server_ns", "clock_bound_ns", "utterance", "position", "position_ms", "state", "phoneme",
                  "viseme", "flash", "pose"];
  check(frames.every((f) => fields.every((k) => k in f)), "every frame log line has the --frame-log fields");
  const visemes = new Set(playing.map((f) => f.viseme));
  check(visemes.size >= 4, `the mouth moved through ${visemes.size} visemes`);
  let monotonic = true;
  for (let i = 1; i < playing.length; i++)
    if (playing[i].utterance === playing[i - 1].utterance && playing[i].position < playing[i - 1].position) monotonic = false;
  check(monotonic, "positions only move forward within an utterance");

  if (args["native-poses"]) await paintsNativeFrames(page, args["native-poses"], args["native-frames"], "browser-vs-native.json", "face");
  check(errors.length === 0, "no page errors" + (errors.length ? ": " + errors.join("; ") : ""));
  await page.close();
}

// The server has just gone away (the shell test stops it and starts it again at the same
// ports); the page must come back by itself.
// The photo face (?face=photo): the picture comes from the server, and the page paints the
// native renderer's photo frames.
async function photoPhase(browser) {
  const { page, errors } = await openDisplay(browser, url("?face=photo"));
  await page.waitForFunction(() => window.avspeech && window.avspeech.poseOf, { timeout: 20000 });
  await paintsNativeFrames(page, args["native-poses"], args["native-frames"], "browser-vs-native-photo.json", "photo face");
  check(errors.length === 0, "no page errors" + (errors.length ? ": " + errors.join("; ") : ""));
  await page.close();
}

// The face maker (/face-maker): a photograph chosen, the landmarks placed and dragged, the
// preview drawn by the engine, the face file saved (the shell test then renders it).
async function facemakerPhase(browser) {
  const page = await browser.newPage({ viewport: { width: 900, height: 1000 }, deviceScaleFactor: 1 });
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(url("face-maker"));
  await page.setInputFiles("#photo", args.photo);
  await page.waitForFunction(() => window.faceMaker && window.faceMaker.ready, null, { timeout: 20000 });
  const loadError = await page.evaluate(() => window.faceMaker.error);
  check(!loadError, "the face maker shows the photograph as the displays decode it" + (loadError ? ": " + loadError : ""));
  const placed = await page.evaluate(() => Object.keys(window.faceMaker.landmarks).length);
  check(placed === 14, `the face maker places the 14 landmark contours at first (${placed})`);
  // A drag with the mouse moves the point under it.
  const box = await page.locator("#landmarks").boundingBox();
  const [before, at] = await page.evaluate(() => {
    const m = window.faceMaker, c = document.getElementById("landmarks");
    const scale = Math.min(c.width / m.image.width, c.height / m.image.height);
    const [x, y] = m.landmarks.nose[2];
    return [[x, y], [(c.width - m.image.width * scale) / 2 + x * scale, (c.height - m.image.height * scale) / 2 + y * scale]];
  });
  await page.mouse.move(box.x + at[0], box.y + at[1]);
  await page.mouse.down();
  await page.mouse.move(box.x + at[0] + 4, box.y + at[1] + 3, { steps: 4 });
  await page.mouse.up();
  const after = await page.evaluate(() => window.faceMaker.landmarks.nose[2]);
  check(after[0] > before[0] && after[1] > before[1], `a dragged point moves (${before} -> ${after})`);
  await page.click("#preview");
  await page.waitForFunction(() => window.faceMaker.previewFrames > 3 || window.faceMaker.error, null, { timeout: 20000 });
  const previewError = await page.evaluate(() => window.faceMaker.error);
  check(!previewError, "the preview draws the face speaking" + (previewError ? ": " + previewError : ""));
  const [download] = await Promise.all([page.waitForEvent("download"), page.click("#save")]);
  await download.saveAs(`${args.out}/myface.json`);
  check(JSON.parse(readFileSync(`${args.out}/myface.json`, "utf8")).photo.landmarks.nose.xy.length === 12,
        "the face file is saved with the landmarks");
  check(errors.length === 0, "no page errors" + (errors.length ? ": " + errors.join("; ") : ""));
  await page.close();
}

async function restartPhase(browser) {
  const { page } = await openDisplay(browser, url());
  const control = await browser.newPage();
  await control.goto(url("control"));
  await control.waitForSelector("#connection.connected", { timeout: 15000 });
  const settled = await page.evaluate(() => (window.avspeech.lastStatus || {}).text || "");
  check(/clock (moved [+-]\d+\.\d{3} ms since it settled|settling)/.test(settled) && !/\d{5,}\.\d{3} ms/.test(settled),
        `the status line says how far the clock moved, not the page clock's distance (${settled})`);
  writeFileSync(`${args.out}/restart-ready`, "");
  await page.waitForFunction(() => !window.avspeech.connected, null, { timeout: 20000 });
  check(true, "the page saw the server go");
  await sleep(200);  // a frame or two drawn while disconnected
  const gone = await page.evaluate(() => window.avspeech.lastStatus);
  check(gone && gone.width <= gone.room && /disconnected/.test(gone.text),
        `the disconnected status line fits the canvas (${gone && Math.round(gone.width)} of ${gone && gone.room} px: ${gone && gone.text})`);
  await page.waitForFunction(() => window.avspeech.connected, null, { timeout: 30000 });
  const before = await page.evaluate(() => window.avspeech.frames);
  await sleep(300);
  const after = await page.evaluate(() => window.avspeech.frames);
  check(after > before, "after the restart the page is connected again and drawing");
  await control.waitForFunction(() => /the server restarted/.test(document.getElementById("events").textContent), null,
                                { timeout: 30000 });
  check(true, "the control page marks the restart in its event list");
  await control.close();
  await page.close();
}

// The control page speaks through the server, and sets the face's expression.
async function controlPhase(browser) {
  const page = await browser.newPage();
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(url("control"));
  await page.waitForSelector("#connection.connected", { timeout: 15000 });
  await page.fill("#text", "The control page speaks.");
  await page.click("#speak");
  await page.waitForFunction(() => /utterance \d+: finished/.test(document.getElementById("events").textContent), null,
                             { timeout: 30000 });
  const events = await page.evaluate(() => document.getElementById("events").textContent);
  check(/queued/.test(events) && /started/.test(events) && /finished/.test(events),
        "the control page's text was queued, started and finished");
  await page.click('#emotions button[data-emotion="happy"]');
  await page.waitForFunction(() => (document.querySelector('#status-list dd[data-field="expression"]') || {}).textContent === "happy",
                             null, { timeout: 10000 });
  check(true, "the control page set the expression (the status says happy)");
  check(errors.length === 0, "no page errors on the control page" + (errors.length ? ": " + errors.join("; ") : ""));
  await page.close();
}

async function tokenPhase(browser) {
  const page = await browser.newPage();
  await page.goto(url("?token=wrong"));
  await page.waitForFunction(() => document.getElementById("notice").textContent.includes("refused"), null,
                             { timeout: 15000 });
  const notice = await page.evaluate(() => document.getElementById("notice").textContent);
  check(/token/.test(notice), `a display with a wrong token is told so: "${notice}"`);
  await page.close();
}

const browser = await launchBrowser();
try {
  const phases = { speak: speakPhase, photo: photoPhase, facemaker: facemakerPhase, restart: restartPhase, token: tokenPhase, control: controlPhase };
  await phases[args.phase](browser);
} catch (e) {
  check(false, `${args.phase}: ${e.message}`);
} finally {
  await browser.close();
}
process.exit(failures.length ? 1 : 0);
