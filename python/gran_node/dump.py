"""The same per-message dump as ``gran-node info --messages``, made by this package's own
decoder: the cross-check that keeps the Rust and Python readers equal (a message of wire
format v2, a 3D run's, has ``"version": 2`` and its run start ``"dimension": 3``)."""

import builtins

import xxhash
from mcap.reader import make_reader

from .recording import ENCODING, _key
from .wire import RECORD, WireError, decode


def _hex(x):
    return f"{x:016x}"


def _h(a):
    return _hex(xxhash.xxh3_64_intdigest(a.tobytes() if hasattr(a, "tobytes") else a))


def _body(kind, b):
    if kind == "run_start" and b["dimension"] != 2:
        return {"scene": b["scene"], "engine": b["engine"], "particles": b["particles"],
                "dimension": b["dimension"]}
    if kind == "run_start":
        return {"scene": b["scene"], "engine": b["engine"], "particles": b["particles"]}
    if kind == "snapshot":
        return {"index": b["index"], "particles": b["particles"], "first": b["first"],
                "part": b["part"], "parts": b["parts"], "n": len(b["pos"]),
                "pos": _h(b["pos"]), "vel": _h(b["vel"])}
    if kind == "collisions":
        return {"interval": b["interval"], "part": b["part"], "parts": b["parts"],
                "records": len(b["records"]), "records_hash": _h(b["records"])}
    if kind == "cells":
        return {"index": b["index"], "grid": b["grid"], "sums": _h(b["sums"])}
    if kind == "status":
        return {"collisions": b["collisions"]}
    return {"outcome": b["outcome"], "collisions": b["collisions"], "snapshots": b["snapshots"],
            "batches": b["batches"], "checksum": _hex(b["checksum"])}


def dump(path):
    """One dict per wire message of the recording at `path`, as ``info --messages``."""
    assert RECORD.itemsize == 40
    with builtins.open(path, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages():
            if channel.message_encoding != ENCODING or _key(channel.topic) is None:
                continue
            try:
                h, b = decode(message.data)
            except WireError as e:
                yield {"topic": channel.topic, "error": str(e)}
                continue
            line = {"topic": channel.topic, "kind": h.kind, "run": h.run, "producer": _hex(h.producer),
                    "seq": h.seq, "tau": h.tau, "body": _body(h.kind, b)}
            if h.version != 1:
                line["version"] = h.version
            yield line
