"""Hessian assembly: the pattern-based assembly against plain assemblies of the element Hessians.

``System.hessian`` sums the constant terms once per pattern and adds only the
changing ones per call (physics.assembly, physics.system). Every entry must still be the sum of
its element contributions in the order of the terms and elements: equal to
the last bit to one sequential scatter of all element entries, and to a plain
COO assembly (whose duplicate summation order is scipy's) to 1e-15 relative.
The model has every term kind: bars, straight and curved bending vectors, a
plain clamp, a link, plane guides, and a rod with a material frame with a
framed clamp and a twist hold (ghost hinges: -1 dofs, dropped).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from physics import Loads, Material, ModelBuilder, NewtonSettings, Section, State, Supports, linalg
from physics.solvers.common import initial_position, prepare


def _every_term():
    b = ModelBuilder()
    mat = Material(E=1e6, G=4e5)
    s = np.linspace(0.0, 1.0, 9)
    framed = b.add_rod(np.column_stack([s, 0.2 * np.sin(2 * s), 0.1 * s**2]), mat, Section.rectangle(0.05, 0.01),
                       normal=[0.0, 0.3, 1.0], rest="given")
    curved = b.add_rod(np.column_stack([s, 1.0 + 0.3 * np.sin(3 * s), 0.0 * s]), mat, Section.circle(0.02),
                       rest="given")
    straight = b.add_rod([[0.0, 2.0, 0.0], [1.0, 2.0, 0.1]], mat, Section.circle(0.02), segments=6, rest="straight")
    model = b.finalize()
    fn, cn, sn = b.rod_nodes(framed), b.rod_nodes(curved), b.rod_nodes(straight)
    model, _ = model.with_links([[fn[4], cn[4]], [cn[-1], sn[3]]], [50.0, 20.0])
    supports = (Supports.free(model).clamp(model, fn[0]).clamp(model, sn[0]).pin(cn[0])
                .hold_twist(model, [fn[-1]], [[-1.0, 0.0, 0.0]], [[0.0, 0.0, 1.0]])
                .guided(sn[2:5], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0], 30.0))
    return model, supports


def _plain(system, x, dof_index, geometric="exact"):
    """(sequential, coo): all element entries scattered in order by one bincount, and a COO assembly."""
    size = int(dof_index.max()) + 1
    vals, rows, cols = [], [], []
    for t in system.terms:
        if t.sparsity != "elements":
            continue
        dofs = t.element_dofs()
        h = t.hessian_values(x, geometric)
        r = np.where(dofs >= 0, dof_index[np.maximum(dofs, 0)], -1)
        p = dofs.shape[1]
        vals.append(h.reshape(-1))
        rows.append(np.repeat(r, p, axis=1).ravel())
        cols.append(np.tile(r, (1, p)).ravel())
    vals, rows, cols = np.concatenate(vals), np.concatenate(rows), np.concatenate(cols)
    keep = (rows >= 0) & (cols >= 0)
    vals, rows, cols = vals[keep], rows[keep], cols[keep]
    coo = sp.coo_matrix((vals, (rows, cols)), shape=(size, size)).toarray()
    key = rows.astype(np.int64) * size + cols
    uniq, inv = np.unique(key, return_inverse=True)
    seq = np.zeros((size, size))
    seq.reshape(-1)[uniq] = np.bincount(inv, weights=vals, minlength=uniq.size)
    return seq, coo


@pytest.fixture(scope="module")
def case():
    model, supports = _every_term()
    loads = Loads.none(model).with_gravity()
    X = initial_position(model, State.initial(model))
    prob = prepare(model, supports, loads, X, NewtonSettings(keep_planar=False))
    rng = np.random.default_rng(5)
    free = prob.free_flat
    X = prob.system.advance(X, free, 0.02 * rng.standard_normal(int(free.sum())))
    return prob, X


def test_the_model_has_every_term_kind(case):
    prob, _ = case
    s = prob.system
    assert s.axial is not None and s.clamps is not None and s.links is not None and s.guides is not None
    assert s.bending is not None and s.bending.curved and s.framed is not None and s.framed.any_ghost
    assert np.any(s.framed.element_dofs() < 0)
    assert s.bending.linear is False  # curved: a changing term (a straight one: test_constant_bending_...)


def test_energy_of_the_last_point_is_remembered_only_for_the_same_coordinates(case):
    """Newton evaluates the point its line search accepted again: the value is remembered, bit for bit the
    same coordinates only (a copy: a change in place is seen), never with contact."""
    prob, X = case
    s = prob.system
    fresh = s._internal_energy(X)
    assert s.internal_energy(X) == fresh
    calls = []
    real = s._internal_energy
    s._internal_energy = lambda x: calls.append(1) or real(x)
    try:
        assert s.internal_energy(X.copy()) == fresh and not calls  # the same bits: remembered
        Y = X.copy()
        assert s.internal_energy(Y) == fresh
        Y[3, 1] = np.nextafter(Y[3, 1], np.inf)  # one bit, in place
        assert s.internal_energy(Y) == real(Y) and len(calls) == 1
        assert s.energy(X) == fresh - float(np.einsum("i,i->", s.f_ext.reshape(-1), X.reshape(-1)))
        assert len(calls) == 2
    finally:
        del s._internal_energy


@pytest.mark.parametrize("geometric", ["exact", "tension", "none"])
def test_hessian_equals_plain_assemblies(case, geometric):
    prob, X = case
    H = prob.system.hessian(X, prob.dof_index, geometric)
    seq, coo = _plain(prob.system, X, prob.dof_index, geometric)
    A = H.toarray()
    assert np.array_equal(A, seq)  # to the last bit
    assert np.abs(A - coo).max() <= 1e-15 * np.abs(coo).max()
    assert np.array_equal(np.flatnonzero(A), np.flatnonzero(seq))


def test_repeated_assemblies_are_independent(case):
    """A matrix still held keeps its values while others are assembled (each has data of its own)."""
    prob, X = case
    s = prob.system
    H1 = s.hessian(X, prob.dof_index)
    first = H1.toarray()
    X2 = X + 0.01
    H2 = s.hessian(X2, prob.dof_index)
    assert H2.data.base is not H1.data.base and np.array_equal(H1.toarray(), first)
    assert np.array_equal(H2.toarray(), _plain(s, X2, prob.dof_index)[0])
    H3 = s.hessian(X, prob.dof_index)
    assert np.array_equal(H3.toarray(), first) and np.array_equal(H1.toarray(), first)
    assert np.array_equal(H2.toarray(), _plain(s, X2, prob.dof_index)[0])


def test_constant_bending_is_summed_once():
    """A straight gridshell: bending, a clamp and guides are constant; only the bars change per call."""
    b = ModelBuilder()
    k = 6
    g = np.linspace(0.0, 1.0, k)
    X, Y = np.meshgrid(g, g, indexing="ij")
    ids = b.add_nodes(np.column_stack([X.ravel(), Y.ravel(), np.zeros(k * k)])).reshape(k, k)
    mat, sec = Material(E=1e7), Section.rectangle(0.02, 0.01)
    for i in range(k):
        b.add_rod_on_nodes(ids[i, :], mat, sec, rest="straight")
        b.add_rod_on_nodes(ids[:, i], mat, sec, rest="straight")
    model = b.finalize()
    supports = Supports.free(model).pin(ids[0, :]).clamp(model, ids[-1, 0]).guided(ids[2, 1:4], [0, 0, 1], [0, 0, 0],
                                                                                   5.0)
    x0 = initial_position(model, State.initial(model))
    prob = prepare(model, supports, Loads.none(model).with_gravity(), x0, NewtonSettings(keep_planar=False))
    s = prob.system
    x = x0 + 1e-2 * np.random.default_rng(2).standard_normal(x0.shape)
    H = s.hessian(x, prob.dof_index)
    pat = s.pattern(prob.dof_index)
    steps = s._assembly(pat, x).steps
    assert [g for g, _, v in steps if v is None] == [0]  # only the bars are evaluated per call
    assert np.array_equal(H.toarray(), _plain(s, x, prob.dof_index)[0])


def test_hessian_is_on_its_pattern_and_factors_without_conversion(case):
    prob, X = case
    H = prob.system.hessian(X, prob.dof_index)
    pat = linalg.known_pattern(H)
    assert pat is not None and H.format == "csc" and H.indices is pat.indices
    assert not H.indices.flags.writeable
    assert np.all(np.diff(H.indptr) > 0)
    # the pattern is symmetric: the same arrays are the CSR of the transpose
    T = sp.csr_matrix((H.data, H.indices, H.indptr), shape=H.shape)
    assert np.array_equal(T.toarray(), H.toarray().T)
    # a positive definite matrix on the pattern, and the same matrix as ordinary arrays (the hashing route)
    data = H.data.copy()
    col = np.repeat(np.arange(H.shape[0]), np.diff(H.indptr))
    data[H.indices == col] += 10.0 * np.abs(H.diagonal()).max()
    M = pat.matrix(data)
    A = sp.csc_matrix((data.copy(), H.indices.copy(), H.indptr.copy()), shape=H.shape)
    assert linalg.known_pattern(M) is pat and linalg.known_pattern(A) is None
    b = np.linspace(1.0, 2.0, H.shape[0])
    backends = ["superlu"] + (["qdldl"] if linalg.has_qdldl() else []) + (
        ["cholmod"] if linalg.has_cholmod() else []) + (
        ["pardiso"] if linalg.has_pardiso() else [])
    for backend in backends:
        x_known, x_plain = linalg.factor_pd(M, backend)(b), linalg.factor_pd(A, backend)(b)
        assert np.abs(A @ x_known - b).max() < 1e-8 * np.abs(b).max()
        if backend != "pardiso":  # the same arrays in: the same bits out (PARDISO may thread differently)
            assert np.array_equal(x_known, x_plain)
        else:
            assert np.abs(x_known - x_plain).max() <= 1e-10 * np.abs(x_plain).max()
    # a shifted copy (scipy's sum) is an ordinary matrix and still factors
    S = H + sp.diags(10.0 * np.abs(H.diagonal()).max() * np.ones(H.shape[0]))
    assert linalg.known_pattern(S) is None
    for backend in backends:
        assert linalg.factor_pd(S, backend) is not None


# ------------------------------------------------------------------ pattern
def _assert_pattern_is_the_reference(system, dof_index, blocks=True):
    from physics.assembly import pattern_by_blocks as _pattern_by_blocks, pattern_by_sort as _pattern_by_sort

    if blocks:  # the fast route applies (no fall-back to the sort)
        assert _pattern_by_blocks(system._element_dofs, dof_index) is not None
    pat = system._build_pattern(dof_index)
    # the reference: one sort of every element entry's key (the fall-back route, built independently)
    ref = _pattern_by_sort(system._element_dofs, dof_index)
    assert pat.size == ref.size and pat.csc.indptr.dtype == np.int32 and pat.csc.indices.dtype == np.int32
    assert np.array_equal(pat.csc.indptr, ref.csc.indptr) and np.array_equal(pat.csc.indices, ref.csc.indices)
    assert len(pat.slots) == len(ref.slots)
    for a, b in zip(pat.slots, ref.slots):
        assert a.dtype == b.dtype and np.array_equal(a, b)


def _gridshell(k, clamp=False):
    b = ModelBuilder()
    g = np.linspace(0.0, 10.0, k)
    X, Y = np.meshgrid(g, g, indexing="ij")
    ids = b.add_nodes(np.column_stack([X.ravel(), Y.ravel(), np.zeros(k * k)])).reshape(k, k)
    mat, sec = Material(E=10e9, density=500.0), Section.rectangle(0.05, 0.02)
    for i in range(k):
        b.add_rod_on_nodes(ids[i, :], mat, sec, rest="straight")
        b.add_rod_on_nodes(ids[:, i], mat, sec, rest="straight")
    model = b.finalize()
    edge = np.zeros((k, k), bool)
    edge[[0, -1], :] = True
    edge[:, [0, -1]] = True
    supports = Supports.free(model).pin(ids[edge])
    if clamp:
        supports = supports.clamp(model, ids[1, 0]).guided(ids[2, 1:4], [0, 0, 1], [0, 0, 0], 5.0)
    return model, supports


def _prepared(model, supports):
    x0 = initial_position(model, State.initial(model))
    return prepare(model, supports, Loads.none(model).with_gravity(), x0, NewtonSettings(keep_planar=False))


def test_pattern_of_the_1e4_gridshell_is_the_reference():
    prob = _prepared(*_gridshell(100))
    _assert_pattern_is_the_reference(prob.system, prob.dof_index)


def test_pattern_with_clamps_links_guides_and_ghosts_is_the_reference(case):
    prob, _ = case
    _assert_pattern_is_the_reference(prob.system, prob.dof_index)
    prob = _prepared(*_gridshell(7, clamp=True))
    _assert_pattern_is_the_reference(prob.system, prob.dof_index)


def test_pattern_of_framed_strips_with_clamps_forks_and_a_rigid_frame_joint_is_the_reference():
    from physics.terms.rods import FramedRods

    builder = ModelBuilder()
    mat = Material(E=1e6, G=4e5)
    sec = Section.rectangle(0.05, 0.01)
    r1 = builder.add_rod([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], mat, sec, segments=4, normal=[0, 0, 1])
    c, s_ = np.cos(np.radians(40)), np.sin(np.radians(40))
    r2 = builder.add_rod([[0.5 - 0.5 * c, -0.5 * s_, 0.0], [0.5 + 0.5 * c, 0.5 * s_, 0.0]], mat, sec, segments=4,
                         normal=[0, 0.2, 1])
    r3 = builder.add_rod([[0.0, 1.0, 0.0], [1.0, 1.0, 0.2]], mat, sec, segments=5, normal=[0, 0, 1])
    model = builder.finalize()
    n1, n2, n3 = builder.rod_nodes(r1), builder.rod_nodes(r2), builder.rod_nodes(r3)
    model, _ = model.with_links([[n1[2], n2[2]], [n1[-1], n3[2]]], [80.0, 20.0])
    e1, e2 = 1, 4 + 2
    nodes = np.array([[n1[1], n1[2], n2[2], n2[3]]])
    probe = FramedRods(nodes[:, [0, 1, 3]], model.node_count + np.array([[e1, e2]]), [[0.25, 0.25]], [0.25],
                       [[3.0, 5.0]], [2.0], [[0.0, 0.0, 0.0]], middle2=nodes[:, 2])
    rest = probe.strains(initial_position(model, State.initial(model)))
    model, _ = model.with_frame_joints(nodes, [[e1, e2]], [[1.0, 1.0]], [[3.0, 5.0, 2.0]], rest, [0.25])
    supports = (Supports.free(model).clamp(model, n1[0]).pin(n2[0]).clamp(model, n3[0])
                .hold_twist(model, [n2[-1], n3[-1]], [[-c, -s_, 0.0], [-1.0, 0.0, -0.2]],
                            [[0.0, 0.2, 1.0], [0.0, 0.0, 1.0]]))
    prob = _prepared(model, supports)
    s = prob.system
    assert s.framed is not None and s.framed.split and np.any(s.framed.element_dofs() < 0)
    _assert_pattern_is_the_reference(s, prob.dof_index)


def test_pattern_falls_back_to_the_sort_when_the_numbering_is_not_in_dof_order(case):
    from physics.assembly import pattern_by_blocks as _pattern_by_blocks

    prob, _ = case
    d = prob.dof_index.copy()
    kept = np.flatnonzero(d >= 0)
    d[kept] = np.random.default_rng(3).permutation(kept.size)
    assert _pattern_by_blocks(prob.system._element_dofs, d) is None
    _assert_pattern_is_the_reference(prob.system, d, blocks=False)
