"""The per-segment summary (physics.design.segment_summary): bows and strings on small scenes whose answer
is known, the criterion's threshold, the HDF5 record, the stage table and the picture."""

from __future__ import annotations

import json
import textwrap

import numpy as np
import pytest

from physics.design import BENDING_RATIO, SEGMENT_CLASSES
from sequencer import load_scenario, run, store

BOW = """
name: bow
materials:
  ply: {E: 5.0e9, density: 0, strength: 40.0e6}
  steel: {E: 2.1e11, density: 0}
sections:
  strip: {type: rectangle, b: 0.05, t: 0.004}
  wire: {type: circle, d: 0.004}
geometry:
  rods:
    - {name: bow, material: ply, section: strip, arc: {through: [[0, 0, 0], [0.5, 0, 0.3], [1, 0, 0]]},
       segments: 20, rest: straight}
    - {name: string, material: steel, section: wire, line: {start: [0, 0, 0], end: [1, 0, 0]}, segments: 1}
solver: {method: newton, tol: 1.0e-10}
recording: {record_every: 0}
stages:
  - name: string-bow
    description: The bow, bent from a straight strip, pushes its sliding foot out; the string holds it.
    actions:
      - {action: pin, nodes: bow.start}
      - {action: pin, nodes: bow.end, axes: yz}
      - {action: pin, nodes: string.start, axes: y}
      - {action: join, a: [bow.start, bow.end], b: [string.start, string.end]}
"""


def go(tmp_path, text: str):
    p = tmp_path / "s.yaml"
    p.write_text(textwrap.dedent(text))
    result = run(load_scenario(p), out=tmp_path / "s.h5")
    assert result.ok, result.message
    return result


def test_a_bent_bow_is_bending_and_its_straight_string_tensile(tmp_path):
    r = go(tmp_path, BOW)
    s = r.stages[0]
    seg = s.checks.segments
    names = list(s.model.rod_names)
    bow, string = names.index("bow"), names.index("string")
    assert SEGMENT_CLASSES[seg.rod_class[bow]] == "bending"
    assert SEGMENT_CLASSES[seg.rod_class[string]] == "tensile"
    # the string carries what holds the bow: its stress is the reaction of the foot over its area
    N = s.axial_force[s.model.bar_rod == string]
    assert N.size == 1 and N[0] > 0
    assert seg.rod_axial_stress[string] == pytest.approx(N[0] / (np.pi * 0.004**2 / 4), rel=1e-12)
    assert seg.rod_bending_stress[string] == 0.0  # one straight segment: no hinge, nothing bends it
    # the bow: peak |M| / W at its crown far above its (compressive) mean axial stress
    assert seg.rod_axial_stress[bow] < 0
    assert seg.rod_bending_stress[bow] > 10 * abs(seg.rod_axial_stress[bow])
    W = 0.05 * 0.004**2 / 6
    assert seg.rod_bending_stress[bow] == pytest.approx(np.abs(s.bending_moment).max() / W, rel=1e-12)
    assert seg.counts() == {"bending": 1, "tensile": 1, "compressive": 0, "unstressed": 0}


def test_the_threshold_decides_by_the_ratio_of_bending_to_axial_stress(tmp_path):
    """A straight strut pushed along its axis is compressive; with a small sideways load its bending grows
    past |axial| and it becomes a bending segment, exactly where BENDING_RATIO says."""
    from physics.design import segment_summary

    text = """
    name: strut
    materials:
      ply: {E: 5.0e9, density: 0}
    sections:
      strip: {type: rectangle, b: 0.05, t: 0.004}
    geometry:
      rods:
        - {name: strut, material: ply, section: strip, line: {start: [0, 0, 0], end: [1, 0, 0]}, segments: 20,
           rest: straight}
    solver: {method: newton, tol: 1.0e-11}
    recording: {record_every: 0}
    stages:
      - name: clamp
        actions:
          - {action: clamp, nodes: strut.start}
      - name: push
        actions:
          - {action: load, nodes: strut.end, force: [-2.0, 0, 0]}
      - name: side
        actions:
          - {action: load, nodes: strut.end, force: [0, 0, 0.01]}
    """
    r = go(tmp_path, text)
    assert SEGMENT_CLASSES[r.stages[0].checks.segments.rod_class[0]] == "unstressed"  # clamped, no load
    push, side = r.stages[1].checks.segments, r.stages[2].checks.segments
    assert SEGMENT_CLASSES[push.rod_class[0]] == "compressive"
    assert push.rod_axial_stress[0] == pytest.approx(-2.0 / (0.05 * 0.004), rel=1e-9)
    ratio = side.rod_bending_stress[0] / abs(side.rod_axial_stress[0])
    assert ratio > BENDING_RATIO and SEGMENT_CLASSES[side.rod_class[0]] == "bending"
    # the same state judged with a threshold above its ratio is compressive
    s = r.stages[2]
    from physics import evaluate, State

    res = evaluate(s.model, s.supports, s.loads, State(position=s.final_positions))
    assert SEGMENT_CLASSES[segment_summary(s.model, res, ratio=1.01 * ratio).rod_class[0]] == "compressive"
    assert SEGMENT_CLASSES[segment_summary(s.model, res, ratio=0.99 * ratio).rod_class[0]] == "bending"


def test_stored_and_in_the_stage_table(tmp_path):
    r = go(tmp_path, BOW)
    _, stages = store.read_run(tmp_path / "s.h5")
    a = stages[0].attrs
    assert json.loads(a["segment_counts"]) == {"bending": 1, "tensile": 1, "compressive": 0, "unstressed": 0}
    assert a["segment_classes"].split(",") == list(SEGMENT_CLASSES) and a["segment_ratio"] == BENDING_RATIO
    final = store.read_stage(tmp_path / "s.h5", stages[0].key)
    seg = r.stages[0].checks.segments
    assert np.array_equal(final["final/rod_class"], seg.rod_class)
    assert np.array_equal(final["final/rod_axial_stress"], seg.rod_axial_stress)
    assert np.array_equal(final["final/rod_bending_stress"], seg.rod_bending_stress)
    from sequencer.tables import STAGE_HEADER, stage_row

    row = stage_row("s", "newton", True, 1, 0.0, 0.0, 0.0, 0.0, segments=a["segment_counts"])
    assert row[STAGE_HEADER.index("rods_bend/ten/comp")] == "1/1/0"


def test_the_picture_colours_rods_by_class(tmp_path):
    from review.pictures import segment_class_picture

    go(tmp_path, BOW)
    out = segment_class_picture(tmp_path / "s.h5", tmp_path / "classes.png")
    assert out.is_file() and out.stat().st_size > 1000
    from PIL import Image

    img = np.asarray(Image.open(out).convert("RGB")).astype(int)
    # the bow's colour and the string's are both drawn
    from review.pictures import SEGMENT_COLOURS

    for name in ("bending", "tensile"):
        rgb = np.array([int(SEGMENT_COLOURS[name][i:i + 2], 16) for i in (1, 3, 5)])
        assert (np.abs(img - rgb).sum(axis=2) < 30).sum() > 20, name


def test_scenario_history_draws_the_segment_picture(tmp_path, capsys):
    from review.cli import main

    go(tmp_path, BOW)
    assert main([str(tmp_path / "s.h5"), "--plot-segments", "seg.png"]) == 0
    assert (tmp_path / "seg.png").is_file()
    out = capsys.readouterr().out
    assert "rods_bend/ten/comp" in out and "1/1/0" in out
