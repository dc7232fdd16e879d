#!/usr/bin/env node
// Reads an MCAP file with the reference reader, @mcap/core (a test-only tool that
// scripts/setup.sh installs; docs/testing.md), and prints what it found as one JSON object:
//   {"version": "...", "stream": {"done": bool, "schemas": n, "channels": n, "chunks": n,
//    "topics": {"/topic": count, ...}}, "indexed": {...same counts...} | {"error": "..."}}
// `stream` is McapStreamReader over the whole file (it reads a file cut short up to its last
// complete record; "done" says a valid footer was reached); `indexed` is McapIndexedReader,
// which needs the summary (an error for a file cut short).
// Usage: node mcap_reference_read.cjs MODULE_DIR FILE   (MODULE_DIR holds node_modules/@mcap/core)
"use strict";
const fs = require("fs");
const path = require("path");

async function main() {
  const [dir, file] = process.argv.slice(2);
  const moduleDir = dir ? path.resolve(dir) : dir;
  if (!moduleDir || !file) {
    console.error("usage: mcap_reference_read.cjs MODULE_DIR FILE");
    process.exit(2);
  }
  const mcap = require(path.join(moduleDir, "node_modules", "@mcap", "core"));
  const bytes = new Uint8Array(fs.readFileSync(file));
  const out = { version: require(path.join(moduleDir, "node_modules", "@mcap", "core",
                                           "package.json")).version };

  const stream = { done: false, schemas: 0, channels: 0, chunks: 0, topics: {} };
  const reader = new mcap.McapStreamReader({ includeChunks: true });
  reader.append(bytes);
  const topics = new Map();
  try {
    for (let r; (r = reader.nextRecord()); ) {
      if (r.type === "Schema") stream.schemas++;
      else if (r.type === "Channel") { stream.channels++; topics.set(r.id, r.topic); }
      else if (r.type === "Chunk") stream.chunks++;
      else if (r.type === "Message") {
        const t = topics.get(r.channelId);
        stream.topics[t] = (stream.topics[t] || 0) + 1;
        JSON.parse(new TextDecoder().decode(r.data));  // every message is JSON
      }
    }
    stream.done = reader.done();
  } catch (e) {
    stream.error = String(e && e.message ? e.message : e);
  }
  out.stream = stream;

  try {
    const readable = new mcap.TempBuffer(bytes);
    const indexed = await mcap.McapIndexedReader.Initialize({ readable });
    const counts = { schemas: indexed.schemasById.size, channels: indexed.channelsById.size,
                     chunks: indexed.chunkIndexes.length, topics: {} };
    for await (const m of indexed.readMessages()) {
      const t = indexed.channelsById.get(m.channelId).topic;
      counts.topics[t] = (counts.topics[t] || 0) + 1;
    }
    out.indexed = counts;
  } catch (e) {
    out.indexed = { error: String(e && e.message ? e.message : e) };
  }
  console.log(JSON.stringify(out));
}

main().catch((e) => {
  console.error(String(e));
  process.exit(1);
});
