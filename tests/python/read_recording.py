"""Independent reader of gran-node recordings: uses only the layout README.md documents.

usage: python3 read_recording.py FILE.mcap
Prints JSON with values from the first snapshot and the first collision batch, which the
Rust test compares with its own decoder.
"""
import json
import struct
import sys

import numpy as np
from mcap.reader import make_reader

HEADER = struct.Struct("<4sHHIQQdQ")  # magic, version, kind, run, producer, seq, tau, wall_ns
SNAPSHOT = struct.Struct("<qdQBddIIII")  # index, time, collisions, elastic, vscale, escale,
#                                           particles, first, part, parts; then u64 len + data
BATCH = struct.Struct("<qddQII")  # interval, time0, probability, collisions, part, parts
RECORD = np.dtype([("i", "<u4"), ("j", "<u4"), ("ci", "<f4", 2), ("cj", "<f4", 2),
                   ("angle", "<f4"), ("v0", "<f4"), ("dt", "<f4"), ("alpha", "<f4")])


def blob(buf, at):
    (n,) = struct.unpack_from("<Q", buf, at)
    return buf[at + 8:at + 8 + n]


def main(path):
    out = {}
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            if channel.message_encoding != "x-gran-bincode":
                continue  # the JSON scalar channels
            data = message.data
            magic, version, kind, run, _, seq, tau, _ = HEADER.unpack_from(data, 0)
            assert magic == b"GRAN" and version == 1, (magic, version)
            body = HEADER.size
            if kind == 2 and "snapshot" not in out:
                f_ = SNAPSHOT.unpack_from(data, body)
                n = f_[6]
                arr = np.frombuffer(blob(data, body + SNAPSHOT.size), "<f8").reshape(4, n)
                out["snapshot"] = {"seq": seq, "tau": tau, "index": f_[0], "particles": n,
                                   "vscale": f_[4],
                                   "x0": arr[0, 0], "y_last": arr[1, -1], "vx17": arr[2, 17],
                                   "vy_last": arr[3, -1]}
            if kind == 3 and "batch" not in out:
                f_ = BATCH.unpack_from(data, body)
                rec = np.frombuffer(blob(data, body + BATCH.size), RECORD)
                out["batch"] = {"seq": seq, "interval": f_[0], "count": int(rec.size),
                                "i5": int(rec["i"][5]), "j5": int(rec["j"][5]),
                                "angle5": float(rec["angle"][5]), "v0_0": float(rec["v0"][0]),
                                "ci5x": float(rec["ci"][5][0]), "alpha_last": float(rec["alpha"][-1])}
    print(json.dumps({k: {a: float(b) if isinstance(b, np.floating) else b for a, b in v.items()}
                      for k, v in out.items()}))


if __name__ == "__main__":
    main(sys.argv[1])
