// N viewers of meridian-web for S seconds, each subscribed to what the console page reads.
// node web_viewers.cjs ws://HOST:PORT N SECONDS -> {"viewers":N,"messages":M,"bytes":B}
"use strict";
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");
const [url, n, seconds] = [process.argv[2], Number(process.argv[3]), Number(process.argv[4])];
const page = ["meridian/servo/status", "meridian/autotrack/error", "meridian/autotrack/state", "meridian/system/state",
  "meridian/monitor/alarm", "meridian/monitor/readiness", "meridian/predict/table", "meridian/pointing/state"];
let messages = 0, bytes = 0, open = 0;
for (let i = 0; i < n; i++) {
  const c = new FoxgloveClient({ ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
  c.on("open", () => { open++; });
  c.on("advertise", (chs) => { for (const ch of chs) if (page.includes(ch.topic)) c.subscribe(ch.id); });
  c.on("message", ({ data }) => { messages++; bytes += data.byteLength; });
}
setTimeout(() => { process.stdout.write(JSON.stringify({ viewers: n, open, messages, bytes }) + "\n"); process.exit(0); },
  seconds * 1000);
