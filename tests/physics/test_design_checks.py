"""EN 1995-1-1 design checks (physics.design): design strengths, the axial-bending interaction, torsion,
load-duration classes, the scenario fields, the HDF5 record and the expectation."""

from __future__ import annotations

import dataclasses
import math
import textwrap

import numpy as np
import pytest

from physics import Loads, Material, ModelBuilder, Section, State, Supports, evaluate
from physics.design import (DURATIONS, DesignInput, DesignStrength, design_check, k_shape_rectangle)
from sequencer import load_scenario, run, store
from sequencer.errors import ScenarioError

E, G, B, T, L = 1.0e10, 6.0e8, 0.05, 0.004, 1.0
KMOD = {"permanent": 0.6, "long": 0.7, "medium": 0.8, "short": 0.9, "instantaneous": 1.1}
GM = 1.2
FM, FT, FC, FV = 50.0e6, 40.0e6, 30.0e6, 8.0e6
W1 = B * T**2 / 6
A = B * T

HEAD = f"""
name: design
materials:
  ply:
    E: {E}
    G: {G}
    strength: {FM}
    k_mod: {{permanent: 0.6, long: 0.7, medium: 0.8, short: 0.9, instantaneous: 1.1}}
    gamma_M: {GM}
    f_t_k: {FT}
    f_c_k: {FC}
    f_v_k: {FV}
sections:
  strip: {{type: rectangle, b: {B}, t: {T}}}
geometry:
  rods:
    - {{name: strip, material: ply, section: strip, line: {{start: [0, 0, 0], end: [{L}, 0, 0]}}, segments: 40,
       normal: [0, 0, 1], rest: straight}}
solver: {{method: newton, tol: 1.0e-11}}
recording: {{record_every: 0}}
stages:
  - name: clamp
    actions:
      - {{action: clamp, nodes: strip.start}}
"""


def go(tmp_path, body: str, head: str = HEAD, ok: bool = True):
    p = tmp_path / "s.yaml"
    p.write_text(head + textwrap.indent(textwrap.dedent(body), "  "))
    result = run(load_scenario(p), out=tmp_path / "s.h5")
    assert result.ok == ok, result.message
    return result


def fd(f_k: float, duration: str = "permanent") -> float:
    return KMOD[duration] * f_k / GM


def test_design_strength_is_k_mod_f_k_over_gamma_m():
    s = DesignStrength(k_mod=KMOD, gamma_M=GM, f_m_k=FM, f_t_k=FT, f_c_k=FC, f_v_k=FV)
    for d in DURATIONS:
        got = s.design(d)
        assert got["f_m1"] == got["f_m2"] == pytest.approx(KMOD[d] * FM / GM, rel=1e-15)
        assert (got["f_t"], got["f_c"], got["f_v"]) == pytest.approx((fd(FT, d), fd(FC, d), fd(FV, d)), rel=1e-15)
    with pytest.raises(ValueError, match="missing instantaneous"):
        DesignStrength(k_mod={k: v for k, v in KMOD.items() if k != "instantaneous"}, gamma_M=GM, f_m_k=FM,
                       f_t_k=FT, f_c_k=FC, f_v_k=FV)
    assert k_shape_rectangle(0.05, 0.004) == 2.0 and k_shape_rectangle(0.1, 0.1) == pytest.approx(1.15)
    assert k_shape_rectangle(0.02, 0.004) == pytest.approx(1.75)


def test_interaction_of_both_axes_with_k_m_in_tension_and_compression():
    """6.2.3/6.2.4 from stresses set by hand on a framed strip: tension linear, compression squared, k_m on
    the smaller of the two bending terms' pairings."""
    b = ModelBuilder()
    b.add_rod([[0, 0, 0], [1, 0, 0]], Material(E=E, G=G), Section.rectangle(B, T), segments=4, rest="straight",
              normal=(0, 0, 1), name="s")
    model = b.finalize()
    res = evaluate(model, Supports.free(model), Loads.none(model), State(position=model.node_position0.copy()))
    s = DesignStrength(k_mod=KMOD, gamma_M=GM, f_m_k=FM, f_m2_k=2 * FM, f_t_k=FT, f_c_k=FC, f_v_k=FV, k_m=0.7)
    din = DesignInput([s], np.zeros(1, np.int64), np.full(1, 2.0))
    h = model.hinge_count
    W2 = T * B**2 / 6
    M1, M2 = 0.2 * W1 * fd(FM), 0.3 * W2 * fd(2 * FM)  # 0.2 and 0.3 of the design bending strengths
    for N, axial in ((0.1 * A * fd(FT), 0.1), (-0.4 * A * fd(FC), 0.16)):
        r = dataclasses.replace(res, bar_axial_force=np.full(model.bar_count, N),
                                hinge_moment=np.tile([M1, M2, 0.0], (h, 1)), hinge_shear_stress=np.zeros(h))
        out = design_check(model, r, din, "permanent")
        assert out.hinge_interaction == pytest.approx(np.full(h, axial + max(0.2 + 0.7 * 0.3, 0.7 * 0.2 + 0.3)),
                                                      rel=1e-12)
        assert out.bar_utilisation == pytest.approx(np.full(model.bar_count, axial), rel=1e-12)
    # torsion: tau / (k_shape f_v,d), the larger of the two governs
    tau = 0.9 * 2.0 * fd(FV)
    r = dataclasses.replace(res, hinge_moment=np.zeros((h, 3)), hinge_shear_stress=np.full(h, tau))
    out = design_check(model, r, din, "permanent")
    assert out.hinge_utilisation == pytest.approx(np.full(h, 0.9), rel=1e-12) and out.governing == "torsion"
    # a rod without design data has none
    none = design_check(model, r, DesignInput([s], np.full(1, -1, np.int64), np.full(1, 2.0)))
    assert np.isnan(none.max_utilisation)


