"""The Python package on a recording of a 3D run (wire format v2) and a 2D one, as
tests/wire3d.rs writes it; the Rust test compares the output with its own decoder.

usage: PYTHONPATH=python python3 read_3d.py FILE.mcap
Prints JSON: "dump", every message as gran_node.dump gives it (`gran-node info --messages`
must say the same); "runs", per scene the chosen copy's dimension, whether it is whole, its
snapshot count and shape, the first snapshot's first position, the last one's last real
velocity, the collision records' count and the first record; "v3", the error a message of
wire format version 3 raises.
"""
import json
import sys

import numpy as np
from mcap.reader import make_reader

import gran_node
from gran_node.dump import dump


def run(copy):
    snaps, batches = list(copy.snapshots()), list(copy.collisions())
    recs = np.concatenate([b["records"] for b in batches])
    return {"dimension": copy.dimension, "clean": copy.clean, "snapshots": len(snaps),
            "shape": list(snaps[0]["pos"].shape), "pos0": snaps[0]["pos"][0].tolist(),
            "vel_last": snaps[-1]["vel"][-1].tolist(), "records": len(recs),
            "first": {k: recs[0][k].tolist() for k in recs.dtype.names}}


def v3(path):
    """The first run start of the recording with its version set to 3: the error."""
    with open(path, "rb") as f:
        start = next(m.data for _, c, m in make_reader(f).iter_messages()
                     if c.topic.endswith("/run_start"))
    try:
        gran_node.decode(start[:4] + (3).to_bytes(2, "little") + start[6:])
    except gran_node.WireError as e:
        return str(e)
    return "no error"


def main(path):
    rec = gran_node.open(path)
    print(json.dumps({"dump": list(dump(path)),
                      "runs": {r.scene: run(r.chosen) for r in rec.runs},
                      "v3": v3(path)}))


if __name__ == "__main__":
    main(sys.argv[1])
