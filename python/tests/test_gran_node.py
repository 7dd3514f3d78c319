"""The Python package on real recordings and real analysis outputs made by gran-node.

The binary is $GRAN_NODE_BIN, else target/debug/gran-node of this checkout (built by
`cargo test`, which `.ci/run` runs first).
"""

import os
import pathlib
import struct
import subprocess

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer

import gran_node
from gran_node.wire import HEADER

REPO = pathlib.Path(__file__).resolve().parents[2]
DEMO = REPO / "recordings" / "demo.mcap"
BIN = os.environ.get("GRAN_NODE_BIN", str(REPO / "target" / "debug" / "gran-node"))


def gran(*args, **kw):
    return subprocess.run([BIN, *map(str, args)], check=True, capture_output=True, text=True, **kw)


def xyz_frames(path):
    """Positions and velocities of every frame of an extended XYZ export."""
    lines, out, at = pathlib.Path(path).read_text().splitlines(), [], 0
    while at < len(lines):
        n = int(lines[at])
        rows = np.array([[float(x) for x in l.split()[1:]] for l in lines[at + 2:at + 2 + n]])
        out.append((rows[:, :2], rows[:, 3:5]))
        at += n + 2
    return out


def test_the_demo_reads_as_the_rust_exporter_reads_it(tmp_path):
    rec = gran_node.open(DEMO)
    assert [(r.scene, r.engine, r.run, len(r.copies)) for r in rec.runs] == [("demo", "md", 0, 1)]
    copy = rec.run("demo").chosen
    assert copy.clean and copy.end["outcome"] == 0
    assert copy.scene["density"] == 0.0125 and isinstance(copy.scene["md"], dict)
    snaps = list(copy.snapshots())
    assert len(snaps) == copy.end["snapshots"] == 23
    # The same frames, bit for bit, as `gran-node export` writes them (shortest round-trip
    # floats): positions and real velocities.
    out = tmp_path / "demo.xyz"
    gran("export", DEMO, "--format", "extxyz", "--out", out)
    frames = xyz_frames(out)
    assert len(frames) == len(snaps)
    for s, (pos, vel) in zip(snaps, frames):
        assert np.array_equal(s["pos"], pos) and np.array_equal(s["vel"], vel), s["tau"]
    batches = list(copy.collisions())
    assert len(batches) == copy.end["batches"]
    assert sum(len(b["records"]) for b in batches) == copy.end["collisions"]
    assert np.all(batches[0]["records"]["v0"] > 0)


def write_recording(dst, messages):
    """Writes `messages` ((topic, encoding, schema, data, log_time), in order) to `dst`."""
    with open(dst, "wb") as g:
        w = Writer(g)
        w.start()
        channels, schemas = {}, {}
        for topic, encoding, schema, data, t in messages:
            if schema is not None and schema.name not in schemas:
                schemas[schema.name] = w.register_schema(schema.name, schema.encoding, schema.data)
            if topic not in channels:
                sid = schemas.get(schema.name, 0) if schema is not None else 0
                channels[topic] = w.register_channel(topic, encoding, sid)
            w.add_message(channels[topic], t, data, t)
        w.finish()


