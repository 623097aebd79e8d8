"""Unit tier: every force term's forces are minus its energy gradient, its Hessian the forces' derivative."""

from __future__ import annotations

import numpy as np
import pytest

from physics.terms import Axial, ClampBending, Links, bending_from_hinges

rng = np.random.default_rng(7)


def _fd_check(term, x, h=1e-6):
    """Compare forces with -dE/dx and the Hessian with -d(forces)/dx by central differences."""
    n = x.shape[0]
    nodes = term.nodes
    f_elem = term.element_forces(x)
    f = np.zeros_like(x)
    for e in range(nodes.shape[0]):  # test code: clarity over speed
        for a in range(nodes.shape[1]):
            f[nodes[e, a]] += f_elem[e, a]
    grad = np.zeros_like(x)
    for i in range(n):
        for k in range(3):
            xp, xm = x.copy(), x.copy()
            xp[i, k] += h
            xm[i, k] -= h
            grad[i, k] = (term.energy(xp) - term.energy(xm)) / (2 * h)
    np.testing.assert_allclose(f, -grad, rtol=1e-5, atol=1e-6 * max(1.0, np.abs(f).max()))
    H_elem = term.element_hessian(x)
    p = nodes.shape[1]
    for e in range(nodes.shape[0]):
        xe = x.copy()
        num = np.zeros((3 * p, 3 * p))
        for a in range(p):
            for k in range(3):
                xp, xm = xe.copy(), xe.copy()
                xp[nodes[e, a], k] += h
                xm[nodes[e, a], k] -= h
                fp = term.element_forces(xp)[e].ravel()
                fm = term.element_forces(xm)[e].ravel()
                num[:, 3 * a + k] = -(fp - fm) / (2 * h)
        np.testing.assert_allclose(H_elem[e], num, rtol=1e-4, atol=1e-5 * max(1.0, np.abs(num).max()))
        np.testing.assert_allclose(H_elem[e], H_elem[e].T, atol=1e-9 * max(1.0, np.abs(num).max()))


def test_axial_gradient_and_hessian():
    x = rng.normal(size=(4, 3))
    nodes = np.array([[0, 1], [1, 2], [2, 3], [0, 3]])
    L = np.linalg.norm(x[nodes[:, 1]] - x[nodes[:, 0]], axis=1)
    term = Axial(nodes, L * np.array([0.8, 1.2, 1.0, 0.9]), np.array([10.0, 20.0, 5.0, 7.0]), np.zeros(4, bool))
    _fd_check(term, x)


def test_cable_is_tension_only():
    x = rng.normal(size=(4, 3))
    nodes = np.array([[0, 1], [1, 2], [2, 3]])
    L = np.linalg.norm(x[nodes[:, 1]] - x[nodes[:, 0]], axis=1)
    term = Axial(nodes, L * np.array([0.8, 1.2, 0.9]), np.ones(3) * 10.0, np.ones(3, bool))
    _fd_check(term, x)
    N = term.axial_force(x)
    assert N[0] > 0 and N[1] == 0.0 and N[2] > 0  # the 1.2 L0 cable is slack


def test_straight_bending_gradient_and_hessian():
    x = rng.normal(size=(5, 3))
    hinges = np.array([[0, 1, 2], [1, 2, 3], [2, 3, 4]])
    rest = rng.uniform(0.5, 1.5, size=(3, 2))
    term = bending_from_hinges(hinges, rest, np.array([2.0, 3.0, 1.0]), np.zeros(3))
    assert term.linear
    _fd_check(term, x)


def test_curved_bending_gradient_and_hessian():
    x = rng.normal(size=(5, 3))
    hinges = np.array([[0, 1, 2], [1, 2, 3], [2, 3, 4]])
    rest = rng.uniform(0.5, 1.5, size=(3, 2))
    term = bending_from_hinges(hinges, rest, np.array([2.0, 3.0, 1.0]), np.array([0.3, 0.1, 0.5]))
    assert not term.linear
    _fd_check(term, x)


def test_clamp_gradient_and_hessian():
    x = rng.normal(size=(4, 3))
    t = rng.normal(size=(2, 3))
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    term = ClampBending(np.array([[0, 1], [3, 2]]), t, np.array([0.5, 0.7]), np.array([2.0, 1.0]))
    _fd_check(term, x)


def test_links_gradient_and_hessian():
    x = rng.normal(size=(4, 3))
    _fd_check(Links(np.array([[0, 1], [2, 3]]), np.array([5.0, 7.0])), x)


