"""Framed rods in scenario files: YAML fields, stage actions that hold and turn frames, the HDF5 record.

The physics of the frame is tested in tests/physics/test_rods.py; here the same
cases are driven through the scenario language, and bad input is refused
with file, line and field.
"""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from reference import closed_form
from sequencer import ScenarioError, load_scenario, run
from sequencer.cli import run_scenario_main

STRIP = """\
name: strip
materials:
  birch: {E: 1.0e10, G: 4.0e9, density: 680}
sections:
  strip: {type: rectangle, b: 0.02, t: 0.004}
geometry:
  rods:
    - {name: strip, material: birch, section: strip, line: {start: [0, 0, 0], end: [1, 0, 0]}, segments: 20,
       normal: [0, 0, 1], rest: straight}
solver: {method: newton, tol: 1.0e-12}
stages:
  - name: clamp
    actions:
      - {action: clamp, nodes: [strip.start, strip.end]}
  - name: twist
    actions:
      - {action: move, nodes: strip.end, turn: 360, increments: 4}
  - name: untwist
    actions:
      - {action: move, nodes: strip.end, turn: -180, increments: 2}
"""


def load(text, tmp_path, overrides=None):
    p = tmp_path / "s.yaml"
    p.write_text(text)
    return load_scenario(p, overrides)


def refused(text, tmp_path, overrides=None) -> str:
    with pytest.raises(ScenarioError) as e:
        load(text, tmp_path, overrides)
    return str(e.value)


def test_a_full_turn_of_a_clamp_gives_the_torque_of_a_full_turn(tmp_path):
    """Turning one clamp by 360 degrees in four increments keeps the whole turn (not modulo 2 pi)."""
    loaded = load(STRIP, tmp_path)
    out = tmp_path / "s.h5"
    r = run(loaded, out)
    assert r.ok
    from sequencer import store

    model = store.read_model(out)
    assert model["edge_nodes"].shape == (20, 2) and "material frame" in str(model["rod_model"][0])
    from physics import Section

    GJ = 4e9 * Section.rectangle(0.02, 0.004).J
    for key, turns in (("01_twist", 1.0), ("02_untwist", 0.5)):
        d = store.read_stage(out, key)
        torque = d["final/hinge_moment"][:, 2]
        ref = closed_form.torsion_torque(GJ, 2 * np.pi * turns, 1.0)
        assert np.abs(-torque / ref - 1).max() < 1e-9, key
        assert np.abs(d["final/positions"][:, 1:]).max() < 1e-12  # pure torsion: straight
        director = d["final/director"]
        assert director.shape == (20, 3) and np.allclose(np.linalg.norm(director, axis=1), 1.0)


def test_interrupted_framed_run_resumes_bit_identically(tmp_path):
    loaded = load(STRIP, tmp_path)
    full, part = tmp_path / "full.h5", tmp_path / "part.h5"
    assert run(loaded, full).ok

    def interrupt(ev):
        if ev.kind == "stage_start" and ev.index == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run(loaded, part, progress=interrupt)
    assert run(loaded, part, resume=True).ok
    with h5py.File(full, "r") as a, h5py.File(part, "r") as b:
        for key in ("final/positions", "final/director", "final/hinge_moment"):
            assert np.array_equal(a[f"stages/02_untwist/{key}"][()], b[f"stages/02_untwist/{key}"][()]), key


def test_run_scenario_says_which_model_each_rod_got(tmp_path, capsys):
    p = tmp_path / "s.yaml"
    p.write_text(STRIP.replace("  - name: untwist\n    actions:\n      - {action: move, nodes: strip.end, turn: -180, "
                               "increments: 2}\n", ""))
    assert run_scenario_main([str(p), "-o", str(tmp_path / "s.h5")]) == 0
    out = capsys.readouterr().out
    assert "rod strip (1): material frame: anisotropic section (EI2/EI1 = 25" in out


FORK = """\
name: fork
materials:
  birch: {E: 1.0e10, G: 4.0e9, density: 680}
sections:
  strip: {type: rectangle, b: 0.02, t: 0.004}
geometry:
  rods:
    - {name: strip, material: birch, section: strip, line: {start: [0, 0, 0], end: [1, 0, 0]}, segments: 20,
       normal: [0, 0, 1], rest: straight}
stages:
  - name: pin
    actions:
      - {action: pin, nodes: [strip.start, strip.end], twist: fixed}
  - name: push
    actions:
      - {action: imperfection, nodes: strip, direction: [0, 0, 1], amplitude: 0.001}
      - {action: move, nodes: strip.end, by: [-0.3, 0, 0], increments: 2}
"""


