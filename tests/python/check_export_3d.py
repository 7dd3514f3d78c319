"""Reads the exports of a 3D run (hard spheres, wire format v2) with the field's own tools
and checks them against the recording as the Python package decodes it.

Usage: PYTHONPATH=python check_export_3d.py RECORDING.mcap SCENE RUN.h5 RUN.xyz RUN.gsd

- reference: gran_node.open(RECORDING).run(SCENE).chosen.snapshots() (parts joined, real
  velocities), every whole full snapshot of the run;
- h5py: particles/all/box with dimension 3, 3 periodic boundaries and edges [L, L, L];
  position and velocity values of shape (frames, N, 3) equal to the reference exactly;
  tau and step as recorded; T = <v^2>/3 and a2 = 3 <v^4> / (5 <v^2>^2) - 1 of each frame;
  every contact pair at |r_i - r_j| = 1 (3D minimum image), and the pair that collided at
  an MD snapshot among them;
- ase.io.read(..., index=':'): N atoms a frame with 3D positions in [0, L) equal to the
  reference, the cell diag(L, L, L), pbc True x 3, velocities (through momenta and masses)
  equal to the reference, the frame's contact pairs;
- gsd.hoomd: dimensions 3, box [L, L, L, 0, 0, 0], positions (shifted to the box centred on
  0) and velocities equal to the reference in float32, log/tau, log/contact_pair;
- MDAnalysis: frames, atoms, box [L, L, L, 90, 90, 90];
- freud: the RDF of the last frame (Box.cube) is 0 inside r < 1 and its mean over
  5 < r < r_max is 1 within 4 standard errors (Poisson pair counts in shells 4 pi r^2 dr);
- OVITO: frame count, a 3D cell with 3 periodic directions, radius 0.5.
Prints a JSON summary; exit 1 (with the reason) on the first mismatch.
"""

import json
import sys

import ase.io
import gsd.hoomd
import h5py
import numpy as np

import gran_node


def reference(recording, scene):
    copy = gran_node.open(recording).run(scene).chosen
    assert copy.dimension == 3, copy.dimension
    snaps = list(copy.snapshots())
    assert len(snaps) >= 3, len(snaps)
    return snaps


def at_contact(p, pairs, l):
    for i, j in pairs:
        d = p[i] - p[j]
        d -= l * np.round(d / l)
        assert abs(np.linalg.norm(d) - 1.0) < 1e-9, (i, j, np.linalg.norm(d))


def check_h5md(h5, ref):
    with h5py.File(h5, "r") as f:
        box = f["particles/all/box"]
        assert box.attrs["dimension"] == 3, box.attrs["dimension"]
        bounds = [b.decode() if isinstance(b, bytes) else b for b in box.attrs["boundary"]]
        assert bounds == ["periodic"] * 3, bounds
        edges = box["edges"][()]
        l = float(edges[0])
        assert edges.shape == (3,) and np.all(edges == l), edges
        pos = f["particles/all/position/value"][()]
        vel = f["particles/all/velocity/value"][()]
        n = len(ref[0]["pos"])
        assert pos.shape == (len(ref), n, 3) == vel.shape, (pos.shape, vel.shape, len(ref), n)
        assert f["parameters"].attrs["particles"] == n
        steps = f["particles/all/position/step"][()]
        tau = f["observables/tau/value"][()]
        temp = f["observables/temperature/value"][()]
        a2 = f["observables/a2/value"][()]
        for k, s in enumerate(ref):
            assert np.array_equal(pos[k], s["pos"]), f"frame {k} positions"
            assert np.array_equal(vel[k], s["vel"]), f"frame {k} velocities"
            assert steps[k] == s["collisions"] and tau[k] == s["tau"], (k, steps[k], tau[k])
            v2 = np.sum(vel[k] ** 2, axis=1)
            t = np.mean(v2) / 3
            assert abs(temp[k] - t) < 1e-12 * t, (k, temp[k], t)
            a = 3 * np.mean(v2**2) / (5 * np.mean(v2) ** 2) - 1
            assert abs(a2[k] - a) < 1e-9, (k, a2[k], a)
        rows = f["observables/contact_pairs/value"][()]
        assert len(rows) >= 1, "no contact pair at all (MD frames are taken at a collision)"
        pairs = {k: [(int(i), int(j)) for kk, i, j in rows if kk == k] for k in range(len(ref))}
        for k, p in pairs.items():
            at_contact(pos[k], p, l)
        # Every inelastic MD frame is taken at a collision: its pair touches.
        touching = sum(1 for k, s in enumerate(ref) if pairs[k])
        assert touching >= len([s for s in ref if s["tau"] > 0]), (touching, len(ref))
    return l, pos, vel, pairs


