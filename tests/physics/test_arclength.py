"""Arc-length continuation traces the load-displacement path through a limit point.

Physics: the two-bar von Mises truss under an apex load has the exact path
P(z) = 2 E A (L0 - L) / L0 * z / L (z the apex height, L the bar length), with
its limit load the maximum of P over z > 0; every traced point must lie on
that path and its peak at that maximum. Scenario: the pinned elastica arch
that snaps under a crown load (tests/physics/test_snap.py) traced as a stage.
"""

from __future__ import annotations

import numpy as np
import pytest

from cases import TRUSS_H, von_mises_load, von_mises_truss
from physics import Loads
from physics.solvers.arclength import ArcLengthSettings, trace

def test_von_mises_truss_path_and_limit_load():
    z = np.linspace(1e-6, TRUSS_H, 200001)
    p_max = von_mises_load(z).max()
    model, supports = von_mises_truss()
    target = 1.5 * p_max
    loads = Loads.none(model).with_force([1], [0, 0, -target])
    out, report, (lam, X) = trace(model, supports, Loads.none(model), loads, None,
                                  ArcLengthSettings(arc_length=0.05, tol=1e-12))
    assert report.converged, report.reason
    apex = X[:, 1, 2]
    # every path point is an equilibrium of the exact truss
    assert np.abs(lam * target - von_mises_load(apex)).max() < 1e-8 * p_max
    # the path passes the limit point: the load factor rises, falls, and rises again to the full load
    k = int(np.argmax(np.diff(lam) < 0))
    assert 0 < k < lam.size - 2 and lam[-1] == pytest.approx(1.0) and apex[-1] < -TRUSS_H
    assert lam[k] * target / p_max - 1 == pytest.approx(0.0, abs=1e-3)
    c = np.polyfit(apex[k - 1:k + 2], lam[k - 1:k + 2] * target, 2)  # a parabola through the peak
    assert (c[2] - c[1] ** 2 / (4 * c[0])) / p_max - 1 == pytest.approx(0.0, abs=1e-4)
    assert out.position[1, 2] == pytest.approx(apex[-1])


TRUSS = """\
name: truss
materials:
  steel: {E: 1.0e11, density: 0}
sections:
  bar: {type: area, A: 1.0e-5}
geometry:
  rods:
    - {name: truss, material: steel, section: bar, points: [[-1, 0, 0], [0, 0, 0.1], [1, 0, 0]]}
solver: {method: newton, tol: 1.0e-10}
stages:
  - name: pin
    actions:
      - {action: pin, nodes: [truss.start, truss.end]}
  - name: apex-load
    solver: {method: arclength, options: {arc_length: 0.05}}
    actions:
      - {action: load, nodes: truss.1, force: [0, 0, -570]}
"""


def test_a_stage_traced_by_arc_length_records_the_path_through_the_limit_point(tmp_path):
    """The truss as a scenario: one rod through the apex (its nominal bending stiffness there, 0.8 N m2, adds
    under 1e-3 to the limit load of 381 N), loaded to 1.5 times that."""
    import h5py

    from sequencer import load_scenario, run

    p = tmp_path / "truss.yaml"
    p.write_text(TRUSS)
    r = run(load_scenario(p), tmp_path / "truss.h5")
    assert r.ok, r.message
    stage = r.stages[1]
    assert stage.final_positions[1, 2] < -TRUSS_H and stage.snapped == 0  # traced, not jumped
    with h5py.File(tmp_path / "truss.h5", "r") as f:
        lam = f["stages/01_apex-load/history/load_factor"][()]
        frames = f["stages/01_apex-load/frames/positions"][()]
    k = int(np.argmax(np.diff(lam) < 0))
    p_max = von_mises_load(np.linspace(1e-6, TRUSS_H, 200001)).max()
    assert lam[k] * 570 / p_max == pytest.approx(1.0, abs=2e-3)
    assert lam[-1] == pytest.approx(1.0) and frames.shape[0] >= lam.size - 1  # every path point recorded
    # the same final equilibrium as a load-controlled solve, which jumps there and is flagged
    newton = load_scenario(p, ["stages.1.solver={method: newton}"])
    r2 = run(newton, tmp_path / "truss_newton.h5")
    assert r2.stages[1].snapped == 1
    assert np.abs(r2.stages[1].final_positions - stage.final_positions).max() < 1e-6
