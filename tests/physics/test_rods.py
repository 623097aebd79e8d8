"""Rods with a material frame (discrete elastic rods): derivatives, then closed forms.

Unit tier: every block of the hinge's gradient and Hessian against finite
differences of its energy along the solver's own step (``advance``), for an
ordinary hinge, one whose second segment runs against the rod's direction,
and a clamp's ghost hinge; then the whole system of a bent, twisted,
pre-curved rod. Physics tier: each case against an independent reference in
``reference.closed_form`` and at second order under refinement.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from physics import (Loads, Material, ModelBuilder, NewtonSettings, Section, State, Supports, evaluate,
                     imperfection, solve)
from physics.solvers.common import initial_position, prepare
from physics.system import System
from reference import closed_form
from physics.terms.rods import FramedRods, advance_directors

E, G = 1e10, 4e9
L = 1.0


def strip(segments: int, b: float = 0.02, t: float = 0.004, normal=(0.0, 0.0, 1.0), section=None):
    """A straight strip along x, its wide face looking along ``normal``."""
    builder = ModelBuilder()
    sec = section or Section.rectangle(b, t)
    r = builder.add_rod([[0.0, 0.0, 0.0], [L, 0.0, 0.0]], Material(E=E, G=G), sec, segments=segments,
                        normal=normal, rest="straight")
    model = builder.finalize()
    return model, builder.rod_nodes(r), sec


def coordinates(model, state) -> np.ndarray:
    return initial_position(model, state)


# ----------------------------------------------------------------- unit tier
def _element(ghost: bool, sign: float, seed: int):
    rng = np.random.default_rng(seed)
    P = np.array([[0, 0, 0], [1.0, 0.1, 0.05], [1.9, 0.5, 0.2]]) + 0.1 * rng.standard_normal((3, 3))
    t = [(P[1] - P[0]) / np.linalg.norm(P[1] - P[0]), (P[2] - P[1]) / np.linalg.norm(P[2] - P[1])]
    d = []
    for tk in t:
        v = rng.standard_normal(3)
        v -= v @ tk * tk
        d.append(v / np.linalg.norm(v))
    X = np.vstack([P, d])
    lever = [[0.9, 1.1 * sign]]
    stiff = dict(l_bar=[0.8], EI=[[2.0, 5.0]], GJ=[1.3], rest=[[0.05, -0.1, 0.2]])
    if ghost:
        gt = t[0] + np.array([0.0, 0.2, 0.0])
        gt /= np.linalg.norm(gt)
        gd = d[0] - d[0] @ gt * gt
        term = FramedRods([[-1, 1, 2]], [[-1, 4]], lever, ghost_t=[gt], ghost_d1=[gd / np.linalg.norm(gd)], **stiff)
    else:
        term = FramedRods([[0, 1, 2]], [[3, 4]], lever, **stiff)
    return X, term


def _advance(X, delta, term):
    """The solver's step on one element: nodes add, directors are transported and turned."""
    Y = X.copy()
    Y[:3] += delta[:9].reshape(3, 3)
    for a, b, row, j in ((0, 1, 3, 0), (1, 2, 4, 1)):
        t_old = (X[b] - X[a]) / np.linalg.norm(X[b] - X[a])
        t_new = (Y[b] - Y[a]) / np.linalg.norm(Y[b] - Y[a])
        Y[row] = advance_directors(X[row][None], t_old[None], t_new[None], np.array([delta[9 + j] / term.lever[0, j]]))[0]
    return Y


