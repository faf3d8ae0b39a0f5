// Decode every message of an MCAP recording the way Foxglove does for ROS 2
// files: each channel's schema parsed by @foxglove/rosmsg (ros2: true), its
// messages read by @foxglove/rosmsg2-serialization, the file by @mcap/core
// (zstd chunks by @foxglove/wasm-zstd). Prints JSON lines on stdout: one
// {topic, sequence, value} per decoded message, then one {topics: {name:
// {schema, encoding, decoded, failed, error}}} (typed arrays as arrays,
// bigints as strings, non-finite numbers as "NaN", "Infinity", "-Infinity").
//   node decode.mjs FILE.mcap
import { open } from "node:fs/promises";
import { McapIndexedReader } from "@mcap/core";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import * as zstd from "@foxglove/wasm-zstd";

const path = process.argv[2];
if (!path) {
  console.error("usage: node decode.mjs FILE.mcap");
  process.exit(2);
}
await zstd.isLoaded;
const handle = await open(path, "r");
const readable = {
  size: async () => BigInt((await handle.stat()).size),
  read: async (offset, length) => {
    const buffer = new Uint8Array(Number(length));
    await handle.read(buffer, 0, Number(length), Number(offset));
    return buffer;
  },
};
const reader = await McapIndexedReader.Initialize({
  readable,
  decompressHandlers: { zstd: (data, size) => zstd.decompress(data, Number(size)) },
});

const plain = (_, v) => {
  if (typeof v === "bigint") return v.toString();
  if (typeof v === "number" && !Number.isFinite(v)) return String(v);
  if (ArrayBuffer.isView(v)) return Array.from(v, (x) => (Number.isFinite(x) ? x : String(x)));
  return v;
};
const topics = {};
const readers = new Map();
for (const [id, channel] of reader.channelsById) {
  const schema = reader.schemasById.get(channel.schemaId);
  const entry = { schema: schema?.name ?? "", encoding: schema?.encoding ?? "", decoded: 0, failed: 0,
                  error: null };
  topics[channel.topic] = entry;
  try {
    if (schema?.encoding !== "ros2msg") throw new Error(`schema encoding ${schema?.encoding}`);
    const text = new TextDecoder().decode(schema.data);
    readers.set(id, new MessageReader(parse(text, { ros2: true })));
  } catch (e) {
    entry.error = `schema: ${e.message}`;
  }
}
for await (const message of reader.readMessages()) {
  const channel = reader.channelsById.get(message.channelId);
  const entry = topics[channel.topic];
  const messageReader = readers.get(message.channelId);
  if (!messageReader) {
    entry.failed += 1;
    continue;
  }
  try {
    const value = messageReader.readMessage(message.data);
    if (messageReader.lastReadByteLength() > message.data.byteLength) throw new Error("read past the end");
    entry.decoded += 1;
    process.stdout.write(JSON.stringify({ topic: channel.topic, sequence: message.sequence, value }, plain) + "\n");
  } catch (e) {
    entry.failed += 1;
    entry.error ??= `message: ${e.message}`;
  }
}
await handle.close();
process.stdout.write(JSON.stringify({ topics }) + "\n");
