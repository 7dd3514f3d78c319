"""Reads gran-node exports with the field's own tools and checks them.

Usage: check_export.py RECORDING.mcap RUN.h5 RUN.xyz

- h5py: the H5MD layout (h5md version 1.1, creator, particles/all/box with dimension 2,
  periodic boundaries and edges, position and velocity as step/time/value, observables T
  and a2, the scene in parameters); the first frame's values equal those the independent
  reader `read_recording.py` decodes from the recording (velocities times the stored scale).
  Every value and time dataset has a `unit`; tau is an observable and the scene JSON
  holds the [md] knobs as an object; the contact pairs of each frame are at contact.
- ase.io.read(..., index=':'): every frame of the extended XYZ file, with the positions and
  the cell of the H5MD file, velocities (read through momenta and masses) equal to the
  H5MD velocities and non-zero, radius 0.5, and the frame's contact pairs.
Prints a JSON summary; exit 1 (with the reason) on any mismatch.
"""

import json
import pathlib
import subprocess
import sys

import ase.io
import h5py
import numpy as np


def main(recording, h5, xyz):
    here = pathlib.Path(__file__).parent
    ref = json.loads(subprocess.check_output(
        [sys.executable, str(here / "read_recording.py"), recording]))["snapshot"]
    with h5py.File(h5, "r") as f:
        assert list(f["h5md"].attrs["version"]) == [1, 1], f["h5md"].attrs["version"]
        assert f["h5md/creator"].attrs["name"] == "gran-node"
        box = f["particles/all/box"]
        assert box.attrs["dimension"] == 2
        assert [b.decode() if isinstance(b, bytes) else b for b in box.attrs["boundary"]] == ["periodic"] * 2
        edges = box["edges"][()]
        pos, vel = f["particles/all/position"], f["particles/all/velocity"]
        frames, n = pos["value"].shape[0], pos["value"].shape[1]
        assert pos["value"].shape == (frames, n, 2) == vel["value"].shape, pos["value"].shape
        for g in (pos, vel, f["observables/temperature"], f["observables/a2"]):
            assert g["step"].shape == (frames,) and g["time"].shape == (frames,), g.name
        assert np.all(np.diff(pos["step"][()]) > 0), "steps must grow"
        assert n == ref["particles"] and f["parameters"].attrs["particles"] == n
        p0, v0 = pos["value"][0], vel["value"][0]
        s = ref["vscale"]
        checks = {"x0": (p0[0, 0], ref["x0"]), "y_last": (p0[-1, 1], ref["y_last"]),
                  "vx17": (v0[17, 0], ref["vx17"] * s), "vy_last": (v0[-1, 1], ref["vy_last"] * s)}
        for k, (got, want) in checks.items():
            assert got == want, f"{k}: {got} != {want}"
        t = f["observables/temperature/value"][0]
        assert abs(t - 0.5 * np.mean(np.sum(v0 ** 2, axis=1))) < 1e-12 * t, t
        positions = pos["value"][()]
        velocities = vel["value"][()]
        for name in ("particles/all/position", "particles/all/velocity", "observables/temperature",
                     "observables/a2", "observables/tau"):
            for d in ("value", "time"):
                assert "unit" in f[name][d].attrs, f"{name}/{d} has no unit"
        assert f["particles/all/position/value"].attrs["unit"] in ("sigma", b"sigma")
        taus = f["observables/tau/value"][()]
        assert len(taus) == frames and np.all(np.diff(taus) > 0), taus
        scene = json.loads(f["parameters"].attrs["scene_json"])
        assert isinstance(scene["md"], dict) and "collapse_collisions" in scene["md"], scene["md"]
        pairs = f["observables/contact_pairs/value"][()]
        assert len(pairs) >= 1, "no contact pair at all (MD frames are taken at a collision)"
        for k, i, j in pairs:
            d = positions[k][i] - positions[k][j]
            d -= edges * np.round(d / edges)
            assert abs(np.hypot(*d) - 1.0) < 1e-9, (k, i, j)
    atoms = ase.io.read(xyz, index=":")
    assert len(atoms) == frames, (len(atoms), frames)
    for k, a in enumerate(atoms):
        assert np.array_equal(a.positions[:, :2], positions[k]), f"frame {k} positions"
        assert np.all(a.positions[:, 2] == 0.0)
        assert np.allclose(a.cell.array, np.diag([edges[0], edges[1], 1.0]), rtol=0, atol=0)
        assert list(a.pbc) == [True, True, False]
        v = a.get_velocities()
        assert np.any(v != 0) and np.allclose(v[:, :2], velocities[k], rtol=1e-14, atol=0), f"frame {k} velocities"
        assert np.all(a.arrays["radius"] == 0.5)
        assert abs(a.info["tau"] - taus[k]) == 0, (a.info["tau"], taus[k])
        mine = [tuple(map(int, p[1:])) for p in pairs if p[0] == k]
        v = a.info.get("contact_pairs", "")
        listed = [int(x) for x in (v.split() if isinstance(v, str) else np.atleast_1d(v).ravel())]
        assert [tuple(listed[i:i + 2]) for i in range(0, len(listed), 2)] == mine, (listed, mine)
    print(json.dumps({"frames": frames, "particles": n, "box": list(map(float, edges))}))


if __name__ == "__main__":
    try:
        main(*sys.argv[1:4])
    except AssertionError as e:
        print(f"mismatch: {e}", file=sys.stderr)
        sys.exit(1)
