#!/usr/bin/env python3
"""Writes fuzz_station's seed corpus (tests/fuzz/corpus/fuzz_station/seed_*.bin): valid requests of
every route and a few bad ones, as the op stream tests/fuzz/fuzz_station.cpp reads with
FuzzedDataProvider (integers taken from the end of the input, strings from the front)."""
import json, os, sys

PATHS = ["/", "/experimenter", "/station.js", "/api/state", "/api/config", "/api/stats", "/api/session",
         "/api/command", "/api/session/start", "/api/session/next", "/api/session/answer",
         "/api/session/trial", "/api/session/end", "/ws", "/api/", "/../etc/passwd", "/index.html"]
METHODS = ["GET", "POST", "PUT", "DELETE", "HEAD", "OPTIONS"]

class Seed:
    def __init__(self, f64_master=False, buttons=False):
        self.front, self.back = bytearray(), bytearray()
        self.boolean(f64_master); self.boolean(buttons)
    def int_(self, v, lo, hi):  # ConsumeIntegralInRange: bytes from the end, first one the highest
        rng, n = hi - lo, 0
        while n < 8 and (rng >> (8 * n)) > 0: n += 1
        x = v - lo
        for i in reversed(range(n)): self.back.append((x >> (8 * i)) & 0xff)
    def boolean(self, b): self.back.append(1 if b else 0)
    def string(self, s, maxlen):
        b = s.encode("latin-1") if isinstance(s, str) else s
        assert len(b) < maxlen
        self.front += b.replace(b"\\", b"\\\\") + b"\\ "
    def op(self, k): self.int_(k, 0, 10)
    def raw(self, text): self.op(0); self.string(text, 2048)
    def request(self, method, path, body=""):
        self.op(1)
        if method == "POST": self.int_(1, 0, 3)
        else: self.int_(0, 0, 3); self.int_(METHODS.index(method), 0, len(METHODS) - 1)
        self.int_(1, 0, 7); self.int_(PATHS.index(path), 0, len(PATHS) - 1)
        self.boolean(False); self.string(body if isinstance(body, str) else json.dumps(body), 256)
    def ws(self, text, second=False):
        self.op(3); self.boolean(second); self.int_(0, 0, 6); self.boolean(False); self.boolean(False)
        self.string(text if isinstance(text, str) else json.dumps(text), 256)
    def telemetry(self, master=True, f64=False):  # ordinary values: small integers
        self.op(4 if master else 5)
        def value(v): self.int_(3, 0, 5); self.int_(v, -2, 9)
        if not master:
            for v in [1, 1, 1, 0, 2, 3, 1]: value(v)
            self.int_(1, 0, 255)
        elif f64:
            for v in [1] * 23: value(v)
        else:
            for v in [2, 3, 1, 2, 4, 1, 5, 1, 1, 1, 0, 1, 1, 1, 0]: value(v)
            for b in [1, 3, 1, 1, 2, 0, 0, 0]: self.int_(b, 0, 255)
        value(1); value(5)  # link: up, rtt
    def drain(self, master=True, reason=0): self.op(6); self.boolean(master); self.int_(reason, 0, 7)
    def tick(self, ms=40): self.op(9); self.int_(ms, 0, 3000)
    def bytes(self):
        return bytes(self.front) + bytes(reversed(self.back))

def http(method, path, body="", headers=""):
    return f"{method} {path} HTTP/1.1\r\nHost: 127.0.0.1\r\n{headers}Content-Length: {len(body)}\r\n\r\n{body}"

seeds = {}
s = Seed(); s.telemetry(); s.telemetry(False); s.tick()
for p in ["/", "/experimenter", "/station.js", "/api/state", "/api/config", "/api/stats", "/api/session"]:
    s.raw(http("GET", p + "?token=fuzz-token-1"))
s.raw(http("GET", "/api/state", headers="Authorization: Bearer fuzz-token-1\r\nCookie: a=b; station_token=fuzz-token-1\r\n"))
seeds["get_routes"] = s
s = Seed(); s.telemetry(); s.telemetry(False); s.tick()
for c in [{"command": "status"}, {"command": "precontact"}, {"command": "mapping", "value": "constant"},
          {"command": "kp", "value": 440}, {"command": "object", "value": "tennis-ball"},
          {"command": "object", "value": "toy-egg", "box": "slave"}]:
    s.request("POST", "/api/command", c); s.drain(c["command"] != "object", 0); s.tick()