def test_pin_with_twist_fixed_is_a_fork_support(tmp_path):
    """Pinned ends that hold the twist: the strip buckles about its weak axis and nothing spins about the chord."""
    r = run(load(FORK, tmp_path), tmp_path / "f.h5")
    assert r.ok, r.message
    x = r.stages[1].final_positions
    assert np.abs(x[:, 2]).max() > 0.1 and np.abs(x[:, 1]).max() < 1e-9
    ref = closed_form.pinned_elastica(0.7)
    assert np.abs(x[:, 2]).max() / ref.rise == pytest.approx(1.0, abs=1e-3)


@pytest.mark.parametrize("old,new,phrase,field", [
    ("normal: [0, 0, 1]", "normal: [1, 0, 0]", "normal is parallel to the rod", "geometry.rods.0.normal"),
    ("birch: {E: 1.0e10, G: 4.0e9, density: 680}", "birch: {E: 1.0e10, density: 680}", "needs a shear modulus G",
     "geometry.rods.0.material"),
    ("birch: {E: 1.0e10, G: 4.0e9, density: 680}", "birch: {E: 1.0e10, G: -4.0e9, density: 680}",
     "greater than 0", "materials.birch.G"),
    ("birch: {E: 1.0e10, G: 4.0e9, density: 680}", "birch: {E: 1.0e10, G: 4.0e9, nu: 0.3}", "not both",
     "materials.birch"),
    ("turn: 360, increments: 4", "turn: 360, increments: 2", "under 180 degrees", "stages.1.actions.0"),
    ("strip: {type: rectangle, b: 0.02, t: 0.004}", "strip: {type: rectangle, b: 0.004, t: 0.02}",
     "thicker (t) than it is wide", "geometry.rods.0.section"),
])
def test_bad_frame_input_is_refused_with_file_line_and_field(tmp_path, old, new, phrase, field):
    text = STRIP.replace(old, new)
    if "b: 0.004" in new:
        text = text.replace(" normal: [0, 0, 1],", "")
    msg = refused(text, tmp_path)
    assert phrase in msg and field in msg and "s.yaml:" in msg, msg


def test_twist_on_a_rod_without_a_frame_is_refused(tmp_path):
    text = STRIP.replace(" normal: [0, 0, 1],", "").replace(
        "{type: rectangle, b: 0.02, t: 0.004}", "{type: circle, d: 0.01}")
    msg = refused(text, tmp_path)
    assert "turns clamps of rods with a material frame" in msg and "stages.1.actions.0.nodes" in msg, msg
    msg = refused(text.replace("- {action: clamp, nodes: [strip.start, strip.end]}",
                               "- {action: pin, nodes: [strip.start, strip.end], twist: fixed}"), tmp_path)
    assert "'twist: fixed' needs a rod with a material frame" in msg and "stages.0.actions.0.twist" in msg, msg


SPLICE = """\
name: splice
materials:
  birch: {E: 1.0e10, G: 4.0e9, density: 680}
sections:
  strip: {type: rectangle, b: 0.02, t: 0.004}
geometry:
  rods:
    - {name: left, material: birch, section: strip, line: {start: [0, 0, 0], end: [0.5, 0, 0]}, segments: 20,
       normal: [0, 0, 1], rest: straight}
    - {name: right, material: birch, section: strip, line: {start: [0.5, 0, 0], end: [1, 0, 0]}, segments: 20,
       normal: [0, 0, 1], rest: straight}
solver: {method: newton, tol: 1.0e-12}
stages:
  - name: splice
    actions:
      - {action: join, a: left.end, b: right.start, type: TYPE, name: splice}
      - {action: clamp, nodes: [left.start, right.end]}
  - name: twist
    actions:
      - {action: move, nodes: right.end, turn: 30, increments: 1}
"""


