// Decode every message of an MCAP recording as the Foxglove app does: @mcap/core reads the
// file, @foxglove/rosmsg parses each channel's ros2msg schema (ros2: true) and
// @foxglove/rosmsg2-serialization's MessageReader decodes the CDR. Nothing of ours is used.
//
//   node test/foxglove_decode.mjs FILE.mcap OUT.json
//
// OUT.json: {"profile", "channels": {topic: {schema, schemaEncoding, messageEncoding,
// metadata, count, errors}}, "messages": {topic: [[logTimeNs, decoded], ...]}}. Integers
// that do not fit a double (uint64, int64) are written as strings.
import { McapIndexedReader } from "@mcap/core";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import { decompress } from "fzstd";
import { open, writeFile } from "node:fs/promises";

const [, , input, output] = process.argv;
const file = await open(input, "r");
const readable = {
  size: async () => BigInt((await file.stat()).size),
  read: async (offset, length) => {
    const buffer = new Uint8Array(Number(length));
    await file.read(buffer, 0, Number(length), Number(offset));
    return buffer;
  },
};
const reader = await McapIndexedReader.Initialize({
  readable,
  decompressHandlers: { zstd: (data, size) => decompress(data, new Uint8Array(Number(size))) },
});

const channels = {};
const readers = new Map();
for (const channel of reader.channelsById.values()) {
  const schema = reader.schemasById.get(channel.schemaId);
  const entry = {
    schema: schema?.name, schemaEncoding: schema?.encoding,
    messageEncoding: channel.messageEncoding, metadata: Object.fromEntries(channel.metadata),
    count: 0, errors: [],
  };
  channels[channel.topic] = entry;
  try {
    const definitions = parse(new TextDecoder().decode(schema.data), { ros2: true });
    readers.set(channel.id, new MessageReader(definitions));
  } catch (error) {
    entry.errors.push(`schema: ${error.message}`);
  }
}

const messages = {};
for await (const message of reader.readMessages()) {
  const topic = reader.channelsById.get(message.channelId).topic;
  const messageReader = readers.get(message.channelId);
  if (!messageReader) continue;
  try {
    const decoded = messageReader.readMessage(message.data);
    channels[topic].count += 1;
    (messages[topic] ??= []).push([message.logTime.toString(), decoded]);
  } catch (error) {
    if (channels[topic].errors.length < 5) channels[topic].errors.push(error.message);
  }
}
await file.close();

const plain = (_key, value) => {
  if (typeof value === "bigint") {
    return Number.isSafeInteger(Number(value)) ? Number(value) : value.toString();
  }
  if (ArrayBuffer.isView(value)) return Array.from(value, (v) => plain("", v));
  if (typeof value === "number" && !Number.isFinite(value)) return String(value);
  return value;
};
await writeFile(output, JSON.stringify({ profile: reader.header.profile, channels, messages },
  plain));
