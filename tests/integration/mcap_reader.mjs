// Reads an MCAP file with the MCAP TypeScript library's indexed reader (@mcap/core's
// McapIndexedReader: footer, summary, chunk index, then only the chunks of the time range), as
// Foxglove does, and prints what it found as JSON on stdout.
//
//   node mcap_reader.mjs NODE_MODULES_DIR FILE START_NS END_NS
//
// NODE_MODULES_DIR is where @mcap/core and fzstd (zstd in JavaScript, for the chunks) are
// installed. Prints {"header", "statistics", "chunks", "compression", "channels", "range",
// "counts", "metadata", "attachments"}: counts per topic of the messages with START_NS <= log
// time <= END_NS; every Metadata record by name, every attachment (its CRC checked) with its
// media type and text. Every chunk
// read has its CRC checked. Exit status 1 (with the reason on stderr) if the reader refuses the
// file.
import { createRequire } from "node:module";
import { open } from "node:fs/promises";
import path from "node:path";
import { pathToFileURL } from "node:url";

const [modules, file, startNs, endNs] = process.argv.slice(2);
if (!modules || !file || startNs === undefined || endNs === undefined) {
  console.error("usage: node mcap_reader.mjs NODE_MODULES_DIR FILE START_NS END_NS");
  process.exit(2);
}
// The packages live outside this script's directory: resolve them from there.
const require = createRequire(path.join(path.resolve(modules), "package.json"));
const load = async (name) => import(pathToFileURL(require.resolve(name)).href);
const { McapIndexedReader } = await load("@mcap/core");
const fzstd = await load("fzstd");

const handle = await open(file, "r");
const readable = {
  size: async () => BigInt((await handle.stat()).size),
  read: async (offset, size) => {
    const buffer = new Uint8Array(Number(size));
    const { bytesRead } = await handle.read(buffer, 0, buffer.length, Number(offset));
    if (bytesRead !== buffer.length) throw new Error(`short read at ${offset}`);
    return buffer;
  },
};

try {
  const reader = await McapIndexedReader.Initialize({
    readable,
    decompressHandlers: {
      zstd: (buffer, decompressedSize) => {
        const out = fzstd.decompress(buffer);
        if (BigInt(out.length) !== decompressedSize) {
          throw new Error(`zstd chunk: ${out.length} bytes, expected ${decompressedSize}`);
        }
        return out;
      },
    },
  });
  const compression = {};
  for (const c of reader.chunkIndexes) {
    compression[c.compression] = (compression[c.compression] ?? 0) + 1;
  }
  const channels = {};
  const counts = {};
  for (const [id, ch] of reader.channelsById) {
    channels[id] = { topic: ch.topic, encoding: ch.messageEncoding,
                     schema: reader.schemasById.get(ch.schemaId)?.name ?? null };
    counts[ch.topic] = 0;
  }
  const startTime = BigInt(startNs);
  const endTime = BigInt(endNs);
  let first = null;
  let last = null;
  for await (const m of reader.readMessages({ startTime, endTime, validateCrcs: true })) {
    const topic = reader.channelsById.get(m.channelId).topic;
    counts[topic] += 1;
    if (first === null || m.logTime < first) first = m.logTime;
    if (last === null || m.logTime > last) last = m.logTime;
  }
  // The Metadata and Attachment records, through the summary's indexes as Foxglove reads them.
  const metadata = {};
  for await (const m of reader.readMetadata()) metadata[m.name] = Object.fromEntries(m.metadata);
  const attachments = {};
  for await (const a of reader.readAttachments({ validateCrcs: true })) {
    attachments[a.name] = { mediaType: a.mediaType, text: new TextDecoder().decode(a.data) };
  }
  const s = reader.statistics;
  const out = {
    header: reader.header,
    statistics: s && {
      messageCount: Number(s.messageCount),
      schemaCount: s.schemaCount,
      channelCount: s.channelCount,
      chunkCount: s.chunkCount,
      messageStartTime: s.messageStartTime.toString(),
      messageEndTime: s.messageEndTime.toString(),
    },
    chunks: reader.chunkIndexes.length,
    chunkSpans: reader.chunkIndexes.map((c) => [c.messageStartTime.toString(),
                                                c.messageEndTime.toString()]),
    compression,
    channels,
    range: { start: startNs, end: endNs, first: first?.toString() ?? null,
             last: last?.toString() ?? null },
    counts,
    metadata,
    attachments,
  };
  console.log(JSON.stringify(out, null, 1));
} catch (e) {
  console.error(`mcap_reader.mjs: ${file}: ${e.message ?? e}`);
  process.exit(1);
} finally {
  await handle.close();
}