@pytest.mark.parametrize("phi", [0.0, 0.1, 0.7, 1.5, 2.5])
def test_bending_vector_identity(phi):
    """|A + C - 2B| = 2 l sin(phi / 2) for equal segments l and turning angle phi."""
    l = 0.37
    A = np.array([-l, 0.0, 0.0])
    B = np.zeros(3)
    C = l * np.array([np.cos(phi), np.sin(phi), 0.0])
    assert np.linalg.norm(A + C - 2 * B) == pytest.approx(2 * l * np.sin(phi / 2), abs=1e-15)
    term = bending_from_hinges(np.array([[0, 1, 2]]), np.array([[l, l]]), np.array([1.0]), np.zeros(1))
    kappa = term.curvature(np.vstack([A, B, C]))[0]
    assert kappa == pytest.approx(2 * np.sin(phi / 2) / l, rel=1e-12)


def test_system_forces_and_energy_equal_the_sum_of_the_terms():
    """The operator-form evaluation in System matches the per-element terms on a mixed model."""
    from physics import Loads, Material, ModelBuilder, Section, Supports
    from physics.system import System

    b = ModelBuilder()
    mat = Material(E=1e9, density=500.0)
    r0 = b.add_rod(rng.normal(size=(6, 3)), mat, Section.rectangle(0.05, 0.01), rest="given")
    r1 = b.add_rod([[0, 0, 0], [1, 0.2, 0.1]], mat, Section.circle(0.02), segments=5, rest="straight")
    n0, n1 = b.rod_nodes(r0), b.rod_nodes(r1)
    b.add_cable(n0[0], n1[-1], mat, Section.area_only(1e-5), rest_length=0.5)
    b.add_link(n0[2], n1[3])
    model = b.finalize()
    supports = Supports.free(model).clamp(model, n1[0], tangent=[0.0, 1.0, 0.0])
    loads = Loads.none(model).with_gravity().with_force(n0[-1], [1.0, 2.0, 3.0])
    system = System(model, supports, loads)
    x = model.node_position0 + 0.05 * rng.normal(size=model.node_position0.shape)
    f, scale = system.forces(x)
    np.testing.assert_allclose(f, system.forces_by_elements(x), rtol=1e-12, atol=1e-9 * scale)
    assert scale == pytest.approx(max(np.abs(system.element_forces(x)).max(), np.abs(system.f_ext).max()))
    # the one list holds every term, the applied forces' potential among them
    energy = sum(t.energy(x) for t in system.terms)
    assert system.energy(x) == pytest.approx(energy, rel=1e-12)
    assert [t.work for t in system.terms].count(True) == 1
    assert system.applied.energy(x) == pytest.approx(-float(np.vdot(system.f_ext, x)), rel=1e-12)
    # and each term's own gradient (the protocol's) sums to minus the system's forces
    grad = sum(t.gradient(x)[0] for t in system.terms)
    np.testing.assert_allclose(-grad.reshape(f.shape), f, rtol=1e-12, atol=1e-9 * scale)
    assert max(t.gradient(x)[1] for t in system.terms) == pytest.approx(scale, rel=1e-12)


def test_plane_guides_gradient_and_hessian():
    from physics.terms import PlaneGuides

    x = rng.normal(size=(4, 3))
    nrm = rng.normal(size=(3, 3))
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    _fd_check(PlaneGuides(np.array([0, 2, 3]), nrm, rng.normal(size=(3, 3)), np.array([3.0, 1.0, 2.0])), x)


@pytest.mark.parametrize("backend", ["superlu", "cholmod"])
def test_factor_pd_refuses_indefinite_and_solves_definite(backend):
    import scipy.sparse as sp

    from physics import linalg

    if backend == "cholmod" and not linalg.has_cholmod():
        pytest.skip("CHOLMOD is not installed (pip install '.[fast]' after apt-get install libsuitesparse-dev)")
    n = 40
    lap = sp.diags([-np.ones(n - 1), 2 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1]).tocsr()
    b = rng.normal(size=n)
    solve = linalg.factor_pd(lap, backend)
    np.testing.assert_allclose(lap @ solve(b), b, atol=1e-10)
    assert linalg.factor_pd(lap - 0.01 * sp.eye(n), backend) is None  # one eigenvalue below 0.01
    assert linalg.factor_pd(sp.diags(np.r_[np.ones(n - 1), -1e-9]).tocsr(), backend) is None