def test_pure_bending_design_is_characteristic_times_gamma_m_over_k_mod(tmp_path):
    M = 0.05 * W1 * FM  # an end moment of 5 % of the characteristic bending strength: a uniform moment
    r = go(tmp_path, f"""
      - name: moment
        actions:
          - {{action: load, nodes: strip.end, moment: [0, {M}, 0], name: m}}
        expect:
          - {{check: max_design_utilisation, max: 0.2}}
      - name: gust
        duration: short
        actions: []
    """)
    perm, short = r.stages[1], r.stages[2]
    assert perm.checks.design.duration == "permanent" and short.checks.design.duration == "short"
    # at every hinge, the one next to the loaded end too: an end moment is uniform along a cantilever
    u = perm.checks.design.hinge_interaction
    assert u == pytest.approx(np.full(u.shape, (M / W1) / fd(FM)), rel=2e-3)
    assert perm.max_design_utilisation == pytest.approx(perm.max_utilisation * GM / KMOD["permanent"], rel=1e-3)
    assert short.max_design_utilisation == pytest.approx(perm.max_design_utilisation * 0.6 / 0.9, rel=1e-9)
    assert perm.checks.design.governing == "interaction"


def test_axial_tension_and_compression(tmp_path):
    P = 2000.0
    r = go(tmp_path, f"""
      - name: pull
        actions:
          - {{action: load, nodes: strip.end, force: [{P}, 0, 0], name: p}}
      - name: push
        actions:
          - {{action: load, nodes: strip.end, force: [-2.0, 0, 0], mode: set}}
    """)
    assert r.stages[1].max_design_utilisation == pytest.approx(P / A / fd(FT), rel=1e-9)
    assert r.stages[2].max_design_utilisation == pytest.approx((2.0 / A / fd(FC)) ** 2, rel=1e-6)


def test_torsion_of_a_twisted_strip(tmp_path):
    """Both ends clamped, one turned by 1 degree: a uniform torque G J theta / L, tau = T r_t / J,
    utilisation tau / (k_shape f_v,d) with k_shape = 2 (b / t = 12.5)."""
    from physics.sections import rectangle_torsion_constant

    J, r_t = rectangle_torsion_constant(B, T)
    theta = math.radians(1.0)
    r = go(tmp_path, """
      - name: twist
        actions:
          - {action: clamp, nodes: strip.end, turn: 1.0}
        accept: []
    """)
    tau = G * J * theta / L * r_t / J
    d = r.stages[1].checks.design
    assert d.governing == "torsion"
    assert d.max_utilisation == pytest.approx(tau / (2.0 * fd(FV)), rel=1e-3)


def test_stored_beside_the_characteristic_utilisation_and_in_the_table(tmp_path):
    M = 0.05 * W1 * FM
    r = go(tmp_path, f"""
      - name: moment
        duration: instantaneous
        actions:
          - {{action: load, nodes: strip.end, moment: [0, {M}, 0]}}
    """)
    _, stages = store.read_run(tmp_path / "s.h5")
    a = stages[1].attrs
    assert a["design_duration"] == "instantaneous" and a["design_governing"] == "interaction"
    assert a["max_design_utilisation"] == pytest.approx(r.stages[1].max_design_utilisation, rel=1e-15)
    assert a["max_utilisation"] == pytest.approx(r.stages[1].max_utilisation, rel=1e-15)
    final = store.read_stage(tmp_path / "s.h5", stages[1].key)
    h = r.stages[1].model.hinge_count
    assert final["final/hinge_design_utilisation"].shape == (h,)
    assert np.nanmax(final["final/hinge_design_utilisation"]) == pytest.approx(a["max_design_utilisation"])
    from sequencer.tables import STAGE_HEADER, stage_row

    row = stage_row("moment", "newton", True, 3, 1e-9, 0.1, 0.2, 5.0, a["max_utilisation"],
                    design_util=a["max_design_utilisation"])
    cell = row[STAGE_HEADER.index("design_util")]
    assert float(cell) == pytest.approx(a["max_design_utilisation"], rel=1e-2)


