"""Sparse Hessian assembly on a fixed pattern: the pattern of element groups, the plan, the summed constants.

``physics.system.System`` declares its terms' element dofs per group (``physics.terms.protocol``: the
terms of sparsity ``"elements"``, in order); a ``Pattern`` is their Hessian's sparsity restricted to
the kept dofs (``linalg.SymmetricPattern``: compressed columns, which for the symmetric pattern are
also the compressed rows), with each element entry's place in the data array. A ``Plan`` says which
constant entries can be summed once; an ``Assembly`` holds those sums and the steps that add the rest,
so that every entry is the sum of its element contributions in the order of the groups and elements,
as one sequential scatter of all of them would give (the same Hessian to the last bit).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .linalg import SymmetricPattern


def _unique_inverse(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """np.unique(keys, return_inverse=True) with one sort instead of two (any sort: ties are equal keys)."""
    order = np.argsort(keys)
    ordered = keys[order]
    new = np.empty(ordered.size, bool)
    new[:1] = True
    np.not_equal(ordered[1:], ordered[:-1], out=new[1:])
    inverse = np.empty(keys.size, np.int64)
    inverse[order] = np.cumsum(new) - 1
    return ordered[new], inverse


@dataclass(eq=False)
class Pattern:
    """Hessian pattern restricted to the ``dof_index >= 0`` rows and columns.

    ``slots[g]`` (one array per element group of the element groups (``physics.system.System._element_dofs``), of
    e p^2 entries in the order of ``element_hessian(x).ravel()``) is each
    element entry's place in the CSC data; dropped entries (a fixed dof, or a
    -1 dof of a framed rod's ghost) point at ``nnz``, one spare slot past the
    end that is never read.
    """

    csc: SymmetricPattern
    slots: list  # per element group: (e p^2,) intp
    plans: dict = field(default_factory=dict)  # per tuple of group kinds: Plan

    @property
    def size(self) -> int:
        return self.csc.size

    @property
    def nnz(self) -> int:
        return self.csc.nnz


@dataclass(eq=False)
class Plan:
    """Which element entries of the constant groups can be summed once, for a given set of changing groups.

    Old and new assemblies give every entry the sum of its contributions in
    the order groups, elements, element entries (left to right). A constant
    entry before the first changing one of its slot is in ``prefix``: those
    are summed once. A constant entry after a changing one of its slot is in
    ``tail``: it must be added after that one, in order, at every assembly
    (floating-point addition is not associative).
    """

    prefix: list  # per group: bool mask over its entries (constant groups), else None
    tail: list  # per group: bool mask over its entries (constant groups), else None


class Assembly:
    """One System's Hessian on one pattern: the summed constant data and the steps that add the rest.

    ``base`` (nnz + 1 values) holds the prefix sums of the constant entries;
    ``steps`` is, in group order, (group, slots, values): values None for a
    changing group (its element Hessian at x, all entries), else the tail
    constants that are not zero (adding +-0 to a sum that is never -0 leaves
    it unchanged). Each Hessian gets data of its own (a copy of ``base``: as
    fast as refilling a pooled array, numpy's allocator keeps the block).
    """

    def __init__(self, base: np.ndarray, steps: list):
        self.base = base
        self.steps = steps


def pattern_by_sort(element_dofs: list, dof_index: np.ndarray) -> Pattern:
    """The pattern from one sort of every element entry's (column, row) key: any element dofs."""
    size = int(dof_index.max()) + 1 if dof_index.size else 0
    m = max(size, 1)
    keys, counts = [], []
    for dofs in element_dofs:
        r = np.where(dofs >= 0, dof_index[np.maximum(dofs, 0)], -1)
        p = dofs.shape[1]
        # entry (j, k) of an element Hessian: row r_j, column r_k; CSC order is by column, then row
        rows = np.repeat(r, p, axis=1).ravel()
        cols = np.tile(r, (1, p)).ravel()
        k = cols.astype(np.int64) * m + rows
        k[(rows < 0) | (cols < 0)] = -1
        keys.append(k)
        counts.append(k.size)
    allkeys = np.concatenate(keys) if keys else np.zeros(0, np.int64)
    del keys
    keep = allkeys >= 0
    kept = allkeys[keep]
    # every diagonal entry exists, so a regularising shift can always be added
    diag = np.arange(size, dtype=np.int64) * (size + 1)
    uniq, inverse = _unique_inverse(np.concatenate([kept, diag]))
    nnz = uniq.size
    slot = np.full(allkeys.size, nnz, np.intp)
    slot[keep] = inverse[: kept.size]
    del inverse, kept, allkeys, keep
    col = uniq // m
    indptr = np.concatenate([[0], np.cumsum(np.bincount(col, minlength=size))])
    csc = SymmetricPattern(indptr, uniq % m, size)
    bounds = np.cumsum([0] + counts)
    return Pattern(csc, [slot[a:b] for a, b in zip(bounds[:-1], bounds[1:])])


_POPCOUNT = np.array([bin(i).count("1") for i in range(8)], np.int64)
# _RANK[mask, c]: how many of the components in mask come before component c
_RANK = np.array([[bin(i & ((1 << c) - 1)).count("1") for c in range(3)] for i in range(8)], np.int64)


def _element_units(dofs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(units (e, q), masks (e, q), column_unit (p,)): the element dofs grouped into units (the rows of
    the position array, dofs 3u..3u+2). Three columns that are always 3u, 3u+1, 3u+2 (or all -1) form one
    unit of mask 7; any other column is a unit of its own with one component. -1 units have no dof."""
    e, p = dofs.shape
    units, masks, col_unit = [], [], np.empty(p, np.intp)
    j = 0
    while j < p:
        d0 = dofs[:, j]
        if j + 2 < p:
            d1, d2 = dofs[:, j + 1], dofs[:, j + 2]
            if np.all(np.where(d0 >= 0, (d0 % 3 == 0) & (d1 == d0 + 1) & (d2 == d0 + 2), (d1 < 0) & (d2 < 0))):
                units.append(np.where(d0 >= 0, d0 // 3, -1))
                masks.append(np.full(e, 7, np.uint8))
                col_unit[j:j + 3] = len(units) - 1
                j += 3
                continue
        units.append(np.where(d0 >= 0, d0 // 3, -1))
        masks.append(np.left_shift(1, np.where(d0 >= 0, d0 % 3, 0)).astype(np.uint8))
        col_unit[j] = len(units) - 1
        j += 1
    return (np.stack(units, axis=1).astype(np.int64) if units else np.zeros((e, 0), np.int64),
            np.stack(masks, axis=1) if masks else np.zeros((e, 0), np.uint8), col_unit)


def _unit_usage(parsed: list, di: np.ndarray, nu: int):
    """(used, nv, used_dof, rank) of the units (see ``pattern_by_blocks``): each unit's used and kept
    components as bits, their count, per dof whether it is used, and its rank in its unit; None when a unit
    is used with different components in different elements."""
    u_all = np.concatenate([u.ravel() for u, _, _ in parsed] + [np.zeros(0, np.int64)])
    m_all = np.concatenate([m.ravel() for _, m, _ in parsed] + [np.zeros(0, np.uint8)])
    occ = u_all >= 0
    u_all, m_all = u_all[occ], m_all[occ]
    lo, hi = np.full(nu, 7, np.uint8), np.zeros(nu, np.uint8)
    np.bitwise_and.at(lo, u_all, m_all)
    np.bitwise_or.at(hi, u_all, m_all)
    if not np.array_equal(lo[u_all], hi[u_all]):
        return None
    k3 = (di >= 0).reshape(nu, 3)
    used = hi & (k3[:, 0] | (k3[:, 1] << 1) | (k3[:, 2] << 2)).astype(np.uint8)  # used and kept
    nv = _POPCOUNT[used]
    used_dof = ((used[:, None] >> np.arange(3, dtype=np.uint8)) & 1).astype(bool).reshape(-1)
    rank = _RANK[used[:, None], np.arange(3)[None, :]].reshape(-1)
    return used, nv, used_dof, rank


def _unit_pairs(parsed: list, nv: np.ndarray, nu: int) -> tuple[np.ndarray, np.ndarray]:
    """(the unique keys ``column unit * nu + row unit`` of the unit pairs that share an element, and every
    used unit with itself, sorted; each element entry's index into them, element group after group)."""
    keys = []
    for u, _, _ in parsed:
        ok = nv[np.maximum(u, 0)] > 0
        ok &= u >= 0
        uu = np.where(ok, u, -1)
        k = uu[:, None, :] * nu + uu[:, :, None]  # [e, s, t]: row unit u_s, column unit u_t
        k[~(ok[:, None, :] & ok[:, :, None])] = -1
        keys.append(k.ravel())
    diag_units = np.flatnonzero(nv > 0).astype(np.int64)
    allkeys = np.concatenate(keys + [diag_units * (nu + 1)])
    del keys
    keep = allkeys >= 0
    uniq, inverse = _unique_inverse(allkeys[keep])
    pair = np.zeros(allkeys.size, np.int64)
    pair[keep] = inverse
    return uniq, pair


def _block_columns(uniq: np.ndarray, nu: int, nv: np.ndarray, used_dof: np.ndarray, di: np.ndarray, size: int):
    """(the SymmetricPattern, each unit pair's offset in its column unit's rows) of the unit pairs ``uniq``."""
    B, A = uniq // nu, uniq % nu
    w = nv[A]
    cw = np.concatenate([[0], np.cumsum(w)])
    first = np.ones(uniq.size, bool)
    np.not_equal(B[1:], B[:-1], out=first[1:])
    seg = np.cumsum(first) - 1
    seg_start = cw[:-1][first]  # in E, the rows of each column unit
    offset = cw[:-1] - seg_start[seg]  # a pair's offset in its column unit's rows
    L = np.zeros(nu, np.int64)
    L[B[first]] = np.diff(np.concatenate([seg_start, [cw[-1]]]))
    E_start = np.zeros(nu, np.int64)
    E_start[B[first]] = seg_start
    # E: per pair, the kept dofs of its row unit in order
    rows3 = 3 * A[:, None] + np.arange(3)
    E = di[rows3][used_dof[rows3]]
    del rows3
    # the columns in dof order (the numbering is increasing): a used dof has its unit's rows, any
    # other kept dof only its diagonal
    kd = np.flatnonzero(di >= 0)
    ku = used_dof[kd]
    cu = kd // 3
    collen = np.where(ku, L[cu], 1)
    src = np.where(ku, E_start[cu], 0)
    lone = np.flatnonzero(~ku)
    src[lone] = E.size + np.arange(lone.size)
    E = np.concatenate([E, di[kd[lone]]])
    indptr = np.concatenate([[0], np.cumsum(collen)])
    nnz = int(indptr[-1])
    indices = E[np.repeat(src - indptr[:-1], collen) + np.arange(nnz)]
    return SymmetricPattern(indptr, indices, size), offset


def pattern_by_blocks(element_dofs: list, dof_index: np.ndarray) -> Pattern | None:
    """The pattern of ``pattern_by_sort``, equal to the last index, from the unique pairs of units.

    Each unit (a node: dofs 3u..3u+2, or a director row: one dof) is always used with the same
    components; the pattern is then, per pair of units that share an element, the block of their
    used, kept dofs, and an element entry's slot is its column's start + its unit pair's offset in
    the column + its row's rank in its unit. One sort of unit-pair keys (a ninth of the entries for
    nodes) instead of one of every element entry. None when the assumptions do not hold (numbering
    not 0..size-1 in dof order, a unit used with different components): then sort the entries.
    """
    nd = dof_index.size
    kept = dof_index >= 0
    size = int(kept.sum())
    if size == 0 or not np.array_equal(dof_index[kept], np.arange(size)):
        return None
    nu = (nd + 2) // 3
    di = np.full(3 * nu, -1, np.int64)
    di[:nd] = dof_index
    parsed = [_element_units(d) for d in element_dofs]
    if any(d.size and d.max() >= nd for d in element_dofs):
        return None
    usage = _unit_usage(parsed, di, nu)  # the components each unit is used with: the same in every occurrence
    if usage is None:
        return None
    _, nv, used_dof, rank = usage
    uniq, pair = _unit_pairs(parsed, nv, nu)  # unit pairs (column unit t, row unit s) of every element
    csc, offset = _block_columns(uniq, nu, nv, used_dof, di, size)
    indptr, nnz = csc.indptr, int(csc.indptr[-1])

    slots = []
    base = 0
    for dofs, (u, _, col_unit) in zip(element_dofs, parsed):
        e, p = dofs.shape
        q = u.shape[1]
        d = np.maximum(dofs, 0)
        r = np.where(dofs >= 0, di[d], -1)
        ok = r >= 0
        colstart = indptr[np.maximum(r, 0)]
        rr = rank[d]
        off = offset[pair[base:base + e * q * q]].reshape(e, q, q)
        base += e * q * q
        if q * 3 == p and np.array_equal(col_unit, np.repeat(np.arange(q), 3)):
            off = np.repeat(np.repeat(off, 3, axis=1), 3, axis=2)
        else:
            off = off[:, col_unit][:, :, col_unit]
        s = off
        s += colstart[:, None, :]
        s += rr[:, :, None]
        s[~(ok[:, :, None] & ok[:, None, :])] = nnz
        slots.append(s.reshape(-1).astype(np.intp, copy=False))
    return Pattern(csc, slots)


def build_pattern(element_dofs: list, dof_index: np.ndarray) -> Pattern:
    """The pattern of element groups' dofs (each (e, p), -1: none) restricted to ``dof_index >= 0``."""
    pat = pattern_by_blocks(element_dofs, dof_index)
    return pat if pat is not None else pattern_by_sort(element_dofs, dof_index)


def plan_for(pat: Pattern, changing: tuple) -> Plan:
    """The plan of a pattern for groups of which ``changing[g]`` say which change with x (cached on it)."""
    plan = pat.plans.get(changing)
    if plan is not None:
        return plan
    # 0: no contribution yet, 1: only constant ones, 2: a changing one
    state = np.zeros(pat.nnz + 1, np.int8)
    prefix, tail = [], []
    for slots, moving in zip(pat.slots, changing):
        before = state[slots]
        if moving:
            prefix.append(None)
            tail.append(None)
            state[slots] = 2
        else:
            pre = before < 2
            prefix.append(pre)
            tail.append(~pre)
            state[slots[pre]] = 1
    prefix = [None if p is None else p & (s < pat.nnz) for p, s in zip(prefix, pat.slots)]
    tail = [None if t is None else t & (s < pat.nnz) for t, s in zip(tail, pat.slots)]
    plan = pat.plans[changing] = Plan(prefix, tail)
    return plan


def new_assembly(pat: Pattern, changing: tuple, constant_values) -> Assembly:
    """The Assembly of a pattern: ``constant_values(g)`` the flat element Hessian entries of constant group g."""
    plan = plan_for(pat, changing)
    pre_slots, pre_vals, steps = [], [], []
    for g, moving in enumerate(changing):
        slots = pat.slots[g]
        if moving:
            steps.append((g, slots, None))
            continue
        h = constant_values(g)
        pre_slots.append(slots[plan.prefix[g]])
        pre_vals.append(h[plan.prefix[g]])
        t_mask = plan.tail[g] & (h != 0)
        if t_mask.any():
            steps.append((g, slots[t_mask], h[t_mask]))
    base = np.zeros(pat.nnz + 1)
    if pre_slots:
        # one sequential sum over the prefix entries in their order, as a whole assembly would
        base[:] = np.bincount(np.concatenate(pre_slots), weights=np.concatenate(pre_vals), minlength=pat.nnz + 1)
    return Assembly(base, steps)