@pytest.mark.parametrize("kind", ["rigid", "pinned"])
def test_a_rigid_join_of_framed_strips_carries_torque_and_a_pin_does_not(tmp_path, kind):
    """Two strips spliced end to end: rigidly, the splice is the continuous strip and carries the torque
    G J phi / L; pinned, the halves turn freely at the splice."""
    p = tmp_path / "s.yaml"
    p.write_text(SPLICE.replace("TYPE", kind))
    r = run(load_scenario(p), tmp_path / "s.h5")
    assert r.ok, r.message
    from physics import Section

    GJ = 4e9 * Section.rectangle(0.02, 0.004).J
    phi, L = np.radians(30.0), 1.0
    torque = r.stages[1].hinge_moment[:, 2]
    if kind == "rigid":
        assert np.abs(-torque / (GJ * phi / L) - 1).max() < 1e-6
    else:
        assert np.abs(torque).max() < 1e-9 * GJ * phi / L


def test_one_rigid_join_splices_many_framed_strips_with_frame_joints_only(tmp_path):
    """A join of many pairs at once (a ring's splices): every pair gets a frame joint and carries the same
    torque as a single splice; no bracing bars are added between framed rods (the frame joint already
    locks both bending axes and the twist)."""
    text = SPLICE.replace("TYPE", "rigid")
    for rod in ("left", "right"):
        text = text.replace(f"{{name: {rod}, material", f"{{name: {rod}, array: {{count: 3, step: [0, 0.1, 0]}}, material")
    text = (text.replace("a: left.end, b: right.start", "a: left_*.end, b: right_*.start")
                .replace("nodes: [left.start, right.end]", "nodes: [left_*.start, right_*.end]")
                .replace("nodes: right.end, turn", "nodes: right_*.end, turn"))
    p = tmp_path / "s.yaml"
    p.write_text(text)
    r = run(load_scenario(p), tmp_path / "s.h5")
    assert r.ok, r.message
    from physics import Section

    GJ = 4e9 * Section.rectangle(0.02, 0.004).J
    phi, L = np.radians(30.0), 1.0
    torque = r.stages[1].hinge_moment[:, 2]
    assert torque.size == 6 * 19 and np.abs(-torque / (GJ * phi / L) - 1).max() < 1e-6
    with h5py.File(tmp_path / "s.h5", "r") as f:  # the rods' 120 segments and nothing else
        assert f["stages/01_twist/final/axial_force"].shape == (120,)
        # the splices carry the same torque as the strip on either side, and report it
        joint = f["stages/01_twist/final/joint_moment"][()]
    assert joint.shape == (3, 3) and np.abs(-joint[:, 2] / (GJ * phi / L) - 1).max() < 1e-6
    assert np.abs(joint[:, :2]).max() < 1e-6 * GJ * phi / L


def test_a_splice_reports_its_moment_and_utilisation(tmp_path):
    """A cantilever of two strips spliced rigidly at mid-length, a small tip load about the weak axis: the
    splice carries P L / 2 (linear theory, to the deflection's order) and its utilisation is that moment
    over the weak-axis section modulus and the strength; it counts in the stage's max utilisation."""
    P, L, b, t, fm = 0.05, 1.0, 0.02, 0.004, 40e6
    text = (SPLICE.replace("TYPE", "rigid").replace("density: 680}", f"density: 0, strength: {fm}}}")
            .replace("nodes: [left.start, right.end]", "nodes: left.start")
            .replace("{action: move, nodes: right.end, turn: 30, increments: 1}",
                     f"{{action: load, nodes: right.end, force: [0, 0, {-P}]}}"))
    p = tmp_path / "s.yaml"
    p.write_text(text)
    r = run(load_scenario(p), tmp_path / "s.h5")
    assert r.ok, r.message
    with h5py.File(tmp_path / "s.h5", "r") as f:
        g = f["stages/01_twist/final"]
        M, u = g["joint_moment"][()], g["joint_utilisation"][()]
        max_u = f["stages/01_twist"].attrs["max_utilisation"]
    assert abs(abs(M[0, 0]) / (P * L / 2) - 1) < 2e-3
    W1, W2 = b * t**2 / 6, t * b**2 / 6
    bending = (abs(M[0, 0]) / W1 + abs(M[0, 1]) / W2) / fm
    assert bending <= u[0] <= bending * (1 + 1e-4)  # plus the small axial stress of the bent strip
    assert max_u >= u[0]
