// The station's foxglove.websocket.v1 as Foxglove's own client library sees it: FoxgloveClient of
// @foxglove/ws-protocol over the `ws` package (package.json pins both), against a running
// teleop-station. Run by tests/station/test_station_foxglove_interop.cpp, which starts the rig and
// judges --out's record against the master's telemetry; by hand:
//   node tests/station/foxglove-interop/interop.mjs --url ws://127.0.0.1:8080/ws --out /tmp/fox.json
// Steps, each waiting for what the station sends (no sleeps): the subprotocol, serverInfo and the
// advertise; every channel's schema compiled (Ajv, strict) and read as Studio's JSON Schema reader
// reads one; all channels subscribed, PER_CHANNEL messages of each decoded and validated; two
// unsubscribed and, once the status of a bad message sent after that is here, only the third
// channel's messages come; bad client messages each get a status; the library reports no error.
// Prints what it saw; exit 0 when every check held, 1 otherwise (the reason in --out's "error").
import { writeFileSync } from "node:fs";
import { createRequire } from "node:module";

import wsProtocol from "@foxglove/ws-protocol";
import Ajv from "ajv";
import WebSocket from "ws";

const { FoxgloveClient, StatusLevel } = wsProtocol;
const PER_CHANNEL = 10;      // messages of each channel decoded and checked
const AFTER_UNSUBSCRIBE = 5; // messages of the one channel left, with none of the others among them
const BOUND_MS = 20000;
const SECOND = 60;           // the id of a second subscription to a subscribed channel, to be refused      // the whole check; the station sends at 60 Hz in the suite

const arg = (name) => {
  const i = process.argv.indexOf(name);
  return i > 0 ? process.argv[i + 1] : undefined;
};
const url = arg("--url");
const out = arg("--out");
if (!url) {
  console.error("usage: interop.mjs --url ws://HOST:PORT/ws [--out FILE]");
  process.exit(2);
}

const record = {
  library: "@foxglove/ws-protocol " + createRequire(import.meta.url)("@foxglove/ws-protocol/package.json").version,
  url, protocol: null, serverInfo: null, channels: [], messages: {}, statuses: [], errors: [], steps: [],
};
const fail = (why) => {
  record.error = why;
  finish(1);
};
let finished = false;
function finish(code) {
  if (finished) return;
  finished = true;
  clearTimeout(bound);
  if (out) writeFileSync(out, JSON.stringify(record, null, 1));
  console.log(code === 0 ? "foxglove-interop: all checks held" : "foxglove-interop: FAILED: " + record.error);
  try { client.close(); } catch { /* already closed */ }
  process.exitCode = code;
  setImmediate(() => process.exit(code));
}
const step = (what) => {
  record.steps.push(what);
  console.log("  " + what);
};
const bound = setTimeout(() => fail(`not done within ${BOUND_MS} ms; last step: ${record.steps.at(-1) ?? "none"}`), BOUND_MS);

// Studio's reader of a jsonschema channel (its mcap-support parseJsonSchema) takes an object of
// fields each of one "type" (boolean, string, number, integer, object, array; arrays with typed
// "items"), and refuses the channel otherwise: our reading of it, checked here because Studio
// itself is not on this machine.
function studioReads(schema, path = "") {
  if (schema.type !== "object") return `${path || "root"}: "type" is ${JSON.stringify(schema.type)}, not "object"`;
  for (const [name, f] of Object.entries(schema.properties ?? {})) {
    const at = path + "." + name;
    if (f.type === "object") {
      const why = studioReads(f, at);
      if (why) return why;
    } else if (f.type === "array") {
      if (!f.items || !["boolean", "string", "number", "integer", "object"].includes(f.items.type))
        return `${at}: an array without "items" of one type`;
    } else if (!["boolean", "string", "number", "integer"].includes(f.type)) {
      return `${at}: "type" ${JSON.stringify(f.type)} is not one Studio reads`;
    }
  }
  return null;
}

const ajv = new Ajv({ strict: true, allErrors: true });
const validators = new Map();  // channel id -> { topic, validate }
const bySub = new Map();       // subscription id -> channel id
const cancelled = new Set();   // subscription ids unsubscribed, their answer (the marker's status) not in yet
let inFlight = 0;              // their messages that came before that answer
const lastT = new Map();       // topic -> last t_ns seen
const textDecoder = new TextDecoder();
let phase = "connect";
let afterStatus = null;        // messages per topic after the unsubscribe's marker status
let pendingBad = [];           // the bad messages still waiting for their status

const sock = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws: sock });

