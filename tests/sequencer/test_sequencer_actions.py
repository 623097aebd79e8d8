"""Every stage action, run through the sequencer on small scenes (sequencer.actions + runner)."""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest

from sequencer import ACTIONS, load_scenario, run

E, B, T, L = 5.0e9, 0.05, 0.004, 2.0
EI = E * B * T**3 / 12

HEAD = f"""\
name: t
materials:
  ply: {{E: {E}, density: 600, strength: 40.0e6}}
  steel: {{E: 210.0e9, density: 7850}}
sections:
  strip: {{type: rectangle, b: {B}, t: {T}}}
  rope: {{type: area, A: 1.0e-5}}
geometry:
  rods:
    - {{name: strip, material: ply, section: strip, line: {{start: [0, 0, 0], end: [{L}, 0, 0]}}, segments: 16, rest: straight}}
"""


def go(tmp_path, body: str, head: str = HEAD):
    p = tmp_path / "s.yaml"
    p.write_text(head + textwrap.dedent(body))
    result = run(load_scenario(p))
    assert result.ok, result.message
    return result


def test_registry_documents_every_action_with_yaml():
    assert set(ACTIONS) == {"pin", "clamp", "move", "release", "self_weight", "load", "wind", "join", "cable",
                            "set_length", "relax", "remove", "imperfection"}
    for name, cls in ACTIONS.items():
        assert "```yaml" in cls.__doc__ and f"action: {name}" in cls.__doc__


def test_clamp_and_load_cantilever_matches_beam_theory(tmp_path):
    P = 0.02  # small tip load (deflection 2 % of L): linear theory P L^3 / (3 EI)
    r = go(tmp_path, f"""
    stages:
      - name: clamp
        actions:
          - {{action: clamp, nodes: strip.start}}
      - name: tip-load
        actions:
          - {{action: load, nodes: strip.end, force: [0, 0, {-P}], name: tip}}
      - name: unload
        actions:
          - {{action: remove, name: tip}}
    """)
    tip = r.stages[1].final_positions[-1, 2]
    assert tip == pytest.approx(-P * L**3 / (3 * EI), rel=0.01)
    assert r.stages[1].reactions[:, 2].sum() == pytest.approx(P, rel=1e-6)
    assert abs(r.stages[2].final_positions[-1, 2]) < 1e-9


def test_load_modes_set_add_remove(tmp_path):
    r = go(tmp_path, """
    stages:
      - name: s
        actions:
          - {action: pin, nodes: [strip.start, strip.end]}
          - {action: load, nodes: strip.mid, force: [0, 0, -1]}
          - {action: load, nodes: strip.mid, force: [0, 0, -2]}
      - name: set
        actions:
          - {action: load, nodes: strip.mid, force: [0, 0, -0.5], mode: set}
      - name: off
        actions:
          - {action: load, nodes: strip.mid, mode: remove}
    """)
    assert r.stages[0].loads.force[:, 2].sum() == -3.0
    assert r.stages[1].loads.force[:, 2].sum() == -0.5
    assert r.stages[1].reactions[:, 2].sum() == pytest.approx(0.5, rel=1e-6)
    assert not r.stages[2].loads.force.any()


def test_pin_roller_move_and_release(tmp_path):
    r = go(tmp_path, """
    stages:
      - name: pins
        actions:
          - {action: pin, nodes: strip.start}
          - {action: pin, nodes: strip.end, axes: yz}
          - {action: pin, nodes: strip.end, axes: x, name: push}
      - name: buckle
        actions:
          - {action: imperfection, nodes: strip, direction: [0, 0, 1], amplitude: 0.01}
          - {action: move, nodes: strip.end, by: [-0.5, 0, 0], increments: 2}
      - name: free-slide
        actions:
          - {action: remove, name: push}
    """)
    assert r.stages[1].increments == 2
    assert r.stages[1].final_positions[-1, 0] == pytest.approx(1.5, abs=1e-12)
    assert r.stages[1].final_positions[8, 2] == pytest.approx(0.5848, abs=0.003)  # closed-form elastica rise
    assert set(r.stages[1].frames_increment.tolist()) == {1, 2}
    # the roller released in x lets the strip spring back straight (rest: straight)
    assert abs(r.stages[2].final_positions[:, 2]).max() < 1e-6
    assert r.stages[2].final_positions[-1, 0] == pytest.approx(L, rel=1e-6)


