// A Foxglove WebSocket client made of Foxglove's own libraries (@foxglove/ws-protocol over
// `ws`, schemas parsed by @foxglove/rosmsg, messages decoded by
// @foxglove/rosmsg2-serialization): an implementation independent of the server's.
//
// node client.js URL OUT_JSON MODE WANT
//   read:  subscribe to every advertised channel, decode every message, and stop once each
//          channel has WANT messages (those with fewer by nature, see OPTIONAL, at least one);
//   sequences: as read, keeping only each message's sequence (or its log time);
//   stall: subscribe to every channel, stop reading the socket after the first message, and
//          read again once a line on stdin names the last force sequence published; keep
//          every sequence read, and stop when that one has come or the server disconnects.
// OUT_JSON gets the advertised channels and, per topic, every decoded message with the
// server's log time (bigints and non-finite numbers as strings).
"use strict";
const fs = require("fs");
const WebSocket = require("ws");
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const { parse } = require("@foxglove/rosmsg");
const { MessageReader } = require("@foxglove/rosmsg2-serialization");

const [url, outPath, mode, wantText] = process.argv.slice(2);
const want = Number(wantText);
const OPTIONAL = new Set(["/lapping/regime", "/lapping/ultrasonic_amplitude", "/diagnostics"]);
const TIMEOUT_MS = 120000;

// The foxglove-sdk's server accepts only its own name of the protocol, foxglove.sdk.v1; the
// client library names foxglove.websocket.v1 and leaves the subprotocols to the caller, so
// both are offered, as the Foxglove app does.
const SUBPROTOCOLS = [FoxgloveClient.SUPPORTED_SUBPROTOCOL, "foxglove.sdk.v1"];
const ws = new WebSocket(url, SUBPROTOCOLS);
const client = new FoxgloveClient({ ws });
const channels = new Map();      // channel id -> {channel, reader}
const bySubscription = new Map(); // subscription id -> channel id
const received = {};              // topic -> [{log_time, message}]
const times = [];                 // the server's time messages, ns
let stalled = false;
let lastForce = null;   // stall: the last force sequence published, once stdin says it
const FORCE = "/lapping/force";

function plain(value) {
  if (typeof value === "bigint") return value.toString();
  if (typeof value === "number" && !Number.isFinite(value)) return String(value);
  if (ArrayBuffer.isView(value)) return Array.from(value, plain);
  if (Array.isArray(value)) return value.map(plain);
  if (value !== null && typeof value === "object") {
    return Object.fromEntries(Object.entries(value).map(([k, v]) => [k, plain(v)]));
  }
  return value;
}

function finish(code, why) {
  const out = {
    why,
    channels: [...channels.values()].map(({ channel }) => ({
      topic: channel.topic, encoding: channel.encoding, schemaName: channel.schemaName,
      schemaEncoding: channel.schemaEncoding, schema: channel.schema })),
    received,
    times,
  };
  fs.writeFileSync(outPath, JSON.stringify(out));
  process.exit(code);
}

function enough() {   // sequences: only the data channels count
  return [...channels.values()].every(({ channel }) => {
    const n = (received[channel.topic] || []).length;
    if (OPTIONAL.has(channel.topic) || channel.topic === "/clock") {
      return mode === "sequences" || n >= 1;
    }
    return n >= want;
  });
}

client.on("error", (error) => finish(1, `client error: ${error}`));
// The sdk disconnects a client whose control messages (the server's time among them) have
// filled its queue: for a stalled client that is one way of losing its own messages.
client.on("close", () => finish(stalled ? 0 : 1, stalled ? "closed by the server while stalled"
                                                          : "connection closed by the server"));
client.on("advertise", (list) => {
  for (const channel of list) {
    const definitions = parse(channel.schema, { ros2: true });
    channels.set(channel.id, { channel, reader: new MessageReader(definitions) });
    received[channel.topic] = [];
    bySubscription.set(client.subscribe(channel.id), channel.id);
  }
});
client.on("time", ({ timestamp }) => {
  if (times.length < 10 * want) times.push(timestamp.toString());
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const { channel, reader } = channels.get(bySubscription.get(subscriptionId));
  const kept = received[channel.topic];
  if (mode === "read" && kept.length < want) {   // the first `want` of each, as they came
    kept.push({ log_time: timestamp.toString(), message: plain(reader.readMessage(data)) });
  } else if (mode !== "read" && (kept.length < want || mode === "stall")) {
    const message = reader.readMessage(data);
    kept.push(message.sequence === undefined ? timestamp.toString() : message.sequence.toString());
    if (mode === "stall" && channel.topic === FORCE && lastForce !== null
        && message.sequence >= lastForce) {
      finish(0, "the last force message came");
    }
  }
  if (mode === "stall" && !stalled) {
    stalled = true;
    ws.pause();   // read nothing more: the server's queue for this client fills
  } else if (mode !== "stall" && channels.size > 0 && enough()) {
    finish(0, "enough");
  }
});
process.stdin.on("data", (line) => {
  lastForce = BigInt(String(line).trim());
  ws.resume();
});
process.on("SIGTERM", () => finish(0, "SIGTERM"));
setTimeout(() => {
  const counts = Object.entries(received).map(([topic, kept]) => `${topic}: ${kept.length}`);
  finish(mode === "stall" ? 0 : 1, `timeout; decoded ${counts.join(", ")}`);
}, TIMEOUT_MS);