@pytest.mark.parametrize("ghost,sign", [(False, 1.0), (False, -1.0), (True, 1.0)])
def test_hinge_gradient_and_hessian_match_finite_differences(ghost, sign):
    X, term = _element(ghost, sign, seed=1)
    energy = lambda d: term.energy(_advance(X, d, term))
    g = term.element_gradient(X)[0][0]
    H = term.element_hessian(X)[0]
    keep = term.element_dofs()[0] >= 0
    I = np.eye(11)
    h = 1e-6
    g_fd = np.array([(energy(h * I[i]) - energy(-h * I[i])) / (2 * h) for i in range(11)])
    assert np.abs(g - g_fd)[keep].max() < 1e-8 * np.abs(g_fd).max()

    def hessian_fd(h):
        out = np.zeros((11, 11))
        for i in range(11):
            for j in range(11):
                a, b = h * I[i], h * I[j]
                out[i, j] = (energy(a + b) - energy(a - b) - energy(b - a) + energy(-a - b)) / (4 * h * h)
        return out[np.ix_(keep, keep)]

    err1 = np.abs(H[np.ix_(keep, keep)] - hessian_fd(8e-4)).max()
    err2 = np.abs(H[np.ix_(keep, keep)] - hessian_fd(4e-4)).max()
    scale = np.abs(H).max()
    assert err2 < 1e-6 * scale
    assert 3.0 < err1 / err2 < 5.0  # the difference is the quotient's own O(h^2) error: the Hessian is exact
    assert np.abs(H - H.T).max() < 1e-12 * scale
    if ghost:  # nothing depends on the ghost's missing node and angle
        assert not np.any(g[~keep]) and not np.any(H[~keep]) and not np.any(H[:, ~keep])


@pytest.mark.parametrize("ghost,sign", [(False, 1.0), (False, -1.0), (True, 1.0)])
def test_one_pass_stress_hessian_is_the_per_strain_hessians_weighted(ghost, sign):
    """element_hessian sums c_k (q_k - q_k0) Hessian(q_k) in one pass over weighted vectors; the
    per-strain Hessians of ``_derivatives`` contracted with the stresses are the reference."""
    for seed in range(6):
        X, term = _element(ghost, sign, seed=seed)
        term.rest = term.rest + np.array([[0.3, -0.4, 0.5]]) * (seed - 2)  # stresses of either sign
        q, _, H = term._derivatives(X, hessian=True)
        ref = np.einsum("ek,ekpq->epq", term.c * (q - term.rest), H)
        _, _, W = term._derivatives(X, hessian=True, weighted=True)
        assert np.abs(ref).max() > 0.1
        assert np.abs(W - ref).max() < 1e-14 * np.abs(ref).max()


def _elements(split: bool):
    """Nine hinges of ``_element`` (ordinary, reversed, ghost; stresses of either sign) in one term, each on
    its own coordinates; ``split``: as rigid joints (``middle2``) whose second node coincides with B."""
    parts = [_element(ghost, sign, seed) for seed in range(3) for ghost, sign in ((False, 1.0), (False, -1.0),
                                                                                   (True, 1.0))]
    X = np.vstack([x for x, _ in parts])
    at = lambda k, v: np.where(np.asarray(v) >= 0, np.asarray(v) + 5 * k, -1)  # noqa: E731
    nodes = np.vstack([at(k, t.nodes) for k, (_, t) in enumerate(parts)])
    cat = lambda name: np.vstack([getattr(t, name) for _, t in parts])  # noqa: E731
    rest = cat("rest") + 0.3 * np.cos(np.arange(27.0)).reshape(9, 3)
    term = FramedRods(nodes, np.vstack([at(k, t.rows) for k, (_, t) in enumerate(parts)]), cat("lever"),
                      np.concatenate([t.l_bar for _, t in parts]), cat("EI"),
                      np.concatenate([t.GJ for _, t in parts]), rest, cat("ghost_t"), cat("ghost_d1"),
                      middle2=nodes[:, 1] if split else None)
    return X, term