s.request("POST", "/api/command", {"command": "kp", "value": 1e6}); s.drain(True, 3); s.tick()
s.raw(http("POST", "/api/command", json.dumps({"command": "mapping", "value": "variable"}))); s.drain(True, 0); s.tick()
seeds["commands"] = s
s = Seed(); s.telemetry(); s.telemetry(False); s.tick()
s.request("POST", "/api/session/start", {"participant": "p1", "experiment": "exp2", "seed": 7, "mapping_order": ["constant"]})
s.drain(False); s.drain(True); s.tick()
for _ in range(10): s.request("POST", "/api/session/next", "{}"); s.drain(False); s.tick()
for a in ["tennis-ball", "ocean-ball", "plush-doll", "toy-egg", "tennis-ball", "ocean-ball"]:
    s.request("POST", "/api/session/answer", {"answer": a}); s.drain(False); s.tick()
s.request("GET", "/api/session"); s.request("POST", "/api/session/end", "{}")
seeds["session_exp2"] = s
s = Seed(buttons=False); s.telemetry(); s.tick()
s.request("POST", "/api/session/start", {"participant": "p2", "experiment": "exp1", "seed": 3, "object": "ocean-ball"})
for a in ["first", "second", "first", "first", "second", "second", "first"]:
    s.request("POST", "/api/session/next", "{}"); s.drain(); s.tick(); s.request("POST", "/api/session/answer", {"answer": a}); s.tick()
s.request("POST", "/api/session/end", "{}")
s.request("POST", "/api/session/start", {"participant": "p2", "experiment": "exp1", "seed": 3, "object": "ocean-ball"})
seeds["session_exp1_resumed"] = s
s = Seed(buttons=True, f64_master=True); s.telemetry(f64=True); s.tick(); s.tick()
s.request("POST", "/api/session/start", {"participant": "b1", "experiment": "exp1", "seed": 5, "object": "toy-egg"})
s.request("POST", "/api/session/next", "{}"); s.telemetry(f64=True); s.tick(); s.request("POST", "/api/session/answer", {"answer": "first"})
seeds["session_buttons"] = s
s = Seed(); s.tick()
s.request("POST", "/api/session/start", {"participant": "m1", "experiment": "exp2", "seed": 1, "manual": True})
s.request("POST", "/api/session/trial", {"phase": "identification", "object": "toy-egg", "answer": "toy-egg", "correct": 1,
                                          "mapping": "constant", "block": 1, "response_s": 1.5, "ks_paper": None})
s.request("POST", "/api/session/trial", {"phase": "identification", "object": "x,y"})
s.request("POST", "/api/session/trial", {"trial": 9})
s.request("POST", "/api/session/end", "{}")
seeds["session_manual"] = s
s = Seed(); s.telemetry(); s.tick()
s.ws({"type": "ping"}); s.ws({"type": "command", "command": "status"}); s.drain(); s.tick()
s.ws({"type": "command", "command": "kp", "value": 500}, True); s.op(8); s.drain(); s.tick()
s.ws("{not json"); s.ws({"type": "frobnicate"}); s.ws([1, 2])
seeds["websocket"] = s
s = Seed(); s.tick()
s.raw("GARBAGE\r\n\r\n"); s.raw(http("GET", "/nope")); s.raw(http("DELETE", "/api/state"))
s.raw("POST /api/command HTTP/1.1\r\nHost: x\r\nContent-Length: 999999\r\n\r\n{")
s.request("POST", "/api/command", "{not json"); s.request("GET", "/api/command")
s.request("POST", "/api/session/start", {"participant": "../x", "experiment": "exp3", "seed": -1})
s.request("POST", "/api/session/answer", {"answer": "first"})
s.raw(http("GET", "/../etc/passwd")); s.raw(http("GET", "/?xtoken=1&token=fuzz-token-1"))
seeds["bad"] = s

out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "corpus", "fuzz_station")
os.makedirs(out, exist_ok=True)
for name, seed in seeds.items():
    with open(os.path.join(out, f"seed_{name}.bin"), "wb") as f: f.write(seed.bytes())
print(f"{len(seeds)} seeds in {out}")
