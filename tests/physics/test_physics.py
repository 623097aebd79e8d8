"""Physics tier: closed-form cases, every solver on the same case, order of accuracy, divergence."""

from __future__ import annotations

import numpy as np
import pytest

from cases import EI, L, cantilever, pinned_elastica, rod
from physics import (DynamicRelaxationSettings, Loads, Material, ModelBuilder, Section, State, Supports,
                     VerletSettings, evaluate, imperfection, settings_for, solve)
from reference import closed_form

ELASTICA = closed_form.pinned_elastica(0.7)


def elastica_errors(segments: int, method: str = "newton", **settings):
    model, supports, loads, state, nodes = pinned_elastica(segments, **settings.pop("case", {}))
    out, report = solve(model, supports, loads, state, settings_for(method, **settings), method=method)
    assert report.converged, report.reason
    x = out.position
    rise = np.abs(x[:, 1]).max()
    e = x[nodes[1]] - x[nodes[0]]
    angle = np.degrees(np.arctan2(abs(e[1]), e[0]))
    P = -evaluate(model, supports, loads, out).reactions[nodes[-1], 0]
    return (rise / ELASTICA.rise - 1, angle / ELASTICA.end_rotation_deg - 1, P / ELASTICA.load - 1), report


def test_published_elastica_numbers_are_the_reference():
    assert ELASTICA.rise == pytest.approx(0.314313, abs=1e-6)
    assert ELASTICA.end_rotation_deg == pytest.approx(64.888, abs=1e-3)
    assert ELASTICA.load == pytest.approx(11.6530, abs=1e-4)


def test_pinned_elastica_newton_matches_closed_form():
    (rise, angle, load), report = elastica_errors(200)
    assert report.stable
    # the first segment lies at s = h/2, where the slope differs from the end slope by h^2/8 P sin(alpha)/EI
    assert abs(rise) < 3e-5 and abs(angle) < 6e-5 and abs(load) < 1e-4


def test_pinned_elastica_converges_at_second_order():
    errors = [abs(elastica_errors(n)[0][2]) for n in (25, 50, 100)]
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(3.6 < r < 4.4 for r in ratios), (errors, ratios)


@pytest.mark.parametrize("alpha", [1.0, 2.0])
def test_cantilever_tip_load_bisshopp_drucker(alpha):
    ref = closed_form.cantilever_tip_load(alpha)
    assert ref.deflection == pytest.approx({1.0: 0.30172, 2.0: 0.49346}[alpha], abs=1e-5)
    errs = []
    for n in (50, 100):
        model, supports, loads, state, nodes = cantilever(n, alpha)
        out, report = solve(model, supports, loads, state)
        assert report.converged, report.reason
        tip = out.position[nodes[-1]]
        errs.append((-tip[1] / ref.deflection - 1, (L - tip[0]) / ref.shortening - 1))
        # the clamp carries the root moment M0 = P x_tip
        M0 = evaluate(model, supports, loads, out).clamp_bending_moment[0]
        assert M0 == pytest.approx(alpha * EI / L**2 * tip[0], rel=2e-2)
    assert abs(errs[1][0]) < 1e-4 and abs(errs[1][1]) < 2e-4
    assert 3.5 < errs[0][0] / errs[1][0] < 4.5  # second order, the clamp included


def test_inextensible_catenary():
    ref = closed_form.catenary(10.0, 12.0)
    assert ref.a == pytest.approx(4.69542, abs=1e-5) and ref.sag == pytest.approx(2.92344, abs=1e-5)
    n = 120
    t = np.linspace(-1.0, 1.0, n + 1)
    pts = np.column_stack([5.0 * t, np.zeros_like(t), 3.5 * (np.abs(t) - 1.0)])  # a taut V to start from
    b = ModelBuilder()
    nodes = b.add_nodes(pts)
    chain = Material(E=1e11, density=1000.0)
    sec = Section.area_only(1e-4)
    for i in range(n):
        b.add_bar(nodes[i], nodes[i + 1], chain, sec, rest_length=12.0 / n)
    model = b.finalize()
    supports = Supports.free(model).pin(nodes[[0, -1]])
    loads = Loads.none(model).with_gravity([0.0, 0.0, -9.81])
    out, report = solve(model, supports, loads, State.initial(model))
    assert report.converged, report.reason
    assert model.hinge_count == 0  # a chain carries no bending term
    sag = -out.position[:, 2].min()
    assert sag == pytest.approx(ref.sag, rel=2e-4)
    w = 1000.0 * 1e-4 * 9.81
    H = abs(evaluate(model, supports, loads, out).reactions[nodes[0], 0])
    assert H == pytest.approx(w * ref.a, rel=1e-3)


def euler_column(case: int, segments: int = 64, shortening: float = 2e-4):
    model, nodes = rod(segments, 1e7)
    top = [L - shortening * L, 0.0, 0.0]
    s = Supports.free(model)
    if case == 1:  # clamped base, free top loaded axially (a roller in x)
        s = s.clamp(model, nodes[0]).pin(nodes[-1], "x", top)
    elif case == 2:
        s = s.pin(nodes[0]).pin(nodes[-1], None, top)
    elif case == 3:
        s = s.clamp(model, nodes[0]).pin(nodes[-1], None, top)
    elif case == 4:
        s = s.clamp(model, nodes[0]).clamp(model, nodes[-1], position=top)
    x = imperfection(model, model.node_position0, nodes, [0.0, 1.0, 0.0], 1e-3 * L)
    return model, s, Loads.none(model), State(x), nodes