@pytest.mark.parametrize("split", [False, True])
@pytest.mark.parametrize("chunk", [2, 2048])
def test_element_derivatives_are_the_per_strain_reference(split, chunk, monkeypatch):
    """The component-major gradient and Hessian (exact and Gauss-Newton, in passes of ``chunk`` elements)
    against ``sum_k s_k grad q_k``, ``sum_k c_k grad q_k grad q_k^T + s_k Hessian(q_k)`` of the element-major,
    per-strain ``_derivatives``, mapped onto a rigid joint's 14 dofs with ``split``."""
    import physics.terms.rods as rods

    monkeypatch.setattr(rods, "CHUNK", chunk)
    X, term = _elements(split)
    q, grad, H = term._derivatives(X, hessian=True)
    s = term.c * (q - term.rest)
    g_ref = np.einsum("ek,ekp->ep", s, grad)
    gn_ref = np.einsum("ek,ekp,ekq->epq", term.c, grad, grad)
    h_ref = gn_ref + np.einsum("ek,ekpq->epq", s, H)
    if split:
        g_ref, gn_ref, h_ref = g_ref @ rods._SPLIT, rods._SPLIT.T @ gn_ref @ rods._SPLIT, rods._SPLIT.T @ h_ref @ rods._SPLIT
    g, s_out = term.element_gradient(X)
    assert g.shape == g_ref.shape and np.abs(s_out - s).max() <= 1e-13 * np.abs(s).max()
    for got, ref in ((g, g_ref), (term.element_hessian(X), h_ref), (term.element_hessian(X, gauss_newton=True), gn_ref)):
        scale = np.abs(ref).reshape(9, -1).max(axis=1)
        assert scale.min() > 1e-3
        assert np.all(np.abs(got - ref).reshape(9, -1).max(axis=1) <= 1e-12 * scale)
    assert term.energy(X) == pytest.approx(0.5 * np.sum(term.c * (q - term.rest) ** 2), rel=1e-14)


def test_element_hessian_held_by_a_caller_is_not_overwritten():
    """The element Hessians of one call are not changed by the next (each call returns its own array)."""
    X, term = _elements(split=True)
    H1 = term.element_hessian(X)
    kept = H1.copy()
    Y = X.copy()
    Y[::5] += 0.05
    H2 = term.element_hessian(Y)
    assert H2 is not H1 and np.array_equal(H1, kept) and not np.allclose(H2, H1)
    view = H2.reshape(-1)
    H3 = term.element_hessian(X)
    assert np.array_equal(H3, kept) and not np.shares_memory(H3, view)
    import copy
    import pickle

    for other in (copy.deepcopy(term), pickle.loads(pickle.dumps(term))):  # without the scratch arrays
        assert np.array_equal(other.element_hessian(X), kept)


def test_system_forces_and_hessian_of_a_bent_twisted_precurved_rod():
    """The whole system (axial, framed hinges, a framed clamp, a twist hold, a link) along ``advance``."""
    builder = ModelBuilder()
    s = np.linspace(0.0, 1.0, 9)
    pts = np.column_stack([s, 0.2 * np.sin(2 * s), 0.1 * s**2])
    mat = Material(E=1e6, G=4e5)
    r = builder.add_rod(pts, mat, Section.rectangle(0.05, 0.01), normal=[0.0, 0.3, 1.0], rest="given")
    r2 = builder.add_rod([[0.0, 1.0, 0.0], [0.5, 0.02, 0.0]], mat, Section.circle(0.02), segments=3)
    model = builder.finalize()
    nodes = builder.rod_nodes(r)
    model, _ = model.with_links([[nodes[4], builder.rod_nodes(r2)[-1]]], [50.0])
    supports = (Supports.free(model).clamp(model, nodes[0]).pin(builder.rod_nodes(r2)[0])
                .hold_twist(model, [nodes[-1]], [[-1.0, 0.0, 0.0]], [[0.0, 0.0, 1.0]]))
    loads = Loads.none(model).with_force(nodes[-1], [0.0, 0.3, -0.2])
    _check_system_derivatives(model, supports, loads)


