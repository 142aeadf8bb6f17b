// Debian's chromium, headless, driven by playwright-core (never a browser of its own), for
// the browser display's tests and benchmark.
import { chromium } from "playwright-core";

export const CHROMIUM = process.env.AVSPEECH_CHROMIUM || "/usr/bin/chromium";

export async function launchBrowser() {
  return chromium.launch({
    executablePath: CHROMIUM,
    headless: true,
    // The benchmark's display writes its log on SIGTERM: the browser must outlive the signal.
    handleSIGTERM: false,
    handleSIGINT: false,
    handleSIGHUP: false,
    // root in a container has no user namespaces for chromium's sandbox
    args: ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"],
  });
}

// Opens the display page at `url` in a page of width × height CSS pixels (scale 1) and
// waits until it has drawn frames while connected. Page errors are collected in `errors`.
export async function openDisplay(browser, url, { width = 640, height = 480, timeoutMs = 20000 } = {}) {
  const page = await browser.newPage({ viewport: { width, height }, deviceScaleFactor: 1 });
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  page.on("console", (m) => { if (m.type() === "error") errors.push("console: " + m.text()); });
  await page.goto(url);
  await page.waitForFunction(() => window.avspeech && (window.avspeech.error || (window.avspeech.connected && window.avspeech.frames > 5)),
                             null, { timeout: timeoutMs });
  const error = await page.evaluate(() => window.avspeech.error);
  if (error) throw new Error("the display page failed: " + error);
  return { page, errors };
}

export function parseArgs(argv) {
  const args = {};
  for (let i = 0; i < argv.length; i++) {
    if (!argv[i].startsWith("--")) continue;
    const key = argv[i].slice(2);
    const next = argv[i + 1];
    if (next === undefined || next.startsWith("--")) args[key] = true;
    else { args[key] = next; i++; }
  }
  return args;
}
