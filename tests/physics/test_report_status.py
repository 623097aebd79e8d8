"""A solve's status is data (physics.Status on Report.status), the reason its sentence for people."""

from __future__ import annotations

import numpy as np
import pytest

from cases import DIVERGING_VERLET
from physics import (DynamicRelaxationSettings, Loads, Material, ModelBuilder, NewtonSettings, Report, Section, State,
                     Status, Supports, VerletSettings, solve)


def _cantilever(segments: int = 10):
    b = ModelBuilder()
    rod = b.add_rod([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], Material(E=1e10, density=500.0), Section.circle(0.01),
                    segments=segments, rest="straight")
    model = b.finalize()
    nodes = b.rod_nodes(rod)
    supports = Supports.free(model).pin(nodes[0]).clamp(model, nodes[0]).pin(nodes, axes="z")
    loads = Loads.none(model).with_force(nodes[-1], [0.0, -1.0, 0.0])
    return model, supports, loads, State.initial(model)


def test_a_report_status_agrees_with_converged_and_diverged():
    kw = dict(solver="x", reason="words", iterations=1, residual=0.0, wall_s=0.0)
    assert Report(converged=True, **kw).status is Status.CONVERGED
    assert Report(converged=False, diverged=True, **kw).status is Status.DIVERGED
    assert Report(converged=False, **kw).status is Status.NOT_CONVERGED
    assert Report(converged=True, status="round-off floor", **kw).status is Status.ROUND_OFF
    with pytest.raises(ValueError, match="status 'diverged'"):
        Report(converged=True, status=Status.DIVERGED, **kw)
    with pytest.raises(ValueError, match="status 'converged'"):
        Report(converged=False, status=Status.CONVERGED, **kw)


def test_newton_says_converged_at_tol_and_at_the_round_off_floor_below_it():
    model, supports, loads, state = _cantilever()
    _, rep = solve(model, supports, loads, state, NewtonSettings(tol=1e-9))
    assert rep.status is Status.CONVERGED and rep.converged and rep.residual <= 1e-9
    _, rep = solve(model, supports, loads, state, NewtonSettings(tol=1e-30))
    assert rep.status is Status.ROUND_OFF and rep.converged and rep.residual > 1e-30
    assert "round-off floor" in rep.reason  # the sentence says it too


def test_explicit_solvers_say_iteration_limit_and_diverged():
    model, supports, loads, state = _cantilever()
    _, rep = solve(model, supports, loads, state, DynamicRelaxationSettings(max_iter=3), method="dynamic_relaxation")
    assert rep.status is Status.ITERATION_LIMIT and not rep.converged and not rep.diverged
    _, first = solve(model, supports, loads, state, VerletSettings(max_iter=1), method="verlet")
    _, rep = solve(model, supports, loads, state, VerletSettings(dt=3.0 * first.stable_dt), method="verlet")
    assert rep.status is Status.DIVERGED and rep.diverged


def test_a_stage_carries_its_solve_as_one_report(tmp_path):
    from sequencer import load_scenario, run

    p = tmp_path / "div.yaml"
    p.write_text(DIVERGING_VERLET)
    first, last = run(load_scenario(p)).stages
    assert first.status in (Status.CONVERGED, Status.ROUND_OFF) and first.converged
    assert last.status is Status.DIVERGED and not last.converged and last.report.diverged
    assert (last.solver, last.iterations, last.reason) == (last.report.solver, last.report.iterations,
                                                           last.report.reason)
    assert np.array_equal(last.history["residual"], last.report.history["residual"])
