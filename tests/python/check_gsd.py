"""Reads a GSD export of gran-node in the field's tools and checks it against the H5MD
export of the same run (full precision; GSD stores float32 as its schema says).

Usage: check_gsd.py RUN.gsd RUN.h5 [PNG]

- gsd.hoomd: frame count, N, dimensions 2, box [L, L, 0, 0, 0, 0], diameter 1, positions
  (shifted to the box centred on 0) and velocities equal to the H5MD values in float32,
  log/tau equal to the H5MD tau, log/contact_count pairs in log/contact_pair, each at
  contact;
- MDAnalysis: frames, atoms, box [L, L, 0, 90, 90, 90] (its 2D box);
- freud: the RDF of the last frame is 0 inside r < 1 and its mean over 5 < r < 10 is 1
  within 4 standard errors (Poisson pair counts);
- OVITO (if PNG is given): frame count, cell.is2D, radius 0.5, and a headless render of
  frame 0 with the Tachyon renderer whose PNG is not blank.
Exit 1 with one line on the first mismatch.
"""

import json
import sys

import gsd.hoomd
import h5py
import numpy as np


def check_gsd(path, h5):
    with h5py.File(h5, "r") as f:
        pos = f["particles/all/position/value"][()]
        vel = f["particles/all/velocity/value"][()]
        tau = f["observables/tau/value"][()]
        edges = f["particles/all/box/edges"][()]
    l = float(edges[0])
    with gsd.hoomd.open(path, "r") as t:
        assert len(t) == len(pos), (len(t), len(pos))
        for k, fr in enumerate(t):
            c = fr.configuration
            assert c.dimensions == 2, c.dimensions
            assert np.array_equal(c.box, np.float32([l, l, 0, 0, 0, 0])), c.box
            n = fr.particles.N
            assert n == pos.shape[1], (n, pos.shape)
            assert np.all(fr.particles.diameter == 1.0)
            want = np.float32(pos[k] - 0.5 * l)
            assert np.array_equal(fr.particles.position[:, :2], want), f"frame {k} positions"
            assert np.all(fr.particles.position[:, 2] == 0)
            assert np.array_equal(fr.particles.velocity[:, :2], np.float32(vel[k])), f"frame {k} velocities"
            assert fr.log["tau"][0] == tau[k], (fr.log["tau"], tau[k])
            count = int(fr.log["contact_count"][0])
            pairs = fr.log["contact_pair"].reshape(-1, 2)
            if count == 0:
                assert np.all(pairs == np.iinfo(np.uint32).max), pairs
                pairs = pairs[:0]
            assert len(pairs) == count, (k, count, pairs)
            for i, j in pairs:
                d = pos[k][i] - pos[k][j]
                d -= l * np.round(d / l)
                assert abs(np.hypot(*d) - 1.0) < 1e-9, (k, i, j, np.hypot(*d))
    return l, len(pos), n, pairs, pos[-1]


def check_mdanalysis(path, frames, n, l):
    import MDAnalysis as mda

    u = mda.Universe(path)
    assert len(u.trajectory) == frames, len(u.trajectory)
    assert len(u.atoms) == n, len(u.atoms)
    box = u.trajectory[0].dimensions
    assert np.allclose(box[:2], [l, l]) and np.allclose(box[3:], [90, 90, 90]), box


def check_freud(l, pairs, last):
    import freud

    box = freud.box.Box.square(l)
    points = np.zeros((len(last), 3), np.float64)
    points[:, :2] = last - 0.5 * l
    r_max = min(10.0, 0.45 * l)
    bins = 40
    rdf = freud.density.RDF(bins=bins, r_max=r_max)
    rdf.compute(system=(box, points))
    g = rdf.rdf
    # The contact pairs (log/contact_pair) sit in the first bin above r = 1 and raise it;
    # the bins beyond 5 sigma do not see them.
    centers = rdf.bin_centers
    assert np.all(g[centers < 0.99] == 0), g[centers < 0.99]
    far = centers > 5.0
    n = len(last)
    width = r_max / bins
    # Pairs expected in each far bin of an uncorrelated gas; the mean of g over those bins
    # has the standard error 1 / sqrt(all of them) (Poisson counts).
    expect = 0.5 * n * (n - 1) / l**2 * 2 * np.pi * centers[far] * width
    mean = float(np.sum(g[far] * expect) / np.sum(expect))
    se = 1.0 / np.sqrt(np.sum(expect))
    assert abs(mean - 1.0) < 4 * se, (mean, se)
    return mean, len(pairs)


def check_ovito(path, frames, n, l, png):
    from ovito.io import import_file
    from ovito.vis import TachyonRenderer, Viewport

    pipe = import_file(path)
    assert pipe.source.num_frames == frames, pipe.source.num_frames
    data = pipe.compute(0)
    assert data.cell.is2D, "cell is 3D"
    radius = data.particles["Radius"] if "Radius" in data.particles else None
    assert radius is not None and np.allclose(radius[...], 0.5), radius
    # One particle type, drawn in OVITO's default colour for it (near white on white):
    # colour the disks as a user would, then every disk shows.
    from ovito.modifiers import AssignColorModifier

    pipe.modifiers.append(AssignColorModifier(color=(0.1, 0.2, 0.6)))
    pipe.add_to_scene()
    vp = Viewport(type=Viewport.Type.Top)
    vp.zoom_all()
    size = 600
    img = vp.render_image(size=(size, size), filename=png, renderer=TachyonRenderer())
    # The disks cover n pi / 4 of the box (3.9 % at n = 0.05): inside the cell (its
    # border cropped off), a sixth of that at least must be clearly drawn (dark pixels
    # on the white background; disks of 4 pixels lose their antialiased rims).
    inner = range(size // 10, size - size // 10, 2)
    drawn = [img.pixelColor(x, y).lightness() < 200 for x in inner for y in inner]
    phi = np.pi / 4 * n / l**2
    assert np.mean(drawn) > phi / 6, f"render shows {np.mean(drawn):.4f} of the box drawn, disks cover {phi:.4f}"
    return float(np.mean(drawn))


def main(path, h5, png=None):
    l, frames, n, pairs, last = check_gsd(path, h5)
    check_mdanalysis(path, frames, n, l)
    g_far, contacts = check_freud(l, pairs, last)
    if png:
        drawn = check_ovito(path, frames, n, l, png)
    out = {"frames": int(frames), "particles": int(n), "g_far": g_far, "contacts": int(contacts)}
    if png:
        out["ovito_drawn_fraction"] = drawn
    print(json.dumps(out))


if __name__ == "__main__":
    try:
        main(*sys.argv[1:4])
    except AssertionError as e:
        print(f"mismatch: {e}", file=sys.stderr)
        sys.exit(1)
