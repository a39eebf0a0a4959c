// The console page (Debian's Chromium, headless) against a stand-in console server speaking the Foxglove
// WebSocket protocol (from `ws`), which answers each command in an order a busy meridian-web may send:
// the station's answer can come before the console's own "sent <topic> seq N" (the answer arrives on a
// DDS thread of the console while the thread that published is still to say so).
// node console_ack_order.cjs ASSETS_DIR [--timeout S]
// Sends three time-bias commands from the page: the first answered ACK_DONE before its "sent", the second
// in the usual order, the third ACK_ACCEPTED and ACK_DONE both before its "sent". Prints one JSON object
// with each command's entry in the page's log; exits 1 when the page did not show each answer.
"use strict";
const http = require("http");
const fs = require("fs");
const path = require("path");
const { WebSocketServer } = require("ws");
const { openPage, giveUpAfter } = require("./browser.cjs");

const args = process.argv.slice(2);
const assets = args[0];
const opt = (name, dflt) => { const i = args.indexOf(name); return i >= 0 ? args[i + 1] : dflt; };
const timeout = Number(opt("--timeout", "60")) * 1000;
const out = { dialogs: [], errors: [], sent: [], log: [] };

const TYPES = { ".html": "text/html", ".js": "text/javascript", ".css": "text/css" };
const server = http.createServer((req, res) => {
  const rel = req.url === "/" ? "index.html" : path.basename(req.url.split("?")[0]);
  const file = path.join(assets, rel);
  if (!fs.existsSync(file)) { res.writeHead(404); res.end(); return; }
  res.writeHead(200, { "Content-Type": TYPES[path.extname(file)] || "application/octet-stream" });
  res.end(fs.readFileSync(file));
});
const wss = new WebSocketServer({ server,
  handleProtocols: (p) => (p.has("foxglove.websocket.v1") ? "foxglove.websocket.v1" : false) });

const REQUEST = "meridian/pointing/request", ACK = "meridian/pointing/ack";
wss.on("connection", (ws) => {
  let ackSub = null, clientChannel = null, seq = 40;
  const text = (m) => ws.send(JSON.stringify(m));
  const ack = (commandSeq, status, reason) => {
    const body = Buffer.from(JSON.stringify({ antenna: "ant", tai_ns: 0, command_seq: commandSeq,
      command_topic: REQUEST, status, reason }));
    const head = Buffer.alloc(13);
    head.writeUInt8(1, 0);
    head.writeUInt32LE(ackSub, 1);
    head.writeBigUInt64LE(0n, 5);
    ws.send(Buffer.concat([head, body]));
  };
  const sent = (s) => text({ op: "status", level: 0, message: `sent ${REQUEST} seq ${s}` });
  text({ op: "serverInfo", name: "stand-in", capabilities: ["clientPublish"], supportedEncodings: ["json"],
    metadata: { station: "stand-in", antenna: "ant" }, sessionId: "1" });
  text({ op: "advertise", channels: [
    { id: 1, topic: REQUEST, encoding: "json", schemaName: "meridian::msg::PointingRequest", schema: "" },
    { id: 2, topic: ACK, encoding: "json", schemaName: "meridian::msg::CommandAck", schema: "" }] });
  ws.on("message", (data, isBinary) => {
    if (!isBinary) {
      const m = JSON.parse(String(data));
      if (m.op === "subscribe") for (const s of m.subscriptions) if (s.channelId === 2) ackSub = s.id;
      if (m.op === "advertise") for (const c of m.channels) if (c.topic === REQUEST) clientChannel = c.id;
      return;
    }
    const buf = Buffer.from(data);
    if (buf.readUInt8(0) !== 1 || buf.readUInt32LE(1) !== clientChannel) return;
    const s = ++seq;
    out.sent.push({ seq: s, body: JSON.parse(buf.subarray(5).toString()) });
    const n = out.sent.length;
    if (n === 1) { ack(s, "ACK_DONE", "in effect"); sent(s); }
    else if (n === 2) { sent(s); ack(s, "ACK_DONE", "in effect"); }
    else { ack(s, "ACK_ACCEPTED", "scheduled"); ack(s, "ACK_DONE", "in effect"); sent(s); }
  });
});

async function main() {
  await new Promise((ok) => server.listen(0, "127.0.0.1", ok));
  const url = `http://127.0.0.1:${server.address().port}/`;
  const { browser, page } = await openPage(out);
  const killer = giveUpAfter(timeout, browser, page, out, "", async (p) => {
    out.log = await p.$$eval("#log li", (l) => l.map((e) => ({ status: e.dataset.status, text: e.textContent })));
  });
  await page.goto(url, { waitUntil: "load" });
  await page.waitForSelector("body[data-link=up]", { timeout: 20000 });
  await page.waitForFunction(() => !document.getElementById("go-tbias").disabled, { timeout: 20000 });
  await page.type("#user", "ana");
  await page.$eval("#user", (e) => e.dispatchEvent(new Event("change")));
  for (const s of ["0.011", "0.022", "0.033"]) {
    await page.$eval("#tbias", (e, v) => { e.value = v; }, s);
    const before = await page.$$eval("#log li", (l) => l.length);
    await page.click("#go-tbias");
    await page.waitForFunction((n) => { const l = document.querySelectorAll("#log li");
      return l.length > n && l[0].dataset.status !== "pending" && l[0].dataset.status !== "ACK_ACCEPTED"; },
      { timeout: 10000 }, before);
  }
  out.log = await page.$$eval("#log li", (l) => l.map((e) => ({ status: e.dataset.status, text: e.textContent })));
  clearTimeout(killer);
  await browser.close();
  server.close();
  wss.close();
  process.stdout.write(JSON.stringify(out) + "\n");
  process.exit(out.log.length === 3 && out.log.every((e) => e.status === "ACK_DONE") ? 0 : 1);
}

main().catch((e) => { out.errors.push(String(e)); process.stdout.write(JSON.stringify(out) + "\n"); process.exit(1); });
