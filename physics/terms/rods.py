"""Rods with a material frame: discrete elastic rods (bending about two axes, and twist).

A strip is not a string: a plywood strip of width b and thickness t is
(b/t)^2 times stiffer about its strong axis than about its weak one, and it
twists where it is coupled. Rods that need it carry a material frame, as in
the discrete elastic rods of Bergou et al. (2008, "Discrete Elastic Rods",
ACM TOG 27(3)) solved statically with Newton's method as in Panetta et al.
(2019, "X-Shells", ACM TOG 38(4)).

Generalized coordinates (see ``physics.system``): the node positions, then
one *director row* per framed segment holding the unit material director
``d1`` (normal to the segment; for a strip, the normal of its wide face).
A director row has one degree of freedom, the rotation ``theta`` of ``d1``
about its segment, carried in the row's first column as the arc length
``u = l theta`` at the segment's rest length ``l`` (so generalized forces are
in newtons like every other, ``torque / l``). A step moves the nodes, carries
each director along by parallel transport from the old to the new segment
tangent and turns it by ``theta`` (``advance_directors``): the reference frame
is the current material frame at every Newton iterate (the time-parallel
frame of Bergou et al. 2010, "Discrete Viscous Threads", and Panetta's
ElasticRods), so the energy, its gradient and Hessian below are those of
``E(advance(X, delta))`` at ``delta = 0``, exactly.

Per interior node i (segments e before it and f after it, ``l_bar`` the rest
Voronoi length ``(l_e + l_f) / 2``)::

    kb     = 2 t_e x t_f / (1 + t_e . t_f)             curvature binormal
    kappa1 = kb . (d2_e + d2_f) / 2                      about d2 = t x d1 (a strip's weak axis)
    kappa2 = -kb . (d1_e + d1_f) / 2                     about d1 (a strip's strong axis)
    m      = angle about t_f from P(t_e -> t_f) d1_e to d1_f   (twist)
    E_i    = [EI1 (kappa1 - k1_0)^2 + EI2 (kappa2 - k2_0)^2 + GJ (m - m_0)^2] / (2 l_bar)

with P the parallel transport (the rotation taking t_e to t_f about
t_e x t_f). ``|kb| = 2 tan(phi / 2)`` for a turning angle phi, so the discrete
energy is the Kirchhoff rod's ``1/2 int EI1 k1^2 + EI2 k2^2 + GJ tau^2 ds`` to
second order in the segment length.

The derivatives of kappa and m with respect to the edge vectors and the
angles follow Bergou et al. (2010) and the primer of Jawed, Novelia &
O'Reilly (2018, "A Primer on the Kinematics of Discrete Elastic Rods",
Springer), written here vectorised over all hinges; every block is checked
against finite differences of the energy in tests/physics/test_rods.py.

A clamped end is the same hinge with a *ghost* segment before the first one:
its tangent and director are the clamp's (fixed in space), its rest Voronoi
length is half the first segment, so the clamp holds position, tangent and
the strip's normal, to second order like the ghost-node clamp of the bending
vector (``physics.terms.bending.ClampBending``). A fork support (twist held,
bending free) is a ghost hinge with no bending rigidity.

A rigid joint between two framed rods is a hinge whose segments end at two
different nodes held together by a link: e = B - A and f = C - B2
(``middle2``). Its energy depends on e and f only, so its gradient and
Hessian are the ordinary hinge's mapped exactly onto the joint's 14 dofs
(``_split_map``); it is stress-free in the shape it is made in.
"""

from __future__ import annotations

import threading

import numpy as np

_EYE = np.eye(3)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (k, 3) arrays: np.cross's arithmetic without its overhead (3x faster on
    small arrays; the same products and differences, so the same bits)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    np.subtract(a1 * b2, a2 * b1, out=out[..., 0])
    np.subtract(a2 * b0, a0 * b2, out=out[..., 1])
    np.subtract(a0 * b1, a1 * b0, out=out[..., 2])
    return out


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("ij,ij->i", a, b)


