// The console page in a real browser: Debian's Chromium, headless, driven by puppeteer-core from npm.
// node console_check.cjs URL --user NAME --screenshot FILE --fault-cmd "COMMAND" [--alarm CODE] [--ready FILE]
//   [--timeout S]
// Loads the page, waits for the link and the servo, commands a position from the page (confirming it)
// and waits for its ack and for the angles to move, runs the fault command, waits for the alarm it raises
// (CODE) to appear, acknowledges it on the page, and takes a screenshot. With --ready, then writes that file (the
// test stops and restarts the console on its port) and waits for the page to say the connection is lost
// and to come back by itself with the servo's samples. Prints one JSON object.
"use strict";
const { openPage, giveUpAfter } = require("./browser.cjs");
const { execSync } = require("child_process");

const args = process.argv.slice(2);
const url = args[0];
const opt = (name, dflt) => { const i = args.indexOf(name); return i >= 0 ? args[i + 1] : dflt; };
const user = opt("--user", "ana");
const shot = opt("--screenshot", "");
const fault = opt("--fault-cmd", "");
const alarm = opt("--alarm", "");
const ready = opt("--ready", "");
const timeout = Number(opt("--timeout", "90")) * 1000;
const out = { url, connected: false, dialogs: [], errors: [] };

async function main() {
  const { browser, page } = await openPage(out);
  const killer = giveUpAfter(timeout, browser, page, out, shot);
  await page.goto(url, { waitUntil: "load" });
  await page.waitForSelector("body[data-link=up]", { timeout: 20000 });
  out.connected = true;
  await page.waitForFunction(() => document.getElementById("mode").textContent !== "—", { timeout: 20000 });
  out.mode_before = await page.$eval("#mode", (e) => e.textContent);
  out.angle_before = await page.$eval("#axis1 .angle", (e) => e.textContent);
  await page.type("#user", user);
  await page.$eval("#user", (e) => e.dispatchEvent(new Event("change")));
  await page.type("#pos1", "5");
  await page.type("#pos2", "10");
  await page.click("#go-position");
  // The command's final answer: ACCEPTED comes first, DONE once the servo is in the mode.
  await page.waitForFunction(() => { const li = document.querySelector("#log li");
    return li && li.dataset.status !== "pending" && li.dataset.status !== "ACK_ACCEPTED"; }, { timeout: 20000 });
  out.go_status = await page.$eval("#log li", (e) => e.dataset.status);
  out.go_text = await page.$eval("#log li", (e) => e.textContent);
  await page.waitForFunction((before) => document.querySelector("#axis1 .angle").textContent !== before,
      { timeout: 20000 }, out.angle_before);
  await new Promise((r) => setTimeout(r, 2000));
  out.angle_after = await page.$eval("#axis1 .angle", (e) => e.textContent);
  out.mode_after = await page.$eval("#mode", (e) => e.textContent);
  if (fault) execSync(fault, { stdio: "ignore" });
  // The alarm the fault raises (--alarm CODE), or else the first to appear. Another may come and go
  // before it (a real-time station on a loaded machine can trip the hardware watchdog): it is left alone.
  const row = alarm ? `#alarm-rows tr[data-code="${alarm}"]` : "#alarm-rows tr[data-code]";
  await page.waitForSelector(`${row} button.ack`, { timeout: 30000 });
  out.alarm_code = await page.$eval(row, (e) => e.dataset.code);
  await page.click(`#alarm-rows tr[data-code="${out.alarm_code}"] button.ack`);
  await page.waitForFunction((code, who) => { const row = document.querySelector(`#alarm-rows tr[data-code="${code}"]`);
    return row && row.children[6].textContent.includes(who); }, { timeout: 20000 }, out.alarm_code, user);
  out.acked_text = await page.$eval(`#alarm-rows tr[data-code="${out.alarm_code}"]`, (e) => e.children[6].textContent);
  out.log = await page.$$eval("#log li", (l) => l.map((e) => e.textContent));
  await new Promise((r) => setTimeout(r, 1500));  // the strip charts' next frames
  // The legends with the pointer off the charts: each series' newest value, not a placeholder.
  out.legend_errors = await page.$$eval("#chart-errors .u-legend .u-value", (l) => l.map((e) => e.textContent));
  out.legend_agc = await page.$$eval("#chart-agc .u-legend .u-value", (l) => l.map((e) => e.textContent));
  if (shot) await page.screenshot({ path: shot, fullPage: true });
  if (ready) {
    require("fs").writeFileSync(ready, "ready\n");
    await page.waitForSelector("body[data-link=down]", { timeout: 20000 });
    out.lost_text = await page.$eval("#link", (e) => e.textContent);
    await page.waitForSelector("body[data-link=up]", { timeout: 40000 });
    const tick = await page.$eval("#clock", (e) => e.textContent);
    await page.waitForFunction((t) => document.getElementById("clock").textContent !== t, { timeout: 20000 }, tick);
    out.reconnected = true;
    // The alarm is shown again from the console's kept state, without the monitor writing anything new.
    // (The new console matches the monitor's alarm writer a moment after its first clock sample.)
    out.alarm_after = await page
      .waitForFunction((c) => document.getElementById("alarm-rows").textContent.includes(c), { timeout: 15000 },
                       out.alarm_code)
      .then(() => true, () => false);
  }
  clearTimeout(killer);
  await browser.close();
  process.stdout.write(JSON.stringify(out) + "\n");
}

main().catch((e) => { out.error = String(e && e.stack || e); process.stdout.write(JSON.stringify(out) + "\n"); process.exit(1); });