client.on("error", (e) => {
  record.errors.push(String(e?.message ?? e));
  fail("the library reported an error: " + String(e?.message ?? e));
});
client.on("close", (e) => { if (!finished) fail(`the station closed the connection (code ${e?.code})`); });
client.on("open", () => {
  record.protocol = sock.protocol;
  if (sock.protocol !== FoxgloveClient.SUPPORTED_SUBPROTOCOL) return fail(`subprotocol "${sock.protocol}" negotiated`);
  step(`connected, subprotocol ${sock.protocol}`);
});
client.on("serverInfo", (info) => {
  record.serverInfo = info;
  if (phase !== "connect") return fail("a second serverInfo");
  if (typeof info.name !== "string" || !Array.isArray(info.capabilities)) return fail("serverInfo without name or capabilities");
  step(`serverInfo: name ${info.name}, capabilities [${info.capabilities.join(", ")}]`);
  phase = "advertise";
});
client.on("advertise", (channels) => {
  if (phase !== "advertise") return fail("advertise before serverInfo, or a second one");
  for (const c of channels) {
    if (typeof c.id !== "number" || typeof c.topic !== "string" || typeof c.schemaName !== "string" || typeof c.schema !== "string")
      return fail("a channel without id, topic, schemaName or schema: " + JSON.stringify(c));
    if (c.encoding !== "json" || c.schemaEncoding !== "jsonschema") return fail(`${c.topic}: encoding ${c.encoding}, schemaEncoding ${c.schemaEncoding}`);
    let schema;
    try {
      schema = JSON.parse(c.schema);
      validators.set(c.id, { topic: c.topic, validate: ajv.compile(schema) });
    } catch (e) {
      return fail(`${c.topic}: its schema does not compile: ${e.message}`);
    }
    const studio = studioReads(schema);
    if (studio) return fail(`${c.topic}: Studio's JSON Schema reader would refuse the channel: ${studio}`);
    record.channels.push({ id: c.id, topic: c.topic, schemaName: c.schemaName });
    record.messages[c.topic] = [];
  }
  step(`advertise: ${channels.map((c) => `${c.id} ${c.topic} (${c.schemaName})`).join(", ")}; schemas compile and read as Studio reads them`);
  if (channels.length !== 3) return fail(`${channels.length} channels advertised, 3 expected`);
  for (const c of channels) bySub.set(client.subscribe(c.id), c.id);
  step(`subscribed: ${[...bySub].map(([s, c]) => `sub ${s} -> channel ${c}`).join(", ")}`);
  phase = "data";
});

client.on("message", ({ subscriptionId, timestamp, data }) => {
  const ch = bySub.get(subscriptionId);
  // written before the station read our unsubscribe: still on the way (Studio, too, lets these pass)
  if (cancelled.has(subscriptionId) && phase === "unsubscribe") return void ++inFlight;
  if (subscriptionId === SECOND) return fail(`the station took subscription ${SECOND}, a second one to a subscribed channel (the spec allows one per channel)`);
  if (cancelled.has(subscriptionId)) return fail(`a message for subscription ${subscriptionId} after the station answered a message sent after its unsubscribe`);
  if (ch === undefined) return fail(`a message for subscription ${subscriptionId}, which is not ours`);
  const { topic, validate } = validators.get(ch);
  let msg;
  try {
    msg = JSON.parse(textDecoder.decode(data));
  } catch (e) {
    return fail(`${topic}: a payload that is not JSON: ${e.message}`);
  }
  if (!validate(msg)) return fail(`${topic}: payload ${JSON.stringify(msg)} does not validate: ${ajv.errorsText(validate.errors)}`);
  const why = plausible(topic, msg);
  if (why) return fail(`${topic}: ${why}: ${JSON.stringify(msg)}`);
  if (typeof timestamp !== "bigint" || timestamp < 1600000000000000000n) return fail(`${topic}: receive time ${timestamp} is not Unix ns`);
  if (afterStatus) {
    afterStatus[topic] = (afterStatus[topic] ?? 0) + 1;
    if (afterStatus[topic] >= AFTER_UNSUBSCRIBE) return badMessages();
    return;
  }
  if (phase !== "data") return;
  const list = record.messages[topic];
  if (list.length < PER_CHANNEL) list.push({ receive_ns: timestamp.toString(), payload: msg });
  if (Object.values(record.messages).every((l) => l.length >= PER_CHANNEL)) unsubscribeTwo();
});

