"""Snap-through is said out loud: a load increment that jumps far beyond its linear response is flagged.

A pinned elastica arch (chord 0.7 L) under a growing crown load passes a limit
point and snaps to the inverted arch. The stage still converges (the inverted
arch is an equilibrium), but the stage table, the HDF5 attributes (`snapped`,
`snap_reason`) and a warning say where it snapped, and `expect: no_snap` turns
it into a failed stage. Below the limit nothing is flagged.
"""

from __future__ import annotations

import h5py
import numpy as np

from sequencer import load_scenario, run
from sequencer.cli import run_scenario_main

ARCH = """\
name: snap
materials:
  ply: {E: 5.0e9, density: 0}
sections:
  strip: {type: rectangle, b: 0.05, t: 0.004}
geometry:
  rods:
    - {name: arch, material: ply, section: strip, line: {start: [0, 0, 0], end: [2, 0, 0]}, segments: 40,
       rest: straight}
solver: {method: newton, tol: 1.0e-10}
stages:
  - name: pin
    actions:
      - {action: pin, nodes: [arch.start, arch.end]}
  - name: arch
    actions:
      - {action: imperfection, nodes: arch, direction: [0, 0, 1], amplitude: 0.001}
      - {action: move, nodes: arch.end, by: [-0.6, 0, 0], increments: 2}
  - name: crown-load
    actions:
      - {action: load, nodes: arch@0.5, force: [0, 0, -LOAD], increments: STEPS}
"""


def _run(tmp_path, load: float, steps: int, expect: str = ""):
    p = tmp_path / f"a{load}_{steps}.yaml"
    p.write_text(ARCH.replace("LOAD", str(load)).replace("STEPS", str(steps)) + expect)
    out = tmp_path / f"a{load}_{steps}.h5"
    return run(load_scenario(p), out), out, p


def test_a_load_below_the_limit_is_not_flagged(tmp_path):
    r, out, _ = _run(tmp_path, 5.0, 1)
    assert r.ok and r.stages[2].snapped == 0
    assert r.stages[2].final_positions[20, 2] > 0.5  # still the upright arch
    with h5py.File(out, "r") as f:
        assert f["stages/02_crown-load"].attrs["snapped"] == 0


def test_snap_through_is_flagged_at_the_increment_where_it_happens(tmp_path):
    r, out, _ = _run(tmp_path, 50.0, 10)
    stage = r.stages[2]
    assert stage.converged and stage.snapped > 1, stage.reason
    # a symmetric arch under its crown load leaves the upright branch at an asymmetric bifurcation (found on
    # the path by the stability tracking), a flatter one at a limit point: either is named
    assert any(w in stage.snap_reason for w in ("limit point", "bifurcation")), stage.snap_reason
    assert any("SNAPPED" in w for w in stage.warnings)
    crown = stage.final_positions[20, 2]
    assert crown < -0.5  # the inverted arch
    with h5py.File(out, "r") as f:
        a = f["stages/02_crown-load"].attrs
        assert a["snapped"] == stage.snapped and f"increment {stage.snapped}/10" in a["snap_reason"]
    # the increment before it was still on the upright branch: the limit load lies between the two
    r_before, _, _ = _run(tmp_path, 50.0 * (stage.snapped - 1) / 10, 1)
    assert r_before.stages[2].snapped == 0 and r_before.stages[2].final_positions[20, 2] > 0.3


def test_one_big_increment_is_flagged_too(tmp_path):
    r, _, _ = _run(tmp_path, 50.0, 1)
    assert r.stages[2].converged and r.stages[2].snapped == 1


def test_expect_no_snap_fails_the_stage(tmp_path, capsys):
    _, _, p = _run(tmp_path, 5.0, 1, "    expect:\n      - {check: no_snap}\n")
    assert run_scenario_main([str(p), "-o", str(tmp_path / "ok.h5"), "--quiet"]) == 0
    p.write_text(p.read_text().replace("-5.0]", "-50.0]"))
    assert run_scenario_main([str(p), "-o", str(tmp_path / "snap.h5"), "--quiet"]) == 1
    err = capsys.readouterr()
    said = err.out + err.err
    assert "no_snap" in said and ("limit point" in said or "bifurcation" in said), said