def test_move_to_and_rotate(tmp_path):
    r = go(tmp_path, """
    stages:
      - name: clamp
        actions:
          - {action: clamp, nodes: strip.start}
          - {action: pin, nodes: strip.end}
      - name: to
        actions:
          - {action: move, nodes: strip.end, to: [1.9, 0, 0.3], increments: 2}
      - name: rotate
        actions:
          - {action: move, nodes: strip.end, rotate: {axis: [0, 1, 0], angle: -10, centre: [0, 0, 0]}, increments: 2}
    """)
    assert np.allclose(r.stages[1].final_positions[-1], [1.9, 0, 0.3], atol=1e-12)
    a = math.radians(-10)
    x, z = 1.9, 0.3
    expect = [x * math.cos(a) + z * math.sin(a), 0, -x * math.sin(a) + z * math.cos(a)]
    assert np.allclose(r.stages[2].final_positions[-1], expect, atol=1e-9)


def test_self_weight_on_off(tmp_path):
    r = go(tmp_path, """
    stages:
      - name: on
        actions:
          - {action: pin, nodes: [strip.start, strip.end]}
          - {action: self_weight}
      - name: off
        actions:
          - {action: self_weight, on: false}
    """)
    weight = 600 * B * T * L * 9.81
    assert r.stages[0].reactions[:, 2].sum() == pytest.approx(weight, rel=1e-6)
    assert r.stages[0].final_positions[8, 2] < -1e-3
    assert abs(r.stages[1].final_positions[8, 2]) < 1e-9


def test_cable_pulls_strip_into_arch_then_set_length_and_remove(tmp_path):
    r = go(tmp_path, """
    stages:
      - name: supports
        actions:
          - {action: pin, nodes: strip.start}
          - {action: pin, nodes: strip.end, axes: yz}
      - name: pull
        actions:
          - {action: imperfection, nodes: strip, direction: [0, 0, 1], amplitude: 0.01}
          - {action: cable, name: tie, a: strip.start, b: strip.end, material: steel, section: rope, contraction: 0.8, increments: 4}
      - name: tighten
        actions:
          - {action: set_length, name: tie, length: 1.4, increments: 2}
      - name: cut
        actions:
          - {action: remove, name: tie}
    """)
    pull, tight, cut = r.stages[1], r.stages[2], r.stages[3]
    tie = len(pull.axial_force) - 1
    chord = lambda s: np.linalg.norm(s.final_positions[-1] - s.final_positions[0])  # noqa: E731
    assert pull.axial_force[tie] > 0  # the cable pulls
    assert chord(pull) == pytest.approx(0.8 * np.linalg.norm(r.stages[0].final_positions[-1]), rel=1e-3)
    assert chord(tight) == pytest.approx(1.4, rel=1e-3)
    assert pull.final_positions[8, 2] > 0.3
    assert cut.axial_force[tie] == 0 and abs(cut.final_positions[:, 2]).max() < 1e-6


TWO = HEAD.replace(f"end: [{L}, 0, 0]}}, segments: 16", "end: [1, 0, 0]}, segments: 8") + \
    "    - {name: b, material: ply, section: strip, line: {start: [1, 0, 0], end: [2, 0, 0]}, segments: 8, rest: straight}\n"


def test_join_pinned_is_a_hinge(tmp_path):
    P = 0.02
    r = go(tmp_path, f"""
    stages:
      - name: build
        actions:
          - {{action: clamp, nodes: strip.start}}
          - {{action: pin, nodes: b.end, axes: z}}
          - {{action: join, a: strip.end, b: b.start, name: splice}}
          - {{action: load, nodes: strip.end, force: [0, 0, {-P}]}}
    """, head=TWO)
    x = r.stages[0].final_positions
    assert np.linalg.norm(x[8] - x[9]) < 1e-6  # the joint holds
    # the hinge carries no moment: the clamped half is a cantilever with the whole load at its tip
    assert x[8, 2] == pytest.approx(-P / (3 * EI), rel=0.02)


L_FRAME = HEAD.replace(f"end: [{L}, 0, 0]}}, segments: 16", "end: [1, 0, 0]}, segments: 8") + \
    "    - {name: b, material: ply, section: strip, line: {start: [1, 0, 0], end: [1, 0, 1]}, segments: 8, rest: straight}\n"


