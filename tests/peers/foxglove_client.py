#!/usr/bin/env python3
"""A Foxglove WebSocket client we did not write the protocol library of: PyPI `websockets`
speaking the Foxglove WebSocket protocol (`foxglove.sdk.v1`, first named
`foxglove.websocket.v1`; spec: github.com/foxglove/ws-protocol, docs/spec.md), decoding
every message with the schema the server advertises: protobuf channels with PyPI
`protobuf` from the advertised FileDescriptorSet, JSON channels validated against the
advertised JSON Schema with `jsonschema`.

It connects (retrying until --connect-timeout: the server may not be up yet), reads
`serverInfo` and the channel advertisement, subscribes to every advertised channel (or
--topic ...), then reads message data until every --expect TOPIC=N is met (--until-close:
until the server closes the connection) or --timeout. It prints a JSON report on stdout
and exits 1 (reason on stderr) when a message fails to decode or validate, a check fails
or an expectation is not met. Checks, with --agents cf1,cf2,...: every `/scene/drones`
update has one cube entity per drone, locked to the drone's frame; every `/tf` transform
goes from `world` to one of the drones; every `/diagnostics` message has one entry per
agent; `/safety` names every drone.

--slow: subscribe, then never read again (receive buffer 4 KiB, no keep-alive pings), until
--timeout or killed: a client that cannot keep up.

Events go to --log FILE as JSON lines: {"event": "connected"}, {"event": "subscribed",
"topics": [...]}, {"event": "expectations-met"}.

Usage: foxglove_client.py --url ws://127.0.0.1:8765 [--subprotocol foxglove.sdk.v1]
       [--agents cf1,cf2] [--expect /tf=10]... [--topic T]... [--until-close] [--slow]
       [--timeout 60] [--connect-timeout 60] [--log FILE]
"""
import argparse
import asyncio
import base64
import json
import socket
import struct
import sys
import time
from collections import Counter, defaultdict
from urllib.parse import urlparse

import jsonschema
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from websockets.asyncio.client import connect
from websockets.exceptions import ConnectionClosed

MESSAGE_DATA = 0x01


class Failure(Exception):
    """A check failed: the report says what."""


class Log:
    def __init__(self, path):
        self.f = open(path, "a", buffering=1) if path else None

    def event(self, name, **fields):
        if self.f:
            self.f.write(json.dumps({"event": name, "t": time.time(), **fields}) + "\n")


class Decoders:
    """One decoder per advertised channel, from the schema the server advertised."""

    def __init__(self):
        self.channels = {}
        self.decode = {}

    def add(self, ch):
        cid = ch["id"]
        self.channels[cid] = ch
        encoding = ch["encoding"]
        schema_encoding = ch.get("schemaEncoding", "")
        if encoding == "protobuf":
            if schema_encoding not in ("", "protobuf"):
                raise Failure(f"{ch['topic']}: protobuf channel with schema encoding {schema_encoding!r}")
            fds = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(ch["schema"]))
            pool = descriptor_pool.DescriptorPool()
            for f in fds.file:
                pool.Add(f)
            cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(ch["schemaName"]))
            self.decode[cid] = lambda data, cls=cls: cls.FromString(data)
        elif encoding == "json":
            validator = None
            if schema_encoding == "jsonschema" and ch["schema"]:
                validator = jsonschema.Draft202012Validator(json.loads(ch["schema"]))

            def decode_json(data, validator=validator):
                value = json.loads(data)
                if validator is not None:
                    validator.validate(value)
                return value

            self.decode[cid] = decode_json
        else:
            self.decode[cid] = lambda data: data


class Report:
    def __init__(self, agents):
        self.agents = agents
        self.data = {
            "subprotocol": None, "server_name": None, "channels": {}, "received": Counter(),
            "decoded": Counter(), "log_times": defaultdict(list), "drone_entities": [],
            "tf_frames": set(), "world_entities": 0, "plan_entities": 0, "ibr_entities": 0,
            "diagnostics_cycles": [], "safety_states": {}, "closed_by_server": False,
        }

    def check(self, topic, schema_name, msg):
        d = self.data
        if schema_name == "foxglove.SceneUpdate":
            for e in msg.entities:
                if not e.id or not e.frame_id:
                    raise Failure(f"{topic}: entity without id or frame: {e}")
            if topic == "/scene/drones":
                ids = sorted(e.id for e in msg.entities)
                d["drone_entities"].append(len(msg.entities))
                if self.agents:
                    want = sorted(f"drone/{a}" for a in self.agents)
                    if ids != want:
                        raise Failure(f"/scene/drones entities {ids}, expected {want}")
                    for e in msg.entities:
                        if e.frame_id != e.id.split("/", 1)[1] or not e.frame_locked or len(e.cubes) != 1:
                            raise Failure(f"/scene/drones: {e.id} not one cube locked to its frame: {e}")
            elif topic == "/scene/world":
                d["world_entities"] = max(d["world_entities"], len(msg.entities))
            elif topic == "/scene/plan":
                d["plan_entities"] = max(d["plan_entities"], len(msg.entities))
            elif topic == "/scene/ibr":
                d["ibr_entities"] = max(d["ibr_entities"], len(msg.entities))
        elif schema_name == "foxglove.FrameTransforms":
            for t in msg.transforms:
                if t.parent_frame_id != "world" or (self.agents and t.child_frame_id not in self.agents):
                    raise Failure(f"/tf: unexpected transform {t.parent_frame_id} -> {t.child_frame_id}")
                d["tf_frames"].add(t.child_frame_id)
        elif topic == "/diagnostics":
            if self.agents and len(msg["agents"]) != len(self.agents):
                raise Failure(f"/diagnostics: {len(msg['agents'])} agents, expected {len(self.agents)}")
            d["diagnostics_cycles"].append(msg["cycle"])
        elif topic == "/safety":
            names = [a["name"] for a in msg["agents"]]
            if self.agents and names != self.agents:
                raise Failure(f"/safety names {names}, expected {self.agents}")
            for a in msg["agents"]:
                d["safety_states"][a["name"]] = a["state"]

    def dump(self):
        d = dict(self.data)
        d["tf_frames"] = sorted(d["tf_frames"])
        d["log_times"] = {k: v for k, v in d["log_times"].items()}
        return json.dumps(d, sort_keys=True)