def check_xyz(xyz, ref, l, pairs):
    atoms = ase.io.read(xyz, index=":")
    assert len(atoms) == len(ref), (len(atoms), len(ref))
    for k, (a, s) in enumerate(zip(atoms, ref)):
        assert len(a) == len(s["pos"]), (len(a), len(s["pos"]))
        assert a.positions.shape == (len(a), 3)
        assert np.all((a.positions >= 0) & (a.positions < l)), f"frame {k} outside [0, L)"
        assert np.array_equal(a.positions, s["pos"]), f"frame {k} positions"
        assert np.all(np.ptp(a.positions, axis=0) > 0.5 * l), "positions are not 3D"
        assert np.array_equal(a.cell.array, np.diag([l, l, l])), a.cell.array
        assert list(a.pbc) == [True, True, True], a.pbc
        v = a.get_velocities()
        assert np.allclose(v, s["vel"], rtol=1e-14, atol=0), f"frame {k} velocities"
        assert np.all(a.arrays["radius"] == 0.5)
        assert a.info["tau"] == s["tau"], (a.info["tau"], s["tau"])
        got = a.info.get("contact_pairs", "")
        got = [int(x) for x in (got.split() if isinstance(got, str) else np.atleast_1d(got).ravel())]
        assert [tuple(got[i:i + 2]) for i in range(0, len(got), 2)] == pairs[k], (got, pairs[k])


def check_gsd(path, ref, l, pairs):
    with gsd.hoomd.open(path, "r") as t:
        assert len(t) == len(ref), (len(t), len(ref))
        for k, (fr, s) in enumerate(zip(t, ref)):
            c = fr.configuration
            assert c.dimensions == 3, c.dimensions
            assert np.array_equal(c.box, np.float32([l, l, l, 0, 0, 0])), c.box
            assert fr.particles.N == len(s["pos"]) and np.all(fr.particles.diameter == 1.0)
            want = np.float32(s["pos"] - 0.5 * l)
            assert np.array_equal(fr.particles.position, want), f"frame {k} positions"
            assert np.array_equal(fr.particles.velocity, np.float32(s["vel"])), f"frame {k} velocities"
            assert fr.log["tau"][0] == s["tau"], (fr.log["tau"], s["tau"])
            count = int(fr.log["contact_count"][0])
            got = fr.log["contact_pair"].reshape(-1, 2)
            got = [] if count == 0 else [tuple(map(int, p)) for p in got]
            assert got == pairs[k], (k, got, pairs[k])


def check_mdanalysis(path, frames, n, l):
    import MDAnalysis as mda

    u = mda.Universe(path)
    assert len(u.trajectory) == frames and len(u.atoms) == n, (len(u.trajectory), len(u.atoms))
    box = u.trajectory[0].dimensions
    assert np.allclose(box, [l, l, l, 90, 90, 90]), box


def check_freud(l, last):
    import freud

    box = freud.box.Box.cube(l)
    r_max, bins = min(10.0, 0.45 * l), 40
    rdf = freud.density.RDF(bins=bins, r_max=r_max)
    rdf.compute(system=(box, last - 0.5 * l))
    g, centers = rdf.rdf, rdf.bin_centers
    assert np.all(g[centers < 0.99] == 0), g[centers < 0.99]
    far = centers > 5.0
    n, width = len(last), r_max / bins
    expect = 0.5 * n * (n - 1) / l**3 * 4 * np.pi * centers[far] ** 2 * width
    mean = float(np.sum(g[far] * expect) / np.sum(expect))
    se = 1.0 / np.sqrt(np.sum(expect))
    assert abs(mean - 1.0) < 4 * se, (mean, se)
    return mean, se


def check_ovito(path, frames):
    from ovito.io import import_file

    pipe = import_file(path)
    assert pipe.source.num_frames == frames, pipe.source.num_frames
    data = pipe.compute(0)
    assert not data.cell.is2D, "cell is 2D"
    assert list(data.cell.pbc) == [True, True, True], data.cell.pbc
    assert np.allclose(data.particles["Radius"][...], 0.5)


def main(recording, scene, h5, xyz, gsd_path):
    ref = reference(recording, scene)
    l, pos, vel, pairs = check_h5md(h5, ref)
    check_xyz(xyz, ref, l, pairs)
    check_gsd(gsd_path, ref, l, pairs)
    check_mdanalysis(gsd_path, len(ref), len(ref[0]["pos"]), l)
    g_far, se = check_freud(l, pos[-1])
    check_ovito(gsd_path, len(ref))
    print(json.dumps({"frames": len(ref), "particles": int(pos.shape[1]), "box": l,
                      "contacts": sum(len(p) for p in pairs.values()), "g_far": g_far, "g_se": se}))


if __name__ == "__main__":
    try:
        main(*sys.argv[1:6])
    except AssertionError as e:
        print(f"mismatch: {e}", file=sys.stderr)
        sys.exit(1)
