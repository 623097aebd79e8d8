"""The pavilion's cut outlines: is cutting every strip segment straight right?

A strip cut with the outline it has in the coupled ring (its strong-axis
curvature there, developed flat) would carry no strong-axis moment in that
state: that is what ``{action: relax, factor: 1}`` on the strong axis sets as
the rest shape, the inverse step from a built form to a cutting pattern. This
script reads the coupled stage of a pavilion run, develops every strip
segment's strong-axis curvature into a flat outline (turning angle
``M2 l_bar / E I2`` at each hinge) and reports how far that outline departs
from the straight line the scenario cuts.

Run: ``python benchmarks/pavilion_layout.py [results/pavilion.h5] [--stage couple]``
(runs ``run-scenario pavilion.yaml`` first when the file is missing).
Measured on 2026-12-16 at 12 segments per strip segment: the stress-free
outlines lie within 0.55 mm of straight on every segment (1.0-1.95 m long),
the strong-axis moment peaks at 101 N m (3.6 MPa, 7 % of the strength):
the connections are reached by twisting the strips and bending them about
their weak axis, so a straight cut is the right cutting pattern here.
"""

from __future__ import annotations

import argparse
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sequencer.cli import run_scenario_main  # noqa: E402
from sequencer.store import read_model, read_run, read_stage  # noqa: E402

E, B, T = 10.97e9, 0.16, 0.0065  # scenarios/pavilion.yaml: birch plywood, strip section


def outline_deviation(model: dict, stage: dict) -> tuple[float, float]:
    """(largest distance [m] of a segment's stress-free flat outline from its chord, largest |M2| [N m])."""
    names = [n.decode() if isinstance(n, bytes) else str(n) for n in model["rod_names"]]
    nodes, hinge_nodes, hinge_rod = model["rod_nodes"], model["hinge_nodes"], model["hinge_rod"]
    x0, M2 = model["node_positions0"], stage["final/hinge_moment"][:, 1]
    EI2 = E * T * B**3 / 12
    worst = 0.0
    for r in range(len(names)):
        nd = nodes[r][nodes[r] >= 0]
        hs = np.flatnonzero(hinge_rod == r)
        where = np.full(x0.shape[0], -1)
        where[nd] = np.arange(nd.size)
        hs = hs[np.argsort(where[hinge_nodes[hs, 1]])]
        seg = np.linalg.norm(np.diff(x0[nd], axis=0), axis=1)
        turn = np.concatenate([[0.0], np.cumsum(M2[hs] * 0.5 * (seg[:-1] + seg[1:]) / EI2)])
        p = np.vstack([[0.0, 0.0], np.cumsum(seg[:, None] * np.column_stack([np.cos(turn), np.sin(turn)]), axis=0)])
        c = (p[-1] - p[0]) / np.linalg.norm(p[-1] - p[0])
        worst = max(worst, float(np.abs(c[0] * (p[:, 1] - p[0, 1]) - c[1] * (p[:, 0] - p[0, 0])).max()))
    return worst, float(np.abs(M2).max())


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("h5", nargs="?", default=str(ROOT / "results" / "pavilion.h5"))
    p.add_argument("--stage", default="couple")
    a = p.parse_args(argv)
    if not pathlib.Path(a.h5).is_file() and run_scenario_main(["pavilion.yaml", "-o", a.h5, "--quiet"]) != 0:
        return 1
    _, stages = read_run(a.h5)
    key = next(s.key for s in stages if s.key.split("_", 1)[1] == a.stage)
    dev, m2 = outline_deviation(read_model(a.h5), read_stage(a.h5, key))
    print(f"stage {a.stage}: stress-free cut outlines within {dev * 1e3:.2f} mm of straight on every segment; "
          f"largest strong-axis moment {m2:.1f} N m ({m2 / (T * B**2 / 6) / 1e6:.2f} MPa)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