def test_system_derivatives_with_a_rigid_frame_joint_between_crossing_strips():
    """Two framed strips crossing at 40 degrees, their crossing nodes linked and their frames joined."""
    builder = ModelBuilder()
    mat = Material(E=1e6, G=4e5)
    sec = Section.rectangle(0.05, 0.01)
    r1 = builder.add_rod([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], mat, sec, segments=4, normal=[0, 0, 1])
    c, s_ = np.cos(np.radians(40)), np.sin(np.radians(40))
    r2 = builder.add_rod([[0.5 - 0.5 * c, -0.5 * s_, 0.0], [0.5 + 0.5 * c, 0.5 * s_, 0.0]], mat, sec, segments=4,
                         normal=[0, 0.2, 1])
    model = builder.finalize()
    a, b = builder.rod_nodes(r1)[2], builder.rod_nodes(r2)[2]
    model, _ = model.with_links([[a, b]], [80.0])
    e1, e2 = 1, 4 + 2  # rod 1's segment into its middle node, rod 2's segment out of its middle node
    nodes = np.array([[builder.rod_nodes(r1)[1], a, b, builder.rod_nodes(r2)[3]]])
    probe = FramedRods(nodes[:, [0, 1, 3]], model.node_count + np.array([[e1, e2]]), [[0.25, 0.25]], [0.25],
                       [[3.0, 5.0]], [2.0], [[0.0, 0.0, 0.0]], middle2=nodes[:, 2])
    rest = probe.strains(coordinates(model, State.initial(model)))
    assert abs(rest[0, 0]) + abs(rest[0, 1]) > 0.1  # a joint at an angle: a large rest curvature
    model, _ = model.with_frame_joints(nodes, [[e1, e2]], [[1.0, 1.0]], [[3.0, 5.0, 2.0]], rest, [0.25])
    supports = Supports.free(model).clamp(model, builder.rod_nodes(r1)[0]).pin(builder.rod_nodes(r2)[0])
    loads = Loads.none(model).with_force(builder.rod_nodes(r2)[-1], [0.0, 0.0, -0.5])
    _check_system_derivatives(model, supports, loads)


def _check_system_derivatives(model, supports, loads):
    rng = np.random.default_rng(3)
    X = coordinates(model, State.initial(model))
    prob = prepare(model, supports, loads, X, NewtonSettings(keep_planar=False))
    system = prob.system
    free = prob.free_flat
    X = system.advance(X, free, 0.02 * rng.standard_normal(int(free.sum())))  # bent and twisted off rest
    f, _ = system.forces(X)
    K = system.hessian(X, prob.dof_index).toarray()
    energy = lambda d: system.energy(system.advance(X, free, d))
    m = int(free.sum())
    h = 1e-6
    I = np.eye(m)
    g_fd = np.array([(energy(h * I[i]) - energy(-h * I[i])) / (2 * h) for i in range(m)])
    assert np.abs(-f.reshape(-1)[free] - g_fd).max() < 1e-6 * np.abs(g_fd).max()
    # the Hessian against second differences of the energy along the same step (differences of the
    # forces would add a term proportional to the torque: each step carries its own reference frame)
    h = 1e-4
    E0 = energy(np.zeros(m))
    Ei = np.array([energy(h * I[i]) for i in range(m)])
    H_fd = np.empty((m, m))
    for i in range(m):
        for j in range(i, m):
            H_fd[i, j] = H_fd[j, i] = (energy(h * (I[i] + I[j])) - Ei[i] - Ei[j] + E0) / (h * h)
    H_fd_c = np.diag([(energy(h * I[i]) - 2 * E0 + energy(-h * I[i])) / (h * h) for i in range(m)])
    off = ~np.eye(m, dtype=bool)
    scale = np.abs(K).max()
    assert np.abs(K - H_fd)[off].max() < 2e-3 * scale  # forward differences: O(h) off the diagonal
    assert np.abs(np.diag(K) - np.diag(H_fd_c)).max() < 1e-5 * scale


