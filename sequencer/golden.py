"""Golden numbers of a scenario run: extract them from an HDF5 file and compare.

Used by the scenario regression test (tests/test_scenarios.py) and by
``run-scenario SCENARIO --check``. Per stage: converged, iterations (exact),
the final position of a probe node (the middle node of the first rod), the
reaction sums along x, y, z, the largest reaction, and the extreme axial force
and bending moment.

Tolerances: runs are deterministic, so floats are compared at relative 1e-6,
with an absolute floor, for values that are zero up to round-off, of 1e-6
times the stage's force scale (its largest reaction or member force) for
forces and 1e-9 m for positions.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

REL = 1e-6
POS_ABS = 1e-9
FORCE_ABS_REL = 1e-6


def golden_dir() -> Path:
    """tests/golden/ of the repository that holds the bundled scenarios folder."""
    import scenarios

    return Path(scenarios.__file__).resolve().parent.parent / "tests" / "golden"


def golden_path(scenario_file: str | Path) -> Path:
    """The committed golden file of a scenario: tests/golden/<file stem>.json."""
    return golden_dir() / (Path(scenario_file).stem + ".json")


def key_numbers(h5: str | Path) -> dict:
    """The key numbers of every stage of a run (a JSON-able dict), read through the store."""
    from . import store

    rod_nodes = store.read_model(h5)["rod_nodes"][0]
    rod_nodes = rod_nodes[rod_nodes >= 0]
    probe = int(rod_nodes[len(rod_nodes) // 2])
    _, infos = store.read_run(h5)
    stages = {}
    for info in sorted(infos, key=lambda i: i.key):
        d = store.read_stage(h5, info.key)
        R, N, M = d["final/reactions"], d["final/axial_force"], d["final/bending_moment"]
        stages[info.key] = {
            "converged": bool(info.attrs["converged"]),
            "iterations": int(info.attrs["iterations"]),
            "probe_node": probe,
            "probe_position": [float(v) for v in d["final/positions"][probe]],
            "reaction_sum": [float(v) for v in R.sum(axis=0)],
            "max_reaction": float(np.abs(R).max()) if R.size else 0.0,
            "axial_min": float(N.min()) if N.size else 0.0,
            "axial_max": float(N.max()) if N.size else 0.0,
            "moment_max_abs": float(np.abs(M).max()) if M.size else 0.0,
        }
    return {"stages": stages}


def diff(got: dict, exp: dict) -> list[str]:
    """Readable list of mismatches between two key-number dicts ([] when equal)."""
    lines = []
    gs, es = got["stages"], exp["stages"]
    for k in sorted(set(gs) | set(es)):
        if k not in gs or k not in es:
            lines.append(f"{k}: stage {'missing' if k not in gs else 'not in golden'}")
            continue
        g, e = gs[k], es[k]
        # the force scale of a stage: its largest reaction or member force
        force_abs = FORCE_ABS_REL * max(e["max_reaction"], abs(e["axial_min"]), abs(e["axial_max"]), 1e-300)
        for f in sorted(set(g) | set(e)):
            gv, ev = g.get(f), e.get(f)
            if isinstance(ev, (bool, int)) and not isinstance(ev, float) or f == "probe_node":
                if gv != ev:
                    lines.append(f"{k}.{f}: got {gv}, golden {ev}")
                continue
            atol = POS_ABS if f.startswith("probe") else force_abs
            gv_, ev_ = np.atleast_1d(np.asarray(gv, float)), np.atleast_1d(np.asarray(ev, float))
            if gv_.shape != ev_.shape or not np.allclose(gv_, ev_, rtol=REL, atol=atol):
                lines.append(f"{k}.{f}: got {gv}, golden {ev} (rtol {REL:g}, atol {atol:.3g})")
    return lines


def write(path: str | Path, numbers: dict) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(numbers, indent=1, sort_keys=True) + "\n")


def read(path: str | Path) -> dict:
    return json.loads(Path(path).read_text())
