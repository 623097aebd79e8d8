"""Scenario regression: every scenario in scenarios/ runs and matches its golden numbers.

Each bundled scenario is run through the CLI (``run_scenario_main``), with the
``--set`` overrides in ``OVERRIDES`` where the full scenario is too slow for the
default test run (the pavilion: 20 segments per strip instead of the bundled 60,
run once per session by the ``pavilion_fast`` fixture of conftest.py, which
tests/scenarios/test_pavilion.py reads too). The key numbers and their comparison live in
``sequencer/golden.py`` (shared with ``run-scenario --check``). Per stage we
compare the physics: the final position of a selected node (the middle node of
the first rod), the extent of the final state, the reaction sums along x, y, z,
the largest reaction, the extreme axial forces, the largest bending moment and
the largest utilisation, against ``tests/golden/<scenario>.json``; and that the
stage converged, in about the golden number of iterations.

Tolerances (derived in ``sequencer/golden.py``): floats at relative 1e-6, with
an absolute floor of max(1e-6, 1e3 * tol) times the run's scale of the quantity
(its largest extent, force, moment or utilisation), tol being the stage's solver
tolerance; iteration counts within max(3, 20 %) of the golden count.

Update the goldens (explicitly, and review the diff in the commit):

    BENDFORM_UPDATE_GOLDENS=1 python -m pytest tests/scenarios/test_scenarios.py
"""

from __future__ import annotations

import json
import os
import pathlib

import h5py
import numpy as np
import pytest

import scenarios
from sequencer.cli import run_scenario_main
from sequencer.golden import diff, key_numbers, stage_scales
from conftest import PAVILION_FAST
from scenarios.design.ring import fast_overrides

SCENARIO_DIR = pathlib.Path(scenarios.__file__).parent
GOLDEN_DIR = pathlib.Path(__file__).parent.parent / "golden"
UPDATE = os.environ.get("BENDFORM_UPDATE_GOLDENS") == "1"

# scenario file -> --set overrides for a fast test run (the pavilion's: see conftest.py; the bundled
# file's 60 segments per strip are what the README reports)
OVERRIDES: dict[str, list[str]] = {"pavilion.yaml": PAVILION_FAST,
                                   # 3 instead of 10 segments per bow and foot (one --set per rod entry)
                                   "pavilion_published.yaml": fast_overrides(segments=3)}

ALL = sorted(p.name for p in SCENARIO_DIR.glob("*.yaml") if not p.name.startswith("."))


def run(name: str, tmp_path) -> pathlib.Path:
    out = tmp_path / (name + ".h5")
    args = [name, "-o", str(out), "--quiet"]
    for s in OVERRIDES.get(name, []):
        args += ["--set", s]
    assert run_scenario_main(args) == 0, f"{name} did not pass"
    return out


@pytest.mark.parametrize("name", ALL)
def test_scenario_matches_golden(name, tmp_path, request):
    # the pavilion's fast run is shared with tests/scenarios/test_pavilion.py
    h5 = request.getfixturevalue("pavilion_fast") if name == "pavilion.yaml" else run(name, tmp_path)
    got = key_numbers(h5)
    if OVERRIDES.get(name):  # run-scenario NAME --check applies them itself
        got["overrides"] = OVERRIDES[name]
    assert all(s["converged"] for s in got["stages"].values())
    path = GOLDEN_DIR / (pathlib.Path(name).stem + ".json")
    if UPDATE:
        GOLDEN_DIR.mkdir(exist_ok=True)
        path.write_text(json.dumps(got, indent=1, sort_keys=True) + "\n")
    assert path.is_file(), f"no golden {path.name}; run BENDFORM_UPDATE_GOLDENS=1 pytest {__file__}"
    problems = diff(got, json.loads(path.read_text()), stage_scales(h5))
    assert not problems, f"{name} differs from its golden values:\n  " + "\n  ".join(problems)


def test_diff_is_readable():
    a = {"stages": {"00_x": {"converged": True, "iterations": 3, "probe_node": 1, "probe_position": [0, 0, 1.0],
                             "reaction_sum": [0, 0, 10.0], "max_reaction": 10.0, "axial_min": -1.0,
                             "axial_max": 1.0, "moment_max_abs": 2.0}}}
    b = json.loads(json.dumps(a))
    assert diff(a, b) == []
    b["stages"]["00_x"]["iterations"] = 7
    b["stages"]["00_x"]["probe_position"][2] = 1.001
    d = diff(a, b)
    assert len(d) == 2 and "00_x.iterations: got 3, golden 7 (band +-3)" in d[0] and "probe_position" in d[1]


def test_iterations_are_compared_within_a_band():
    """max(3, 20 %) of the golden count: elastica_drop's 29 against a golden 30 is round-off, a count that
    doubles or a force-free stage that starts iterating is not."""
    def its(n, golden):
        a = {"stages": {"00_x": {"converged": True, "iterations": n}}}
        return diff(a, {"stages": {"00_x": {"converged": True, "iterations": golden}}})

    assert its(29, 30) == [] and its(36, 30) == [] and its(24, 30) == []
    assert its(37, 30) and its(23, 30) and its(60, 30)
    assert its(3, 0) == [] and its(4, 0)
    assert its(61 + 12, 61) == [] and its(61 + 13, 61)  # the pavilion's pull-together: band 12


def _one_stage(probe, reaction_sum=(0.0, 0.0, 10.0)):
    return {"stages": {"04_drop": {"converged": True, "iterations": 3, "probe_node": 32,
                                   "probe_position": list(probe), "reaction_sum": list(reaction_sum),
                                   "max_reaction": 7.2, "axial_min": -8.0, "axial_max": 2.0,
                                   "moment_max_abs": 4.6}}}


