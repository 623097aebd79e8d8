"""Independent checks of physics.closed_form.

Two kinds of check:
* published reference numbers, asserted to the digits in which they are quoted
  (Timoshenko & Gere; Bisshopp & Drucker 1945; catenary example);
* the elliptic-integral forms against direct high-accuracy ODE integrations
  (solve_ivp, rtol 1e-12) of the same elastica equations.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from physics.closed_form import (
    cantilever_self_weight,
    cantilever_tip_load,
    catenary,
    catenary_shape,
    euler_critical_load,
    pinned_elastica,
    pinned_elastica_drop,
    pinned_elastica_shape,
    tan_x_equals_x_root,
)

ODE = dict(method="DOP853", rtol=1e-12, atol=1e-13)


def quoted(value, reference, digits_after_point):
    """``value`` agrees with ``reference`` as quoted with that many decimals."""
    return abs(value - reference) <= 0.5 * 10.0 ** (-digits_after_point) + 1e-15


# ---------------------------------------------------------------------------
# pinned-pinned elastica
# ---------------------------------------------------------------------------


def test_pinned_elastica_published_chord_07():
    e = pinned_elastica(0.7)
    assert quoted(e.rise, 0.314313, 6)
    assert quoted(e.end_rotation_deg, 64.888, 3)
    assert quoted(e.load, 11.6530, 4)
    assert e.k == pytest.approx(math.sin(0.5 * e.end_rotation), rel=1e-14)
    assert e.load == pytest.approx(4.0 * e.K ** 2, rel=1e-14)
    assert e.max_moment == pytest.approx(e.load * e.rise, rel=1e-13)


def test_pinned_elastica_drop_shape_ends_touch():
    d = pinned_elastica_drop()
    assert 2.0 * d.E == pytest.approx(d.K, rel=1e-14)
    assert quoted(d.end_rotation_deg, 130.7, 1)
    assert quoted(d.k, 0.9089, 4)
    e = pinned_elastica(0.0)  # via the chord inversion
    assert e.k == pytest.approx(d.k, rel=1e-13)
    assert e.load == pytest.approx(d.load, rel=1e-13)
    assert e.rise == pytest.approx(d.rise, rel=1e-13)
    shape = pinned_elastica_shape(0.0, 201)
    assert np.allclose(shape[0], shape[-1], atol=1e-15)


def test_pinned_elastica_straight_limit_and_monotonicity():
    assert pinned_elastica(1.0).load == pytest.approx(math.pi ** 2, rel=1e-15)
    assert pinned_elastica(1.0).load == pytest.approx(euler_critical_load(2), rel=1e-15)
    near = pinned_elastica(1.0 - 1e-8)
    assert near.load == pytest.approx(math.pi ** 2, rel=1e-7)
    # small-amplitude theory: chord ~ 1 - m, rise ~ 2 k / pi
    assert near.rise == pytest.approx(2.0 / math.pi * math.sqrt(1e-8), rel=1e-6)
    chords = np.linspace(0.99, -0.9, 40)
    recs = [pinned_elastica(c) for c in chords]
    for c, r in zip(chords, recs):
        assert 2.0 * r.E / r.K - 1.0 == pytest.approx(c, abs=1e-14)
    assert np.all(np.diff([r.load for r in recs]) > 0)
    assert np.all(np.diff([r.end_rotation for r in recs]) > 0)
    with pytest.raises(ValueError):
        pinned_elastica(1.01)
    with pytest.raises(ValueError):
        pinned_elastica(-1.0)


def _elastica_ode(load, alpha):
    # pinned end at s = 0: moment-free so theta' = 0, theta = alpha; theta'' = -load sin(theta)
    def rhs(s, y):
        th, ka = y[0], y[1]
        return [ka, -load * math.sin(th), math.cos(th), math.sin(th)]

    return solve_ivp(rhs, (0.0, 1.0), [alpha, 0.0, 0.0, 0.0], dense_output=True, **ODE)


@pytest.mark.parametrize("chord", [0.95, 0.7, 0.3, 0.0, -0.5])
def test_pinned_elastica_against_ode(chord):
    e = pinned_elastica(chord)
    sol = _elastica_ode(e.load, e.end_rotation)
    th1, ka1, x1, y1 = sol.y[:, -1]
    assert th1 == pytest.approx(-e.end_rotation, abs=1e-9)
    assert ka1 == pytest.approx(0.0, abs=1e-8)       # moment-free at the far pin
    assert x1 == pytest.approx(chord, abs=1e-10)
    assert y1 == pytest.approx(0.0, abs=1e-10)
    assert sol.sol(0.5)[3] == pytest.approx(e.rise, abs=1e-10)
    assert sol.sol(0.5)[1] == pytest.approx(-e.max_moment, rel=1e-9)  # curvature L at midspan
    # shape from Jacobi elliptic functions vs the integrated curve, same arclengths
    n = 65
    shape = pinned_elastica_shape(chord, n)
    ref = sol.sol(np.linspace(0.0, 1.0, n))[2:4].T
    assert shape.shape == (n, 2)
    assert np.max(np.abs(shape - ref)) < 1e-10
    # equal arclength spacing 1/(n-1) (chord of each short arc slightly less)
    seg = np.linalg.norm(np.diff(shape, axis=0), axis=1)
    assert np.all(seg <= 1.0 / (n - 1) + 1e-14)
    assert seg.sum() == pytest.approx(1.0, abs=1e-3)


def test_pinned_elastica_shape_scaling():
    a = pinned_elastica_shape(0.7, 11)
    b = pinned_elastica_shape(0.7, 11, length=3.0)
    assert np.allclose(b, 3.0 * a, rtol=1e-15, atol=0)
    assert a[5, 0] == pytest.approx(0.35, abs=1e-14)
    assert a[5, 1] == pytest.approx(pinned_elastica(0.7).rise, abs=1e-14)
    assert np.allclose(pinned_elastica_shape(1.0, 5), np.column_stack([np.linspace(0, 1, 5), np.zeros(5)]))


# ---------------------------------------------------------------------------
# cantilever, tip load of fixed direction
# ---------------------------------------------------------------------------


def test_cantilever_tip_load_bisshopp_drucker():
    r1 = cantilever_tip_load(1.0)
    assert quoted(r1.deflection, 0.30172, 5)
    assert quoted(r1.shortening, 0.05643, 5)
    r2 = cantilever_tip_load(2.0)
    assert quoted(r2.deflection, 0.49346, 5)
    assert quoted(r2.shortening, 0.16064, 5)


def _shoot_tip_load(alpha):
    def rhs(s, y):
        th, ka = y[0], y[1]
        return [ka, -alpha * math.cos(th), 2.0 * math.sin(0.5 * th) ** 2, math.sin(th)]

    def run(k0):
        return solve_ivp(rhs, (0.0, 1.0), [0.0, k0, 0.0, 0.0], **ODE).y[:, -1]

    # root moment of the physical branch: theta in [0, theta0 < pi/2], so
    # k0 = sqrt(2 alpha sin theta0) < sqrt(2 alpha); step down from that bound
    # to bracket it (small k0 can reach spurious curled solutions at large alpha)
    hi = math.sqrt(2.0 * alpha)
    lo = 0.9 * hi
    while run(lo)[1] > 0.0:
        hi, lo = lo, 0.9 * lo
    k0 = brentq(lambda k: run(k)[1], lo, hi, xtol=1e-14, rtol=1e-15)
    return k0, run(k0)


@pytest.mark.parametrize("alpha", [0.3, 1.0, 2.0, 5.0, 20.0])
def test_cantilever_tip_load_against_shooting(alpha):
    r = cantilever_tip_load(alpha)
    k0, (th1, _ka1, u1, v1) = _shoot_tip_load(alpha)
    assert r.tip_rotation == pytest.approx(th1, abs=1e-9)
    assert r.deflection == pytest.approx(v1, abs=1e-9)
    assert r.shortening == pytest.approx(u1, abs=1e-9)
    assert r.root_moment == pytest.approx(k0, rel=1e-9)
    assert r.k ** 2 == pytest.approx(0.5 * (1.0 + math.sin(r.tip_rotation)), rel=1e-14)


@pytest.mark.parametrize("alpha", [50.0, 100.0])
def test_cantilever_tip_load_large_alpha_satisfies_ode(alpha):
    # shooting is ill-conditioned here (the physical root moment lies within
    # ~1e-8 relative of sqrt(2 alpha) and curled spurious roots exist below),
    # so integrate forward from the closed-form root curvature instead
    r = cantilever_tip_load(alpha)

    def rhs(s, y):
        th, ka = y[0], y[1]
        return [ka, -alpha * math.cos(th), 2.0 * math.sin(0.5 * th) ** 2, math.sin(th)]

    th1, ka1, u1, v1 = solve_ivp(rhs, (0.0, 1.0), [0.0, r.root_moment, 0.0, 0.0], **ODE).y[:, -1]
    assert ka1 == pytest.approx(0.0, abs=1e-6 * alpha)
    assert th1 == pytest.approx(r.tip_rotation, abs=1e-9)
    assert u1 == pytest.approx(r.shortening, abs=1e-9)
    assert v1 == pytest.approx(r.deflection, abs=1e-9)


def test_incomplete_elliptic_integrals_avoid_scipy_19498():
    # scipy.special.ellipeinc / ellipkinc are wrong at this (phi, m) pair (scipy issue #19498)
    from scipy.integrate import quad

    from physics.closed_form import _ell_e, _ell_f

    phi, m = 1.344970406492151, 0.28780776004652775
    e_ref = quad(lambda t: math.sqrt(1.0 - m * math.sin(t) ** 2), 0.0, phi, epsabs=1e-15)[0]
    f_ref = quad(lambda t: 1.0 / math.sqrt(1.0 - m * math.sin(t) ** 2), 0.0, phi, epsabs=1e-15)[0]
    assert _ell_e(phi, m) == pytest.approx(e_ref, rel=1e-14)
    assert _ell_f(phi, m) == pytest.approx(f_ref, rel=1e-14)
    assert _ell_e(-phi, m) == pytest.approx(-e_ref, rel=1e-14)


def test_cantilever_tip_load_limits_and_branch_continuity():
    a = 1e-4
    r = cantilever_tip_load(a)
    assert r.deflection == pytest.approx(a / 3.0, rel=1e-6)        # P L^3 / 3 EI
    assert r.tip_rotation == pytest.approx(a / 2.0, rel=1e-6)      # P L^2 / 2 EI
    assert r.shortening == pytest.approx(a * a / 15.0, rel=1e-3)   # (1/2) int theta^2 ds
    assert cantilever_tip_load(0.0).deflection == 0.0
    lo, hi = cantilever_tip_load(1.0), cantilever_tip_load(1.0 + 1e-12)
    assert hi.deflection - lo.deflection == pytest.approx(0.0, abs=1e-12)
    assert hi.shortening - lo.shortening == pytest.approx(0.0, abs=1e-12)
    big = cantilever_tip_load(1e3)  # tip nearly along the load, x_tip -> sqrt(2/alpha)
    assert 0.0 < math.pi / 2 - big.tip_rotation < 1e-12
    assert 1.0 - big.shortening == pytest.approx(math.sqrt(2.0 / 1e3), rel=1e-12)
    assert big.deflection == pytest.approx(1.0 - (2.0 - math.sqrt(2.0)) / math.sqrt(1e3), rel=1e-9)
    with pytest.raises(ValueError):
        cantilever_tip_load(-1.0)


# ---------------------------------------------------------------------------
# cantilever, uniform load of fixed direction
# ---------------------------------------------------------------------------


def test_cantilever_self_weight_small_deflection_limit():
    b = 1e-3
    r = cantilever_self_weight(b)
    assert r.linear_deflection == b / 8.0
    assert r.deflection == pytest.approx(b / 8.0, rel=1e-5)
    assert r.root_moment == pytest.approx(b / 2.0, rel=1e-5)
    assert r.tip_rotation == pytest.approx(b / 6.0, rel=1e-5)


def _shoot_self_weight(beta):
    def rhs(s, y):
        th, ka = y[0], y[1]
        return [ka, -beta * (1.0 - s) * math.cos(th), 2.0 * math.sin(0.5 * th) ** 2, math.sin(th)]

    def run(k0):
        return solve_ivp(rhs, (0.0, 1.0), [0.0, k0, 0.0, 0.0], **ODE).y[:, -1]

    k0 = brentq(lambda k: run(k)[1], 0.0, 0.5 * beta, xtol=1e-14, rtol=1e-15)
    return k0, run(k0)


@pytest.mark.parametrize("beta", [1.0, 5.0, 20.0])
def test_cantilever_self_weight_bvp_against_shooting(beta):
    r = cantilever_self_weight(beta)
    k0, (th1, _ka1, u1, v1) = _shoot_self_weight(beta)
    assert r.deflection == pytest.approx(v1, abs=1e-8)
    assert r.shortening == pytest.approx(u1, abs=1e-8)
    assert r.tip_rotation == pytest.approx(th1, abs=1e-8)
    assert r.root_moment == pytest.approx(k0, rel=1e-7)
    assert r.deflection < r.linear_deflection


# ---------------------------------------------------------------------------
# catenary
# ---------------------------------------------------------------------------


def test_catenary_reference():
    c = catenary(10.0, 12.0)
    assert quoted(c.a, 4.69542, 5)
    assert quoted(c.sag, 2.92344, 5)
    assert 2.0 * c.a * math.sinh(10.0 / (2.0 * c.a)) == pytest.approx(12.0, rel=1e-14)
    assert c.sag == pytest.approx(c.a * (math.cosh(5.0 / c.a) - 1.0), rel=1e-13)
    w = 2.5
    cw = catenary(10.0, 12.0, w=w)
    assert cw.H == pytest.approx(w * c.a, rel=1e-15)
    assert cw.V == pytest.approx(w * 6.0, rel=1e-15)
    assert cw.T_max == pytest.approx(math.hypot(cw.H, cw.V), rel=1e-13)


def test_catenary_shallow_limit_and_shape():
    # shallow cable: length - span ~ 8 sag^2 / (3 span)  (Irvine, ch. 1)
    c = catenary(10.0, 10.0 + 1e-8)
    assert c.sag == pytest.approx(math.sqrt(3.0 * 10.0 * 1e-8 / 8.0), rel=1e-6)
    pts = catenary_shape(10.0, 12.0, 401)
    assert pts.shape == (401, 2)
    assert np.allclose(pts[[0, -1]], [[0.0, 0.0], [10.0, 0.0]], atol=1e-15)
    assert pts[200, 0] == pytest.approx(5.0, abs=1e-14)
    assert pts[200, 1] == pytest.approx(-catenary(10.0, 12.0).sag, abs=1e-14)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert seg.sum() == pytest.approx(12.0, rel=1e-5)
    assert np.all(seg <= 12.0 / 400 + 1e-14)
    a = catenary(10.0, 12.0).a
    assert np.allclose(pts[:, 1], a * (np.cosh((pts[:, 0] - 5.0) / a) - np.cosh(5.0 / a)), atol=1e-12)
    with pytest.raises(ValueError):
        catenary(10.0, 9.0)


# ---------------------------------------------------------------------------
# Euler buckling
# ---------------------------------------------------------------------------


def test_euler_critical_loads():
    assert quoted(euler_critical_load(1), 2.4674, 4)
    assert quoted(euler_critical_load(2), 9.8696, 4)
    assert quoted(euler_critical_load(3), 20.19, 2)
    assert quoted(euler_critical_load(3), 20.1907, 4)
    assert quoted(euler_critical_load(4), 39.478, 3)
    x = tan_x_equals_x_root()
    assert quoted(x, 4.4934, 4)
    assert math.tan(x) == pytest.approx(x, rel=1e-12)
    assert euler_critical_load("clamped-pinned") == euler_critical_load(3)
    assert euler_critical_load("Pinned_Pinned") == euler_critical_load(2)
    with pytest.raises(ValueError):
        euler_critical_load(5)
