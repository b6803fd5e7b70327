// Reads an MCAP file with the reference TypeScript reader (@mcap/core, the
// library Foxglove uses), independently of the writer under test, and prints
// what it found as one JSON object for the C++ tests to check:
//   node check_mcap.mjs FILE [--sample TOPIC:PATH ...] [--first TOPIC ...]
// header, statistics, summary offsets, the data-section CRC (stored and
// recomputed here), schemas (foxglove ones compared with @foxglove/schemas,
// the properties of the others),
// channels, chunk indexes, metadata, message counts per topic through the
// indexed reader and through the streaming reader (which checks every chunk
// CRC), messages that fail their channel's JSON Schema (ajv), messages out of
// time order, the values at PATH (dots: nested keys) of every TOPIC message,
// and the first message of each --first TOPIC.
import { readFile } from "node:fs/promises";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import zstd from "@foxglove/wasm-zstd";
import foxglove from "@foxglove/schemas/jsonschema.js";
import Ajv2020 from "ajv/dist/2020.js";
import Ajv from "ajv";

function fail(message) {
  console.error("check_mcap.mjs: " + message);
  process.exit(2);
}

const args = process.argv.slice(2);
if (args.length < 1) fail("usage: check_mcap.mjs FILE [--sample TOPIC:PATH ...] [--first TOPIC ...]");
const file = args[0];
const samples = [];
const firsts = [];
for (let i = 1; i < args.length; i += 2) {
  if (args[i] === "--sample") samples.push(args[i + 1]);
  else if (args[i] === "--first") firsts.push(args[i + 1]);
  else fail("unknown option " + args[i]);
}