# -------------------------------------------------------------- physics tier
def test_rectangle_section_gives_both_axes_and_the_torsion_constant():
    sec = Section.rectangle(0.1, 0.0065)
    assert sec.I == pytest.approx(0.1 * 0.0065**3 / 12) and sec.I2 == pytest.approx(0.0065 * 0.1**3 / 12)
    assert sec.J == pytest.approx(closed_form.rectangle_torsion_constant(0.1, 0.0065), rel=1e-12)
    assert Section.circle(0.01).J == pytest.approx(2 * Section.circle(0.01).I)
    assert Material(E=2.6e9, nu=0.3).shear_modulus == pytest.approx(1e9)


def _cantilever_tip(segments: int) -> np.ndarray:
    model, nodes, sec = strip(segments)
    supports = Supports.free(model).clamp(model, nodes[0])
    P = 1e-4 * E * sec.I / L**2
    loads = Loads.none(model).with_force(nodes[-1], P * np.array([0.0, 1.0, 1.0]) / np.sqrt(2))
    out, report = solve(model, supports, loads, None, NewtonSettings(tol=1e-10))
    assert report.converged and report.stable, report.reason
    tip = out.position[nodes[-1]]
    return np.array([tip[2] / closed_form.cantilever_small_deflection(P / np.sqrt(2), L, E * sec.I),
                     tip[1] / closed_form.cantilever_small_deflection(P / np.sqrt(2), L, E * sec.I2)])


def test_cantilever_strip_tip_load_between_the_axes():
    """A tip load at 45 degrees deflects along each principal axis by P L^3 / (3 E I) of that axis."""
    coarse, fine = _cantilever_tip(50) - 1.0, _cantilever_tip(100) - 1.0
    assert np.all(np.abs(fine) < 6e-5)
    assert np.all((3.8 < coarse / fine) & (coarse / fine < 4.2))  # second order
    assert np.all(np.abs((4.0 * fine - coarse) / 3.0) < 1e-6)  # Richardson: the limit is the closed form


def test_pure_torsion_torque_is_GJ_phi_over_L():
    model, nodes, sec = strip(40)
    phi = 1e-3
    supports = Supports.free(model).clamps(model, [nodes[0], nodes[-1]]).turned([nodes[-1]], phi)
    out, report = solve(model, supports, Loads.none(model), None, NewtonSettings(tol=1e-12))
    assert report.converged, report.reason
    torque = evaluate(model, supports, Loads.none(model), out).hinge_moment[:, 2]
    ref = closed_form.torsion_torque(G * sec.J, phi, L)
    # the far clamp's tangent points into the rod (-x): turning it by +phi twists the strip by -phi
    assert np.abs(-torque / ref - 1.0).max() < 1e-6
    assert np.abs(out.position[:, 1:]).max() < 1e-12  # pure torsion: the axis stays straight


def _lowest_eigenvalue(model, supports, loads, state) -> float:
    X = coordinates(model, state)
    prob = prepare(model, supports, loads, X, NewtonSettings())
    return float(np.linalg.eigvalsh(prob.system.hessian(X, prob.dof_index).toarray())[0])


def _greenhill_critical(n: int) -> float:
    model, nodes, sec = strip(n, section=Section.circle(0.01), normal=(0.0, 0.0, 1.0))
    ref = closed_form.greenhill_twisted_rod(E * sec.I, L, G * sec.J, ends="clamped")
    base = Supports.free(model).clamps(model, [nodes[0], nodes[-1]])
    quiet = NewtonSettings(tol=1e-10, check_stability=False)
    state, turned = None, 0.0
    below = 0.9 * ref.twist_angle
    while turned < below - 1e-12:  # the turn of a clamp per solve stays below half a turn
        turned = min(turned + np.pi / 2, below)
        state, report = solve(model, base.turned([nodes[-1]], turned), Loads.none(model), state, quiet)
        assert report.converged, report.reason
    assert _lowest_eigenvalue(model, base.turned([nodes[-1]], turned), Loads.none(model), state) > 0

    def lowest(angle):
        sup = base.turned([nodes[-1]], angle)
        out, rep = solve(model, sup, Loads.none(model), state, quiet)
        assert rep.converged, rep.reason
        return _lowest_eigenvalue(model, sup, Loads.none(model), out)

    return brentq(lowest, below, 1.05 * ref.twist_angle, xtol=1e-8 * ref.twist_angle) / ref.twist_angle - 1.0


