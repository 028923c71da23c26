// A Foxglove WebSocket client for the integration test (test_foxglove.py): FoxgloveClient of
// @foxglove/ws-protocol over the `ws` package, as Foxglove itself speaks the protocol. It
// subscribes to the topics given, decodes vehicle/state from its CDR (below) and the JSON
// channels as JSON, and prints one JSON object a line on stdout:
//   {"kind": "serverInfo", ...}            the server's info
//   {"kind": "advertise", "channels": [...]}
//   {"kind": "subscribed", "topics": [...]}  once every topic asked for has been subscribed
//   {"kind": "message", "topic", "log_time_ns", "size", "value"}   value: decoded (the topics
//                                            with a decoder here and the JSON channels)
//   {"kind": "counts", "counts"}            the messages of every other topic, per topic, at
//                                            the close
// --topics '*' subscribes to every channel advertised.
//   {"kind": "time", "time_ns"}             the server's clock (only the first and then one a
//                                            second of them, to keep the output small)
//   {"kind": "status", ...}                 a status message of the server
//   {"kind": "closed", "code", "reason", "times"}  the server closed: the last line
// usage: node foxglove_client.mjs --modules DIR --url ws://127.0.0.1:PORT --topics a,b
//        [--timeout S]
// DIR holds node_modules with @foxglove/ws-protocol 0.8 and ws. Exits 0 when the server closes
// the connection, 1 on an error, 2 after the timeout.
import { createRequire } from "node:module";
import path from "node:path";

function arg(name, fallback) {
  const i = process.argv.indexOf(name);
  if (i < 0 || i + 1 >= process.argv.length) {
    if (fallback !== undefined) return fallback;
    console.error(`foxglove_client.mjs: ${name} is required`);
    process.exit(1);
  }
  return process.argv[i + 1];
}

const modules = path.resolve(arg("--modules"));
const url = arg("--url");
const wanted = arg("--topics").split(",").filter((t) => t.length > 0);
const timeoutS = Number(arg("--timeout", "300"));

// The packages live in the build tree, not beside this script: load them from there.
const require = createRequire(path.join(modules, "node_modules", "index.js"));
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");

// XCDR1 (PLAIN_CDR) as Fast DDS writes it: a 4-byte encapsulation header (representation id,
// big-endian: 0x0001 little-endian CDR, 0x0000 big-endian; then 2 bytes of options), then the
// fields in order, each aligned to its size counted from the end of the header.
class CdrReader {
  constructor(view) {
    this.view = view;
    const representation = view.getUint16(0, false);
    if (representation !== 0x0000 && representation !== 0x0001) {
      throw new Error(`not a plain CDR encapsulation: 0x${representation.toString(16)}`);
    }
    this.little = representation === 0x0001;
    this.offset = 4;
  }
  align(n) {
    const rel = this.offset - 4;
    this.offset += (n - (rel % n)) % n;
  }
  uint32() {
    this.align(4);
    const v = this.view.getUint32(this.offset, this.little);
    this.offset += 4;
    return v;
  }
  int64() {
    this.align(8);
    const v = this.view.getBigInt64(this.offset, this.little);
    this.offset += 8;
    return Number(v);
  }
  float64() {
    this.align(8);
    const v = this.view.getFloat64(this.offset, this.little);
    this.offset += 8;
    return v;
  }
  float64s(n) {
    return Array.from({ length: n }, () => this.float64());
  }
  boolean() {
    const v = this.view.getUint8(this.offset);
    this.offset += 1;
    if (v > 1) throw new Error(`boolean byte ${v}`);
    return v === 1;
  }
}

// uav::msg::VehicleState of idl/uav_msgs.idl, field by field.
function decodeVehicleState(view) {
  const r = new CdrReader(view);
  const m = {
    vehicle_id: r.uint32(),
    tick: r.int64(),
    time_s: r.float64(),
    position_m: r.float64s(3),
    velocity_mps: r.float64s(3),
    euler_rad: r.float64s(3),
    body_rates_radps: r.float64s(3),
    euler_rates_radps: r.float64s(3),
    motors_cut: r.boolean(),
    command_tick: r.int64(),
  };
  m.cdr_bytes_read = r.offset;
  return m;
}

const decoders = {
  "vehicle/state": decodeVehicleState,
};
const textDecoder = new TextDecoder();

function print(obj) {
  process.stdout.write(JSON.stringify(obj) + "\n");
}

const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });
const channels = new Map(); // channel id -> channel
const subscriptions = new Map(); // subscription id -> channel
let times = 0;
const counts = {}; // topic -> messages of a topic not decoded here
let lastPrintedTime = null;

client.on("serverInfo", (info) => print({ kind: "serverInfo", ...info }));
client.on("status", (s) => print({ kind: "status", ...s }));
client.on("error", (e) => {
  console.error(`foxglove_client.mjs: ${e && e.message ? e.message : e}`);
  process.exit(1);
});
client.on("advertise", (list) => {
  print({ kind: "advertise", channels: list });
  for (const c of list) channels.set(c.id, c);
  const subscribed = [];
  // "*": every channel advertised.
  const topics = wanted.includes("*") ? list.map((ch) => ch.topic) : wanted;
  for (const topic of topics) {
    const c = list.find((ch) => ch.topic === topic);
    if (!c) continue;
    subscriptions.set(client.subscribe(c.id), c);
    subscribed.push(topic);
  }
  const missing = topics.filter((t) => !subscribed.includes(t));
  if (missing.length > 0) {
    console.error(`foxglove_client.mjs: the server advertises no ${missing.join(", ")}`);
    process.exit(1);
  }
  print({ kind: "subscribed", topics: subscribed });
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const c = subscriptions.get(subscriptionId);
  if (!c) {
    console.error(`foxglove_client.mjs: a message for unknown subscription ${subscriptionId}`);
    process.exit(1);
  }
  let value;
  if (c.encoding === "json") {
    value = JSON.parse(textDecoder.decode(data));
  } else if (decoders[c.topic]) {
    value = decoders[c.topic](data);
  } else {
    // CDR this script does not decode: counted, the counts printed at the close.
    counts[c.topic] = (counts[c.topic] ?? 0) + 1;
    return;
  }
  print({
    kind: "message",
    topic: c.topic,
    log_time_ns: timestamp.toString(),
    size: data.byteLength,
    value,
  });
});
client.on("time", ({ timestamp }) => {
  ++times;
  const ns = Number(timestamp);
  if (lastPrintedTime === null || ns - lastPrintedTime >= 1e9) {
    lastPrintedTime = ns;
    print({ kind: "time", time_ns: timestamp.toString() });
  }
});
client.on("close", (event) => {
  print({ kind: "counts", counts });
  print({ kind: "closed", code: event.code, reason: String(event.reason || ""), times });
  process.exit(0);
});

setTimeout(() => {
  console.error(`foxglove_client.mjs: no close from the server within ${timeoutS} s`);
  process.exit(2);
}, timeoutS * 1000);