// CRC-32 (IEEE, reflected, as zlib and the MCAP spec), written here so the
// data-section check depends on neither the writer's zlib nor the reader.
const table = new Uint32Array(256);
for (let n = 0; n < 256; n++) {
  let c = n;
  for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
  table[n] = c >>> 0;
}
function crc32(bytes) {
  let c = 0xffffffff;
  for (let i = 0; i < bytes.length; i++) c = table[(c ^ bytes[i]) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

const bytes = new Uint8Array(await readFile(file));
await zstd.isLoaded;
const decompressHandlers = {
  zstd: (buffer, decompressedSize) => zstd.decompress(buffer, Number(decompressedSize)),
};
const readable = {
  size: async () => BigInt(bytes.byteLength),
  read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
};

const num = (v) => (typeof v === "bigint" ? Number(v) : v);
const out = {};
let reader;
try {
  reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
} catch (error) {
  fail(file + ": the indexed reader rejects the file: " + error.message);
}
out.header = { profile: reader.header.profile, library: reader.header.library };
const s = reader.statistics;
out.statistics = s && {
  messageCount: num(s.messageCount),
  schemaCount: s.schemaCount,
  channelCount: s.channelCount,
  attachmentCount: s.attachmentCount,
  metadataCount: s.metadataCount,
  chunkCount: s.chunkCount,
  messageStartTime: num(s.messageStartTime),
  messageEndTime: num(s.messageEndTime),
  channelMessageCounts: Object.fromEntries([...s.channelMessageCounts].map(([k, v]) => [k, num(v)])),
};
out.summaryOffsets = [...reader.summaryOffsetsByOpcode.keys()].sort((a, b) => a - b);

// The data section: from the magic up to the DataEnd record, which lies just before the summary.
const dataEnd = Number(reader.footer.summaryStart) - (1 + 8 + 4);
out.dataSectionCrc = {
  stored: reader.dataSectionCrc ?? null,
  computed: crc32(bytes.subarray(0, dataEnd)),
};

const byName = Object.fromEntries(Object.values(foxglove).filter((s) => s && s.title).map((s) => [s.title, s]));
function sameJson(a, b) {
  return JSON.stringify(sortKeys(a)) === JSON.stringify(sortKeys(b));
}
function sortKeys(v) {
  if (Array.isArray(v)) return v.map(sortKeys);
  if (v && typeof v === "object")
    return Object.fromEntries(Object.keys(v).sort().map((k) => [k, sortKeys(v[k])]));
  return v;
}
const decoder = new TextDecoder();
const validators = new Map();  // schema id -> ajv validate
const ajv = new Ajv({ strict: false, allErrors: false });
const ajv2020 = new Ajv2020({ strict: false, allErrors: false });
out.schemas = [];
for (const schema of reader.schemasById.values()) {
  const text = decoder.decode(schema.data);
  let parsed = null;
  try {
    parsed = JSON.parse(text);
  } catch (error) {
    fail(`schema ${schema.name}: its data is not JSON (${error.message})`);
  }
  const reference = schema.name.startsWith("foxglove.") ? byName[schema.name] : undefined;
  out.schemas.push({
    id: schema.id,
    name: schema.name,
    encoding: schema.encoding,
    title: parsed.title ?? null,
    matchesFoxglove: reference ? sameJson(parsed, reference) : null,
    properties: reference ? null : parsed.properties ?? null,
  });
  const engine = String(parsed.$schema ?? "").includes("2020-12") ? ajv2020 : ajv;
  validators.set(schema.id, engine.compile(parsed));
}
out.channels = [...reader.channelsById.values()].map((c) => ({
  id: c.id,
  topic: c.topic,
  schemaId: c.schemaId,
  messageEncoding: c.messageEncoding,
  metadata: Object.fromEntries(c.metadata),
}));
out.chunkIndexes = reader.chunkIndexes.map((c) => ({
  compression: c.compression,
  compressedSize: num(c.compressedSize),
  uncompressedSize: num(c.uncompressedSize),
  messageStartTime: num(c.messageStartTime),
  messageEndTime: num(c.messageEndTime),
  channels: c.messageIndexOffsets.size,
}));
out.metadata = [];
for await (const m of reader.readMetadata()) out.metadata.push({ name: m.name, metadata: Object.fromEntries(m.metadata) });

// Every message through the index, in log-time order.
const topicOf = new Map([...reader.channelsById.values()].map((c) => [c.id, c]));
const wanted = samples.map((spec) => {
  const at = spec.indexOf(":");
  return { spec, topic: spec.slice(0, at), path: spec.slice(at + 1).split("."), values: [] };
});
out.counts = {};
out.invalid = {};
out.outOfOrder = 0;
out.first = {};
let last = -1n;
for await (const message of reader.readMessages()) {
  const channel = topicOf.get(message.channelId);
  const topic = channel.topic;
  out.counts[topic] = (out.counts[topic] ?? 0) + 1;
  if (message.logTime < last) out.outOfOrder++;
  last = message.logTime;
  let value;
  try {
    value = JSON.parse(decoder.decode(message.data));
  } catch (error) {
    out.invalid[topic] = out.invalid[topic] ?? { count: 0, first: "not JSON: " + error.message };
    out.invalid[topic].count++;
    continue;
  }
  const validate = validators.get(channel.schemaId);
  if (validate && !validate(value)) {
    out.invalid[topic] = out.invalid[topic] ?? { count: 0, first: ajv.errorsText(validate.errors) };
    out.invalid[topic].count++;
  }
  if (firsts.includes(topic) && !(topic in out.first)) out.first[topic] = value;
  for (const w of wanted) {
    if (w.topic !== topic) continue;
    let v = value;
    for (const key of w.path) v = v === undefined || v === null ? undefined : v[key];
    w.values.push(v === undefined ? null : v);
  }
}
out.samples = Object.fromEntries(wanted.map((w) => [w.spec, w.values]));

// Again from the start, record by record, the way a streaming player reads it.
const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
stream.append(bytes);
out.streamCounts = {};
const streamChannels = new Map();
let record;
try {
  while ((record = stream.nextRecord())) {
    if (record.type === "Channel") streamChannels.set(record.id, record.topic);
    if (record.type === "Message") {
      const topic = streamChannels.get(record.channelId);
      out.streamCounts[topic] = (out.streamCounts[topic] ?? 0) + 1;
    }
  }
} catch (error) {
  fail(file + ": the streaming reader rejects the file: " + error.message);
}
out.streamDone = stream.done();

console.log(JSON.stringify(out));
