// Debian's Chromium, headless, driven by puppeteer-core: what the page checks share.
"use strict";
const puppeteer = require("puppeteer-core");

/// The browser, and a page of 1400 x 1000 whose dialogs (the console's confirmations) are accepted and
/// noted in out.dialogs, its errors in out.errors.
async function openPage(out) {
  const browser = await puppeteer.launch({
    executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
    headless: true,
    args: ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"],
  });
  const page = await browser.newPage();
  await page.setViewport({ width: 1400, height: 1000 });
  page.on("dialog", async (d) => { out.dialogs.push(d.message()); await d.accept(); });
  page.on("pageerror", (e) => out.errors.push(String(e)));
  page.on("requestfailed", (r) => out.errors.push("request failed: " + r.url()));
  return { browser, page };
}

/// After `ms`: `out` printed with timed_out (and what `note(page)` adds, and a screenshot to `shot`), the
/// browser closed, exit 1. Returns the timer, to clear when the check is done.
function giveUpAfter(ms, browser, page, out, shot, note) {
  return setTimeout(async () => {
    out.timed_out = true;
    if (note) await note(page).catch(() => {});
    if (shot) await page.screenshot({ path: shot, fullPage: true }).catch(() => {});
    process.stdout.write(JSON.stringify(out) + "\n");
    await browser.close().catch(() => {});
    process.exit(1);
  }, ms);
}

module.exports = { openPage, giveUpAfter };
