"""Closed-form and high-precision reference solutions for tests and benchmarks.

This module is deliberately *independent* of the rest of ``bendform``: it
imports numpy and scipy only, never another project module, so that it can
serve as an external check of the particle-spring-bending physics.

All results are dimensionless unless stated otherwise (lengths divided by the
member length ``L``, loads in the usual buckling form ``P L^2 / EI``), so the
functions are unit-system agnostic.

Contents
--------
``pinned_elastica`` / ``pinned_elastica_shape`` / ``pinned_elastica_drop``
    Inextensible pinned-pinned Euler elastica (first mode) for a prescribed
    chord, via complete elliptic integrals and Jacobi elliptic functions.
    Timoshenko & Gere, *Theory of Elastic Stability* (2nd ed., 1961), sec. 2.7;
    Love, *A Treatise on the Mathematical Theory of Elasticity* (4th ed.,
    1927), ch. XIX (the "kinetic analogue" / elastica); Frisch-Fay,
    *Flexible Bars* (1962), ch. 3.
``cantilever_tip_load``
    Cantilever with a tip load of fixed (vertical) direction; elliptic-integral
    solution of Bisshopp & Drucker, "Large deflection of cantilever beams",
    Quart. Appl. Math. 3 (1945) 272-275.
``cantilever_self_weight``
    Cantilever under a uniformly distributed load of fixed (vertical)
    direction, by ``scipy.integrate.solve_bvp`` (no closed form exists);
    small-deflection limit ``q L^4 / (8 EI)``.
``catenary`` / ``catenary_shape``
    Inextensible chain hanging between supports at equal height.
    Irvine, *Cable Structures* (1981), ch. 1.
``euler_critical_load``
    The four Euler buckling cases; Timoshenko & Gere, secs. 2.1-2.5.

Sign conventions are stated per function.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_bvp
from scipy.optimize import brentq
from scipy.special import ellipe, ellipj, ellipk, ellipkm1, elliprd, elliprf

__all__ = [
    "PinnedElastica",
    "pinned_elastica",
    "pinned_elastica_shape",
    "pinned_elastica_drop",
    "CantileverTipLoad",
    "cantilever_tip_load",
    "CantileverSelfWeight",
    "cantilever_self_weight",
    "Catenary",
    "catenary",
    "catenary_shape",
    "euler_critical_load",
    "tan_x_equals_x_root",
]

_XTOL = 1e-15  # absolute root tolerance used with brentq
_RTOL = 4 * np.finfo(float).eps


# ---------------------------------------------------------------------------
# Incomplete elliptic integrals
# ---------------------------------------------------------------------------
#
# scipy.special.ellipkinc / ellipeinc (Cephes) return grossly wrong values for
# isolated argument pairs (scipy issue #19498, open; e.g. ellipeinc(1.344970406492151,
# 0.28780776004652775) = 1.3503 instead of 1.2596, hit by the elastica shape at
# chord 0.7). The incomplete integrals are therefore evaluated from Carlson's
# symmetric forms (DLMF 19.25.5, 19.25.9), valid for |phi| <= pi/2, 0 <= m <= 1:
#     F(phi|m) = s R_F(c^2, 1 - m s^2, 1)
#     E(phi|m) = s R_F(c^2, 1 - m s^2, 1) - (m/3) s^3 R_D(c^2, 1 - m s^2, 1)


def _ell_f(phi, m):
    """Incomplete elliptic integral of the first kind F(phi | m), |phi| <= pi/2."""
    s, c = np.sin(phi), np.cos(phi)
    return s * elliprf(c * c, 1.0 - m * s * s, 1.0)


def _ell_e(phi, m):
    """Incomplete elliptic integral of the second kind E(phi | m), |phi| <= pi/2."""
    s, c = np.sin(phi), np.cos(phi)
    d = 1.0 - m * s * s
    return s * elliprf(c * c, d, 1.0) - (m / 3.0) * s ** 3 * elliprd(c * c, d, 1.0)


# ---------------------------------------------------------------------------
# Pinned-pinned elastica
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class PinnedElastica:
    """First-mode inextensible pinned-pinned elastica of length ``L``.

    Attributes
    ----------
    chord_ratio : chord between the pins / L (1 = straight, 0 = ends touch).
    k : elliptic modulus, ``k = sin(alpha / 2)`` with ``alpha`` the end rotation.
    m : elliptic parameter ``m = k**2`` (scipy convention).
    m1 : complementary parameter ``1 - m``, kept separately because it is
        resolved far more finely than ``m`` when ``k -> 1``.
    K, E : complete elliptic integrals of the first and second kind at ``m``.
    load : axial end load ``P L^2 / EI = 4 K(m)^2``.
    rise : midspan rise (maximum distance from the chord) / L, ``= k / K``.
    end_rotation : end slope ``alpha`` relative to the chord [rad].
    end_rotation_deg : the same in degrees.
    max_moment : midspan bending moment ``M L / EI = P L^2/EI * rise = 4 k K``
        (equal to the midspan curvature times L).
    """

    chord_ratio: float
    k: float
    m: float
    m1: float
    K: float
    E: float
    load: float
    rise: float
    end_rotation: float
    end_rotation_deg: float
    max_moment: float


def _elastica_from_m(m: float, m1: float | None = None, chord_ratio: float | None = None) -> PinnedElastica:
    """Assemble the elastica record from the parameter ``m`` (and ``m1 = 1 - m``)."""
    if m1 is None:
        m1 = 1.0 - m
    K = float(ellipkm1(m1)) if m > 0.5 else float(ellipk(m))
    E = float(ellipe(m))
    k = math.sqrt(m)
    if chord_ratio is None:
        chord_ratio = 2.0 * E / K - 1.0
    # alpha = 2 asin(k) = pi - 2 asin(k'), the latter accurate as k -> 1
    alpha = 2.0 * math.asin(k) if m <= 0.5 else math.pi - 2.0 * math.asin(math.sqrt(m1))
    return PinnedElastica(
        chord_ratio=float(chord_ratio), k=k, m=m, m1=m1, K=K, E=E, load=4.0 * K * K, rise=k / K,
        end_rotation=alpha, end_rotation_deg=math.degrees(alpha), max_moment=4.0 * k * K,
    )


_CHORD_M_HALF = float(2.0 * ellipe(0.5) / ellipk(0.5) - 1.0)  # chord at m = 1/2 (0.4569)


def pinned_elastica(chord_ratio: float) -> PinnedElastica:
    """Inextensible pinned-pinned Euler elastica (first mode) with a given chord.

    A bar of length ``L`` and bending stiffness ``EI``, pinned at both ends, is
    pushed together until the distance between the pins is
    ``chord_ratio * L``. With the tangent angle ``theta`` measured from the
    chord and the substitution ``sin(theta/2) = k sin(phi)`` the exact solution
    is (Timoshenko & Gere, Theory of Elastic Stability, sec. 2.7; Love,
    Treatise, ch. XIX)::

        lambda L     = 2 K(k)                 (lambda^2 = P / EI)
        P L^2 / EI   = 4 K(k)^2
        chord / L    = 2 E(k) / K(k) - 1
        rise / L     = k / K(k)
        end rotation = 2 arcsin(k)

    ``K``, ``E`` are the complete elliptic integrals; scipy's parameter
    convention ``m = k^2`` is used. ``k`` is found from the chord relation
    with ``brentq`` (the chord decreases monotonically from 1 at ``k = 0`` to
    -1 as ``k -> 1``).

    Parameters
    ----------
    chord_ratio : float in (-1, 1]. ``1`` returns the straight bar at the
        bifurcation (``load = pi^2``). ``0`` is the drop-shaped configuration
        in which the pins meet (end rotation 130.7 deg). Negative chords mean
        the pins have passed each other (the curve then crosses itself near
        the pins, which is physical only for a bar that can pass itself, e.g.
        out of plane). The root is solved in ``log(1 - m)`` for ``m > 1/2``, so
        the scalar results stay accurate to ~1e-14 down to chord ~ -0.99;
        the *shape* (``ellipj`` takes ``m`` itself) loses accuracy as
        ``1 - m`` approaches machine epsilon (chord below ~ -0.85).

    Returns
    -------
    PinnedElastica

    Reference values: chord 0.7 -> rise 0.314313, end rotation 64.888 deg,
    ``P L^2/EI = 11.6530`` (k = 0.536477); chord 0 -> k = 0.908909, end
    rotation 130.710 deg, ``P L^2/EI = 21.5491``, rise 0.391594.
    """
    c = float(chord_ratio)
    if not (-1.0 < c <= 1.0):
        raise ValueError(f"chord_ratio must lie in (-1, 1], got {chord_ratio!r}")
    if c == 1.0:
        return _elastica_from_m(0.0, 1.0, 1.0)
    if c >= _CHORD_M_HALF:
        # small modulus (m <= 1/2): solve for m itself
        f = lambda m: 2.0 * ellipe(m) / ellipk(m) - 1.0 - c  # noqa: E731
        m = brentq(f, 0.0, 0.5, xtol=1e-17, rtol=_RTOL, maxiter=200)
        return _elastica_from_m(m, chord_ratio=c)
    # m > 1/2: solve for log(m1), m1 = 1 - m, with K(m) = ellipkm1(m1), so that
    # k -> 1 (large end rotations, negative chords) stays resolved
    g = lambda t: 2.0 * ellipe(1.0 - math.exp(t)) / ellipkm1(math.exp(t)) - 1.0 - c  # noqa: E731
    lo, hi = math.log(1e-300), math.log(0.5)
    if g(lo) > 0.0:
        raise ValueError(f"chord_ratio {c} too close to -1 to be resolved in double precision")
    t = brentq(g, lo, hi, xtol=1e-14, rtol=_RTOL, maxiter=200)
    m1 = math.exp(t)
    return _elastica_from_m(1.0 - m1, m1, c)


def pinned_elastica_drop() -> PinnedElastica:
    """The drop-shaped pinned elastica whose ends touch (chord 0).

    Solved directly from ``2 E(k) = K(k)`` (independently of the chord
    inversion in :func:`pinned_elastica`): ``k = 0.908909``, end rotation
    ``130.71 deg``, ``P L^2/EI = 21.549``, rise ``0.39159 L``
    (Love, Treatise, ch. XIX; Timoshenko & Gere, sec. 2.7).
    """
    m = brentq(lambda m: 2.0 * ellipe(m) - ellipk(m), 0.5, 0.99, xtol=1e-17, rtol=_RTOL, maxiter=200)
    return _elastica_from_m(m, chord_ratio=0.0)


def pinned_elastica_shape(chord_ratio: float, n: int = 101, length: float = 1.0) -> np.ndarray:
    """Deformed shape of :func:`pinned_elastica` at ``n`` equally spaced arclengths.

    With ``u = lambda s - K`` (``s`` the arclength from the left pin, so
    ``u`` runs from ``-K`` to ``K``) the shape is given by Jacobi elliptic
    functions (Love, Treatise, ch. XIX; Frisch-Fay, Flexible Bars, ch. 3)::

        x(s) = [2 E(am u | m) - u + 2 E(m) - K(m)] / lambda
        y(s) = 2 k cn(u | m) / lambda

    Parameters
    ----------
    chord_ratio : see :func:`pinned_elastica`.
    n : number of points (>= 2), equally spaced in arclength, both pins included.
    length : bar length ``L``; the coordinates are scaled by it.

    Returns
    -------
    (n, 2) array: ``x`` along the chord from the left pin (the right pin is at
    ``chord_ratio * length``), ``y`` the rise (>= 0) normal to the chord.
    """
    if n < 2:
        raise ValueError("n must be >= 2")
    el = pinned_elastica(chord_ratio)
    s = np.linspace(0.0, 1.0, int(n))
    if el.k == 0.0:
        return np.column_stack([s, np.zeros_like(s)]) * length
    lam = 2.0 * el.K  # lambda * L
    u = lam * s - el.K
    _sn, cn, _dn, ph = ellipj(u, el.m)
    eps = _ell_e(ph, el.m)  # Jacobi epsilon function E(am u | m)
    x = (2.0 * eps - u + 2.0 * el.E - el.K) / lam
    y = 2.0 * el.k * cn / lam
    x[0], y[0] = 0.0, 0.0
    x[-1], y[-1] = el.chord_ratio, 0.0
    return np.column_stack([x, np.maximum(y, 0.0)]) * length


# ---------------------------------------------------------------------------
# Cantilever, tip load of fixed direction (Bisshopp & Drucker 1945)
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class CantileverTipLoad:
    """Large-deflection cantilever under a tip load normal to the undeformed axis.

    Attributes
    ----------
    alpha : load parameter ``P L^2 / EI``.
    deflection : tip deflection in the load direction / L.
    shortening : ``(L - x_tip) / L``, the horizontal shortening (along the
        undeformed axis).
    tip_rotation : tip slope relative to the undeformed axis [rad].
    tip_rotation_deg : the same in degrees.
    root_moment : clamping moment ``M0 L / EI = alpha * x_tip / L``.
    k : elliptic modulus, ``k^2 = (1 + sin(tip_rotation)) / 2``.
    """

    alpha: float
    deflection: float
    shortening: float
    tip_rotation: float
    tip_rotation_deg: float
    root_moment: float
    k: float


def cantilever_tip_load(alpha: float) -> CantileverTipLoad:
    """Inextensible cantilever with a tip load of fixed direction (Bisshopp & Drucker).

    The bar is clamped at ``s = 0`` along the x axis; a load ``P`` acts at the
    free end perpendicular to the undeformed axis and keeps its direction
    (non-follower). With ``theta(s)`` the slope, ``EI theta'' = -P cos(theta)``,
    ``theta(0) = 0``, ``theta'(L) = 0``. Writing ``theta0`` for the tip slope,
    ``k^2 = (1 + sin theta0) / 2`` and ``sin(phi1) = 1 / (k sqrt 2)``, the
    solution of Bisshopp & Drucker, "Large deflection of cantilever beams",
    Quart. Appl. Math. 3 (1945) 272-275, reads::

        sqrt(alpha)   = K(k) - F(phi1, k)
        deflection/L  = 1 - 2 / sqrt(alpha) * [E(k) - E(phi1, k)]
        x_tip / L     = sqrt(2 sin(theta0) / alpha)

    ``theta0`` is found with ``brentq``. For ``alpha <= 1`` the Legendre
    addition theorem, ``K - F(phi1) = F(psi)`` and
    ``E - E(phi1) = E(psi) - k^2 sin(phi1) sin(psi)`` with
    ``tan(psi) = sqrt(2 sin theta0 / (1 - sin theta0))``, removes the
    cancellation at small loads; for ``alpha > 1`` the unknown is
    ``log(1 - k^2)`` so that the tip slope near 90 deg stays resolved
    (valid up to ``alpha ~ 1e5``). Absolute accuracy ~1e-14 (the small-load
    shortening ``~ alpha^2 / 15`` therefore has a relative error
    ``~1e-15 / alpha^2``).

    Reference values (Bisshopp & Drucker's table): ``alpha = 1``: deflection
    0.30172, shortening 0.05643; ``alpha = 2``: 0.49346, 0.16064.
    """
    a = float(alpha)
    if not (a >= 0.0 and math.isfinite(a)):
        raise ValueError(f"alpha must be finite and >= 0, got {alpha!r}")
    if a == 0.0:
        return CantileverTipLoad(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, math.sqrt(0.5))
    ra = math.sqrt(a)
    if a <= 1.0:
        def parts(t0: float):
            s0 = math.sin(t0)
            m = 0.5 * (1.0 + s0)
            psi = math.atan(math.sqrt(2.0 * s0 / (1.0 - s0)))
            phi1 = math.asin(min(1.0, 1.0 / math.sqrt(2.0 * m)))
            return s0, m, psi, phi1

        def g(t0: float) -> float:
            _s0, m, psi, _phi1 = parts(t0)
            return float(_ell_f(psi, m)) - ra

        t0 = brentq(g, 0.0, 0.5, xtol=1e-17, rtol=_RTOL, maxiter=200)  # theta0(1) = 0.4614
        s0, m, psi, phi1 = parts(t0)
        e_diff = float(_ell_e(psi, m)) - m * math.sin(phi1) * math.sin(psi)
    else:
        def parts_q(t: float):
            q = math.exp(t)  # q = 1 - k^2 = (1 - sin theta0) / 2
            m = 1.0 - q
            phi1 = math.asin(min(1.0, 1.0 / math.sqrt(2.0 * m)))
            return q, m, phi1

        def h(t: float) -> float:
            q, m, phi1 = parts_q(t)
            return float(ellipkm1(q)) - float(_ell_f(phi1, m)) - ra

        lo = math.log(1e-300)
        if h(lo) < 0.0:
            raise ValueError(f"alpha = {a} too large to be resolved in double precision")
        t = brentq(h, lo, math.log(0.5), xtol=1e-15, rtol=_RTOL, maxiter=200)
        q, m, phi1 = parts_q(t)
        s0 = 1.0 - 2.0 * q
        t0 = 0.5 * math.pi - 2.0 * math.asin(math.sqrt(q))
        e_diff = float(ellipe(m)) - float(_ell_e(phi1, m))
    deflection = 1.0 - 2.0 / ra * e_diff
    xr = math.sqrt(2.0 * s0 / a)
    return CantileverTipLoad(
        alpha=a, deflection=deflection, shortening=1.0 - xr, tip_rotation=t0,
        tip_rotation_deg=math.degrees(t0), root_moment=a * xr, k=math.sqrt(m),
    )


# ---------------------------------------------------------------------------
# Cantilever, uniformly distributed load of fixed direction (solve_bvp)
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class CantileverSelfWeight:
    """Large-deflection cantilever under a uniform vertical load ``q`` per length.

    Attributes
    ----------
    beta : load parameter ``q L^3 / EI``.
    deflection : tip deflection (in the load direction) / L.
    shortening : ``(L - x_tip) / L``.
    tip_rotation : tip slope [rad].
    root_moment : clamping moment ``M0 L / EI`` (``beta / 2`` in linear theory).
    linear_deflection : small-deflection value ``beta / 8`` (``q L^4 / 8 EI``).
    """

    beta: float
    deflection: float
    shortening: float
    tip_rotation: float
    root_moment: float
    linear_deflection: float


def cantilever_self_weight(beta: float, tol: float = 1e-10) -> CantileverSelfWeight:
    """Cantilever under a uniformly distributed load of fixed (vertical) direction.

    Inextensible Euler-Bernoulli bar clamped at ``s = 0`` along the x axis,
    load ``q`` per unit *arclength* (self weight) acting downward and keeping
    its direction. In the dimensionless arclength ``s in [0, 1]``::

        theta'' = -beta (1 - s) cos(theta),   beta = q L^3 / EI
        theta(0) = 0,  theta'(1) = 0,
        (1 - cos theta) integrates to the shortening, sin(theta) to the deflection,

    solved with ``scipy.integrate.solve_bvp`` (continuation in ``beta`` from
    the linear solution for large loads). There is no closed form; the
    small-deflection limit is the textbook ``q L^4 / (8 EI)``, i.e.
    deflection / L -> beta / 8 (Timoshenko & Gere, Mechanics of Materials;
    large-deflection discussion in Frisch-Fay, Flexible Bars, ch. 4).
    """
    b = float(beta)
    if not (b >= 0.0 and math.isfinite(b)):
        raise ValueError(f"beta must be finite and >= 0, got {beta!r}")
    if b == 0.0:
        return CantileverSelfWeight(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    s = np.linspace(0.0, 1.0, 41)

    def linear_guess(bb: float) -> np.ndarray:
        th = bb * (1.0 - (1.0 - s) ** 3) / 6.0
        ka = bb * (1.0 - s) ** 2 / 2.0
        v = bb / 6.0 * (s + ((1.0 - s) ** 4 - 1.0) / 4.0)
        u = np.zeros_like(s)
        return np.vstack([th, ka, u, v])

    def make(bb: float):
        def fun(x, y):
            th, ka = y[0], y[1]
            return np.vstack([ka, -bb * (1.0 - x) * np.cos(th), 2.0 * np.sin(0.5 * th) ** 2, np.sin(th)])

        def bc(ya, yb):
            return np.array([ya[0], ya[2], ya[3], yb[1]])

        return fun, bc

    # continuation: the linear guess is excellent up to beta ~ 1; step geometrically beyond
    betas = [b] if b <= 2.0 else list(np.geomspace(2.0, b, max(2, int(math.ceil(math.log(b / 2.0) / math.log(2.0))) + 1)))
    xs, ys = s, linear_guess(min(b, 2.0))
    sol = None
    for i, bb in enumerate(betas):
        fun, bc = make(float(bb))
        # intermediate continuation steps only need a good guess for the next one
        step_tol = tol if i == len(betas) - 1 else max(tol, 1e-5)
        sol = solve_bvp(fun, bc, xs, ys, tol=step_tol, max_nodes=100000, bc_tol=1e-13)
        if not sol.success:
            raise RuntimeError(f"solve_bvp failed at beta = {bb}: {sol.message}")
        xs, ys = sol.x, sol.y
    th1, _k1, u1, v1 = sol.sol(1.0)
    return CantileverSelfWeight(
        beta=b, deflection=float(v1), shortening=float(u1), tip_rotation=float(th1),
        root_moment=float(sol.sol(0.0)[1]), linear_deflection=b / 8.0,
    )


# ---------------------------------------------------------------------------
# Catenary
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Catenary:
    """Inextensible catenary between two supports at the same height.

    Attributes
    ----------
    span, length : support distance and chain length (same units).
    a : catenary parameter ``H / w`` (length units).
    sag : midspan sag below the supports.
    w : weight per unit length used for the forces.
    H : horizontal tension ``w a`` (constant along the chain).
    V : vertical support reaction ``w length / 2``.
    T_max : tension at the supports ``w (a + sag) = sqrt(H^2 + V^2)``.
    """

    span: float
    length: float
    a: float
    sag: float
    w: float
    H: float
    V: float
    T_max: float


def _sinhc_minus_one(u: float) -> float:
    """``sinh(u)/u - 1`` without cancellation for small ``u``."""
    if abs(u) < 1e-2:
        u2 = u * u
        return u2 / 6.0 * (1.0 + u2 / 20.0 * (1.0 + u2 / 42.0 * (1.0 + u2 / 72.0)))
    return math.sinh(u) / u - 1.0


def catenary(span: float, length: float, w: float = 1.0) -> Catenary:
    """Catenary of an inextensible chain, supports at equal height (Irvine, Cable Structures, ch. 1).

    The parameter ``a = H / w`` solves ``length = 2 a sinh(span / (2 a))``
    (``brentq`` on ``u = span / (2a)``, ``sinh(u)/u = length/span``); then
    ``sag = a (cosh(span/(2a)) - 1)`` and ``H = w a``.

    Reference: span 10, length 12 -> a = 4.69542, sag = 2.92344.
    """
    span, length = float(span), float(length)
    if not (span > 0.0 and length > span):
        raise ValueError("need span > 0 and length > span (inextensible chain)")
    e = (length - span) / span
    f = lambda u: _sinhc_minus_one(u) - e  # noqa: E731
    hi = 1.0
    while f(hi) < 0.0:
        hi *= 2.0
        if hi > 1e3:
            raise ValueError("length / span too large")
    u = brentq(f, 0.0, hi, xtol=1e-300, rtol=_RTOL, maxiter=500)
    a = span / (2.0 * u)
    sag = a * 2.0 * math.sinh(0.5 * u) ** 2  # a (cosh u - 1) without cancellation
    H = w * a
    V = 0.5 * w * length
    return Catenary(span=span, length=length, a=a, sag=sag, w=float(w), H=H, V=V, T_max=w * (a + sag))


def catenary_shape(span: float, length: float, n: int = 101) -> np.ndarray:
    """Points of :func:`catenary` at ``n`` equally spaced arclengths.

    Returns an ``(n, 2)`` array, ``x`` from 0 (left support) to ``span``,
    ``y`` measured upward from the support level (so ``y <= 0``, minimum
    ``-sag`` at midspan). With ``sigma`` the arclength from the low point,
    ``x = span/2 + a asinh(sigma / a)``, ``y = sqrt(a^2 + sigma^2) - a cosh(span / 2a)``.
    Negate ``y`` for the inverted (funicular arch) form.
    """
    if n < 2:
        raise ValueError("n must be >= 2")
    c = catenary(span, length)
    a = c.a
    sigma = np.linspace(-0.5 * c.length, 0.5 * c.length, int(n))
    x = 0.5 * c.span + a * np.arcsinh(sigma / a)
    y = np.hypot(a, sigma) - (a + c.sag)
    x[0], x[-1] = 0.0, c.span
    y[0], y[-1] = 0.0, 0.0
    return np.column_stack([x, y])


# ---------------------------------------------------------------------------
# Euler buckling
# ---------------------------------------------------------------------------


def tan_x_equals_x_root() -> float:
    """Smallest positive root of ``tan x = x`` (4.493409457909064...).

    Solved as ``sin x - x cos x = 0`` on ``(pi, 3 pi / 2)`` with ``brentq``.
    """
    return brentq(lambda x: math.sin(x) - x * math.cos(x), math.pi, 1.5 * math.pi, xtol=1e-15, rtol=_RTOL)


_EULER_NAMES = {
    "clamped-free": 1, "fixed-free": 1, "cantilever": 1,
    "pinned-pinned": 2, "hinged-hinged": 2,
    "clamped-pinned": 3, "fixed-pinned": 3, "pinned-clamped": 3,
    "clamped-clamped": 4, "fixed-fixed": 4,
}


def euler_critical_load(case: int | str) -> float:
    """Critical load ``P_cr L^2 / EI`` of the four Euler cases (Timoshenko & Gere, secs. 2.1-2.5).

    ====  ===============  =====================  ========
    case  supports         P_cr L^2 / EI          value
    ====  ===============  =====================  ========
    1     clamped-free     pi^2 / 4               2.4674
    2     pinned-pinned    pi^2                   9.8696
    3     clamped-pinned   x1^2, tan x1 = x1      20.1907
    4     clamped-clamped  4 pi^2                 39.478
    ====  ===============  =====================  ========

    ``case`` may be the number or a name such as ``"clamped-pinned"``.
    """
    if isinstance(case, str):
        key = case.strip().lower().replace("_", "-").replace(" ", "-")
        if key not in _EULER_NAMES:
            raise ValueError(f"unknown Euler case {case!r}; use 1-4 or one of {sorted(_EULER_NAMES)}")
        case = _EULER_NAMES[key]
    if case == 1:
        return math.pi ** 2 / 4.0
    if case == 2:
        return math.pi ** 2
    if case == 3:
        return tan_x_equals_x_root() ** 2
    if case == 4:
        return 4.0 * math.pi ** 2
    raise ValueError(f"Euler case must be 1, 2, 3 or 4, got {case!r}")
