// An independent client of meridian-web: @foxglove/ws-protocol's FoxgloveClient over the `ws` package.
// node web_check.cjs ws://HOST:PORT [--samples N] [--mode MODE] [--until-mode MODE] [--timeout S]
// Lists the advertised channels, subscribes to meridian/servo/status and decodes N samples (JSON channels
// with a JSON Schema), tries to publish on a topic the console may not write (must be refused), and, with
// --mode, publishes a mode command on meridian/servo/mode and waits for its ack on meridian/servo/ack;
// with --until-mode, goes on until a servo status in that mode (keeping the last N samples, and every mode
// seen in `modes`).
// Prints one JSON object.
"use strict";
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");

const args = process.argv.slice(2);
const url = args[0];
const opt = (name, dflt) => { const i = args.indexOf(name); return i >= 0 ? args[i + 1] : dflt; };
const want = Number(opt("--samples", "5"));
const mode = opt("--mode", "");
const untilMode = opt("--until-mode", "");
const timeout = Number(opt("--timeout", "30")) * 1000;

const out = { url, server: null, channels: [], schemas: {}, samples: [], modes: [], statuses: [], ack: null, sent_seq: null };
const client = new FoxgloveClient({ ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
const subs = new Map();
let modeChannel = null, published = false;
const decoder = new TextDecoder();

function finish(code) {
  process.stdout.write(JSON.stringify(out) + "\n");
  try { client.close(); } catch (e) { /* closing */ }
  process.exit(code);
}
setTimeout(() => { out.timed_out = true; finish(1); }, timeout);

const acks = [];
function done() {
  if (mode && !out.ack && out.sent_seq !== null)
    out.ack = acks.find((a) => a.command_seq === out.sent_seq && a.command_topic === "meridian/servo/mode" &&
                               a.status !== "ACK_ACCEPTED") || null;
  return out.samples.length >= want && (!mode || out.ack) && (!untilMode || out.modes.includes(untilMode)) &&
         out.statuses.some((s) => s.level === 2);
}

client.on("serverInfo", (info) => { out.server = info; });
client.on("status", (s) => {
  out.statuses.push(s);
  const m = /^sent meridian\/servo\/mode seq (\d+)$/.exec(s.message);
  if (m) out.sent_seq = Number(m[1]);
  if (done()) finish(0);
});
client.on("error", (e) => { out.error = String(e && e.message || e); });
client.on("advertise", (channels) => {
  for (const c of channels) {
    out.channels.push(c.topic);
    if (c.topic === "meridian/servo/status" || c.topic === "meridian/servo/ack") {
      out.schemas[c.topic] = { encoding: c.encoding, schemaEncoding: c.schemaEncoding, schema: JSON.parse(c.schema) };
      subs.set(client.subscribe(c.id), c.topic);
    }
  }
  // Not a command topic: the console must refuse it with a status.
  client.advertise({ topic: "meridian/hw/drive", encoding: "json", schemaName: "meridian::msg::DriveCommand" });
  if (mode) modeChannel = client.advertise({ topic: "meridian/servo/mode", encoding: "json", schemaName: "meridian::msg::ModeCommand" });
});
client.on("message", ({ subscriptionId, data }) => {
  const topic = subs.get(subscriptionId);
  const msg = JSON.parse(decoder.decode(new Uint8Array(data.buffer, data.byteOffset, data.byteLength)));
  if (topic === "meridian/servo/status") {
    if (!out.modes.includes(msg.mode)) out.modes.push(msg.mode);
    if (out.samples.length < want) out.samples.push(msg);
    else if (untilMode && !out.modes.includes(untilMode)) { out.samples.shift(); out.samples.push(msg); }
    if (mode && !published && out.samples.length >= 1 && modeChannel !== null) {
      published = true;
      client.sendMessage(modeChannel, new TextEncoder().encode(JSON.stringify({ mode, value: [0, 0], source: "web_check" })));
    }
  } else if (topic === "meridian/servo/ack") {
    acks.push(msg);
  }
  if (done()) finish(0);
});