// What the telemetry makes plausible: forces finite and not absurd, angles finite, t_ns increasing.
function plausible(topic, m) {
  const finite = (v) => typeof v === "number" && Number.isFinite(v);
  if ("t_ns" in m) {
    if (!finite(m.t_ns) || m.t_ns <= 0) return "t_ns is not a positive time";
    const last = lastT.get(topic);
    if (last !== undefined && m.t_ns < last) return `t_ns went back from ${last}`;
    lastT.set(topic, m.t_ns);
  }
  if (topic === "/teleop/forces") {
    if (!Array.isArray(m.f) || m.f.length !== 3 || !m.f.every(finite) || !finite(m.f_m)) return "forces missing or not finite";
    if (![...m.f, m.f_m].every((v) => Math.abs(v) < 100)) return "a force beyond 100 N";
  }
  if (topic === "/teleop/joints" && (!Array.isArray(m.q) || m.q.length !== 3 || !m.q.every(finite))) return "joint angles missing or not finite";
  return null;
}

function unsubscribeTwo() {
  phase = "unsubscribe";
  for (const topic of Object.keys(record.messages)) {
    const ts = record.messages[topic].map((x) => x.payload.t_ns).filter((t) => t !== undefined);
    if (ts.length > 1 && !(ts.at(-1) > ts[0])) return fail(`${topic}: t_ns did not move in ${ts.length} messages`);
  }
  step(`decoded and validated ${PER_CHANNEL} messages of each channel; t_ns increasing; the last of each:`);
  for (const [topic, list] of Object.entries(record.messages)) step(`  ${topic}: ${JSON.stringify(list.at(-1).payload)}`);
  const keep = [...bySub].find(([, c]) => validators.get(c).topic === "/teleop/state");
  for (const [s, c] of [...bySub]) {
    if (s === keep[0]) continue;
    client.unsubscribe(s);
    bySub.delete(s);
    cancelled.add(s);
    lastT.delete(validators.get(c).topic);
  }
  // a marker: its status comes after the unsubscribes were taken (the station answers in order)
  pendingBad = [{ what: "marker: not JSON", send: () => sock.send("not json") }];
  pendingBad[0].send();
  step("unsubscribed /teleop/forces and /teleop/joints, sent a marker (not JSON)");
}

client.on("status", (s) => {
  record.statuses.push(s);
  if (![StatusLevel.INFO, StatusLevel.WARNING, StatusLevel.ERROR].includes(s.level) || typeof s.message !== "string")
    return fail("a status the library does not know: " + JSON.stringify(s));
  const bad = pendingBad.shift();
  if (!bad) return fail("a status nobody asked for: " + JSON.stringify(s));
  step(`status level ${s.level} for ${bad.what}: ${s.message}`);
  if (bad.level !== undefined && s.level !== bad.level) return fail(`${bad.what}: level ${s.level}, ${bad.level} expected`);
  if (phase === "unsubscribe") {
    phase = "after";
    afterStatus = {};
    step(`messages of the unsubscribed channels still on the way before the marker's status: ${inFlight}`);
  } else if (pendingBad.length > 0) {
    pendingBad[0].send();
  } else {
    finish(0);
  }
});

// Once only /teleop/state came after the marker: each bad message in turn, each answered by a status.
function badMessages() {
  if (phase !== "after") return;
  phase = "bad";
  const others = Object.keys(afterStatus).filter((t) => t !== "/teleop/state");
  if (others.length) return fail(`messages of ${others.join(", ")} after their unsubscribe was answered`);
  step(`after the marker's status: ${afterStatus["/teleop/state"]} messages of /teleop/state, none of the unsubscribed channels`);
  afterStatus = null;
  const [stateSub, stateCh] = [...bySub][0];
  const frames = [...bySub.values()];
  pendingBad = [
    { what: "an unknown op", send: () => sock.send(JSON.stringify({ op: "frobnicate" })) },
    { what: "a subscription to channel 99", send: () => sock.send(JSON.stringify({ op: "subscribe", subscriptions: [{ id: 50, channelId: 99 }] })) },
    { what: "a subscription id in use", send: () => sock.send(JSON.stringify({ op: "subscribe", subscriptions: [{ id: stateSub, channelId: frames[0] === 1 ? 2 : 1 }] })) },
    { what: "a second subscription to a subscribed channel", send: () => sock.send(JSON.stringify({ op: "subscribe", subscriptions: [{ id: SECOND, channelId: stateCh }] })) },
    { what: "an unsubscribe of an unknown subscription", send: () => client.unsubscribe(77) },
    { what: "client message data (no clientPublish)", send: () => client.sendMessage(1, new Uint8Array([1, 2, 3])) },
  ];
  pendingBad[0].send();
}
