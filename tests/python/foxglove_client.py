"""A Foxglove WebSocket client (subprotocol foxglove.sdk.v1) for a live gran-node analysis.

Usage: foxglove_client.py ws://HOST:PORT TIMEOUT_SECONDS [--points N L]

Connects (retrying until the server is up), subscribes to every advertised
`foxglove.CompressedImage` and `gran-node.scalars` channel, and exits 0 once it has
received one field map (a JSON body validating against the advertised schema, holding a
base64 PNG) and one scalar record; exit 1 on a timeout or a bad message. With
`--points N L`, it waits for one `foxglove.PointCloud` instead (a 3D run's particles):
N points of x, y, z as float32 (stride 12), every coordinate in [0, L).
"""

import asyncio
import base64
import json
import struct
import sys
import time

import jsonschema
import websockets

WANTED = ("foxglove.CompressedImage", "gran-node.scalars")
POINTS = None  # (N, L) with --points


def check_cloud(body, topic):
    n, side = POINTS
    assert body["point_stride"] == 12, body["point_stride"]
    fields = [(f["name"], f["offset"], f["type"]) for f in body["fields"]]
    assert fields == [("x", 0, 7), ("y", 4, 7), ("z", 8, 7)], fields
    pose = body["pose"]
    assert pose["position"] == {"x": 0.0, "y": 0.0, "z": 0.0}, pose
    assert pose["orientation"] == {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}, pose
    data = base64.b64decode(body["data"], validate=True)
    assert len(data) == 12 * n, (len(data), n)
    xyz = struct.unpack(f"<{3 * n}f", data)
    assert all(0.0 <= c < side for c in xyz), (min(xyz), max(xyz), side)
    assert topic.startswith("particles/"), topic
    assert body["frame_id"] == topic.removeprefix("particles/"), (body["frame_id"], topic)
    return {"points": n, "min": min(xyz), "max": max(xyz)}


async def connect(url, deadline):
    while True:
        try:
            return await websockets.connect(url, subprotocols=["foxglove.sdk.v1"], max_size=None)
        except OSError:
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.2)


async def run(url, timeout):
    deadline = time.monotonic() + timeout
    ws = await connect(url, deadline)
    subs, got, next_id = {}, {}, 1
    async with ws:
        while len(got) < len(WANTED):
            left = deadline - time.monotonic()
            if left <= 0:
                print(f"timed out; received {sorted(got)}", file=sys.stderr)
                return 1
            msg = await asyncio.wait_for(ws.recv(), left)
            if isinstance(msg, str):
                m = json.loads(msg)
                if m.get("op") != "advertise":
                    continue
                new = []
                for ch in m["channels"]:
                    if ch.get("schemaName") in WANTED and ch.get("encoding") == "json":
                        subs[next_id] = ch
                        new.append({"id": next_id, "channelId": ch["id"]})
                        next_id += 1
                if new:
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": new}))
                continue
            if msg[0] != 1:  # 1: message data
                continue
            sub, _log_time = struct.unpack_from("<IQ", msg, 1)
            ch = subs[sub]
            body = json.loads(msg[13:])
            jsonschema.validate(body, json.loads(ch["schema"]))
            if ch["schemaName"] == "foxglove.PointCloud":
                got["cloud"] = check_cloud(body, ch["topic"])
            elif ch["schemaName"] == "foxglove.CompressedImage":
                png = base64.b64decode(body["data"], validate=True)
                assert png.startswith(b"\x89PNG"), ch["topic"]
                assert "/map/" in ch["topic"], ch["topic"]
            else:
                assert "temperature" in body and "tau" in body, body
            got.setdefault(ch["schemaName"], ch["topic"])
    print(json.dumps(got))
    return 0


if __name__ == "__main__":
    if len(sys.argv) == 6 and sys.argv[3] == "--points":
        WANTED = ("foxglove.PointCloud",)
        POINTS = (int(sys.argv[4]), float(sys.argv[5]))
    sys.exit(asyncio.run(run(sys.argv[1], float(sys.argv[2]))))
