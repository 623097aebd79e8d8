"""Independent checks of reference.closed_form.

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

from reference.closed_form import (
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

    from reference.closed_form import _ell_e, _ell_f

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


# ---------------------------------------------------------------------------
# rods with torsion: small deflection, St Venant torsion constant
# ---------------------------------------------------------------------------

from reference.closed_form import (  # noqa: E402
    cantilever_small_deflection,
    greenhill_twisted_rod,
    lateral_torsional_cantilever,
    michell_ring_critical_twist,
    rectangle_torsion_constant,
    torsion_torque,
)


def test_cantilever_small_deflection_and_torsion_torque():
    assert cantilever_small_deflection(2.0, 3.0, 4.0) == pytest.approx(4.5, rel=1e-15)
    # the large-deflection closed form tends to it (deflection / L -> alpha / 3)
    a = 1e-5
    assert cantilever_tip_load(a).deflection == pytest.approx(cantilever_small_deflection(a, 1.0, 1.0), rel=1e-9)
    assert torsion_torque(3.0, 0.2, 1.5) == pytest.approx(0.4, rel=1e-15)


def test_rectangle_torsion_constant_square_and_thin_strip():
    # square: J = 0.1406 b^4 (Timoshenko & Goodier k1 = 0.141; 0.1406 as usually quoted)
    assert quoted(rectangle_torsion_constant(1.0, 1.0), 0.1406, 4)
    assert rectangle_torsion_constant(2.0, 2.0) == pytest.approx(16.0 * rectangle_torsion_constant(1.0, 1.0), rel=1e-14)
    # thin strip b/t = 15.4: Roark's b t^3/3 (1 - 0.63 t/b); the exact coefficient is
    # 0.630249 and the neglected terms ~ exp(-pi b/t), so agreement ~2e-5 < 1e-3
    b, t = 15.4, 1.0
    roark = b * t ** 3 / 3.0 * (1.0 - 0.63 * t / b)
    assert rectangle_torsion_constant(b, t) == pytest.approx(roark, rel=1e-3)
    assert rectangle_torsion_constant(b, t) == pytest.approx(roark, rel=1e-4)
    assert rectangle_torsion_constant(t, b) == rectangle_torsion_constant(b, t)  # symmetric
    with pytest.raises(ValueError):
        rectangle_torsion_constant(1.0, 0.0)


@pytest.mark.parametrize("ratio,k1", [(1.0, 0.141), (1.5, 0.196), (2.0, 0.229), (2.5, 0.249),
                                      (3.0, 0.263), (4.0, 0.281), (5.0, 0.291), (10.0, 0.312)])
def test_rectangle_torsion_constant_timoshenko_goodier_table(ratio, k1):
    # Timoshenko & Goodier's table of k1 = J / (b t^3), quoted to 3 decimals
    J = rectangle_torsion_constant(ratio, 1.0)
    assert quoted(J / ratio, k1, 3)
    # Roark's b t^3 [1/3 - 0.21 t/b (1 - t^4 / (12 b^4))]: within 0.2 % for every b/t
    roark = ratio * (1.0 / 3.0 - 0.21 / ratio * (1.0 - 1.0 / (12.0 * ratio ** 4)))
    assert J == pytest.approx(roark, rel=2e-3)


# ---------------------------------------------------------------------------
# lateral-torsional buckling of a tip-loaded cantilever strip
# ---------------------------------------------------------------------------


def test_lateral_torsional_cantilever_bessel_vs_ode():
    pb = lateral_torsional_cantilever(1.0, 1.0, 1.0)
    po = lateral_torsional_cantilever(1.0, 1.0, 1.0, method="ode")
    # Bessel zero to ~1e-15; the shooting root to ~1e-12 (rtol 1e-13): 1e-10 is safe
    assert po == pytest.approx(pb, rel=1e-10)
    assert quoted(pb, 4.0126, 4)               # Prandtl / Michell / Timoshenko & Gere: 4.013
    # scaling P_cr = gamma sqrt(EI1 GJ) / L^2
    assert lateral_torsional_cantilever(2.0, 3.0, 1.5) == pytest.approx(pb * math.sqrt(6.0) / 2.25, rel=1e-14)
    assert lateral_torsional_cantilever(2.0, 3.0, 1.5, method="ode") == pytest.approx(pb * math.sqrt(6.0) / 2.25, rel=1e-10)


def test_lateral_torsional_cantilever_mode_shape_is_the_bessel_solution():
    # phi = sqrt(1 - s) J_{-1/4}(gamma (1 - s)^2 / 2) solves phi'' + gamma^2 (1-s)^2 phi = 0,
    # is zero at the clamp and has zero slope at the free end
    from scipy.special import jv

    g = lateral_torsional_cantilever(1.0, 1.0, 1.0)
    phi = lambda s: math.sqrt(1.0 - s) * jv(-0.25, 0.5 * g * (1.0 - s) ** 2)  # noqa: E731
    assert abs(phi(0.0)) < 1e-14
    h = 1e-4
    for s in (0.2, 0.5, 0.8):
        d2 = (phi(s + h) - 2 * phi(s) + phi(s - h)) / h ** 2
        assert d2 + (g * (1.0 - s)) ** 2 * phi(s) == pytest.approx(0.0, abs=1e-6)
    assert (phi(1.0 - 1e-6) - phi(1.0 - 2e-6)) / 1e-6 == pytest.approx(0.0, abs=1e-5)


@pytest.mark.parametrize("beta,c", [(240.0, 1.5), (4.0, 1.3)])
def test_lateral_torsional_cantilever_finite_EI2_two_routes(beta, c):
    # reduced linearised equations about the Bisshopp-Drucker planar state vs
    # the full nonlinear 3-D Kirchhoff rod (finite-difference Jacobian,
    # error ~1e-9): 1e-8
    p1 = lateral_torsional_cantilever(1.0, c, 1.0, EI2=beta)
    p2 = lateral_torsional_cantilever(1.0, c, 1.0, EI2=beta, method="kirchhoff3d")
    assert p1 == pytest.approx(p2, rel=1e-8)
    assert p1 > lateral_torsional_cantilever(1.0, c, 1.0)


def test_lateral_torsional_cantilever_finite_EI2_limits():
    p_inf = lateral_torsional_cantilever(1.0, 1.5, 1.0)
    # a 100 x 6.5 mm strip (EI2/EI1 = 240, GJ/EI1 = 1.5): the docstring's 1.006179
    assert quoted(lateral_torsional_cantilever(1.0, 1.5, 1.0, EI2=240.0) / p_inf, 1.006179, 6)
    # EI2 -> inf recovers the Bessel value
    assert lateral_torsional_cantilever(1.0, 1.5, 1.0, EI2=1e9) == pytest.approx(p_inf, rel=1e-8)
    # first order in 1/EI2: P_cr / P_inf - 1 = (a EI1 + b GJ) / EI2. In the
    # linearised equations EI1 enters only through dM3' = -M2 (1/EI1 - 1/EI2) dM1,
    # i.e. EI1 -> EI1 / (1 - EI1/EI2), so a = 1/2 exactly (the pure-bending
    # factor's term, Timoshenko & Gere ch. 6); second-order terms ~1/beta = 1e-5
    beta = 1e5
    x = [(lateral_torsional_cantilever(1.0, c, 1.0, EI2=beta) / lateral_torsional_cantilever(1.0, c, 1.0) - 1.0) * beta
         for c in (0.5, 1.0)]
    a, b = 2.0 * x[0] - x[1], 2.0 * (x[1] - x[0])
    assert a == pytest.approx(0.5, abs=1e-3)
    assert b == pytest.approx(0.643, abs=1e-3)  # the docstring's fitted value
    with pytest.raises(ValueError):
        lateral_torsional_cantilever(1.0, 1.0, 1.0, EI2=0.5)


# ---------------------------------------------------------------------------
# Greenhill: twisted straight rod
# ---------------------------------------------------------------------------


def _boundary_matrix_smallest_sv(M, t, ends):
    """Smallest singular value of the 4x4 boundary matrix of EI w'''' - i M w''' - T w'' = 0.

    EI = L = 1. Basis of solutions from the characteristic roots r = 0 (double)
    and EI r^2 - i M r - T = 0 (r = 0 triple and r = i M when T = 0); each
    column normalised. Built directly from the ODE and the boundary conditions,
    independently of the characteristic equations in closed_form.
    """
    if t == 0.0:
        k = M
        fns = [(lambda s: 1.0, lambda s: 0.0, lambda s: 0.0),
               (lambda s: s, lambda s: 1.0, lambda s: 0.0),
               (lambda s: s * s, lambda s: 2 * s, lambda s: 2.0),
               (lambda s: np.exp(1j * k * s), lambda s: 1j * k * np.exp(1j * k * s), lambda s: -k * k * np.exp(1j * k * s))]
    else:
        lam = np.roots([1.0, -M, t]).astype(complex)  # w = exp(i lam s): -lam^2 + M lam - t = 0
        fns = [(lambda s: 1.0, lambda s: 0.0, lambda s: 0.0), (lambda s: s, lambda s: 1.0, lambda s: 0.0)]
        for la in lam:
            fns.append((lambda s, la=la: np.exp(1j * la * s), lambda s, la=la: 1j * la * np.exp(1j * la * s),
                        lambda s, la=la: -la * la * np.exp(1j * la * s)))
    rows = []
    for s in (0.0, 1.0):
        if ends == "clamped":
            rows.append([f(s) for f, _d, _dd in fns])                 # w = 0
            rows.append([d(s) for _f, d, _dd in fns])                 # w' = 0
        else:
            rows.append([f(s) for f, _d, _dd in fns])                 # w = 0
            rows.append([1j * dd(s) + M * d(s) for _f, d, dd in fns])  # i EI w'' + M w' = 0: moment = axial torque
    A = np.array(rows, dtype=complex)
    A = A / np.linalg.norm(A, axis=0)
    return np.linalg.svd(A, compute_uv=False)[-1]


def test_greenhill_clamped_published():
    g = greenhill_twisted_rod(1.0, 1.0)
    assert quoted(g.torque_factor, 8.9868, 4)
    assert quoted(g.torque_factor / math.pi, 2.86, 2)   # Timoshenko & Gere: 2.86 pi EI / L
    assert g.torque_factor == pytest.approx(2.0 * tan_x_equals_x_root(), rel=1e-15)
    r = greenhill_twisted_rod(2.0, 3.0, GJ=2.0 / 1.3)
    assert r.torque == pytest.approx(g.torque_factor * 2.0 / 3.0, rel=1e-14)
    assert r.twist_angle == pytest.approx(g.torque_factor * 1.3, rel=1e-14)
    assert quoted(r.turns, 1.8594, 4)
    assert r.twist_density == pytest.approx(r.twist_angle / 3.0, rel=1e-14)


@pytest.mark.parametrize("t", [-30.0, -10.0, 0.0, 1e-6, 5.0, 50.0, 200.0])
def test_greenhill_clamped_closed_vs_ritz(t):
    # Rayleigh-Ritz with 24 polynomials converges spectrally (~1e-13): 1e-10
    closed = greenhill_twisted_rod(1.0, 1.0, axial_force=t).torque_factor
    ritz = greenhill_twisted_rod(1.0, 1.0, axial_force=t, method="ritz").torque_factor
    assert closed == pytest.approx(ritz, rel=1e-10)


@pytest.mark.parametrize("ends,t", [("clamped", 0.0), ("clamped", 5.0), ("clamped", -10.0),
                                    ("pinned", 0.0), ("pinned", 5.0), ("pinned", -3.0)])
def test_greenhill_boundary_matrix_singular_first_at_m_cr(ends, t):
    m_cr = greenhill_twisted_rod(1.0, 1.0, axial_force=t, ends=ends).torque_factor
    assert _boundary_matrix_smallest_sv(m_cr, t, ends) < 1e-9
    # and regular below: no smaller critical torque
    for m in np.linspace(0.05, 0.98, 40) * m_cr:
        assert _boundary_matrix_smallest_sv(m, t, ends) > 1e-4


def test_greenhill_pinned_and_limits():
    assert greenhill_twisted_rod(1.0, 1.0, ends="pinned").torque_factor == pytest.approx(2.0 * math.pi, rel=1e-15)
    # compression approaching the Euler load needs no torque
    assert greenhill_twisted_rod(1.0, 1.0, axial_force=-4.0 * math.pi ** 2 * (1 - 1e-6)).torque_factor < 0.1
    with pytest.raises(ValueError):
        greenhill_twisted_rod(1.0, 1.0, axial_force=-40.0)
    with pytest.raises(ValueError):
        greenhill_twisted_rod(1.0, 1.0, ends="pinned", method="ritz")


# ---------------------------------------------------------------------------
# Michell: twisted ring
# ---------------------------------------------------------------------------


def test_michell_ring_published():
    r = michell_ring_critical_twist(1.0, 1.0, 1.0)
    assert quoted(r.turns, 1.7321, 4)                      # sqrt(3) turns for EI = GJ
    s = michell_ring_critical_twist(1.3, 1.0, 2.0)         # nu = 0.3 circle: EI/GJ = 1.3
    assert s.turns == pytest.approx(math.sqrt(3.0) * 1.3, rel=1e-15)
    assert quoted(s.turns, 2.2517, 4)
    assert s.twist_angle == pytest.approx(2.0 * math.pi * s.turns, rel=1e-15)
    assert s.twist_density == pytest.approx(s.twist_angle / (2.0 * math.pi * 2.0), rel=1e-15)
    assert s.torque * 2.0 / 1.3 == pytest.approx(math.sqrt(3.0), rel=1e-14)   # GJ tau R / EI = sqrt 3


@pytest.mark.parametrize("ratio,mode", [(1.3, 2), (0.7, 2), (1.0, 3)])
def test_michell_ring_closed_vs_energy(ratio, mode):
    # energy with a Fuller-writhe and central-difference Hessians (step 1e-4:
    # error ~1e-8; trapezoid sums spectrally exact): 1e-6
    closed = michell_ring_critical_twist(ratio, 1.0, 1.0, mode=mode)
    energy = michell_ring_critical_twist(ratio, 1.0, 1.0, mode=mode, method="energy")
    assert energy.turns == pytest.approx(closed.turns, rel=1e-6)
    assert closed.turns == pytest.approx(math.sqrt(mode * mode - 1.0) * ratio, rel=1e-15)
