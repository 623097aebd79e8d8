"""Reliability of the explicit solvers across the stability map (see benchmarks/stability.py).

Past the stability estimate an explicit integrator must *report* divergence
(``diverged`` True, ``converged`` False, the cause naming the time step and
the stability estimate), never hand back garbage as a result. With default
settings it must not diverge anywhere in the slenderness range
E A L^2 / E I = 1e2 .. 1e8. Small models (8 segments) and small step budgets
keep this in the normal test run; timings are never asserted.
"""

from __future__ import annotations

import numpy as np
import pytest

from physics import Loads, Material, ModelBuilder, Section, State, Supports, imperfection, settings_for, solve

SEGMENTS = 8
SLENDERNESS = [1e2, 1e4, 1e6, 1e8]


def _rod(S: float):
    """L = 1, EI = 1, EA = S."""
    E = 1e6
    b = ModelBuilder()
    rod = b.add_rod([[0, 0, 0], [1, 0, 0]], Material(E=E, density=1.0), Section(A=S / E, I=1 / E, c=0.01),
                    segments=SEGMENTS, rest="straight")
    return b.finalize(), b.rod_nodes(rod)


def pinned(S: float):
    """Pinned-pinned rod pushed to a chord of 0.7 L (a buckling elastica)."""
    m, nodes = _rod(S)
    s = Supports.free(m).pin(nodes[0]).pin(nodes[-1], position=[0.7, 0, 0])
    return m, s, Loads.none(m), State(imperfection(m, m.node_position0, nodes, [0, 1, 0], 1e-3))


def cantilever(S: float):
    """Clamped rod with a tip load P L^2 / EI = 1."""
    m, nodes = _rod(S)
    s = Supports.free(m).clamp(m, nodes[0])
    return m, s, Loads.none(m).with_force(nodes[-1], [0, -1.0, 0]), State(m.node_position0.copy())


def _assert_reported_divergence(state, report):
    assert report.diverged, report.reason
    assert not report.converged
    assert report.reason.startswith("diverged"), report.reason
    assert "time step" in report.reason and "stability estimate" in report.reason, report.reason


@pytest.mark.parametrize("S", SLENDERNESS)
@pytest.mark.parametrize("factor", [2.0, 4.0])
def test_verlet_past_its_stability_estimate_reports_divergence(S, factor):
    args = pinned(S)
    _, first = solve(*args, settings_for("verlet", max_iter=1), method="verlet")
    assert np.isfinite(first.stable_dt) and first.stable_dt > 0
    state, report = solve(*args, settings_for("verlet", dt=factor * first.stable_dt, max_iter=2000), method="verlet")
    _assert_reported_divergence(state, report)


@pytest.mark.parametrize("S", SLENDERNESS)
@pytest.mark.parametrize("mass_factor", [0.25, 0.1])  # time step 2x and 3.2x the stability estimate
def test_dynamic_relaxation_below_the_mass_limit_reports_divergence(S, mass_factor):
    state, report = solve(*pinned(S), settings_for("dynamic_relaxation", mass_factor=mass_factor, max_iter=2000),
                          method="dynamic_relaxation")
    _assert_reported_divergence(state, report)


@pytest.mark.parametrize("method", ["verlet", "dynamic_relaxation"])
@pytest.mark.parametrize("S", SLENDERNESS)
@pytest.mark.parametrize("case", [
    pinned,
    cantilever,
])
def test_default_settings_do_not_diverge_across_slenderness(case, S, method):
    # only max_iter is changed from the defaults: a short run must not blow up
    state, report = solve(*case(S), settings_for(method, max_iter=1500), method=method)
    assert not report.diverged, report.reason
    assert np.all(np.isfinite(state.position))
    assert np.abs(state.position).max() < 2.0  # a rod of length 1 stays near where it was
