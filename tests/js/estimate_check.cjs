// The console's predict-error card in a real browser (Debian's Chromium, headless, puppeteer-core).
// node estimate_check.cjs URL --user NAME --min-samples N [--max-sigma-ms S] [--screenshot FILE] [--timeout S]
// Loads the page, waits until the estimator has taken N samples, its time bias's 1-sigma is at most S ms
// and the card's button may add its time bias to the one in use, reads what the card shows, presses the button (confirming it) and waits for the
// pointing service's answer in the command log. Prints one JSON object.
"use strict";
const { openPage, giveUpAfter } = require("./browser.cjs");

const args = process.argv.slice(2);
const url = args[0];
const opt = (name, dflt) => { const i = args.indexOf(name); return i >= 0 ? args[i + 1] : dflt; };
const user = opt("--user", "ana");
const minSamples = Number(opt("--min-samples", "20"));
const maxSigmaMs = Number(opt("--max-sigma-ms", "Infinity"));
const shot = opt("--screenshot", "");
const timeout = Number(opt("--timeout", "90")) * 1000;
const out = { url, dialogs: [], errors: [] };

async function main() {
  const { browser, page } = await openPage(out);
  const killer = giveUpAfter(timeout, browser, page, out, shot,
      async (p) => { out.card = await p.$eval("#estimate-card", (e) => e.innerText); });
  await page.goto(url, { waitUntil: "load" });
  await page.waitForSelector("body[data-link=up]", { timeout: 20000 });
  await page.waitForFunction((n, s) => Number(document.getElementById("est-samples").textContent) >= n &&
      Number(document.getElementById("est-tb-s").textContent) <= s &&
      !document.getElementById("apply-tbias").disabled, { timeout }, minSamples, maxSigmaMs);
  const text = (id) => page.$eval("#" + id, (e) => e.textContent);
  out.phase = await text("estimate-phase");
  out.time_bias_ms = Number(await text("est-tb"));
  out.time_bias_sigma_ms = Number(await text("est-tb-s"));
  out.misalignment_mrad = [Number(await text("est-m1")), Number(await text("est-m2"))];
  out.samples = Number(await text("est-samples"));
  out.button_title = await page.$eval("#apply-tbias", (e) => e.title);
  await page.type("#user", user);
  await page.$eval("#user", (e) => e.dispatchEvent(new Event("change")));
  await page.click("#apply-tbias");
  await page.waitForFunction(() => { const li = document.querySelector("#log li");
    return li && li.dataset.status !== "pending" && li.dataset.status !== "ACK_ACCEPTED"; }, { timeout: 20000 });
  out.apply_status = await page.$eval("#log li", (e) => e.dataset.status);
  out.apply_text = await page.$eval("#log li", (e) => e.textContent);
  if (shot) await page.screenshot({ path: shot, fullPage: true });
  clearTimeout(killer);
  await browser.close();
  process.stdout.write(JSON.stringify(out) + "\n");
}

main().catch((e) => { out.errors.push(String(e)); process.stdout.write(JSON.stringify(out) + "\n"); process.exit(1); });
