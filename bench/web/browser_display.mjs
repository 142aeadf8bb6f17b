// A browser display for the benchmark: Debian's headless chromium (tests/web/browser.mjs)
// showing avspeechd's display page at a given size, logging every frame (the --frame-log
// fields) and the time the WebAssembly module took for it (pose and paint), until SIGTERM;
// then it writes them out with the page's time origin, from which sync_run.py knows the
// page's clock exactly.
//
//   node browser_display.mjs --url URL --width W --height H --frames FILE --info FILE
import { writeFileSync } from "node:fs";
import { launchBrowser, openDisplay, parseArgs } from "../../tests/web/browser.mjs";

const args = parseArgs(process.argv.slice(2));
const browser = await launchBrowser();
const { page, errors } = await openDisplay(browser, args.url, { width: Number(args.width), height: Number(args.height) });
await page.evaluate(() => window.avspeech.startFrameLog());
writeFileSync(args.info + ".ready", "ready\n");  // connected and drawing: sync_run.py may speak

async function finish() {
  const log = await page.evaluate(() => ({
    ...window.avspeech.takeFrameLog(),
    timeOrigin: performance.timeOrigin,
    isolated: crossOriginIsolated,
    canvas: [document.getElementById("face").width, document.getElementById("face").height],
  }));
  writeFileSync(args.frames, log.lines.join("\n") + (log.lines.length ? "\n" : ""));
  writeFileSync(args.info, JSON.stringify({
    time_origin_ms: log.timeOrigin,
    cross_origin_isolated: log.isolated,
    canvas: log.canvas,
    frame_times_ms: log.frameTimesMs,
    page_errors: errors,
  }));
  await browser.close();
  process.exit(0);
}
process.on("SIGTERM", () => { finish().catch((e) => { console.error(e); process.exit(1); }); });
console.log("browser display running at " + args.url);
