"""The wire format: one message (header and body) from bytes, by wire format version.

Every message is bincode 2 with fixed-width little-endian integers: a 44-byte header, then
the body of its kind (docs/reference.md, "Wire format"). Strings and byte blobs are a u64
length then the bytes; each length is checked against what is left of the message before
anything is read or allocated, and anything left over is an error: a malformed message
raises :class:`WireError` naming its kind, never a wrong array.

Version 1 is a 2D run's, version 2 a 3D run's: its run start begins with ``dimension``
(u8, 3), its snapshots hold three components a vector (``pos`` and ``vel`` N x 3), its
collision records are :data:`RECORD3`, and it has no reduced snapshots. Every body of a
snapshot, collision batch or run start says its ``dimension``. Any other version raises
:class:`WireError` in one line.
"""

import struct
from dataclasses import dataclass

import numpy as np

MAGIC = b"GRAN"
HEADER = struct.Struct("<4sHHIQQdQ")
#: Most particles a run start may declare (as the Rust side's bounds).
MAX_PARTICLES = 50_000_000
KINDS = {1: "run_start", 2: "snapshot", 3: "collisions", 4: "status", 5: "run_end", 6: "cells"}
#: A collision record: the two disks, pre-collision velocities over v0, the angle of the
#: unit vector from j to i, v0, the time from the batch's time0, the restitution used.
RECORD = np.dtype([("i", "<u4"), ("j", "<u4"), ("ci", "<f4", 2), ("cj", "<f4", 2),
                   ("angle", "<f4"), ("v0", "<f4"), ("dt", "<f4"), ("alpha", "<f4")])
#: A 3D collision record (wire format v2): sigma_hat's three components instead of an angle.
RECORD3 = np.dtype([("i", "<u4"), ("j", "<u4"), ("ci", "<f4", 3), ("cj", "<f4", 3),
                    ("sigma", "<f4", 3), ("v0", "<f4"), ("dt", "<f4"), ("alpha", "<f4")])
#: A cell of a reduced snapshot: count, sum vx, sum vy, sum v^2, sum v^4 (stored velocities).
CELL = np.dtype([("count", "<f8"), ("vx", "<f8"), ("vy", "<f8"), ("v2", "<f8"), ("v4", "<f8")])


class WireError(ValueError):
    """A message that does not decode: its kind (if the header read) and why."""


@dataclass(frozen=True)
class Header:
    version: int
    kind: str
    run: int
    producer: int
    seq: int
    tau: float
    wall_ns: int


class _Reader:
    """Reads fields off a message, every size checked against what is left."""

    def __init__(self, data, at, kind):
        self.data, self.at, self.kind = memoryview(data), at, kind

    def fail(self, why):
        raise WireError(f"{self.kind} message: {why}")

    def take(self, fmt):
        s = struct.Struct("<" + fmt)
        if self.at + s.size > len(self.data):
            self.fail(f"ends inside its fixed fields ({len(self.data)} bytes)")
        v = s.unpack_from(self.data, self.at)
        self.at += s.size
        return v

    def blob(self, what, unit=1):
        (n,) = self.take("Q")
        left = len(self.data) - self.at
        if n > left:
            self.fail(f"{what} declares {n} bytes, {left} are left")
        if n % unit:
            self.fail(f"{what} of {n} bytes is not a whole number of {unit}-byte items")
        b = bytes(self.data[self.at:self.at + n])
        self.at += n
        return b

    def text(self, what):
        try:
            return self.blob(what).decode("utf-8")
        except UnicodeDecodeError:
            self.fail(f"{what} is not UTF-8")

    def done(self):
        if self.at != len(self.data):
            self.fail(f"{len(self.data) - self.at} bytes left over")


