"""What ``gran-node analyze`` wrote: per scene and engine, the tables as pandas
DataFrames and ``summary.json`` with values, errors and the reasons for absent numbers.
"""

import json
import pathlib
from dataclasses import dataclass

import pandas as pd

#: The tables of a group: attribute name and file.
TABLES = {"timeseries": "timeseries.csv", "runs": "runs.csv", "collisional": "collisional.csv",
          "p_b": "p_b.csv", "p_phi": "p_phi.csv"}


class Summary:
    """``summary.json``: ``s["zeta_star_measured"]`` is ``(value, error)`` (None where
    absent or unknown); ``s.why("tau_st")`` the analysis's reason a number is absent;
    ``s.raw`` the whole JSON object."""

    def __init__(self, raw):
        self.raw = raw

    def __getitem__(self, key):
        if key not in self.raw:
            raise KeyError(f"summary.json has no {key}")
        return self.raw[key], self.raw.get(f"{key}_err")

    def why(self, key):
        return self.raw.get("absent", {}).get(key)

    def __repr__(self):
        return f"Summary({self.raw.get('scene')}/{self.raw.get('engine')}, runs {self.raw.get('runs')})"


@dataclass
class Group:
    """One scene and engine: its tables and summary."""

    scene: str
    engine: str
    timeseries: pd.DataFrame
    runs: pd.DataFrame
    collisional: pd.DataFrame
    p_b: pd.DataFrame
    p_phi: pd.DataFrame
    summary: Summary


class Results:
    """Every group of an analysis folder: ``r.groups[(scene, engine)]`` or ``r[scene]``
    (the only engine of that scene, else KeyError)."""

    def __init__(self, folder):
        self.folder = pathlib.Path(folder)
        self.groups = {}
        for s in sorted(self.folder.glob("*/*/summary.json")):
            scene, engine = s.parent.parent.name, s.parent.name
            tables = {k: _table(s.parent / f) for k, f in TABLES.items()}
            raw = json.loads(s.read_text())
            self.groups[(scene, engine)] = Group(scene, engine, summary=Summary(raw), **tables)
        if not self.groups:
            raise FileNotFoundError(f"{self.folder}: no <scene>/<engine>/summary.json")

    def __getitem__(self, scene):
        found = [g for (s, _), g in self.groups.items() if s == scene]
        if len(found) != 1:
            raise KeyError(f"{scene}: {len(found)} groups (use .groups[(scene, engine)])")
        return found[0]


def _table(path):
    return pd.read_csv(path) if path.is_file() else pd.DataFrame()


def results(folder):
    """Reads the analysis folder `folder` (``DIR`` of ``gran-node analyze --out DIR``)."""
    return Results(folder)
