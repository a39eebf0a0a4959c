// An independent check of a Meridian MCAP file with the npm readers (@mcap/core, @foxglove/omgidl-*; zstd
// and lz4 chunks decompressed by fzstd and lz4js, JavaScript decoders of their own):
//   node mcap_check.cjs FILE [--stream] [--decode TOPIC [--where FIELD=VALUE]]
// prints one JSON object: channels (topic, schema name and encoding, message encoding, messages read),
// the Statistics record's counts, the metadata, and with --decode the first message of TOPIC (decoded from
// its CDR by its omgidl schema) whose FIELD equals VALUE; chunk_compression counts the chunks by compression. --stream reads front to back without the summary
// (a file cut short), as McapStreamReader does.
"use strict";
const fs = require("fs");
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");
const { parseIDL } = require("@foxglove/omgidl-parser");
const { MessageReader } = require("@foxglove/omgidl-serialization");
const fzstd = require("fzstd");
const lz4js = require("lz4js");

// The specification's chunk compressions; @mcap/core checks each chunk's CRC over what these return.
function sized(out, size, what) {
  if (out.length !== Number(size)) throw new Error(`${what} chunk decompressed to ${out.length} bytes, states ${size}`);
  return out;
}
const decompressHandlers = {
  zstd: (buf, size) => sized(fzstd.decompress(buf, new Uint8Array(Number(size))), size, "zstd"),
  lz4: (buf, size) => sized(Uint8Array.from(lz4js.decompress(buf, Number(size))), size, "lz4"),
};

function usage(msg) {
  process.stderr.write(`mcap_check: ${msg}\nusage: node mcap_check.cjs FILE [--stream] [--decode TOPIC [--where FIELD=VALUE]]\n`);
  process.exit(2);
}

const args = process.argv.slice(2);
if (args.length < 1) usage("no file");
const file = args[0];
let stream = false, decodeTopic = null, where = null;
for (let i = 1; i < args.length; ++i) {
  if (args[i] === "--stream") stream = true;
  else if (args[i] === "--decode") decodeTopic = args[++i];
  else if (args[i] === "--where") {
    const w = args[++i] || "";
    const eq = w.indexOf("=");
    if (eq < 1) usage("--where takes FIELD=VALUE");
    where = [w.slice(0, eq), w.slice(eq + 1)];
  } else usage(`unknown argument ${args[i]}`);
}

function plain(v) {
  if (typeof v === "bigint") return v.toString();
  if (ArrayBuffer.isView(v)) return Array.from(v, plain);
  if (Array.isArray(v)) return v.map(plain);
  if (v && typeof v === "object") {
    const o = {};
    for (const [k, x] of Object.entries(v)) o[k] = plain(x);
    return o;
  }
  return v;
}

const readers = new Map();  // schema id -> MessageReader
function readerFor(schema) {
  if (!readers.has(schema.id)) {
    if (schema.encoding !== "omgidl") throw new Error(`schema ${schema.name}: encoding ${schema.encoding}, not omgidl`);
    const text = new TextDecoder().decode(schema.data);
    readers.set(schema.id, new MessageReader(schema.name, parseIDL(text)));
  }
  return readers.get(schema.id);
}

const out = { file, channels: {}, statistics: null, metadata: {}, decoded: null, messages: 0, chunk_compression: {} };
const schemas = new Map(), channels = new Map();

function onMessage(m) {
  const ch = channels.get(m.channelId);
  if (!ch) throw new Error(`message on unknown channel ${m.channelId}`);
  out.channels[ch.topic].messages += 1;
  out.messages += 1;
  if (decodeTopic && ch.topic === decodeTopic && out.decoded === null) {
    const msg = readerFor(schemas.get(ch.schemaId)).readMessage(m.data);
    if (!where || String(plain(msg[where[0]])) === where[1]) out.decoded = plain(msg);
  }
}
function onChannel(c) {
  if (channels.has(c.id)) return;  // the summary repeats the data section's channels
  channels.set(c.id, c);
  const s = schemas.get(c.schemaId);
  out.channels[c.topic] = { schema: s ? s.name : "", schema_encoding: s ? s.encoding : "",
                            message_encoding: c.messageEncoding, metadata: Object.fromEntries(c.metadata),
                            messages: 0 };
}

async function indexed() {
  const fd = fs.openSync(file, "r");
  const size = fs.fstatSync(fd).size;
  const readable = {
    size: async () => BigInt(size),
    read: async (offset, length) => {
      const b = Buffer.alloc(Number(length));
      fs.readSync(fd, b, 0, Number(length), Number(offset));
      return new Uint8Array(b.buffer, b.byteOffset, b.byteLength);
    },
  };
  const r = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  for (const ci of r.chunkIndexes) {
    const k = ci.compression === "" ? "none" : ci.compression;
    out.chunk_compression[k] = (out.chunk_compression[k] || 0) + 1;
  }
  for (const s of r.schemasById.values()) schemas.set(s.id, s);
  for (const c of r.channelsById.values()) onChannel(c);
  if (r.statistics) {
    const counts = {};
    for (const [id, n] of r.statistics.channelMessageCounts) counts[channels.get(id).topic] = n.toString();
    out.statistics = { message_count: r.statistics.messageCount.toString(), chunk_count: r.statistics.chunkCount,
                       channel_message_counts: counts };
  }
  for await (const m of r.readMessages({ validateCrcs: true })) onMessage(m);
  for (const idx of r.metadataIndexes) {
    for await (const md of r.readMetadata({ name: idx.name })) out.metadata[md.name] = Object.fromEntries(md.metadata);
  }
  fs.closeSync(fd);
}

function streamed() {
  const r = new McapStreamReader({ validateCrcs: true, decompressHandlers });
  r.append(new Uint8Array(fs.readFileSync(file)));
  let rec;
  while ((rec = r.nextRecord()) !== undefined) {
    if (rec.type === "Schema") schemas.set(rec.id, rec);
    else if (rec.type === "Channel") onChannel(rec);
    else if (rec.type === "Message") onMessage(rec);
    else if (rec.type === "Metadata") out.metadata[rec.name] = Object.fromEntries(rec.metadata);
  }
  out.complete = r.done();
}

(async () => {
  try {
    if (stream) streamed(); else await indexed();
    process.stdout.write(JSON.stringify(out) + "\n");
  } catch (e) {
    process.stderr.write(`mcap_check: ${file}: ${e.message}\n`);
    process.exit(1);
  }
})();