def test_greenhill_twisted_rod_clamped_at_both_ends():
    """A straight rod twisted by turning one clamp loses stability at M L / EI = 8.9868 (tan a = a)."""
    coarse, fine = _greenhill_critical(40), _greenhill_critical(80)
    assert abs(fine) < 5e-3
    assert 3.6 < coarse / fine < 4.4  # second order
    assert abs((4.0 * fine - coarse) / 3.0) < 1e-3  # Richardson


def _ltb_critical(segments: int) -> float:
    model, nodes, sec = strip(segments, b=0.02, t=0.004, normal=(0.0, 1.0, 0.0))  # wide face vertical
    supports = Supports.free(model).clamp(model, nodes[0])
    ref = closed_form.lateral_torsional_cantilever(E * sec.I, G * sec.J, L, EI2=E * sec.I2)
    state = None

    def lowest(P):
        nonlocal state
        loads = Loads.none(model).with_force(nodes[-1], [0.0, 0.0, -P])
        state, rep = solve(model, supports, loads, state, NewtonSettings(tol=1e-10, check_stability=False))
        assert rep.converged, rep.reason
        return _lowest_eigenvalue(model, supports, loads, state)

    return brentq(lowest, 0.97 * ref, 1.03 * ref, xtol=1e-7 * ref) / ref - 1.0


def test_lateral_torsional_buckling_of_a_cantilever_strip():
    """Prandtl-Michell: P_cr = 4.013 sqrt(E I1 G J) / L^2, raised by the strong-axis deflection before buckling."""
    coarse, fine = _ltb_critical(50), _ltb_critical(100)
    assert abs(fine) < 1e-3
    assert 3.5 < coarse / fine < 4.5  # second order


def test_michell_instability_of_a_twisted_ring():
    """A ring with two turns of twist buckles once GJ / EI exceeds sqrt(3) / 2 (Michell 1889)."""
    n, R, turns = 40, 1.0, 2
    phi = 2 * np.pi * (np.arange(n) + 0.5) / n
    pts = R * np.column_stack([np.cos(phi - np.pi / n), np.sin(phi - np.pi / n), np.zeros(n)])
    sec = Section.circle(0.01)
    EI = E * sec.I
    ref = closed_form.michell_ring_critical_twist(EI, G * sec.J, R)  # Tw_c = sqrt(3) EI / GJ turns
    radial = np.column_stack([np.cos(phi), np.sin(phi), np.zeros(n)])
    angle = 2 * np.pi * turns * np.arange(n) / n
    director = np.cos(angle)[:, None] * radial + np.sin(angle)[:, None] * np.array([0.0, 0.0, 1.0])

    def negative_modes(ratio):
        """Unstable modes of the twisted ring with GJ / EI = ratio (rigid and frame-spin modes excluded)."""
        builder = ModelBuilder()
        builder.add_rod(pts, Material(E=E, G=ratio * EI / sec.J), sec, closed=True, normal=[0.0, 0.0, 1.0],
                        rest="straight")
        model = builder.finalize()
        state = State(position=model.node_position0.copy(), director=director)
        supports, loads = Supports.free(model), Loads.none(model)
        out, rep = solve(model, supports, loads, state, NewtonSettings(tol=1e-11, check_stability=False))
        assert rep.converged, rep.reason
        X = coordinates(model, out)
        prob = prepare(model, supports, loads, X, NewtonSettings())
        w = np.linalg.eigvalsh(prob.system.hessian(X, prob.dof_index).toarray())
        # the six rigid motions and the spin of the frame of an isotropic rod are zero modes (|w| ~ 1e-9)
        return int(np.sum(w < -1e-4 * EI / R**2))

    critical = np.sqrt(3.0) / turns  # GJ / EI at which two turns are Michell's critical twist
    assert ref.turns * (G * sec.J / EI) == pytest.approx(np.sqrt(3.0))
    assert negative_modes(0.9 * critical) == 0
    assert negative_modes(1.1 * critical) == 2  # mode 2, in its two orientations
    lo, hi = 0.9, 1.1
    while hi - lo > 1e-5:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if negative_modes(mid * critical) else (mid, hi)
    assert abs(0.5 * (lo + hi) - 1.0) < 3e-3