def _outer(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[:, :, None] * b[:, None, :]


def _skew(v: np.ndarray) -> np.ndarray:
    """(k, 3, 3) cross-product matrices [v]x, so [v]x w = v x w."""
    S = np.zeros(v.shape[:1] + (3, 3))
    S[:, 0, 1], S[:, 0, 2] = -v[:, 2], v[:, 1]
    S[:, 1, 0], S[:, 1, 2] = v[:, 2], -v[:, 0]
    S[:, 2, 0], S[:, 2, 1] = -v[:, 1], v[:, 0]
    return S


def _unit(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = np.sqrt(_dot(v, v))
    return v / n[:, None], n


# --- component-major helpers: vectors (3, e), matrices (k, k, e). numpy's loops run over the innermost
# axis, so with the elements last every operation is one long contiguous loop; with them first (e, 3, 3)
# each loop is 3 long and an outer product costs several times more.
def _cr(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross products of (3, e) columns."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    np.subtract(a[1] * b[2], a[2] * b[1], out=out[0])
    np.subtract(a[2] * b[0], a[0] * b[2], out=out[1])
    np.subtract(a[0] * b[1], a[1] * b[0], out=out[2])
    return out


def _dt(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot products of (3, e) columns."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _to_element(z: np.ndarray, split: bool, axis: int = 0, out: np.ndarray | None = None) -> np.ndarray:
    """Element-dof entries from edge-dof entries z = (e, f, u_e, u_f) along ``axis`` (8 -> p).

    The element dofs are (A, B, C, u_e, u_f) with e = B - A, f = C - B (p = 11), or with ``split``
    (A, B, B2, C, u_e, u_f) with e = B - A, f = C - B2 (p = 14): a gradient maps as x_p = T^T z for a
    constant T of 0 and +-1, a Hessian as T H T^T (the rows mapped, then the columns)."""
    p = 14 if split else 11
    shape = list(z.shape)
    shape[axis] = p
    out = np.empty(shape) if out is None else out

    def at(sl):
        return (slice(None),) * axis + (sl,)

    E, F, U = z[at(slice(0, 3))], z[at(slice(3, 6))], z[at(slice(6, 8))]
    np.negative(E, out=out[at(slice(0, 3))])
    if split:
        out[at(slice(3, 6))] = E
        np.negative(F, out=out[at(slice(6, 9))])
        out[at(slice(9, 12))] = F
    else:
        np.subtract(E, F, out=out[at(slice(3, 6))])
        out[at(slice(6, 9))] = F
    out[at(slice(p - 2, p))] = U
    return out


def transport(a: np.ndarray, b: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Parallel transport of v from unit tangent a to unit tangent b (the rotation about a x b).

    ``P v = (a.b) v + (a x b) x v + ((a x b).v) / (1 + a.b) (a x b)``; exact for
    any a, b not opposite.
    """
    c = _cross(a, b)
    ab = _dot(a, b)
    return ab[:, None] * v + _cross(c, v) + (_dot(c, v) / (1.0 + ab))[:, None] * c


def signed_angle(u: np.ndarray, v: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Angle from u to v about axis (u, v normal to axis), in (-pi, pi]."""
    return np.arctan2(_dot(_cross(u, v), axis), _dot(u, v))


def advance_directors(d: np.ndarray, t_old: np.ndarray, t_new: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Directors carried from tangents t_old to t_new by parallel transport, then turned by theta about t_new.

    The result is re-orthonormalised against t_new (round-off only).
    """
    p = transport(t_old, t_new, d)
    c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
    out = c * p + s * _cross(t_new, p)
    out -= _dot(out, t_new)[:, None] * t_new
    return out / np.sqrt(_dot(out, out))[:, None]


def project_directors(d: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Directors made unit and normal to the tangents t (after a linear extrapolation)."""
    out = d - _dot(d, t)[:, None] * t
    return out / np.sqrt(_dot(out, out))[:, None]


def material_curvature_and_twist(te: np.ndarray, tf: np.ndarray, d1e: np.ndarray, d1f: np.ndarray):
    """(kappa1, kappa2, m, kb): material curvatures about d2 and d1, twist, curvature binormal."""
    chi = 1.0 + _dot(te, tf)
    kb = 2.0 * _cross(te, tf) / chi[:, None]
    d2e, d2f = _cross(te, d1e), _cross(tf, d1f)
    k1 = 0.5 * _dot(kb, d2e + d2f)
    k2 = -0.5 * _dot(kb, d1e + d1f)
    m = signed_angle(transport(te, tf, d1e), d1f, tf)
    return k1, k2, m, kb


def _split_map() -> np.ndarray:
    """(11, 14) P with (A, B, C, th_e, th_f) = P (A, B, B2, C, th_e, th_f) for e = B - A, f = C - B2.

    An energy of e and f only, written for an ordinary hinge (f = C - B), has gradient P^T g and
    Hessian P^T H P in the joint's dofs: take A_v = A, B_v = B, C_v = C - B2 + B.
    """
    P = np.zeros((11, 14))
    I3 = np.eye(3)
    P[0:3, 0:3] = I3
    P[3:6, 3:6] = I3
    P[6:9, 9:12] = I3
    P[6:9, 6:9] = -I3
    P[6:9, 3:6] = I3
    P[9, 12] = P[10, 13] = 1.0
    return P


_SPLIT = _split_map()
CHUNK = 2048
"""Elements per pass of the element Hessian: its scratch arrays (about 1.5 kB an element) stay in a
core's cache."""


def _reference_hessians(e_cnt, te, tf, kb, chi, k1, k2, dt1, dt2, d1e, d1f, d2e, d2f, ie, jf, tt, live, Le, Lf):
    """(e, 3, 11, 11) the Hessians of the strains (kappa1, kappa2, m) of ``FramedRods._derivatives`` (the
    element-major reference form), from its geometry: tangents, curvature binormal, directors and their
    sums over chi, inverse edge lengths, the angle levers and which elements are live (not a clamp's ghost)."""
    I3 = _EYE[None]
    ee2, ff2, ef_ = ie * ie, jf * jf, ie * jf
    tto = _outer(tt, tt)
    H = np.zeros((e_cnt, 3, 11, 11))

    def edge_hessians(k, kk, dtk, dke, dkf, sgn):
        """Second derivatives of kappa_k with respect to (e, f), as in Jawed et al.'s primer.

        sgn +1 for kappa1 (with the d2 directors), -1 for kappa2 (with d1).
        """
        a = _cross(tf, dtk)  # tf x d~
        b = _cross(te, dtk)  # te x d~
        Hee = (ee2[:, None, None] * (2 * kk[:, None, None] * tto - sgn * (_outer(a, tt) + _outer(tt, a)))
               - (kk / chi * ee2)[:, None, None] * (I3 - _outer(te, te))
               + sgn * (0.25 * ee2)[:, None, None] * (_outer(kb, dke) + _outer(dke, kb)))
        Hff = (ff2[:, None, None] * (2 * kk[:, None, None] * tto + sgn * (_outer(b, tt) + _outer(tt, b)))
               - (kk / chi * ff2)[:, None, None] * (I3 - _outer(tf, tf))
               + sgn * (0.25 * ff2)[:, None, None] * (_outer(kb, dkf) + _outer(dkf, kb)))
        Hef = (-(kk / chi * ef_)[:, None, None] * (I3 + _outer(te, tf))
               + ef_[:, None, None] * (2 * kk[:, None, None] * tto - sgn * _outer(a, tt) + sgn * _outer(tt, b)
                                       - sgn * _skew(dtk)))
        return Hee, Hef, Hff

    blocks = [
        edge_hessians(0, k1, dt2, d2e, d2f, 1.0),
        edge_hessians(1, k2, dt1, d1e, d1f, -1.0),
    ]
    # twist
    Hee = -(0.25 * ee2)[:, None, None] * (_outer(kb, te + tt) + _outer(te + tt, kb))
    Hff = -(0.25 * ff2)[:, None, None] * (_outer(kb, tf + tt) + _outer(tf + tt, kb))
    Hef = (0.5 * ef_)[:, None, None] * ((2.0 / chi)[:, None, None] * _skew(te) - _outer(kb, tt))
    blocks.append((Hee, Hef, Hff))
    for k, (Hee, Hef, Hff) in enumerate(blocks):
        Hee, Hef = live[:, None, None] * Hee, live[:, None, None] * Hef
        Hfe = np.swapaxes(Hef, 1, 2)
        h = H[:, k]
        h[:, 0:3, 0:3] = Hee
        h[:, 0:3, 3:6] = -Hee + Hef
        h[:, 0:3, 6:9] = -Hef
        h[:, 3:6, 0:3] = -Hee + Hfe
        h[:, 3:6, 3:6] = Hee - Hef - Hfe + Hff
        h[:, 3:6, 6:9] = Hef - Hff
        h[:, 6:9, 0:3] = -Hfe
        h[:, 6:9, 3:6] = Hfe - Hff
        h[:, 6:9, 6:9] = Hff
    # angle blocks of the curvatures (the twist is linear in the angles)
    H[:, 0, 9, 9] = -0.5 * _dot(kb, d2e) / Le**2
    H[:, 0, 10, 10] = -0.5 * _dot(kb, d2f) / Lf**2
    H[:, 1, 9, 9] = 0.5 * _dot(kb, d1e) / Le**2
    H[:, 1, 10, 10] = 0.5 * _dot(kb, d1f) / Lf**2
    # mixed edge-angle blocks: d/dtheta of the edge gradients
    mixed = {
        (0, 9): (ie[:, None] * (0.5 * _dot(kb, d1e)[:, None] * tt - _cross(tf, d1e) / chi[:, None]),
                 jf[:, None] * (0.5 * _dot(kb, d1e)[:, None] * tt + _cross(te, d1e) / chi[:, None]), Le),
        (0, 10): (ie[:, None] * (0.5 * _dot(kb, d1f)[:, None] * tt - _cross(tf, d1f) / chi[:, None]),
                  jf[:, None] * (0.5 * _dot(kb, d1f)[:, None] * tt + _cross(te, d1f) / chi[:, None]), Lf),
        (1, 9): (ie[:, None] * (0.5 * _dot(kb, d2e)[:, None] * tt - _cross(tf, d2e) / chi[:, None]),
                 jf[:, None] * (0.5 * _dot(kb, d2e)[:, None] * tt + _cross(te, d2e) / chi[:, None]), Le),
        (1, 10): (ie[:, None] * (0.5 * _dot(kb, d2f)[:, None] * tt - _cross(tf, d2f) / chi[:, None]),
                  jf[:, None] * (0.5 * _dot(kb, d2f)[:, None] * tt + _cross(te, d2f) / chi[:, None]), Lf),
    }
    for (k, j), (ge, gf, L) in mixed.items():
        ge = live[:, None] * ge
        col = np.concatenate([-ge, ge - gf, gf], axis=1) / L[:, None]
        H[:, k, 0:9, j] = col
        H[:, k, j, 0:9] = col
    H[:, :, 9, :] *= live[:, None, None]
    H[:, :, :, 9] *= live[:, None, None]
    return H


class FramedRods:
    """Energy, generalized forces and Hessian of the framed hinges of a model.

    Each element is one hinge: nodes (A, B, C), segments e = B - A and
    f = C - B with director rows (re, rf). A *ghost* element (a clamp) has no
    node A and no row re: its segment e is the clamp's fixed tangent and
    director. Element dofs: x_A (3), x_B (3), x_C (3), u_e, u_f (the turns of
    the two directors, as arc lengths ``l theta``).

    nodes (e, 3) int (A = -1 for a ghost); rows (e, 2) int director rows (re = -1
    for a ghost); lever (e, 2) [m] the rest lengths that scale the turns;
    l_bar (e,) [m] rest Voronoi length; EI (e, 2) [N m2] about d2 (weak) and
    d1 (strong); GJ (e,) [N m2]; rest (e, 3) rest kappa1, kappa2 [-] and twist
    [rad]; ghost_t, ghost_d1 (e, 3) the clamp tangent and director (ghosts only).
    """

    linear = False

    def __init__(self, nodes, rows, lever, l_bar, EI, GJ, rest, ghost_t=None, ghost_d1=None, middle2=None):
        self.nodes = np.asarray(nodes, np.int64).reshape(-1, 3)
        # a rigid joint between two framed rods is a hinge whose two segments end at two nodes held
        # together by a link: e = B - A, f = C - B2 (B2 = B for an ordinary hinge)
        self.middle2 = self.nodes[:, 1] if middle2 is None else np.asarray(middle2, np.int64).reshape(-1)
        self.split = middle2 is not None
        self.rows = np.asarray(rows, np.int64).reshape(-1, 2)
        self.lever = np.asarray(lever, float).reshape(-1, 2)
        self.l_bar = np.asarray(l_bar, float).reshape(-1)
        self.EI = np.asarray(EI, float).reshape(-1, 2)
        self.GJ = np.asarray(GJ, float).reshape(-1)
        self.rest = np.asarray(rest, float).reshape(-1, 3)
        e = self.nodes.shape[0]
        self.ghost = self.nodes[:, 0] < 0
        self.ghost_t = np.zeros((e, 3)) if ghost_t is None else np.asarray(ghost_t, float).reshape(-1, 3)
        self.ghost_d1 = np.zeros((e, 3)) if ghost_d1 is None else np.asarray(ghost_d1, float).reshape(-1, 3)
        self.any_ghost = bool(self.ghost.any())
        # stiffness over Voronoi length: energy = sum_k c_k / 2 (q_k - q_k0)^2 with q = (kappa1, kappa2, m)
        self.c = np.column_stack([self.EI / self.l_bar[:, None], self.GJ / self.l_bar])

    @property
    def count(self) -> int:
        return int(self.nodes.shape[0])

    def element_dofs(self) -> np.ndarray:
        """(e, 11) flat generalized dof of each element entry, -1 where a ghost has none; (e, 14) with
        ``middle2`` (nodes A, B, B2, C, then the two turns)."""
        nodes = (np.column_stack([self.nodes[:, :2], self.middle2, self.nodes[:, 2]]) if self.split
                 else self.nodes)
        n3 = 3 * nodes[:, :, None] + np.arange(3)[None, None, :]
        n3 = np.where(nodes[:, :, None] >= 0, n3, -1).reshape(nodes.shape[0], -1)
        r = np.where(self.rows >= 0, 3 * self.rows, -1)
        return np.concatenate([n3, r], axis=1)

    # -------------------------------------------------------------- geometry
    def _geometry(self, X: np.ndarray):
        A, B, C = self.nodes[:, 0], self.nodes[:, 1], self.nodes[:, 2]
        ef = X[C] - X[self.middle2]
        ee = X[B] - X[np.maximum(A, 0)]
        d1e = X[np.maximum(self.rows[:, 0], 0)]
        d1f = X[self.rows[:, 1]]
        if self.any_ghost:
            g = self.ghost
            ee = np.where(g[:, None], self.ghost_t, ee)
            d1e = np.where(g[:, None], self.ghost_d1, d1e)
        te, ne = _unit(ee)
        tf, nf = _unit(ef)
        if self.any_ghost:
            # a ghost segment has the length that makes its derivative blocks vanish harmlessly
            ne = np.where(self.ghost, np.abs(self.lever[:, 1]), ne)
        return te, tf, ne, nf, d1e, d1f

    def _frame(self, X: np.ndarray, sl: slice = slice(None)):
        """Component-major geometry of the elements ``sl``: te, tf, d1e, d1f (3, e) and ne, nf (e,), as
        ``_geometry``."""
        XT = np.asarray(X).T
        n, rows = self.nodes[sl], self.rows[sl]
        ee = XT[:, n[:, 1]] - XT[:, np.maximum(n[:, 0], 0)]
        ef = XT[:, n[:, 2]] - XT[:, self.middle2[sl]]
        d1e = XT[:, np.maximum(rows[:, 0], 0)]
        d1f = XT[:, rows[:, 1]]
        g = self._ghosts(sl)
        if g.size:
            ee[:, g] = self.ghost_t[sl][g].T
            d1e[:, g] = self.ghost_d1[sl][g].T
        ne, nf = np.sqrt(_dt(ee, ee)), np.sqrt(_dt(ef, ef))
        te, tf = ee / ne, ef / nf
        if g.size:
            ne[g] = np.abs(self.lever[sl][g, 1])
        return te, tf, ne, nf, d1e, d1f

    def _strains(self, X: np.ndarray, sl: slice = slice(None)):
        """(q (3, e), frame): kappa1, kappa2, m component-major, and what they were computed from."""
        te, tf, ne, nf, d1e, d1f = self._frame(X, sl)
        d2e, d2f = _cr(te, d1e), _cr(tf, d1f)
        c = _cr(te, tf)
        ab = _dt(te, tf)
        chi = 1.0 + ab
        kb = (2.0 / chi) * c
        q = np.empty((3, te.shape[1]))
        np.multiply(0.5, _dt(kb, d2e + d2f), out=q[0])
        np.multiply(-0.5, _dt(kb, d1e + d1f), out=q[1])
        p = ab * d1e + _cr(c, d1e) + (_dt(c, d1e) / chi) * c  # d1e transported to tf (``transport``)
        np.arctan2(_dt(_cr(p, d1f), tf), _dt(p, d1f), out=q[2])
        return q, (te, tf, ne, nf, d1e, d1f, d2e, d2f, chi, kb)

    def _ghosts(self, sl: slice) -> np.ndarray:
        """Positions of the ghost elements among the elements ``sl``."""
        return np.flatnonzero(self.ghost[sl]) if self.any_ghost else np.zeros(0, np.intp)

    def strains(self, X: np.ndarray) -> np.ndarray:
        """(e, 3) kappa1, kappa2 [-] (integrated curvatures) and twist m [rad]."""
        return np.ascontiguousarray(self._strains(X)[0].T)

    def energy(self, X: np.ndarray) -> float:
        q = self._strains(X)[0] - self.rest.T
        return float(0.5 * np.sum(self.c.T * q * q))

    # ----------------------------------------------------------- derivatives
    def _derivatives(self, X: np.ndarray, hessian: bool, weighted: bool = False):
        """(q, grad, H): the strains (e, 3), their gradients (e, 3, 11) and, with ``hessian``, their
        Hessians (e, 3, 11, 11); with ``weighted`` instead the one (e, 11, 11) matrix
        ``sum_k c_k (q_k - q_k0) Hessian(q_k)`` of ``_edge_hessian`` (one pass, component-major).
        This element-major, per-strain form is the reference the tests check the fast one against."""
        te, tf, ne, nf, d1e, d1f = self._geometry(X)
        d2e, d2f = _cross(te, d1e), _cross(tf, d1f)
        chi = 1.0 + _dot(te, tf)
        kb = 2.0 * _cross(te, tf) / chi[:, None]
        k1 = 0.5 * _dot(kb, d2e + d2f)
        k2 = -0.5 * _dot(kb, d1e + d1f)
        m = signed_angle(transport(te, tf, d1e), d1f, tf)
        tt = (te + tf) / chi[:, None]
        dt1 = (d1e + d1f) / chi[:, None]
        dt2 = (d2e + d2f) / chi[:, None]
        ie, jf = 1.0 / ne, 1.0 / nf
        # gradients with respect to the edge vectors e, f and the angles (theta_e, theta_f)
        k1_e = ie[:, None] * (-k1[:, None] * tt + _cross(tf, dt2))
        k1_f = jf[:, None] * (-k1[:, None] * tt - _cross(te, dt2))
        k2_e = ie[:, None] * (-k2[:, None] * tt - _cross(tf, dt1))
        k2_f = jf[:, None] * (-k2[:, None] * tt + _cross(te, dt1))
        m_e = (0.5 * ie)[:, None] * kb
        m_f = (0.5 * jf)[:, None] * kb
        # a ghost segment (clamp) is fixed in space: nothing depends on it or on its angle
        live = (~self.ghost).astype(float)
        k1_e, k2_e, m_e = live[:, None] * k1_e, live[:, None] * k2_e, live[:, None] * m_e
        e_cnt = self.count
        grad = np.zeros((e_cnt, 3, 11))  # d(kappa1, kappa2, m) / d(element dofs)

        def put_nodes(k, ge, gf):
            grad[:, k, 0:3] = -ge
            grad[:, k, 3:6] = ge - gf
            grad[:, k, 6:9] = gf

        put_nodes(0, k1_e, k1_f)
        put_nodes(1, k2_e, k2_f)
        put_nodes(2, m_e, m_f)
        Le, Lf = self.lever[:, 0], self.lever[:, 1]
        grad[:, 0, 9] = -0.5 * _dot(kb, d1e) / Le
        grad[:, 0, 10] = -0.5 * _dot(kb, d1f) / Lf
        grad[:, 1, 9] = -0.5 * _dot(kb, d2e) / Le
        grad[:, 1, 10] = -0.5 * _dot(kb, d2f) / Lf
        grad[:, 2, 9] = -1.0 / Le
        grad[:, 2, 10] = 1.0 / Lf
        grad[:, :, 9] *= live[:, None]
        q = np.column_stack([k1, k2, m])
        if not hessian:
            return q, grad, None
        if weighted:
            W = self._edge_hessian(X, stress=True, material=False)
            W = _to_element(_to_element(W, False, 0), False, 1)
            return q, grad, np.ascontiguousarray(W.transpose(2, 0, 1))
        H = _reference_hessians(e_cnt, te, tf, kb, chi, k1, k2, dt1, dt2, d1e, d1f, d2e, d2f, ie, jf, tt, live,
                                Le, Lf)
        return q, grad, H

    def _edge_gradients(self, X: np.ndarray, sl: slice = slice(None)):
        """(s, J, parts): the generalized stresses s = c (q - q0) (3, e) and the strains' gradients J
        (3, 8, e) in the edge dofs z = (e, f, u_e, u_f) (edge vectors and director turns as arc lengths),
        component-major; ``parts`` what the Hessian needs besides. The same expressions as
        ``_derivatives``; a ghost's e and u_e entries are zero."""
        q, (te, tf, ne, nf, d1e, d1f, d2e, d2f, chi, kb) = self._strains(X, sl)
        ic = 1.0 / chi
        tt, dt1, dt2 = (te + tf) * ic, (d1e + d1f) * ic, (d2e + d2f) * ic
        ie, jf = 1.0 / ne, 1.0 / nf
        k1, k2 = q[0], q[1]
        J = np.empty((3, 8, te.shape[1]))
        J[0, 0:3] = ie * (_cr(tf, dt2) - k1 * tt)
        J[0, 3:6] = -jf * (k1 * tt + _cr(te, dt2))
        J[1, 0:3] = -ie * (k2 * tt + _cr(tf, dt1))
        J[1, 3:6] = jf * (_cr(te, dt1) - k2 * tt)
        np.multiply(0.5 * ie, kb, out=J[2, 0:3])
        np.multiply(0.5 * jf, kb, out=J[2, 3:6])
        lever = self.lever[sl]
        iLe, iLf = 1.0 / lever[:, 0], 1.0 / lever[:, 1]
        kd = np.stack([_dt(kb, d1e), _dt(kb, d1f), _dt(kb, d2e), _dt(kb, d2f)])
        np.multiply(-0.5 * iLe, kd[0], out=J[0, 6])
        np.multiply(-0.5 * iLf, kd[1], out=J[0, 7])
        np.multiply(-0.5 * iLe, kd[2], out=J[1, 6])
        np.multiply(-0.5 * iLf, kd[3], out=J[1, 7])
        np.negative(iLe, out=J[2, 6])
        J[2, 7] = iLf
        g = self._ghosts(sl)
        if g.size:  # a ghost segment (clamp) is fixed in space: nothing depends on it or its angle
            J[:, 0:3, g] = 0.0
            J[:, 6, g] = 0.0
        s = self.c[sl].T * (q - self.rest[sl].T)
        return s, J, (q, te, tf, d1e, d1f, d2e, d2f, ic, kb, tt, dt1, dt2, ie, jf, iLe, iLf, kd)

    def element_gradient(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(e, 11 or 14) dE/d(element dofs) and (e, 3) generalized stresses c (q - q0): moments [N m], torque."""
        # sum_k s_k grad q_k of ``_edge_gradients`` collected by vector: kappa -> s1 kappa1 + s2 kappa2,
        # d~ -> s1 d~2 - s2 d~1 (as in ``_edge_hessian``), without the (3, 8, e) gradients
        q, (te, tf, ne, nf, d1e, d1f, d2e, d2f, chi, kb) = self._strains(X)
        s = self.c.T * (q - self.rest.T)
        w0, w1, w2 = s
        ic = 1.0 / chi
        Dt = (w0 * ic) * (d2e + d2f) - (w1 * ic) * (d1e + d1f)
        kt = (w0 * q[0] + w1 * q[1]) * ic * (te + tf)
        hk = (0.5 * w2) * kb
        gz = np.empty((8, te.shape[1]))
        np.multiply(1.0 / ne, _cr(tf, Dt) - kt + hk, out=gz[0:3])
        np.multiply(1.0 / nf, hk - kt - _cr(te, Dt), out=gz[3:6])
        gz[6] = -(0.5 * (w0 * _dt(kb, d1e) + w1 * _dt(kb, d2e)) + w2) / self.lever[:, 0]
        gz[7] = (w2 - 0.5 * (w0 * _dt(kb, d1f) + w1 * _dt(kb, d2f))) / self.lever[:, 1]
        g = self._ghosts(slice(None))
        if g.size:
            gz[0:3, g] = 0.0
            gz[6, g] = 0.0
        return np.ascontiguousarray(_to_element(gz, self.split).T), np.ascontiguousarray(s.T)

    def element_hessian(self, X: np.ndarray, gauss_newton: bool = False) -> np.ndarray:
        """(e, 11, 11) Hessian of each element's energy in the element dofs ((e, 14, 14) with ``middle2``).

        gauss_newton: only ``sum_k c_k grad q_k grad q_k^T``, dropping the
        ``(q_k - q_k0) Hessian(q_k)`` part, positive semi-definite. Far from
        equilibrium a rod cut with a curved outline (rest curvature about its
        strong axis) has large ``q - q0`` everywhere, and that part makes the
        exact Hessian strongly indefinite; the Gauss-Newton matrix of this
        least-squares energy is then the better model, as for the bars
        (physics.terms.axial). Newton uses it while the residual is large.

        Computed component-major in the 8 edge dofs (``_edge_hessian``), then mapped to the element dofs
        and written element-major into an array that is reused by a later call once nothing refers to it.
        """
        e, p = self.count, 14 if self.split else 11
        if gauss_newton:  # sum_k c_k grad q_k grad q_k^T as stacked (p, 3) (3, p) products, element-major
            s, J, _ = self._edge_gradients(X)
            G = np.ascontiguousarray(_to_element(J, self.split, 1).transpose(2, 0, 1))  # (e, 3, p)
            return np.matmul(G.transpose(0, 2, 1), self.c[:, :, None] * G, out=self._buffer((e, p, p)))
        out = self._buffer((e, p, p)).reshape(e, p * p)
        for a in range(0, e, CHUNK):
            sl = slice(a, min(a + CHUNK, e))
            n = sl.stop - a
            Hz = self._edge_hessian(X, stress=not gauss_newton, material=True, sl=sl)
            rows = _to_element(Hz, self.split, 0, out=self._work("rows", (p, 8, n)))
            full = _to_element(rows, self.split, 1, out=self._work("full", (p, p, n)))
            np.copyto(out[sl], full.reshape(p * p, n).T)
        return out.reshape(e, p, p)

    @staticmethod
    def _buffer(shape: tuple) -> np.ndarray:
        """A new (e, p, p) output array for each call (as fast as refilling the last one: numpy's allocator
        keeps the block; measured 0.66 against 0.61 ms for the pavilion's 4,880 elements)."""
        return np.empty(shape)

    def __getstate__(self) -> dict:  # copies and pickles leave the scratch arrays (and their thread-local) behind
        state = dict(self.__dict__)
        state.pop("_scratch", None)
        return state

    def _store(self) -> dict:
        """This thread's arrays kept between calls."""
        local = self.__dict__.get("_scratch")
        if local is None:
            local = self.__dict__["_scratch"] = threading.local()
        store = getattr(local, "arrays", None)
        if store is None:
            store = local.arrays = {}
        return store

    def _work(self, name: str, shape: tuple) -> np.ndarray:
        """A scratch array kept between calls (per thread): a new multi-megabyte array per call costs its
        page faults again (about as much as the arithmetic done in it)."""
        store = self._store()
        size = int(np.prod(shape))
        a = store.get(name)
        if a is None or a.size < size:
            a = store[name] = np.empty(size)
        return a[:size].reshape(shape)

    def _edge_hessian(self, X: np.ndarray, stress: bool, material: bool, sl: slice = slice(None)) -> np.ndarray:
        """(8, 8, e) Hessians in the edge dofs z = (e, f, u_e, u_f): the material part
        ``sum_k c_k grad q_k grad q_k^T`` and/or the stress part ``sum_k s_k Hessian(q_k)``, s = c (q - q0).

        The stress part in one pass: every block of ``_derivatives``' per-strain Hessians is linear in the
        vectors it is built from (``d~``, the directors, ``kb``), so the weighted sum is the same
        expressions with the weighted vectors: ``kappa -> s1 kappa1 + s2 kappa2``, ``d~ -> s1 d~2 - s2 d~1``,
        the directors ``s1 d2 - s2 d1`` and the twist's ``-s3 (t + t~)`` beside them.
        """
        s, J, (q, te, tf, d1e, d1f, d2e, d2f, ic, kb, tt, dt1, dt2, ie, jf, iLe, iLf, kd) = self._edge_gradients(X, sl)
        e = s.shape[1]
        H = self._work("H", (8, 8, e))
        if material:  # sum_k c_k J_k J_k^T: one einsum pass, no (8, 8, e) temporaries
            np.einsum("kie,kje->ije", self.c[sl].T[:, None, :] * J, J, out=H)
        else:
            H[...] = 0.0
        if not stress:
            return H
        w0, w1, w2 = s
        kap = w0 * q[0] + w1 * q[1]
        kc = kap * ic
        Dt = w0 * dt2 - w1 * dt1
        ee2, ff2, ef = ie * ie, jf * jf, ie * jf
        De = w0 * d2e - w1 * d1e - w2 * (te + tt)
        Df = w0 * d2f - w1 * d1f - w2 * (tf + tt)
        # The (e, f) blocks of the stress part as a sum of seven outer products l_r r_r^T of 6-vectors (the
        # edge parts), then the identity, cross-product-matrix, angle and mixed terms entry by entry. With
        # p = (ie t~, jf t~), a = (-ie tf x D~, jf te x D~), n = (ie te, -jf tf):
        #   ee: ie^2 [2 kappa t~t~^T - sym(A t~^T) + sym(kb De^T) / 4 + kc te te^T - kc I]
        #   ff: jf^2 [2 kappa t~t~^T + sym(B t~^T) + sym(kb Df^T) / 4 + kc tf tf^T - kc I]
        #   ef: ie jf [2 kappa t~t~^T - (A + s3 kb / 2) t~^T + t~ B^T - kc te tf^T - [v]x - kc I]
        # = 2 kappa p p^T + p a^T + a p^T + kc n n^T + the kb terms below, A = tf x D~, B = te x D~.
        Lr = self._work("L", (7, 6, e))
        Rr = self._work("R", (7, 6, e))
        np.multiply(ie, tt, out=Lr[0, 0:3])
        np.multiply(jf, tt, out=Lr[0, 3:6])
        np.multiply(-ie, _cr(tf, Dt), out=Lr[1, 0:3])
        np.multiply(jf, _cr(te, Dt), out=Lr[1, 3:6])
        np.multiply(2.0 * kap, Lr[0], out=Rr[0])
        Rr[0] += Lr[1]
        Rr[1] = Lr[0]
        np.multiply(ie, te, out=Rr[2, 0:3])
        np.multiply(-jf, tf, out=Rr[2, 3:6])
        np.multiply(kc, Rr[2], out=Lr[2])
        # ee: kb De^T / 4 and its transpose with the ef (fe) part -s3 kb t~^T / 2; ff: kb Df^T / 4 and transpose
        np.multiply(ie, kb, out=Lr[3, 0:3])
        Lr[3, 3:6] = 0.0
        np.multiply(0.25 * ie, De, out=Rr[3, 0:3])
        np.multiply(-0.5 * w2 * jf, tt, out=Rr[3, 3:6])
        Lr[4] = Rr[3]
        Rr[4] = Lr[3]
        Lr[5, 0:3] = 0.0
        np.multiply(jf, kb, out=Lr[5, 3:6])
        Rr[5, 0:3] = 0.0
        np.multiply(0.25 * jf, Df, out=Rr[5, 3:6])
        Lr[6] = Rr[5]
        Rr[6] = Lr[5]
        H[0:6, 0:6] += np.einsum("rie,rje->ije", Lr, Rr, out=self._work("W", (6, 6, e)))
        v = (Dt - (w2 * ic) * te) * ef  # ie jf [v]x: minus in the ef block, plus in the fe block
        for i, j, k, sign in ((0, 1, 2, 1.0), (0, 2, 1, -1.0), (1, 2, 0, 1.0)):  # [v]x[i, j] = -sign v_k
            H[i, 3 + j] += sign * v[k]
            H[j, 3 + i] -= sign * v[k]
            H[3 + j, i] += sign * v[k]
            H[3 + i, j] -= sign * v[k]
        for i in range(3):
            H[i, i] -= kc * ee2
            H[3 + i, 3 + i] -= kc * ff2
            H[i, 3 + i] -= kc * ef
            H[3 + i, i] -= kc * ef
        # mixed edge-angle blocks: d/dtheta of the edge gradients, weighted (kappa1 with d1, kappa2 with d2)
        for j, (d_a, d_b, iL) in ((6, (d1e, d2e, iLe)), (7, (d1f, d2f, iLf))):
            de = w0 * d_a + w1 * d_b  # the weighted director: linear in what follows
            kdt = (0.5 * _dt(kb, de)) * tt
            ce = (ie * iL) * (kdt - _cr(tf, de) * ic)
            cf = (jf * iL) * (kdt + _cr(te, de) * ic)
            H[0:3, j] += ce
            H[j, 0:3] += ce
            H[3:6, j] += cf
            H[j, 3:6] += cf
        H[6, 6] += (w1 * kd[0] - w0 * kd[2]) * 0.5 * iLe**2
        H[7, 7] += (w1 * kd[1] - w0 * kd[3]) * 0.5 * iLf**2
        g = self._ghosts(sl)
        if g.size:
            H[0:3, :, g] = 0.0
            H[:, 0:3, g] = 0.0
            H[6, :, g] = 0.0
            H[:, 6, g] = 0.0
        return H

    def moments(self, X: np.ndarray) -> np.ndarray:
        """(e, 3) bending moments about d2 (weak) and d1 (strong) [N m], and the torque [N m]."""
        q = self.strains(X)
        return self.c * (q - self.rest)
