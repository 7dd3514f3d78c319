"""Recordings: the runs in an MCAP file, each copy of a run, and one copy's messages.

A *run* is a key ``scene/engine/run``; each producer that published on it is a *copy*
(a retried Slurm task, a second engine by mistake). Copies are never merged. The copy that
stands for the run is the analysis's rule (docs/reference.md, "Run identity"): the first
copy that ended whole — run end seen, no sequence number missing below it, its checksum
and its snapshot and batch counts equal to what arrived — else the first copy with a run
start. Reading streams message by message: a snapshot is held only until its parts are
joined.
"""

import builtins
import json
from dataclasses import dataclass, field

import numpy as np
import xxhash
from mcap.reader import make_reader

from .wire import HEADER, WireError, decode

ENCODING = "x-gran-bincode"
#: Most snapshots of one copy being joined at once (as the Rust exporter).
OPEN = 2


def _hash(message):
    """xxh3-64 of a message with its wall-clock field zeroed (as the engine hashes it)."""
    if len(message) < HEADER.size:
        return xxhash.xxh3_64_intdigest(message)
    return xxhash.xxh3_64_intdigest(message[:36] + bytes(8) + message[HEADER.size:])


def _fold(acc, h):
    return xxhash.xxh3_64_intdigest(h.to_bytes(8, "little"), seed=acc)


def _key(topic):
    """``(scene, engine, run, kind)`` of a data key, or None."""
    parts = topic.split("/")
    if len(parts) != 6 or parts[:2] != ["gran", "data"] or not parts[4].isdigit():
        return None
    return parts[2], parts[3], int(parts[4]), parts[5]


@dataclass
class Copy:
    """One producer's messages on one run key."""

    recording: "Recording"
    key: tuple
    producer: int
    start: dict = None
    end: dict = None
    _seen: dict = field(default_factory=dict, repr=False)
    _counts: list = field(default_factory=lambda: [0, 0], repr=False)
    _end_seq: int = None

    def _add(self, header, body, message):
        if header.kind == "status" or header.seq in self._seen:
            return
        self._seen[header.seq] = _hash(message)
        if header.kind in ("snapshot", "cells"):
            self._counts[0] += 1
        elif header.kind == "collisions":
            self._counts[1] += 1
        elif header.kind == "run_end":
            self.end, self._end_seq = body, header.seq
        elif header.kind == "run_start" and self.start is None:
            self.start = body

    @property
    def clean(self):
        """Run start and run end seen, nothing missing, checksum and counts right."""
        if self.start is None or self.end is None:
            return False
        below = sorted(s for s in self._seen if s < self._end_seq)
        if below != list(range(self._end_seq)):
            return False
        acc = 0
        for s in below:
            acc = _fold(acc, self._seen[s])
        return acc == self.end["checksum"] and self._counts == [self.end["snapshots"],
                                                                self.end["batches"]]

    @property
    def scene(self):
        """The scene parameters of the run start (its scene JSON), or {}."""
        try:
            return json.loads(self.start["meta_json"]) if self.start else {}
        except ValueError:
            return {}

    def messages(self, kinds=None):
        """``(Header, body)`` of this copy's messages in recording order (duplicates
        skipped), only of `kinds` if given."""
        seen = set()
        for header, body in self.recording._messages(self.key):
            if header.producer != self.producer or header.seq in seen:
                continue
            seen.add(header.seq)
            if kinds is None or header.kind in kinds:
                yield header, body

    @property
    def dimension(self):
        """2 or 3, as the run start says (2 without one)."""
        return self.start["dimension"] if self.start else 2

    def snapshots(self):
        """Every whole full snapshot: dicts with index, tau, time, collisions, elastic and
        ``pos``, ``vel`` (N x d, real velocities; d = :attr:`dimension`); parts joined,
        checked not to overlap and to be of the run start's dimension."""
        n, d = (self.start["particles"] if self.start else 0), self.dimension
        open_ = {}  # at most OPEN snapshots being joined; an older unfinished one is dropped
        for h, s in self.messages({"snapshot"}):
            if s["particles"] != n:
                raise WireError(f"snapshot {s['index']}: {s['particles']} particles, run start says {n}")
            if s["dimension"] != d:
                raise WireError(f"snapshot {s['index']}: {s['dimension']}D (wire format v{h.version}), "
                                f"the run start says {d}D")
            if s["index"] not in open_ and len(open_) >= OPEN:
                del open_[min(open_)]
            p = open_.setdefault(s["index"], {"pos": np.zeros((n, d)), "vel": np.zeros((n, d)),
                                              "filled": np.zeros(n, bool)})
            k = len(s["pos"])
            sl = slice(s["first"], s["first"] + k)
            if p["filled"][sl].any():
                raise WireError(f"snapshot {s['index']}: part {s['part']} overlaps another part")
            p["filled"][sl] = True
            p["pos"][sl], p["vel"][sl] = s["pos"], s["vel"] * s["velocity_scale"]
            if p["filled"].all():
                del open_[s["index"]]
                yield {"index": s["index"], "tau": h.tau, "time": s["time"],
                       "collisions": s["collisions"], "elastic": bool(s["elastic"]),
                       "pos": p["pos"], "vel": p["vel"]}

    def cells(self):
        """Every reduced snapshot (cell sums on the 30 x 30 grid, stored velocities)."""
        for h, c in self.messages({"cells"}):
            yield dict(c, tau=h.tau)

    def collisions(self):
        """Every collision batch: dicts with interval, time0, probability and ``records``
        (a structured array, :data:`gran_node.wire.RECORD`, in 3D
        :data:`gran_node.wire.RECORD3`), checked to be of the run start's dimension."""
        for h, b in self.messages({"collisions"}):
            if b["dimension"] != self.dimension:
                raise WireError(f"collision batch {b['interval']}: {b['dimension']}D (wire format "
                                f"v{h.version}), the run start says {self.dimension}D")
            yield b

    def status(self):
        """The status messages (collisions, rate, elapsed)."""
        for _, b in self.messages({"status"}):
            yield b