def test_a_design_utilisation_above_the_expectation_fails_and_warns(tmp_path):
    M = 0.45 * W1 * FM  # 0.45 characteristic, 0.9 permanent design (uniform: an end moment)
    r = go(tmp_path, f"""
      - name: moment
        actions:
          - {{action: load, nodes: strip.end, moment: [0, {M}, 0], increments: 4}}
        expect:
          - {{check: max_design_utilisation, max: 0.8}}
    """, ok=False)
    assert "max_design_utilisation, permanent" in r.stages[1].failures[0]
    r = go(tmp_path, f"""
      - name: moment
        actions:
          - {{action: load, nodes: strip.end, moment: [0, {1.2 * M}, 0], increments: 4}}
    """)
    assert any("max design utilisation" in w and "> 1" in w for w in r.stages[1].warnings)


def test_no_design_data_fails_the_expectation_with_words(tmp_path):
    head = "\n".join(line for line in HEAD.splitlines()
                     if not line.strip().startswith(("k_mod", "gamma_M", "f_t_k", "f_c_k", "f_v_k"))) + "\n"
    r = go(tmp_path, """
      - name: nothing
        actions: []
        expect:
          - {check: max_design_utilisation, max: 1}
    """, head=head, ok=False)
    assert "no material of this structure gives design data" in r.stages[1].failures[0]
    assert r.stages[1].checks.design is None


@pytest.mark.parametrize("edit, field, words", [
    (("    f_v_k: 8000000.0\n", ""), "materials.ply", "also need f_v_k"),
    (("instantaneous: 1.1}", "instant: 1.1}"), "materials.ply.k_mod", "instant"),
    (("gamma_M: 1.2", "gamma_M: 0.8"), "materials.ply.gamma_M", "greater than or equal to 1"),
    (("f_t_k: 40000000.0", "f_t_k: 4.0e15"), "materials.ply.f_t_k", "plausible range"),
])
def test_bad_design_data_is_refused_naming_file_line_and_field(tmp_path, edit, field, words):
    head = HEAD.replace(*edit)
    assert head != HEAD
    p = tmp_path / "s.yaml"
    p.write_text(head)
    with pytest.raises(ScenarioError) as e:
        load_scenario(p)
    text = str(e.value)
    assert "s.yaml" in text and field in text and words in text, text


def test_unknown_duration_is_refused(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text(HEAD + "    duration: gust\n")  # on the clamp stage
    with pytest.raises(ScenarioError) as e:
        load_scenario(p)
    assert "stages.0.duration" in str(e.value) and "permanent" in str(e.value)


def test_a_splice_is_checked_like_the_strip_it_joins(tmp_path):
    """Two strips spliced end to end (a rigid frame joint) under a uniform moment: the joint's design
    utilisation is the strip's, M / W over f_m,d."""
    head = HEAD.replace(
        f"    - {{name: strip, material: ply, section: strip, line: {{start: [0, 0, 0], end: [{L}, 0, 0]}}, "
        f"segments: 40,",
        f"    - {{name: a, material: ply, section: strip, line: {{start: [0, 0, 0], end: [0.5, 0, 0]}}, segments: 20,\n"
        f"       normal: [0, 0, 1], rest: straight}}\n"
        f"    - {{name: strip, material: ply, section: strip, line: {{start: [0.5, 0, 0], end: [{L}, 0, 0]}}, "
        f"segments: 20,").replace("nodes: strip.start}", "nodes: a.start}\n      - {action: join, a: a.end, "
                                                            "b: strip.start, type: rigid}")
    assert head.count("name: a,") == 1 and "type: rigid" in head
    M = 0.05 * W1 * FM
    r = go(tmp_path, f"""
      - name: moment
        actions:
          - {{action: load, nodes: strip.end, moment: [0, {M}, 0]}}
    """, head=head)
    d = r.stages[1].checks.design
    assert d.joint_utilisation.shape == (1,)
    assert d.joint_utilisation[0] == pytest.approx((M / W1) / fd(FM), rel=2e-3)
    _, stages = store.read_run(tmp_path / "s.h5")
    final = store.read_stage(tmp_path / "s.h5", stages[1].key)
    assert final["final/joint_design_utilisation"] == pytest.approx(d.joint_utilisation, rel=1e-15)
