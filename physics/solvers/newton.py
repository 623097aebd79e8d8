"""Static Newton solver: sparse Hessian, inertia-controlled shift, line search, increment cut-back.

Each iteration solves ``(H + mu D) dx = f`` on the free degrees of freedom,
with H the sparse Hessian of the total potential energy (supports
eliminated) and D its diagonal. The factorisation is a symmetric-mode
SuperLU (diagonal pivots only), so by Sylvester's law of inertia the signs of
U's diagonal count the negative eigenvalues: the shift ``mu`` grows until the
shifted matrix is positive definite, which makes ``dx`` a descent direction
past buckling (post-buckling, an indefinite H) and where zero-energy modes
remain. ``mu`` decays again as iterations succeed, so convergence is
quadratic near a stable equilibrium (a modified Newton / Levenberg-Marquardt
scheme; Nocedal & Wright, Numerical Optimization, ch. 3.4).

A backtracking (Armijo) line search on the total potential energy accepts
steps, and a step is never longer than a quarter of the structure's size.

Prescribed motion (support targets moved since the state) and, with
``settings.previous_loads``, load changes are applied in increments: the
whole change first; when an increment fails, it is halved (cut back) and
retried from the last converged state, and grows again after successes. A
secant predictor extrapolates the free degrees of freedom along the path.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from ..model import Model
from ..state import Loads, Report, State, Supports
from ..system import System
from .common import Clock, NewtonSettings, initial_position, prepare, strain_guard


def _factor(H: sp.csr_matrix, mu: float, D: np.ndarray):
    """Factor H + mu diag(D); returns (lu, number of non-positive pivots) or (None, -1) if singular."""
    A = H if mu == 0 else H + sp.diags(mu * D)
    try:
        lu = splu(A.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                  options={"SymmetricMode": True})
    except RuntimeError:
        return None, -1
    d = lu.U.diagonal()
    if not np.all(np.isfinite(d)):
        return None, -1
    return lu, int(np.count_nonzero(d <= 0))


def _harmonic_predictor(system: System, prob, x: np.ndarray, xt: np.ndarray) -> np.ndarray:
    """Spread a jump of the prescribed nodes into the structure by harmonic extension.

    Every free node moves by the average of its neighbours' moves (a graph
    Laplacian solve over bars, hinges and links), so a support pushed by more
    than a segment length compresses the whole rod evenly instead of
    inverting the segment next to it. A linear-elastic predictor would not
    do: for a nearly straight rod it linearises inextensibility and throws
    the rod far sideways.
    """
    jump = xt - x
    if not np.any(jump):
        return xt
    L = system.graph_laplacian()
    out = xt.copy()
    for k in range(3):
        if not np.any(jump[:, k]):
            continue
        free = ~prob.fixed[:, k]
        if not free.any():
            continue
        rhs = -(L[free][:, ~free] @ jump[~free, k])
        try:
            out[free, k] += splu(L[free][:, free].tocsc()).solve(rhs)
        except RuntimeError:  # a free part connected to no support along k: leave it
            pass
    return out


def _chord_corrections(system: System, prob, x: np.ndarray, lu, E: float, tol_E: float, steps: int) -> np.ndarray:
    """Shamanskii chord steps: re-use the factorisation for up to ``steps`` more corrections.

    A Newton step rotates segments linearly, which stretches them to second
    order; with a large E A / E I that stretch dominates the next residual.
    A chord step with the same factors removes most of it for one force
    evaluation and a back-substitution. Kept only while energy decreases.
    """
    free = prob.free_flat
    for _ in range(steps):
        f, _ = system.forces(x)
        dx = lu.solve(f.reshape(-1)[free])
        xn = x.reshape(-1).copy()
        xn[free] += dx
        xn = xn.reshape(x.shape)
        En = system.energy(xn)
        if not (np.isfinite(En) and En <= E + tol_E):
            break
        x, E = xn, En
    return x


def _iterate(system: System, prob, x: np.ndarray, settings: NewtonSettings, hist: list, it0: int,
             step_cap: float):
    """Newton iterations at fixed targets. Returns (ok, x, iterations, residual, reason)."""
    free = prob.free_flat
    mu = 0.0
    for it in range(settings.max_iter):
        f, scale = system.forces(x)
        res = prob.residual(f, scale)
        hist.append(res)
        if settings.observer is not None and settings.record_every and (it0 + it) % settings.record_every == 0:
            settings.observer(it0 + it, x, res)
        if res <= settings.tol:
            return True, x, it, res, "converged"
        guard = strain_guard(system, x)
        if guard:
            return False, x, it, res, f"diverged: {guard}"
        r = f.reshape(-1)[free]
        H = system.hessian(x, prob.dof_index)
        D = np.abs(H.diagonal())
        D[D == 0] = D.max() if D.max() > 0 else 1.0
        mu = mu / 4.0 if mu > 1e-10 else 0.0
        lu, neg = _factor(H, mu, D)
        tries = 0
        while (lu is None or neg > 0) and tries < 60:
            mu = max(mu * 4.0, 1e-8)
            lu, neg = _factor(H, mu, D)
            tries += 1
        if lu is None or neg > 0:
            return False, x, it, res, "failed: no positive definite shift of the Hessian found"
        dx = lu.solve(r)
        big = float(np.abs(dx).max())
        if big > step_cap:
            dx *= step_cap / big
        slope = float(r @ dx)
        E0 = system.energy(x)
        tol_E = 1e-12 * (abs(system.internal_energy(x)) + abs(float(np.vdot(system.f_ext, x)))) + 1e-300
        alpha, accepted = 1.0, False
        xf = x.reshape(-1)
        for _ in range(40):
            xn = xf.copy()
            xn[free] += alpha * dx
            xn = xn.reshape(x.shape)
            E1 = system.energy(xn)
            if np.isfinite(E1) and E1 <= E0 - 1e-4 * alpha * slope + tol_E:
                accepted = True
                break
            alpha *= 0.5
        if not accepted:
            return False, x, it, res, "failed: the line search found no decrease of energy"
        x = _chord_corrections(system, prob, xn, lu, E1, tol_E, settings.chord_steps)
    f, scale = system.forces(x)
    res = prob.residual(f, scale)
    return res <= settings.tol, x, settings.max_iter, res, "iteration limit"


def solve(model: Model, supports: Supports, loads: Loads, state: State | None = None,
          settings: NewtonSettings | None = None) -> tuple[State, Report]:
    """Static equilibrium by Newton's method with incremental prescribed motion."""
    settings = settings or NewtonSettings()
    clock = Clock()
    x0 = initial_position(model, state)
    system = System(model, supports, loads)
    prob = prepare(model, supports, loads, x0, settings, system)
    fixed = prob.fixed
    start, end = x0[fixed], prob.target[fixed]
    f_new = system.f_ext.copy()
    f_old = settings.previous_loads.external(model) if settings.previous_loads is not None else f_new
    ramp_loads = not np.array_equal(f_old, f_new)
    span = float(np.ptp(np.vstack([x0, prob.target]), axis=0).max()) or 1.0
    step_cap = 0.25 * span

    hist: list[float] = []
    x = x0.copy()
    x_prev, s_prev = None, 0.0
    s_done, step = 0.0, 1.0
    iterations, increments, cutbacks = 0, 0, 0
    reason = ""
    res = float("nan")
    converged = False
    while True:
        s_try = min(1.0, s_done + step)
        xt = x.copy()
        if x_prev is not None and s_done > s_prev:
            xt += (s_try - s_done) / (s_done - s_prev) * (x - x_prev)
        xt[fixed] = start + s_try * (end - start)
        if x_prev is None or s_done <= s_prev:
            xt = _harmonic_predictor(system, prob, x, xt)
        system.f_ext = f_old + s_try * (f_new - f_old) if ramp_loads else f_new
        ok, xn, its, res, why = _iterate(system, prob, xt, settings, hist, iterations, step_cap)
        iterations += its
        if ok:
            increments += 1
            x_prev, s_prev = x, s_done
            x, s_done = xn, s_try
            if s_done >= 1.0:
                converged = True
                break
            step = min(2.0 * step, 1.0 - s_done)
            if increments >= settings.max_increments:
                reason = (f"did not converge: {increments} increments reached only {100 * s_done:.1f}% "
                          f"of the prescribed change (max_increments={settings.max_increments})")
                break
            continue
        cutbacks += 1
        if cutbacks > settings.max_cutbacks:
            reason = (f"did not converge: the increment was cut back {settings.max_cutbacks} times and still failed "
                      f"({why}, relative residual {res:.3g}); reached {100 * s_done:.1f}% of the prescribed change. "
                      f"Check supports (a mechanism?), give an imperfection, or raise max_cutbacks")
            break
        step *= 0.5
    system.f_ext = f_new
    f, scale = system.forces(x)
    final_res = prob.residual(f, scale) if converged else res
    if converged:
        reason = (f"converged: residual {final_res:.2e} <= tol {settings.tol:.0e} after {iterations} iterations "
                  f"in {increments} increment{'s' if increments != 1 else ''}"
                  + (f" ({cutbacks} cut-backs)" if cutbacks else ""))
    if settings.observer is not None:
        settings.observer(iterations, x, final_res)
    report = Report(solver="newton", converged=converged, reason=reason, iterations=iterations,
                    residual=final_res, wall_s=clock.elapsed, history={"residual": np.asarray(hist)},
                    diverged=reason.startswith("diverged"), increments=increments)
    return State(position=x, velocity=np.zeros_like(x)), report
