// Decode every message of an MCAP file with Foxglove's own libraries
// (@mcap/core, @foxglove/rosmsg, @foxglove/rosmsg2-serialization) and print a
// JSON report: message counts per topic, sample fields, and any problem.
import { open } from "node:fs/promises";
import { McapIndexedReader } from "@mcap/core";
import { parse } from "@foxglove/rosmsg";
import { MessageReader, MessageWriter } from "@foxglove/rosmsg2-serialization";
import { decompress } from "fzstd";

const path = process.argv[2];
const handle = await open(path, "r");
const readable = {
  size: async () => BigInt((await handle.stat()).size),
  read: async (offset, length) => {
    const buf = Buffer.alloc(Number(length));
    await handle.read(buf, 0, Number(length), Number(offset));
    return new Uint8Array(buf.buffer, buf.byteOffset, buf.byteLength);
  },
};
const reader = await McapIndexedReader.Initialize({
  readable,
  decompressHandlers: {
    zstd: (data, size) => decompress(data, new Uint8Array(Number(size))),
  },
});

const report = { profile: reader.header.profile, counts: {}, problems: [], samples: {}, metadata: [] };
const codecs = new Map();
for (const channel of reader.channelsById.values()) {
  const schema = reader.schemasById.get(channel.schemaId);
  if (channel.messageEncoding !== "cdr" || schema.encoding !== "ros2msg") {
    report.problems.push(`${channel.topic}: encoding ${channel.messageEncoding}/${schema.encoding}`);
    continue;
  }
  const defs = parse(new TextDecoder().decode(schema.data), { ros2: true });
  codecs.set(channel.id, { topic: channel.topic, reader: new MessageReader(defs), writer: new MessageWriter(defs) });
}
for await (const record of reader.readMessages({ validateCrcs: true })) {
  const codec = codecs.get(record.channelId);
  if (!codec) continue;
  const { topic } = codec;
  report.counts[topic] = (report.counts[topic] ?? 0) + 1;
  try {
    const msg = codec.reader.readMessage(record.data);
    const size = codec.writer.calculateByteSize(msg);
    if (size !== record.data.byteLength) {
      report.problems.push(`${topic}: ${record.data.byteLength} bytes but the message takes ${size}`);
    }
    if (!(topic in report.samples)) {
      const s = {};
      if (msg.header) s.stamp = [msg.header.stamp.sec, msg.header.stamp.nanosec];
      if (msg.encoding !== undefined) Object.assign(s, { width: msg.width, height: msg.height, encoding: msg.encoding, bytes: msg.data.length });
      if (msg.detections) s.detections = msg.detections.map((d) => [d.results[0]?.hypothesis.class_id, d.bbox.size_x, d.bbox.size_y]);
      if (msg.points && msg.texts) s.rectangles = msg.points.length;
      if (msg.info && msg.info.resolution !== undefined) s.grid = [msg.info.width, msg.info.height];
      if (msg.data !== undefined && typeof msg.data === "string") s.text = msg.data;
      if (msg.transforms) s.transforms = msg.transforms.map((t) => [t.header.frame_id, t.child_frame_id]);
      report.samples[topic] = s;
    }
  } catch (err) {
    report.problems.push(`${topic}: ${err.message}`);
  }
}
for await (const m of reader.readMetadata()) report.metadata.push(m.name);
await handle.close();
console.log(JSON.stringify(report));