def _run_start(r, dimension=2):
    scene, engine = r.text("scene"), r.text("engine")
    run, seed, particles, box_side, alpha, every, window, prob = r.take("IQIddddd")
    body = dict(scene=scene, engine=engine, run=run, seed=seed, particles=particles,
                box_side=box_side, restitution=alpha, snapshot_every=every,
                collision_window=window, record_probability=prob)
    body["software"], body["meta_json"] = r.text("software"), r.text("meta_json")
    body["dimension"] = dimension
    if not 1 <= particles <= MAX_PARTICLES:
        r.fail(f"particles = {particles} (must be 1..={MAX_PARTICLES})")
    if not (box_side > 0 and box_side < float("inf")):
        r.fail(f"box_side = {box_side}")
    return body


def _run_start_3d(r):
    (dimension,) = r.take("B")
    if dimension != 3:
        r.fail(f"dimension = {dimension} in wire format v2 (the format of 3D runs)")
    return _run_start(r, dimension)


def _snapshot(r, d=2):
    names = ("index", "time", "collisions", "elastic", "velocity_scale", "energy_scale",
             "particles", "first", "part", "parts")
    body = dict(zip(names, r.take("qdQBddIIII")))
    data = r.blob("data", 16 * d)
    n = len(data) // (16 * d)
    if body["first"] + n > body["particles"] or body["part"] >= max(body["parts"], 1):
        r.fail(f"part {body['part']}/{body['parts']} with particles "
               f"{body['first']}+{n} of {body['particles']}")
    a = np.frombuffer(data, "<f8").reshape(2 * d, n)
    body["pos"], body["vel"] = a[:d].T.copy(), a[d:].T.copy()
    body["dimension"] = d
    return body


def _collisions(r, record=RECORD, d=2):
    names = ("interval", "time0", "probability", "collisions", "part", "parts")
    body = dict(zip(names, r.take("qddQII")))
    body["records"] = np.frombuffer(r.blob("records", record.itemsize), record)
    body["dimension"] = d
    return body


def _no_cells(r):
    r.fail("reduced snapshots are 2D only: wire format v2 (3D) has none")


def _status(r):
    return dict(zip(("collisions", "rate", "elapsed"), r.take("Qdd")))


def _run_end(r):
    names = ("outcome", "collisions", "snapshots", "batches", "checksum", "tc_fraction")
    body = dict(zip(names, r.take("BQQQQd")))
    body["diagnostic"] = r.text("diagnostic")
    return body


def _cells(r):
    names = ("index", "time", "collisions", "elastic", "velocity_scale", "particles", "grid")
    body = dict(zip(names, r.take("qdQBdII")))
    sums = r.blob("sums", CELL.itemsize)
    g = body["grid"]
    if len(sums) != g * g * CELL.itemsize:
        r.fail(f"{len(sums)} bytes of sums for a {g} x {g} grid")
    body["sums"] = np.frombuffer(sums, CELL).reshape(g, g)
    return body


#: Body decoders by wire format version (1: 2D runs, 2: 3D runs), then kind.
DECODERS = {1: {"run_start": _run_start, "snapshot": _snapshot, "collisions": _collisions,
                "status": _status, "run_end": _run_end, "cells": _cells},
            2: {"run_start": _run_start_3d, "snapshot": lambda r: _snapshot(r, 3),
                "collisions": lambda r: _collisions(r, RECORD3, 3), "status": _status,
                "run_end": _run_end, "cells": _no_cells}}


def decode(data):
    """Decodes one message: ``(Header, body dict)``; raises :class:`WireError`."""
    if len(data) < HEADER.size:
        raise WireError(f"message of {len(data)} bytes is shorter than the {HEADER.size}-byte header")
    magic, version, kind, run, producer, seq, tau, wall = HEADER.unpack_from(data, 0)
    if magic != MAGIC:
        raise WireError(f"not a gran-node message (magic {magic!r})")
    if version not in DECODERS:
        raise WireError(f"wire format version {version}: this reader knows {sorted(DECODERS)} "
                        "(1: 2D runs, 2: 3D runs)")
    name = KINDS.get(kind)
    if name is None:
        raise WireError(f"unknown kind {kind}")
    r = _Reader(data, HEADER.size, name)
    body = DECODERS[version][name](r)
    r.done()
    return Header(version, name, run, producer, seq, tau, wall), body