async def open_socket(url, deadline, slow):
    """A TCP connection to the server, retried until `deadline` (it may not be up yet)."""
    u = urlparse(url)
    while True:
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        if slow:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        try:
            s.connect((u.hostname, u.port))
            s.setblocking(False)
            return s
        except OSError:
            s.close()
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.1)


async def run(args):
    agents = [a for a in args.agents.split(",") if a] if args.agents else []
    report = Report(agents)
    log = Log(args.log)
    expect = {}
    for e in args.expect:
        topic, n = e.rsplit("=", 1)
        expect[topic] = int(n)
    start = time.monotonic()
    sock = await open_socket(args.url, start + args.connect_timeout, args.slow)
    decoders = Decoders()
    subscriptions = {}
    kwargs = {"max_queue": 1, "ping_interval": None} if args.slow else {}
    async with connect(args.url, sock=sock, subprotocols=[args.subprotocol], max_size=None,
                       open_timeout=args.connect_timeout, **kwargs) as ws:
        report.data["subprotocol"] = ws.subprotocol
        log.event("connected", subprotocol=ws.subprotocol)
        deadline = time.monotonic() + args.timeout
        try:
            while True:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    break
                try:
                    raw = await asyncio.wait_for(ws.recv(), timeout=remaining)
                except asyncio.TimeoutError:
                    break
                if isinstance(raw, str):
                    msg = json.loads(raw)
                    op = msg.get("op")
                    if op == "serverInfo":
                        report.data["server_name"] = msg.get("name")
                    elif op == "advertise":
                        subs = []
                        for ch in msg["channels"]:
                            decoders.add(ch)
                            report.data["channels"][ch["topic"]] = {
                                "schema": ch["schemaName"], "encoding": ch["encoding"],
                                "schema_encoding": ch.get("schemaEncoding", ""),
                            }
                            if args.topic and ch["topic"] not in args.topic:
                                continue
                            sid = len(subscriptions) + 1
                            subscriptions[sid] = ch["id"]
                            subs.append({"id": sid, "channelId": ch["id"]})
                        if subs:
                            await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                            topics = [decoders.channels[s["channelId"]]["topic"] for s in subs]
                            log.event("subscribed", topics=topics)
                            if args.slow:
                                # never read again: the server must not wait for us
                                await asyncio.sleep(max(0.0, deadline - time.monotonic()))
                                break
                    elif op == "status" and msg.get("level", 0) >= 2:
                        raise Failure(f"server error status: {msg.get('message')}")
                    continue
                if not raw or raw[0] != MESSAGE_DATA:
                    continue
                sid, log_time = struct.unpack_from("<IQ", raw, 1)
                cid = subscriptions.get(sid)
                if cid is None:
                    raise Failure(f"message data for unknown subscription {sid}")
                ch = decoders.channels[cid]
                topic = ch["topic"]
                report.data["received"][topic] += 1
                report.data["log_times"][topic].append(log_time)
                try:
                    value = decoders.decode[cid](raw[13:])
                except Exception as e:  # noqa: BLE001 - any decode failure fails the check
                    raise Failure(f"{topic}: does not decode with the advertised schema "
                                  f"{ch['schemaName']!r}: {e}") from e
                report.data["decoded"][topic] += 1
                report.check(topic, ch["schemaName"], value)
                if not args.until_close and expect and all(
                        report.data["decoded"][t] >= n for t, n in expect.items()):
                    log.event("expectations-met")
                    break
        except ConnectionClosed:
            report.data["closed_by_server"] = True
    print(report.dump())
    missing = {t: (report.data["decoded"][t], n) for t, n in expect.items() if report.data["decoded"][t] < n}
    if missing:
        raise Failure(f"expectations not met (decoded, expected): {missing}")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--url", required=True)
    p.add_argument("--subprotocol", default="foxglove.sdk.v1")
    p.add_argument("--agents", default="")
    p.add_argument("--expect", action="append", default=[], metavar="TOPIC=N")
    p.add_argument("--topic", action="append", default=[])
    p.add_argument("--until-close", action="store_true")
    p.add_argument("--slow", action="store_true")
    p.add_argument("--timeout", type=float, default=60.0)
    p.add_argument("--connect-timeout", type=float, default=60.0)
    p.add_argument("--log")
    args = p.parse_args()
    try:
        asyncio.run(run(args))
    except Failure as e:
        print(f"foxglove_client: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
