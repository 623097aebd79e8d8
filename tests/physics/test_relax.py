"""Stress relaxation (action ``relax``, physics.relax) on the pinned elastica, with and without a frame.

Relaxed fully, the arch's current shape is its rest shape in bending: the
shape stays and the reactions vanish up to what the segments' axial
shortening (which relaxation leaves alone) still pushes: a fraction of the
thrust proportional to E I / (E A L^2) = t^2 / (12 L^2), tested by halving the
thickness. Relaxed by half, every bending moment halves, so the horizontal
thrust of the pinned arch halves (to first order: the shape barely moves).
"""

from __future__ import annotations

import numpy as np
import pytest

from sequencer import load_scenario, run

ARCH = """\
name: relax
materials:
  ply: {E: 5.0e9, G: 5.0e8, density: 600}
sections:
  strip: {type: rectangle, b: 0.05, t: 0.004}
geometry:
  rods:
    - {name: strip, material: ply, section: strip, line: {start: [0, 0, 0], end: [1, 0, 0]}, segments: 40,
       rest: straight FRAME}
solver: {method: newton, tol: 1.0e-10}
stages:
  - name: pin
    actions:
      - {action: pin, nodes: [strip.start, strip.end] TWIST}
  - name: arch
    actions:
      - {action: imperfection, nodes: strip, direction: [0, 0, 1], amplitude: 0.001}
      - {action: move, nodes: strip.end, by: [-0.3, 0, 0], increments: 2}
  - name: relax
    actions:
      - {action: relax, nodes: strip, factor: FACTOR}
"""


def _run(tmp_path, factor: float, framed: bool, t: float = 0.004):
    text = ARCH.replace("FACTOR", str(factor)).replace("t: 0.004", f"t: {t}")
    text = text.replace(" FRAME", ", normal: [0, 0, 1]" if framed else "")
    text = text.replace(" TWIST", ", twist: fixed" if framed else "")
    p = tmp_path / f"r{factor}{framed}{t}.yaml"
    p.write_text(text)
    r = run(load_scenario(p), tmp_path / f"r{factor}{framed}{t}.h5")
    assert r.ok, r.message
    arch, relaxed = r.stages[1], r.stages[2]
    end = arch.model.rod_node_list[0][-1]
    return arch, relaxed, end


@pytest.mark.parametrize("framed", [False, True])
def test_full_relaxation_makes_the_shape_stress_free(tmp_path, framed):
    left = []
    for t in (0.004, 0.002):
        arch, relaxed, end = _run(tmp_path, 1.0, framed, t)
        H0 = abs(arch.reactions[end, 0])
        left.append(abs(relaxed.reactions[end, 0]) / H0)
        assert left[-1] < 100 * t**2 / 12  # L = 1 m
        EA = 5.0e9 * 0.05 * t
        # the shape stays, but for the release of the axial shortening, about H0 L / (E A)
        assert np.abs(relaxed.final_positions - arch.final_positions).max() < 10 * H0 / EA
        assert np.abs(relaxed.bending_moment).max() < 1e-3 * np.abs(arch.bending_moment).max()
    assert 3.8 < left[0] / left[1] < 4.2  # what is left is the axial part: it scales with t^2


@pytest.mark.parametrize("framed", [False, True])
def test_half_relaxation_halves_the_thrust(tmp_path, framed):
    arch, relaxed, end = _run(tmp_path, 0.5, framed)
    ratio = relaxed.reactions[end, 0] / arch.reactions[end, 0]
    assert ratio == pytest.approx(0.5, abs=1e-4)


def test_a_splice_relaxes_with_the_strip(tmp_path):
    """The framed arch made of two strips spliced rigidly at its crown: relaxed by half, the splice's moment
    halves like the strip's on either side of it (a splice that kept its prestress would not)."""
    text = (ARCH.replace("FACTOR", "0.5").replace(" FRAME", ", normal: [0, 0, 1]").replace(" TWIST", ", twist: fixed")
            .replace("{name: strip, material: ply, section: strip, line: {start: [0, 0, 0], end: [1, 0, 0]}, segments: 40,",
                     "{name: a, material: ply, section: strip, line: {start: [0, 0, 0], end: [0.5, 0, 0]}, segments: 20,\n"
                     "       rest: straight, normal: [0, 0, 1]}\n"
                     "    - {name: b, material: ply, section: strip, line: {start: [0.5, 0, 0], end: [1, 0, 0]}, segments: 20,")
            .replace("nodes: [strip.start, strip.end]", "nodes: [a.start, b.end]")
            .replace("{action: imperfection, nodes: strip,", "{action: imperfection, nodes: [a, b],")
            .replace("nodes: strip.end, by:", "nodes: b.end, by:")
            .replace("{action: relax, nodes: strip,", "{action: relax, nodes: [a, b],"))
    text = text.replace("  - name: pin\n    actions:\n", "  - name: pin\n    actions:\n"
                        "      - {action: join, a: a.end, b: b.start, type: rigid}\n")
    p = tmp_path / "splice.yaml"
    p.write_text(text)
    r = run(load_scenario(p), tmp_path / "splice.h5")
    assert r.ok, r.message
    arch, relaxed = r.stages[1], r.stages[2]
    m0, m1 = abs(arch.joint_moment[0, 0]), abs(relaxed.joint_moment[0, 0])
    crown = np.abs(arch.hinge_moment[:, 0]).max()
    assert m0 == pytest.approx(crown, rel=0.02)  # the splice sits at the crown: it carries the largest moment
    # 0.500008 measured; a splice that kept its prestress gives 0.52 (it then carries more than its share)
    assert m1 / m0 == pytest.approx(0.5, abs=1e-3)
