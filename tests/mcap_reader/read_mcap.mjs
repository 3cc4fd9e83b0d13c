#!/usr/bin/env node
// Reads one MCAP file with the reference reader, @mcap/core, and prints what it found as
// one line of JSON on stdout. The tests McapReference.* (label fieldlog,
// tests/integration/test_mcap_reference.cpp) compare that with our own reader.
//
//   node read_mcap.mjs FILE [--indexed]
//
// The streaming reader (McapStreamReader) is fed the file in pieces, as a reader of a
// growing file or a socket would be, and nextRecord() is called until it returns
// undefined. What it returns is counted: records by type, the schemas and channels by
// id, messages per channel topic, the metadata names, whether it returned the Footer and
// whether it says the stream is done (a complete file). Bytes it was given but could not
// make a record of yet are `bytesRemaining`: a cut file's incomplete tail.
//
// --indexed: also opens the file with McapIndexedReader (the summary-section reader
// Foxglove uses for random access) and reports what it gives: its schemas, channels,
// statistics, chunk and metadata indexes, and how many messages and metadata records its
// readMessages() and readMetadata() return.
//
// Exit code 0 when the reader parsed everything it was given (a cut tail is not an
// error), 1 when it threw (a parse error; the JSON then has `error`), 2 on bad arguments
// or an unreadable file.
import { readFileSync } from "node:fs";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";

const kPiece = 64 * 1024;  // bytes handed to append() at a time

function usage(message) {
  process.stderr.write(`read_mcap.mjs: ${message}\nusage: node read_mcap.mjs FILE [--indexed]\n`);
  process.exit(2);
}

const args = process.argv.slice(2);
const indexed = args.includes("--indexed");
const files = args.filter((a) => a !== "--indexed");
if (files.length !== 1 || files[0].startsWith("--")) usage("expected one file");
const file = files[0];

let bytes;
try {
  bytes = readFileSync(file);
} catch (e) {
  usage(`cannot read ${file}: ${e.message}`);
}

const summary = {
  file,
  bytes: bytes.length,
  ok: true,
  error: null,
  records: {},  // record type -> how many the streaming reader returned
  recordCount: 0,
  unknownOpcodes: [],  // opcodes the reader did not know (none in a file of ours)
  header: null,
  schemas: {},   // id -> {name, encoding, dataBytes}
  schemaCount: 0,
  channels: {},  // id -> {topic, schemaId, messageEncoding}
  channelCount: 0,
  messagesByTopic: {},
  messageCount: 0,
  metadata: [],  // names, in file order
  footer: false,
  done: false,
  bytesConsumed: 0,
  bytesRemaining: 0,
};

const stream = new McapStreamReader();
const channelTopic = new Map();

function take(record) {
  summary.records[record.type] = (summary.records[record.type] ?? 0) + 1;
  ++summary.recordCount;
  switch (record.type) {
    case "Header":
      summary.header = { profile: record.profile, library: record.library };
      break;
    case "Schema":
      summary.schemas[record.id] = { name: record.name, encoding: record.encoding, dataBytes: record.data.byteLength };
      break;
    case "Channel":
      summary.channels[record.id] = {
        topic: record.topic,
        schemaId: record.schemaId,
        messageEncoding: record.messageEncoding,
      };
      channelTopic.set(record.id, record.topic);
      break;
    case "Message": {
      const topic = channelTopic.get(record.channelId);
      summary.messagesByTopic[topic] = (summary.messagesByTopic[topic] ?? 0) + 1;
      ++summary.messageCount;
      break;
    }
    case "Metadata":
      summary.metadata.push(record.name);
      break;
    case "Footer":
      summary.footer = true;
      break;
    case "Unknown":
      summary.unknownOpcodes.push(record.opcode);
      break;
    default:
      break;
  }
}

let appended = 0;
try {
  for (let at = 0; at < bytes.length && !stream.done(); at += kPiece) {
    const piece = bytes.subarray(at, Math.min(at + kPiece, bytes.length));
    stream.append(piece);
    appended += piece.length;
    for (let record; (record = stream.nextRecord()) !== undefined; ) take(record);
  }
  if (stream.done() && appended < bytes.length) {
    // The reader stops at the Footer and its magic; bytes after them are not MCAP.
    throw new Error(`${bytes.length - appended} bytes after the MCAP footer and trailing magic were not read`);
  }
} catch (e) {
  summary.ok = false;
  summary.error = e.message;
}
summary.done = stream.done();
summary.bytesRemaining = summary.ok ? stream.bytesRemaining() : 0;
summary.bytesConsumed = appended - summary.bytesRemaining;
summary.schemaCount = Object.keys(summary.schemas).length;
summary.channelCount = Object.keys(summary.channels).length;

if (indexed) {
  const readable = {
    size: async () => BigInt(bytes.length),
    read: async (offset, size) => bytes.subarray(Number(offset), Number(offset + size)),
  };
  const ix = { ok: true, error: null };
  try {
    const reader = await McapIndexedReader.Initialize({ readable });
    ix.schemaCount = reader.schemasById.size;
    ix.channels = {};
    for (const [id, c] of reader.channelsById) ix.channels[id] = { topic: c.topic, schemaId: c.schemaId };
    ix.channelCount = reader.channelsById.size;
    ix.chunkIndexes = reader.chunkIndexes.length;
    ix.metadataIndexes = reader.metadataIndexes.length;
    ix.statistics = null;
    if (reader.statistics) {
      const s = reader.statistics;
      const byTopic = {};
      for (const [id, n] of s.channelMessageCounts) byTopic[reader.channelsById.get(id)?.topic ?? `(channel ${id})`] = Number(n);
      ix.statistics = {
        messageCount: Number(s.messageCount),
        schemaCount: s.schemaCount,
        channelCount: s.channelCount,
        metadataCount: s.metadataCount,
        chunkCount: s.chunkCount,
        messageStartTime: s.messageStartTime.toString(),
        messageEndTime: s.messageEndTime.toString(),
        messagesByTopic: byTopic,
      };
    }
    ix.summaryOffsets = [...reader.summaryOffsetsByOpcode.keys()].sort((a, b) => a - b);
    ix.messagesRead = 0;
    for await (const _ of reader.readMessages()) ++ix.messagesRead;
    ix.metadataRead = 0;
    for await (const _ of reader.readMetadata()) ++ix.metadataRead;
  } catch (e) {
    ix.ok = false;
    ix.error = e.message;
  }
  summary.indexed = ix;
}

process.stdout.write(JSON.stringify(summary) + "\n");
process.exit(summary.ok ? 0 : 1);
