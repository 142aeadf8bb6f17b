// The browser display's picture for the README: Debian's headless chromium (through the
// tests' playwright-core) on avspeechd's page, saved once the face shows AT_MS of the
// utterance being heard.
//   node browser_shot.mjs --url http://127.0.0.1:PORT/ --out browser.png --at-ms 1500 [--width 480 --height 360]
//                         [--ready FILE]   (written once the page draws: speak after it)
import { writeFileSync } from "node:fs";
import { launchBrowser, openDisplay, parseArgs } from "../../tests/web/browser.mjs";

const args = parseArgs(process.argv.slice(2));
const atMs = Number(args["at-ms"] || 1500);
const browser = await launchBrowser();
try {
  const { page, errors } = await openDisplay(browser, args.url, { width: Number(args.width || 480),
                                                                   height: Number(args.height || 360) });
  await page.evaluate(() => window.avspeech.startFrameLog());
  if (args.ready) writeFileSync(args.ready, "ready\n");
  await page.waitForFunction((at) => {
    const lines = window.avspeech.frameLog || [];
    if (lines.length > 600) lines.splice(0, lines.length - 10);  // only the newest matter
    const last = lines.length ? JSON.parse(lines[lines.length - 1]) : null;
    return last && last.utterance !== 0 && last.position_ms >= at;
  }, atMs, { timeout: 60000, polling: 10 });
  await page.screenshot({ path: args.out });
  if (errors.length) throw new Error("the page reported: " + errors.join("; "));
} finally {
  await browser.close();
}