def test_zero_up_to_round_off_is_not_a_difference():
    # elastica_drop's crown sits at x = 0: 9.3e-8 m in the golden, 4.0e-8 m on another machine
    # (tol 1e-10, span 2 m); the floor is max(1e-6, 1e3 tol) * span = 2e-6 m
    exp = _one_stage([9.306425864368759e-08, 0.0, 0.7836221335899122])
    got = _one_stage([3.985884456268663e-08, 0.0, 0.783622133589917])
    scales = {"04_drop": {"tol": 1e-10, "span": 2.0}}
    assert diff(got, exp, scales) == []


def test_real_changes_are_still_differences():
    exp = _one_stage([0.0, 0.0, 0.7836], reaction_sum=(0.0, 0.0, 1e-9))
    scales = {"04_drop": {"tol": 1e-10, "span": 2.0}}
    # 10 um at the crown of a 2 m strip is a real change (the discretisation error is 4e-4 m)
    assert "probe_position" in diff(_one_stage([1e-5, 0.0, 0.7836]), exp, scales)[0]
    # a net reaction of 1e-4 N against a force scale of 8 N is not round-off
    assert "reaction_sum" in diff(_one_stage([0.0, 0.0, 0.7836], reaction_sum=(0.0, 0.0, 1e-4)), exp, scales)[0]
    # a stage solved to tol 1e-6 is compared with a floor of 1e-3 * span
    loose = {"04_drop": {"tol": 1e-6, "span": 2.0}}
    near = (0.0, 0.0, 1e-9)
    assert diff(_one_stage([1e-3, 0.0, 0.7836], near), exp, loose) == []
    assert diff(_one_stage([3e-3, 0.0, 0.7836], near), exp, loose) != []


def test_a_force_free_stage_is_judged_against_the_forces_of_the_run():
    """A stage whose forces are round-off (strips laid flat: 4e-10 N) compares them against the forces the
    run carries elsewhere (8 N), not against themselves; a real force there is still a difference."""
    def run_(flat_force, util=0.46):
        return {"stages": {
            "00_flat": {"max_reaction": flat_force, "axial_min": -flat_force, "axial_max": flat_force,
                        "moment_max_abs": flat_force / 2, "max_utilisation": 1e-13},
            "01_bent": {"max_reaction": 7.2, "axial_min": -8.0, "axial_max": 2.0, "moment_max_abs": 4.6,
                        "max_utilisation": util}}}
    scales = {"00_flat": {"tol": 1e-8, "span": 2.0}, "01_bent": {"tol": 1e-8, "span": 2.0}}
    assert diff(run_(4e-10), run_(1.3e-8), scales) == []
    # 1e-3 N against 8 N solved to tol 1e-8: beyond the floor 1e3 * tol * 8 N = 8e-5 N
    d = diff(run_(1e-3), run_(1.3e-8), scales)
    assert len(d) == 4 and all(line.startswith("00_flat.") for line in d) and "moment_max_abs" in " ".join(d)
    # utilisation 1 % higher
    assert diff(run_(4e-10, util=0.4646), run_(4e-10), scales) == ["01_bent.max_utilisation: got 0.4646, golden 0.46 "
                                                                   "(rtol 1e-06, atol 4.6e-06)"]


def test_a_key_missing_on_one_side_is_a_difference():
    a = {"stages": {"00_x": {"converged": True, "max_utilisation": None}}}
    assert diff(a, a) == []
    assert diff(a, {"stages": {"00_x": {"converged": True}}}) == ["00_x.max_utilisation: not in golden"]
    assert diff(a, {"stages": {"00_x": {"converged": True, "max_utilisation": 0.5}}}) == [
        "00_x.max_utilisation: got None, golden 0.5"]


def test_stage_scales_read_the_stage_tolerance_and_span(tmp_path):
    h5 = run("elastica_drop.yaml", tmp_path)
    sc = stage_scales(h5)
    assert set(sc) == set(key_numbers(h5)["stages"])
    assert all(s["tol"] == 1e-10 for s in sc.values())  # the scenario's solver.tol
    assert sc["00_pin-ends"]["span"] == 2.0  # the flat 2 m strip


def test_pavilion_planar_symmetric_and_weight_balanced(tmp_path):
    h5 = run("pavilion_planar.yaml", tmp_path)
    with h5py.File(h5, "r") as f:
        names = [n.decode() if isinstance(n, bytes) else str(n) for n in f["model/rod_names"][()]]
        rod_nodes = f["model/rod_nodes"][()]
        last = f["stages"][sorted(f["stages"])[-1]]
        x = last["final/positions"][()]
        R = last["final/reactions"][()]
        mass = f["model/node_mass"][()]
    # every arch is the first one rotated about the ring axis, to 1e-8 m (round-off of a
    # 10 m ring solved to a residual of 1e-8; each arch is kept in its radial plane)
    for family in ("upper", "lower"):
        idx = [names.index(f"{family}_{i}") for i in range(40)]
        ref = x[rod_nodes[idx[0]][rod_nodes[idx[0]] >= 0]]
        for i, r in enumerate(idx):
            a = -2 * np.pi * i / 40
            rot = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
            xi = x[rod_nodes[r][rod_nodes[r] >= 0]] @ rot.T
            assert np.allclose(xi, ref, rtol=0, atol=1e-8), f"{family}_{i} breaks the rotational symmetry"
    weight = 9.81 * mass.sum()
    assert weight == pytest.approx(40 * (4.5 + 4.4) * 0.25 * 0.0065 * 680 * 9.81, rel=1e-9)
    assert R[:, 2].sum() == pytest.approx(weight, rel=1e-7)