@pytest.mark.parametrize("case", [1, 2, 3, 4])
def test_euler_critical_loads(case):
    expected = {1: 2.4674, 2: 9.8696, 3: 20.19, 4: 39.478}[case]
    ref = closed_form.euler_critical_load(case)
    assert ref == pytest.approx(expected, rel=2e-4)
    model, supports, loads, state, nodes = euler_column(case)
    out, report = solve(model, supports, loads, state)
    assert report.converged and report.stable, report.reason
    P = -evaluate(model, supports, loads, out).reactions[nodes[-1], 0]
    assert P == pytest.approx(ref * EI / L**2, rel=2e-3)
    assert np.abs(out.position[:, 1]).max() > 1e-3  # it buckled, past the critical load


ALL_SOLVERS = ["newton", "dynamic_relaxation", "verlet"]


@pytest.mark.parametrize("method", ALL_SOLVERS)
def test_every_solver_finds_the_same_elastica(method):
    """One coarse, stocky case that every solver can do: all agree with Newton's answer."""
    case = {"slenderness": 1e4}
    model, supports, loads, state, nodes = pinned_elastica(12, **case)
    ref, _ = solve(model, supports, loads, state)
    out, report = solve(model, supports, loads, state, settings_for(method, tol=1e-9, max_iter=200_000),
                        method=method)
    assert report.converged, report.reason
    assert np.abs(out.position[:, 1]).max() == pytest.approx(np.abs(ref.position[:, 1]).max(), rel=1e-6)
    assert report.residual <= 1e-9 and report.wall_s > 0 and report.iterations > 0


def test_verlet_over_large_time_step_is_reported_as_divergence():
    model, supports, loads, state, nodes = pinned_elastica(10, slenderness=1e4)
    _, first = solve(model, supports, loads, state, VerletSettings(max_iter=1), method="verlet")
    out, report = solve(model, supports, loads, state, VerletSettings(dt=3.0 * first.stable_dt), method="verlet")
    assert report.diverged and not report.converged
    assert "exceeds the stability estimate" in report.reason


def test_dynamic_relaxation_too_light_masses_are_reported_as_divergence():
    model, supports, loads, state, nodes = pinned_elastica(10, slenderness=1e4)
    out, report = solve(model, supports, loads, state, DynamicRelaxationSettings(mass_factor=0.2),
                        method="dynamic_relaxation")
    assert report.diverged and not report.converged
    assert "stability" in report.reason


def test_straight_column_without_imperfection_does_not_stay_on_the_unstable_branch():
    model, nodes = rod(40, 1e7)
    supports = Supports.free(model).pin(nodes[0]).pin(nodes[-1], position=[0.95 * L, 0.0, 0.0])
    out, report = solve(model, supports, Loads.none(model), State.initial(model))
    assert report.converged, report.reason
    # either it left the saddle and buckled, or it says plainly that it is unstable
    buckled = np.abs(out.position[:, 1]).max() > 0.05
    assert buckled == bool(report.stable), report.reason


def test_a_planar_part_in_an_oblique_plane_stays_in_it():
    """The elastica built in a vertical plane at 30 degrees to x: same answer as in the xy plane, no drift."""
    from physics.solvers.common import planar_parts

    c, s_ = np.cos(np.radians(30)), np.sin(np.radians(30))
    model, nodes = rod(60, 1e7, direction=(c, s_, 0.0))
    supports = Supports.free(model).pin(nodes[0]).pin(nodes[-1], position=[0.7 * c, 0.7 * s_, 0.0])
    x0 = imperfection(model, model.node_position0, nodes, [0.0, 0.0, 1.0], 1e-3)
    parts = planar_parts(model, supports, Loads.none(model), x0)
    assert len(parts) == 1 and abs(parts[0][1] @ [-s_, c, 0.0]) == pytest.approx(1.0)
    out, report = solve(model, supports, Loads.none(model), State(x0))
    assert report.converged and report.stable, report.reason
    off_plane = out.position @ np.array([-s_, c, 0.0])
    assert np.abs(off_plane).max() < 1e-12
    ref, _ = solve(*pinned_elastica(60)[:4])
    assert out.position[:, 2].max() == pytest.approx(ref.position[:, 1].max(), rel=1e-9)


@pytest.mark.parametrize("case", ["elastica", "cantilever"])
def test_linear_solver_backends_agree(case):
    """Newton with CHOLMOD and with SuperLU finds the same equilibrium (the backend is only speed)."""
    from physics import linalg

    if not linalg.has_cholmod():
        pytest.skip("CHOLMOD is not installed (pip install '.[fast]' after apt-get install libsuitesparse-dev)")
    args = pinned_elastica(50)[:4] if case == "elastica" else cantilever(50, 2.0)[:4]
    a, ra = solve(*args, settings_for("newton", linear_solver="superlu"))
    b, rb = solve(*args, settings_for("newton", linear_solver="cholmod"))
    assert ra.converged and rb.converged and ra.stable and rb.stable
    np.testing.assert_allclose(b.position, a.position, rtol=0, atol=1e-9)