@dataclass
class Run:
    """A run key and its copies, in first-seen order."""

    scene: str
    engine: str
    run: int
    copies: list

    @property
    def chosen(self):
        """The copy that stands for the run (see the module's rule), or None."""
        return next((c for c in self.copies if c.clean), None) or next(
            (c for c in self.copies if c.start is not None), None)


class Recording:
    """An MCAP recording of gran-node messages (see :func:`open`)."""

    def __init__(self, path):
        self.path = path
        copies = {}
        for key, header, body, message in self._raw():
            c = copies.setdefault((key, header.producer), Copy(self, key, header.producer))
            c._add(header, body, message)
        runs = {}
        for (key, _), c in copies.items():
            runs.setdefault(key, []).append(c)
        self.runs = [Run(*k, v) for k, v in runs.items()]

    def run(self, scene, engine="md", run=0):
        """The run ``scene/engine/run``; KeyError if the recording has none."""
        for r in self.runs:
            if (r.scene, r.engine, r.run) == (scene, engine, run):
                return r
        raise KeyError(f"{self.path}: no run {scene}/{engine}/{run}")

    def _raw(self):
        with builtins.open(self.path, "rb") as f:
            for _, channel, message in make_reader(f).iter_messages():
                if channel.message_encoding != ENCODING:
                    continue
                key = _key(channel.topic)
                if key is None:
                    continue
                header, body = decode(message.data)
                if header.kind != key[3] or header.run != key[2]:
                    raise WireError(f"{channel.topic}: a {header.kind} message of run {header.run}")
                yield key[:3], header, body, message.data

    def _messages(self, key):
        for k, header, body, _ in self._raw():
            if k == key:
                yield header, body


def open(path):
    """Opens the recording at `path` (one streaming pass to list its runs and copies)."""
    return Recording(path)