def test_join_rigid_transmits_moment_at_a_corner(tmp_path):
    """L-frame, clamped leg 1 m, upright 1 m, horizontal tip load: u = P h^3 / 3EI + (P h L / EI) h.

    The rigid join braces one segment of each leg (a gusset), so the error is
    first order in the segment length: it halves when the segments halve.
    """
    P = 0.02
    exact = P / EI * (1 / 3 + 1)
    errors = []
    for n in (8, 16):
        head = L_FRAME.replace("segments: 8", f"segments: {n}")
        r = go(tmp_path, f"""
        stages:
          - name: build
            actions:
              - {{action: clamp, nodes: strip.start}}
              - {{action: join, a: strip.end, b: b.start, type: rigid}}
              - {{action: load, nodes: b.end, force: [{P}, 0, 0]}}
        """, head=head)
        errors.append(abs(r.stages[0].final_positions[-1, 0] - 1.0 - exact) / exact)
    assert errors[1] < 0.06
    assert 1.7 < errors[0] / errors[1] < 2.3


def test_join_within_finds_coincident_nodes(tmp_path):
    r = go(tmp_path, """
    stages:
      - name: build
        accept: [mechanism]  # two straight rods pinned at the ends and to each other: the middle pin moves freely
        actions:
          - {action: pin, nodes: [strip.start, b.end]}
          - {action: join, nodes: all, within: 1.0e-6}
    """, head=TWO)
    assert r.stages[0].model.link_count == 1


def test_imperfection_shape(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text(HEAD + "stages:\n  - name: s\n    actions:\n      - {action: pin, nodes: [strip.start, strip.end]}\n")
    ctx = load_scenario(p).compiled.initial
    act = ACTIONS["imperfection"](nodes="strip", direction=(0, 2, 0), amplitude=0.02)
    y = act.apply(ctx, 1.0).position[:, 1]
    assert np.allclose(y, 0.02 * np.sin(np.pi * np.linspace(0, 1, 17)), atol=1e-15)
    assert not ctx.position[:, 1].any()  # the context it was given is unchanged


def test_move_scale_pushes_each_node_towards_the_centre(tmp_path):
    """Two strips on different radial lines: one scaling moves each outer foot along its own radius."""
    head = HEAD.replace(
        "segments: 16, rest: straight}",
        "segments: 16, rest: straight, polar: {count: 3, axis: [0, 0, 1], centre: [-1, 0, 0], angle: 360}}")
    assert head != HEAD
    r = go(tmp_path, """
    stages:
      - name: pin
        actions:
          - {action: pin, nodes: [strip_0.start, strip_1.start, strip_2.start]}
          - {action: pin, nodes: [strip_0.end, strip_1.end, strip_2.end], name: outer}
      - name: push
        actions:
          - {action: imperfection, nodes: all, each_rod: true, direction: [0, 0, 1], amplitude: 0.01}
          - {action: move, nodes: [strip_0.end, strip_1.end, strip_2.end], scale: {factor: 0.8, centre: [-1, 0, 0], axes: xy}, increments: 2}
    """, head)
    x0 = r.stages[0].final_positions
    x = r.stages[1].final_positions
    ends = [16, 33, 50]  # the last node of each 16-segment strip
    c = np.array([-1.0, 0.0, 0.0])
    for e in ends:
        assert np.allclose(x[e] - c, 0.8 * (x0[e] - c), atol=1e-12)
    # each strip got its own upward hint and buckled upwards, all alike (the scene is symmetric)
    rises = [x[e - 8, 2] for e in ends]
    assert min(rises) > 0.3 and max(rises) - min(rises) < 1e-9


def test_move_scale_needs_pinned_axes(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text(HEAD + textwrap.dedent("""
    stages:
      - name: s
        actions:
          - {action: pin, nodes: strip.start}
          - {action: pin, nodes: strip.end, axes: x}
          - {action: move, nodes: strip.end, scale: {factor: 0.5, centre: [0, 1, 0]}}
    """))
    with pytest.raises(Exception) as e:
        load_scenario(p)
    assert "not pinned along y" in str(e.value) and "s.yaml" in str(e.value)
