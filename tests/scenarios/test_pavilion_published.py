"""The ring as published (scenarios/pavilion_published.yaml, written by scenarios/design/ring.py).

The generator: deterministic, the bundled file is its output, the pattern has no two pairs alike and more
than 500 distinct part lengths. One run at 3 segments per bow and foot part (the bundled file has 10;
about a minute here): every stage converges, every bow is classed bending by the per-rod summary, every
string pulls (tension) while its bows push (compression), and the cut files count at least 500 distinct
parts. The strings are not classed tensile: their hinges bend with the bows (a few MPa against a tension of
tenths of a MPa), which the scenario's header states.
"""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

import scenarios
from review import fabrication
from scenarios.design import ring as design
from sequencer import store
from sequencer.cli import run_scenario_main

YAML = pathlib.Path(scenarios.__file__).parent / "pavilion_published.yaml"
FAST_SEGMENTS = 3


def test_generator_is_deterministic_and_wrote_the_bundled_file():
    r = design.Ring()
    text = design.scenario_text(r)
    assert text == design.scenario_text(design.Ring())
    assert text == YAML.read_text(), "scenarios/pavilion_published.yaml differs: python3 -m scenarios.design.ring"
    other = design.scenario_text(design.Ring(bow_excess=0.08))
    assert other != text and "bow_excess=0.08" in other


def test_the_pattern_shifts_so_no_two_pairs_are_alike():
    r = design.Ring()
    sa, sb = design.connections(r)
    assert sa.shape == (40, 7)
    gaps = np.abs(sa[:, None, :] - sa[None, :, :]).max(axis=2) + np.eye(40)
    assert gaps.min() > 1e-3  # every pair's connections differ from every other's by more than 1 mm somewhere
    lengths = design.part_lengths(r)
    assert np.allclose(lengths.sum(axis=1), 10.0)
    assert design.distinct_lengths(r) == 640
    role = design.roles(r)
    bow_minus_string = lengths[0::2, 1:-1] - lengths[1::2, 1:-1]  # strip a's part against strip b's
    assert np.allclose(np.where(role[0::2, 1:-1] == "bow", 1, -1) * bow_minus_string, r.bow_excess)


def test_bad_parameters_are_refused_by_name():
    with pytest.raises(ValueError, match="strips"):
        design.Ring(strips=7).check()
    with pytest.raises(ValueError, match="strip_length"):
        design.Ring(strip_length=3.0).check()


@pytest.fixture(scope="module")
def fast_run(tmp_path_factory) -> pathlib.Path:
    out = tmp_path_factory.mktemp("published") / "pavilion_published.h5"
    args = [str(YAML), "-o", str(out), "--quiet"]
    for o in design.fast_overrides(segments=FAST_SEGMENTS):
        args += ["--set", o]
    assert run_scenario_main(args) == 0
    return out


def test_fast_run_bows_bend_strings_pull_and_500_distinct_parts(fast_run):
    model = store.read_model(fast_run)
    names = [n.decode() for n in model["rod_names"]]
    role = np.array([design.roles(design.Ring())[2 * int(n[1:3]) + "ab".index(n[3]), int(n.split("_")[1])]
                     for n in names])
    _, stages = store.read_run(fast_run)
    assert [s.attrs["name"] for s in stages] == ["lay-flat", "bend", "pull-together", "couple", "self-weight"]
    assert all(s.attrs["converged"] and s.attrs["passed"] for s in stages)
    for st in stages[3:]:
        d = store.read_stage(fast_run, st.key)
        codes = st.attrs["segment_classes"].split(",")
        cls = np.array(codes)[d["final/rod_class"]]
        axial, bending = d["final/rod_axial_stress"], d["final/rod_bending_stress"]
        bows, strings = role == "bow", role == "string"
        assert bows.sum() == strings.sum() == 240
        assert (cls[bows] == "bending").all(), st.attrs["name"]
        assert (axial[bows] < 0).all() and (axial[strings] > 0).all(), st.attrs["name"]
        assert bending[strings].max() < bending[bows].min()
    parts = fabrication.parts(fast_run)
    s = fabrication.summary(parts)
    assert s.parts == 640 and s.distinct_outlines >= 500