def test_a_killed_copy_first_is_not_the_run_the_clean_one_is(tmp_path):
    with open(DEMO, "rb") as f:
        msgs = [(c.topic, c.message_encoding, s, m.data, m.log_time)
                for s, c, m in make_reader(f).iter_messages()]
    # A killed attempt first (producer 7, the first half of the messages, no run end),
    # then the whole clean copy.
    killed = [(t, e, s, d[:12] + struct.pack("<Q", 7) + d[20:], lt)
              for t, e, s, d, lt in msgs[:len(msgs) // 2]]
    path = tmp_path / "two.mcap"
    write_recording(path, killed + msgs)
    run = gran_node.open(path).run("demo")
    assert [c.producer for c in run.copies][0] == 7 and len(run.copies) == 2
    assert not run.copies[0].clean and run.copies[1].clean
    assert run.chosen is run.copies[1]
    assert len(list(run.chosen.snapshots())) == 23
    # The Rust side picks the same copy: its export has all 23 frames.
    out = tmp_path / "two.xyz"
    gran("export", path, "--format", "extxyz", "--out", out)
    assert len(xyz_frames(out)) == 23


def reduced_md_scene(tmp_path, name, tau_max, window):
    """nodes/small-elastic.toml renamed, shortened to `tau_max`, full dumps every 2 tau
    (reduced snapshots at every one)."""
    scene = tmp_path / f"{name}.toml"
    scene.write_text((REPO / "nodes" / "small-elastic.toml").read_text()
                     .replace('name = "small-elastic"', f'name = "{name}"')
                     .replace("tau_max = 20.0", f"tau_max = {tau_max}")
                     .replace("collision_window = 5.0", f"collision_window = {window}")
                     + "\n[output]\nfull_snapshot_every = 2.0\n")
    return scene


def test_reduced_snapshots_and_analysis_results_of_a_real_run(tmp_path):
    scene = reduced_md_scene(tmp_path, "cells", 4.0, 2.0)
    out = tmp_path / "out"
    gran("run", scene, "--out", out, timeout=300)
    copy = gran_node.open(out / "recording.mcap").run("cells").chosen
    assert copy.clean
    cells, snaps = list(copy.cells()), list(copy.snapshots())
    # Snapshots at tau = -10 ... 4: cells at every one, full dumps at even ones.
    assert len(cells) == 15 and len(snaps) == 8, (len(cells), len(snaps))
    for c in cells:
        assert c["sums"].shape == (30, 30) and c["sums"]["count"].sum() == 1000
    status = list(copy.status())
    assert all(s["collisions"] >= 0 for s in status)
    res = gran_node.results(out / "analysis")
    g = res["cells"]
    assert len(g.timeseries) == 15 and {"tau", "temperature", "a2"} <= set(g.timeseries.columns)
    raw = __import__("json").loads((out / "analysis/cells/md/summary.json").read_text())
    value, err = g.summary["phi_mean_elastic_over_pi"]
    # One run: a value, its error unknown (null in the file).
    assert value == raw["phi_mean_elastic_over_pi"] and err is None
    assert g.summary.why("tau_st") == "no_clustering"


def message(kind, body):
    return HEADER.pack(b"GRAN", 1, kind, 0, 1, 0, 0.0, 0) + body


def test_malformed_messages_raise_naming_them_before_any_allocation():
    with pytest.raises(gran_node.WireError, match="shorter than"):
        gran_node.decode(b"GRAN")
    with pytest.raises(gran_node.WireError, match="version 9"):
        gran_node.decode(HEADER.pack(b"GRAN", 9, 2, 0, 1, 0, 0.0, 0))
    with pytest.raises(gran_node.WireError, match="unknown kind 77"):
        gran_node.decode(message(77, b""))
    # A snapshot whose data declares 2^40 bytes: refused from the length, nothing read.
    fixed = struct.pack("<qdQBddIIII", 0, 0.0, 0, 0, 1.0, 1.0, 4, 0, 0, 1)
    with pytest.raises(gran_node.WireError, match="snapshot message: data declares 1099511627776"):
        gran_node.decode(message(2, fixed + struct.pack("<Q", 1 << 40)))
    # A part beyond the particles of its snapshot.
    data = np.zeros(4 * 2).tobytes()
    bad = struct.pack("<qdQBddIIII", 0, 0.0, 0, 0, 1.0, 1.0, 4, 3, 0, 1)
    with pytest.raises(gran_node.WireError, match="particles 3\\+2 of 4"):
        gran_node.decode(message(2, bad + struct.pack("<Q", len(data)) + data))
    # Collision records that are not whole 40-byte records; bytes left over.
    head = struct.pack("<qddQII", 0, 0.0, 1.0, 0, 0, 1)
    with pytest.raises(gran_node.WireError, match="not a whole number of 40-byte"):
        gran_node.decode(message(3, head + struct.pack("<Q", 41) + bytes(41)))
    # A run start declaring more particles than any run may have: refused before any
    # snapshot of it sizes an array.
    t = lambda x: struct.pack("<Q", len(x)) + x  # noqa: E731
    start = t(b"s") + t(b"md") + struct.pack("<IQIddddd", 0, 1, 4_000_000_000, 10.0, 0.9, 1, 5, 1)
    with pytest.raises(gran_node.WireError, match="particles = 4000000000"):
        gran_node.decode(message(1, start + t(b"v") + t(b"{}")))
    with pytest.raises(gran_node.WireError, match="status message: 3 bytes left over"):
        gran_node.decode(message(4, struct.pack("<Qdd", 1, 2.0, 3.0) + b"xyz"))


def every_kind_recording(tmp_path):
    """A real recording of both engines (MD with reduced snapshots, DSMC with snapshots in
    parts) by gran-node run."""
    md = reduced_md_scene(tmp_path, "mdcells", 2.0, 1.0)
    dsmc = tmp_path / "dsmc.toml"
    text = (REPO / "nodes" / "small-dsmc-hcs.toml").read_text()
    # 300 000 simulated particles: a full snapshot is 9.6 MB, so it goes in two parts.
    dsmc.write_text(text.replace('name = "small-dsmc-hcs"', 'name = "dsmc"')
                    .replace("runs = 3", "runs = 1").replace("tau_max = 50.0", "tau_max = 1.0")
                    .replace("particles = 100000 ", "particles = 300000 "))
    out = tmp_path / "out"
    gran("run", md, dsmc, "--out", out, timeout=300)
    return out / "recording.mcap"


def test_the_python_dump_equals_gran_nodes_message_by_message(tmp_path):
    import json

    for path in [DEMO, every_kind_recording(tmp_path)]:
        rust = [json.loads(l) for l in gran("info", "--messages", path).stdout.splitlines()]
        mine = list(gran_node.dump.dump(path))
        assert len(rust) == len(mine) > 0
        for a, b in zip(rust, mine):
            assert a == b, (a, b)
        kinds = {m["kind"] for m in mine}
        engines = {m["topic"].split("/")[3] for m in mine}
        if path != DEMO:
            assert kinds == {"run_start", "snapshot", "cells", "collisions", "status", "run_end"}, kinds
            assert engines == {"md", "dsmc"}, engines
            assert any(m["kind"] == "snapshot" and m["body"]["parts"] > 1 for m in mine)
            # The multi-part snapshots join into whole frames.
            copy = gran_node.open(path).run("dsmc", "dsmc").chosen
            frames = list(copy.snapshots())
            assert frames and all(len(f["pos"]) == 300000 for f in frames)


def free_port():
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def live_run(listen, connect, cwd=None, router_args=(), engine_args=(), config=None):
    """A router listening on `listen`, a subscriber and the demo MD run connecting to
    `connect`: the messages the subscriber got, and what it could not decode."""
    import threading
    import time

    router = subprocess.Popen([BIN, "router", *router_args, "--listen", listen], cwd=cwd,
                              stderr=subprocess.PIPE)
    got, errors = [], []
    try:
        time.sleep(1.0)
        stream = gran_node.subscribe(connect, config=config,
                                     on_error=lambda t, e: errors.append((t, e)))

        def listen_():
            for key, header, body in stream:
                got.append((key, header, body))
                if header.kind == "run_end":
                    return

        t = threading.Thread(target=listen_, daemon=True)
        t.start()
        time.sleep(1.5)
        # The demo scene again: same scene and seed as recordings/demo.mcap, same data.
        gran("md", *engine_args, "--connect", connect, "--scene", REPO / "nodes" / "demo.toml",
             timeout=120, cwd=cwd)
        t.join(60)
        assert not t.is_alive(), f"no run end after {len(got)} messages"
    finally:
        router.terminate()
        router.wait(10)
    return got, errors


def same_as_the_demo(got, errors):
    assert not errors, errors
    live = [b for _, h, b in got if h.kind == "snapshot"]
    recorded = [b for _, b in gran_node.open(DEMO).run("demo").chosen.messages({"snapshot"})]
    assert len(live) == len(recorded) == 23
    for a, b in zip(live, recorded):
        assert a["index"] == b["index"] and np.array_equal(a["pos"], b["pos"])
        assert np.array_equal(a["vel"], b["vel"])
    assert got[-1][1].kind == "run_end" and got[0][0] == ("demo", "md", 0)


def test_the_live_bus_gives_the_runs_messages_as_the_recording_has_them():
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    same_as_the_demo(*live_run(endpoint, endpoint))


def test_the_live_bus_over_tls_with_the_analyzer_login(tmp_path):
    # Certificates and logins by the shipped make-certs.sh; the router of its config on a
    # loopback port, the engine with its login, this subscriber with the analyzer's.
    subprocess.run(["sh", str(REPO / "nodes/zenoh/make-certs.sh"), "certs"], cwd=tmp_path,
                   check=True, capture_output=True)
    port = free_port()
    certs = tmp_path / "certs"
    got, errors = live_run(
        f"tls/127.0.0.1:{port}", f"tls/localhost:{port}", cwd=tmp_path,
        router_args=("--config", str(certs / "router-tls.json5")),
        engine_args=("--config", str(certs / "engine-tls.json5")),
        config=str(certs / "analyzer-tls.json5"))
    same_as_the_demo(got, errors)


def test_other_wire_versions_are_refused_in_one_line():
    # 3D runs' messages (wire format v2, made by the Rust side) are read in
    # tests/wire3d.rs through tests/python/read_3d.py; here the refusals, on the demo's bytes.
    with open(DEMO, "rb") as f:
        first = {}
        for _, c, m in make_reader(f).iter_messages():
            first.setdefault(c.topic.rsplit("/", 1)[-1], m.data)
    start = first["run_start"]
    for version in (0, 3, 65535):
        with pytest.raises(gran_node.WireError) as e:
            gran_node.decode(start[:4] + struct.pack("<H", version) + start[6:])
        assert f"version {version}:" in str(e.value) and "\n" not in str(e.value)
    # A v2 run start is the dimension byte, then the v1 fields.
    v2 = start[:4] + struct.pack("<H", 2) + start[6:HEADER.size] + b"\x03" + start[HEADER.size:]
    h, b = gran_node.decode(v2)
    assert (h.version, b["dimension"], b["scene"]) == (2, 3, "demo")
    assert gran_node.decode(start)[1]["dimension"] == 2
    with pytest.raises(gran_node.WireError, match="dimension = 2 in wire format v2"):
        gran_node.decode(v2[:HEADER.size] + b"\x02" + v2[HEADER.size + 1:])
    # A 2D snapshot's blob under a v2 header is not a whole number of 3D particles.
    snap = first["snapshot"]
    with pytest.raises(gran_node.WireError, match="48-byte items"):
        gran_node.decode(snap[:4] + struct.pack("<H", 2) + snap[6:])