def _elastica(segments: int, normal, hint) -> tuple:
    """The pinned elastica (chord 0.7 L) of a strip whose ends hold its twist (fork supports)."""
    model, nodes, sec = strip(segments, b=0.02, t=0.002, normal=normal)
    supports = (Supports.free(model).pin(nodes[0]).pin(nodes[-1], position=[0.7 * L, 0.0, 0.0])
                .hold_twist(model, [nodes[0], nodes[-1]], [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]], [normal, normal]))
    x = imperfection(model, model.node_position0, nodes, hint, 1e-3)
    out, report = solve(model, supports, Loads.none(model), State(x), NewtonSettings())
    assert report.converged and report.stable, report.reason
    R = evaluate(model, supports, Loads.none(model), out).reactions
    return out.position, -R[nodes[-1], 0] / (E * sec.I / L**2), report


def test_strip_bent_about_its_weak_axis_is_the_elastica_with_twist_active():
    ref = closed_form.pinned_elastica(0.7)
    x, load, _ = _elastica(100, (0.0, 0.0, 1.0), (0.0, 0.0, 1.0))
    assert np.abs(x[:, 2]).max() / ref.rise - 1.0 == pytest.approx(0.0, abs=5e-5)
    assert load / ref.load - 1.0 == pytest.approx(0.0, abs=5e-4)
    assert np.abs(x[:, 1]).max() == 0.0


def test_strip_with_its_wide_face_vertical_buckles_sideways():
    """Pushed with a hint mostly upwards, a strip standing on edge buckles about its weak axis: sideways."""
    ref = closed_form.pinned_elastica(0.7)
    x, load, _ = _elastica(50, (0.0, 1.0, 0.0), (0.0, 0.1, 1.0))
    assert np.abs(x[:, 1]).max() / ref.rise - 1.0 == pytest.approx(0.0, abs=3e-4)
    assert np.abs(x[:, 2]).max() < 1e-9


@pytest.mark.parametrize("make,phrase", [
    (lambda b, m: b.add_rod([[0, 0, 0], [1, 0, 0]], m, Section.rectangle(0.1, 0.01), segments=4, normal=[1, 0, 0]),
     "normal is parallel to the rod"),
    (lambda b, m: b.add_rod([[0, 0, 0], [1, 0, 0]], Material(E=1e9), Section.rectangle(0.1, 0.01), segments=4,
                            normal=[0, 0, 1]), "needs a shear modulus G"),
])
def test_bad_frames_are_refused(make, phrase):
    with pytest.raises(ValueError, match=phrase):
        make(ModelBuilder(), Material(E=1e9, G=4e8))


def test_shear_modulus_must_be_positive():
    with pytest.raises(ValueError, match="shear modulus G must be positive"):
        Material(E=1e9, G=0.0)


def test_turning_a_clamp_of_a_rod_without_a_frame_is_refused():
    builder = ModelBuilder()
    builder.add_rod([[0, 0, 0], [1, 0, 0]], Material(E=1e9), Section.circle(0.01), segments=4)
    model = builder.finalize()
    supports = Supports.free(model).clamp(model, 0)
    with pytest.raises(ValueError, match="no clamp or twist hold with a material frame"):
        supports.turned([0], 0.1)


def test_explicit_solvers_refuse_framed_rods_with_the_reason():
    model, nodes, _ = strip(4)
    with pytest.raises(ValueError, match="use the newton solver"):
        solve(model, Supports.free(model).clamp(model, nodes[0]), Loads.none(model), method="verlet")
