"""Nonsense is never reported as converged (physics side).

An equilibrium of the model can still be no structure: a support moved ten lengths away is an exact
equilibrium of linear springs (0 iterations, residual 0, strain 9). Newton refuses such states, never
calls a non-finite state converged, warns about members strained beyond their material's elastic range,
and runs its stability test also when convergence comes on the last allowed iteration.
"""

from __future__ import annotations

import numpy as np
import pytest

from cases import DIVERGING_VERLET, pinned_elastica, rod
from physics import Loads, Material, ModelBuilder, NewtonSettings, Section, State, Supports, evaluate, solve
from physics.solvers.common import ELASTIC_STRAIN, STRAIN_LIMIT


def _stretched(to: float):
    """A pinned-pinned rod of length 1 whose far end is moved to x = ``to``."""
    model, nodes = rod(16)
    supports = Supports.free(model).pin(nodes[0]).pin(nodes[-1], position=[to, 0.0, 0.0])
    return solve(model, supports, Loads.none(model), State.initial(model))


def test_a_strip_stretched_to_ten_times_its_length_is_not_converged():
    state, report = _stretched(10.0)
    assert not report.converged
    assert "implausible equilibrium: axial strain reached 9" in report.reason
    assert f"limit {STRAIN_LIMIT:g}" in report.reason
    assert report.stable is None and not report.warnings


def test_a_strain_beyond_the_elastic_range_converges_with_a_warning():
    state, report = _stretched(1.5)
    assert report.converged, report.reason
    assert len(report.warnings) == 1 and "axial strain 0.5" in report.warnings[0]
    assert f"({ELASTIC_STRAIN:g};" in report.warnings[0]


def test_the_elastic_range_is_the_material_strength_over_E_when_given():
    b = ModelBuilder()
    steel = Material(E=200e9, density=0.0, strength=400e6)  # elastic to 0.2 %
    b.add_rod([[0, 0, 0], [1, 0, 0]], steel, Section.rectangle(0.02, 0.001), segments=8, rest="straight")
    model = b.finalize()
    n = model.rod_node_list[0]
    for to, warned in ((1.001, False), (1.01, True)):
        supports = Supports.free(model).pin(n[0]).pin(n[-1], position=[to, 0.0, 0.0])
        _, report = solve(model, supports, Loads.none(model), State.initial(model))
        assert report.converged and bool(report.warnings) == warned, (to, report.warnings)
    assert "(0.002;" in report.warnings[0]


def test_an_ordinary_converged_state_has_no_warning():
    model, supports, loads, state, _ = pinned_elastica(50)
    _, report = solve(model, supports, loads, state)
    assert report.converged and report.warnings == []


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_a_non_finite_state_is_never_converged():
    """A support moved by 1e300 m: today 'converged' with residual NaN and NaN positions."""
    b = ModelBuilder()
    b.add_rod([[0, 0, 0], [1, 0, 0]], Material(E=2e11, density=0.0), Section.rectangle(0.02, 0.001), segments=8,
              rest="straight")
    model = b.finalize()
    n = model.rod_node_list[0]
    supports = Supports.free(model).clamp(model, n[0]).pin(n[-1], axes="x", position=[1e300, 0.0, 0.0])
    loads = Loads.none(model).with_force(n[-1], [0.0, 0.0, 1.0])
    state, report = solve(model, supports, loads, State.initial(model))
    assert not report.converged
    assert "non-finite" in report.reason
    assert np.all(np.isfinite(state.position))  # the last good state, not the blown-up one


def test_convergence_on_the_last_allowed_iteration_still_tests_stability():
    model, supports, loads, state, _ = pinned_elastica(50)
    _, free_run = solve(model, supports, loads, state)
    assert free_run.converged and free_run.increments == 1
    budget = free_run.iterations  # converges exactly when the budget runs out
    _, report = solve(model, supports, loads, state, NewtonSettings(max_iter=budget))
    assert report.converged and report.iterations == budget
    assert report.stable is True
    out = evaluate(model, supports, loads, _)
    assert np.all(np.isfinite(out.reactions))


def test_a_diverged_stage_stores_its_last_good_state_not_the_blown_up_one(tmp_path):
    """Verlet at a time step 5000x its stability estimate blows up; the stage's stored state is the start."""
    from sequencer import load_scenario, run

    p = tmp_path / "div.yaml"
    p.write_text(DIVERGING_VERLET)
    r = run(load_scenario(p), tmp_path / "div.h5")
    stage = r.stages[-1]
    assert not stage.converged and "diverged" in stage.reason and "last converged one (the stage start)" in stage.reason
    assert np.array_equal(stage.final_positions, r.stages[0].final_positions)
    assert np.abs(stage.reactions).max() < 1.0  # the weight, 0.03 N, not a blown-up 1e6 N


def test_a_stage_at_the_round_off_floor_far_above_its_tol_says_so(tmp_path, capsys):
    """elastica.yaml at 1000 segments with tol 1e-12: its forces cannot resolve that; the stage converges at
    the floor (it no longer fails after 1300 iterations) and the CLI warns once per stage."""
    from sequencer.cli import run_scenario_main

    rc = run_scenario_main(["elastica.yaml", "-o", str(tmp_path / "e.h5"), "--quiet", "--set",
                            "geometry.rods.0.segments=1000", "--set", "solver.tol=1e-12"])
    err = capsys.readouterr().err
    assert rc == 0
    assert err.count("stage 1 'buckle': converged at the round-off floor") == 1, err
