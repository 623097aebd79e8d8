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

from dataclasses import replace

import numpy as np
import scipy.sparse as sp

from ..linalg import factor_pd
from ..model import Model
from ..stability import check as stability_of
from ..state import Loads, Report, State, Status, Supports
from ..system import System
from .common import (Clock, NewtonSettings, final_state, harmonic_spread, initial_position, prepare, strain_guard,
                     STRAIN_LIMIT, trust_check)

IMPLAUSIBLE = "implausible equilibrium: "
"""Start of the reason of an increment whose equilibrium is no structure (see common.STRAIN_LIMIT)."""
SADDLE_SHIFT = 0.1
"""A try stops when, with the exact Hessian (near equilibrium), two iterations in a row need a shift of at least
this many times its diagonal and do not halve the residual: it is creeping towards an unstable equilibrium
(the strip on edge bent about its stiff axis: 12 such iterations before its first try failed)."""
ALIGNED = 0.5
"""No branch switch where the structure's lean from its shape as built moves its nodes along the critical
mode's directions, node by node, to more than this (the mean |cos| weighted by both): the predictor's
steps follow such a lean onto the mode's branch (``_switch_branch``)."""



def _dot(a: np.ndarray, b: np.ndarray) -> float:
    """The dot product of two arrays of one size, as einsum's single-threaded loop: BLAS's dot product
    waits for a thread of a busy core (17-20 ms a call on a loaded 2-core machine, against 0.05 ms)."""
    return float(np.einsum("i,i->", np.ravel(a), np.ravel(b)))

def _factor(H: sp.csr_matrix, mu: float, D: np.ndarray | None, backend: str = "auto"):
    """A solver for H + mu diag(D), or None when that is not positive definite."""
    A = H if mu == 0 or D is None else H + sp.diags(mu * D)
    return factor_pd(A, backend)


def _shifted_factor(H: sp.csr_matrix, mu: float, backend: str, tries: int = 60):
    """(solver, mu, tries): the smallest shift mu' >= mu/4 (x4 steps) making H + mu' D positive definite."""
    D = np.abs(H.diagonal())
    D[D == 0] = D.max() if D.size and D.max() > 0 else 1.0
    mu = mu / 4.0 if mu > 1e-10 else 0.0
    solve = _factor(H, mu, D, backend)
    k = 0
    while solve is None and k < tries:
        mu = max(mu * 4.0, 1e-8)
        solve = _factor(H, mu, D, backend)
        k += 1
    return solve, mu, k


def _predictor(system: System, prob, x: np.ndarray, xt: np.ndarray, backend: str = "auto",
               steps: int = 3, switch: bool = False) -> np.ndarray | None:
    """Spread a jump of the prescribed dofs into the structure.

    1. Harmonic extension (``common.harmonic_spread``).
    2. A few steps with the Hessian of the last equilibrium (positive definite
       there), each scaled by the minimum of the energy over a geometric
       range of step lengths. For a nearly straight rod pushed together this
       finds the buckling mode and its amplitude, which grows like the square
       root of the shortening where a linear predictor would throw the rod
       far sideways.

    With ``switch`` (the solver's second try at an increment whose first failed), the steps from the
    spread point stepped onto the branch along its critical mode (``_switch_branch``), or None
    when there is nothing to switch to. The steps alone follow the lean: where it is along the critical
    mode (a hint that picks the buckling direction) they find the mode's amplitude better than a
    straight line along it; where it is not they take the
    structure down another branch (a strip on edge pushed with a hint along its stiff axis: they bend it
    about that axis, a state of 150 times the energy of its weak-axis elastica and unstable sideways,
    which Newton then leaves over hundreds of iterations).
    """
    if not np.any(xt != x) or prob.free_count == 0:
        return None if switch else xt
    out = harmonic_spread(system, prob, x, xt)
    if system.crosses(x, out):
        out = xt
    H = system.hessian(x, prob.dof_index)
    lu, _, _ = _shifted_factor(H, 0.0, backend)
    if lu is None:
        return None if switch else out
    if switch:
        span = float(np.ptp(system.layout.positions(out), axis=0).max()) or 1.0
        xs = _switch_branch(system, prob, x, out, 0.25 * span, backend)
        if xs is None:
            return None  # nothing to switch to: the caller's own prediction stands
        out = xs
    return _steps(system, prob, out, lu, steps)


def _steps(system: System, prob, out: np.ndarray, lu, steps: int) -> np.ndarray:
    """The predictor's steps: the last equilibrium's factor ``lu`` on the forces at ``out``, each scaled
    by the least energy over step lengths 2^-k (k = 0 ... 29)."""
    free = prob.free_flat
    best_E = system.energy(out)
    betas = 2.0 ** -np.arange(0, 30)
    for _ in range(steps):
        f, _ = system.forces(out)
        d = lu(f.reshape(-1)[free])
        improved = False
        for beta in betas:
            cand = system.advance(out, free, beta * d)
            E = system.energy(cand)
            if np.isfinite(E) and E < best_E and not system.crosses(out, cand):
                best, best_E, improved = cand, E, True
        if not improved:
            break
        out = best
    return out


def _corrected_search(system: System, xf: np.ndarray, free: np.ndarray, dx: np.ndarray, lu, E0: float,
                      slope: float, tol_E: float, shape, second_order: bool) -> tuple:
    """Backtracking (Armijo) search along dx, each trial point given a second-order correction.

    A Newton step rotates segments linearly, which stretches them to second
    order; with E A L^2 / E I up to 1e8 that stretch, not bending, limits the
    step. At a trial point ``x + a dx`` the force left over is, to second
    order, ``(1 - a) f + a^2 q`` with q from the stretch; solving with the same
    factors and removing the linear part gives the correction ``a^2 H^-1 q``,
    which pulls the point back onto constant lengths (a second-order
    correction as in SQP; Nocedal & Wright, Numerical Optimization, 18.3): a
    rotation by theta then stretches by O(theta^4) instead of O(theta^2).
    The correction is used only while it is smaller than the step itself.
    """
    alpha = 1.0
    for _ in range(40):
        xa = system.advance(xf, free, alpha * dx).reshape(shape)
        candidates = []
        if second_order:
            fa, _ = system.forces(xa)
            corr = lu(fa.reshape(-1)[free]) - (1.0 - alpha) * dx
            if np.all(np.isfinite(corr)) and np.abs(corr).max() <= alpha * np.abs(dx).max():
                candidates.append(system.advance(xa, free, corr))
        candidates.append(xa)
        bound = E0 - 1e-4 * alpha * slope + tol_E
        for xn in candidates:
            E1 = system.energy(xn)
            if np.isfinite(E1) and E1 <= bound and not system.crosses(xf.reshape(shape), xn):
                return xn, E1, alpha
        alpha *= 0.5
    return None, E0, 0.0


def _negative_curvature_direction(H: sp.csr_matrix, backend: str, iterations: int = 30) -> np.ndarray | None:
    """A direction v with v^T H v < 0 (an unstable mode), scaled to max |v| = 1, or None.

    Inverse iteration with the smallest positive definite shift of H: it
    converges to the mode of lowest shifted curvature, which is where H is
    most negative. Deterministic (fixed start vector) and one factorisation.
    """
    solve, _, _ = _shifted_factor(H, 0.0, backend)
    if solve is None:
        return None
    n = H.shape[0]
    v = 1.0 + 0.01 * np.cos(np.arange(n))
    for _ in range(iterations):
        v = solve(v)
        v /= np.abs(v).max()
    if not _dot(v, H @ v) < 0:
        return None
    return v


def _escape(system: System, prob, x: np.ndarray, H: sp.csr_matrix, span: float, backend: str) -> np.ndarray | None:
    """Leave an unstable equilibrium downhill along a negative curvature direction."""
    v = _negative_curvature_direction(H, backend)
    if v is None:
        return None
    free = prob.free_flat
    E0 = system.energy(x)
    best, best_E = None, E0
    for sign in (1.0, -1.0):
        for a in span * 2.0 ** -np.arange(2, 30):
            xn = system.advance(x, free, sign * a * v)
            E = system.energy(xn)
            if E < best_E and not system.crosses(x, xn):
                best, best_E = xn, E
    return best


def _switch_branch(system: System, prob, x_start: np.ndarray, xt: np.ndarray, span: float,
                   backend: str) -> np.ndarray | None:
    """Branch switching: the increment's start point ``xt`` stepped onto the branch along the critical
    mode when it lies past a critical point (its Hessian not positive definite, its members' forces
    beyond their first buckling load); None when it does not, or no step lowers the energy.

    The critical mode is the first linear buckling mode of the stress state at ``xt``: the lowest
    ``lambda`` making ``K + lambda G`` singular, K the Gauss-Newton (material) part of the Hessian,
    G the geometric part (physics.stability.buckling_factors), switched to when ``lambda <= 1``. Not the
    lowest eigenvector at ``xt``: for a strip pushed far past its Euler load that is a wiggle of many
    waves. Its sign is the way the structure already leans from its shape as built (the scenario's
    imperfection or hint, or the stages before: the sign of the mode's product with ``x_start -
    x_built`` over the node coordinates); where that is no guide (a product under 1e-6 of the norms: a
    hint along another mode) it is the sign that makes the mode's largest component positive. No switch
    where the lean already moves the nodes the way the mode does (``ALIGNED``: a hint in the buckling
    plane, which the predictor's steps follow onto its branch and size better than a straight line): the
    switch is for a lean that points elsewhere, e.g. a hint along a strip's stiff axis. The amplitude is
    the one of least energy over ``span * 2^(-k/4)`` (k = 4 ... 80), once more from there while the point
    is still unstable: a straight strip pushed past its Euler load gets the sideways amplitude that gives
    back its length. Used at the start of an increment of prescribed motion; a load stage's
    past-critical solve is not switched (a straight line along the mode stretches the members it turns,
    and its least energy then lies at a far too small amplitude).
    """
    from ..stability import buckling_factors, mode_rows

    free = prob.free_flat
    x = xt
    E = system.energy(x)
    moved = False
    for _ in range(2):
        H = system.hessian(x, prob.dof_index).copy()
        if factor_pd(H, backend) is not None:
            break
        K = system.hessian(x, prob.dof_index, "none").copy()
        try:
            out = buckling_factors(K, H, H - K, 3, backend)  # k = 1 alone can miss the first (ARPACK)
        except Exception:  # an eigen-solve that fails leaves the increment to Newton as before
            break
        if out is None or not out[0].size or not out[0][0] <= 1.0:
            break
        v = mode_rows(out[1][:, 0], free, system.rows)  # largest component positive: the default sign
        lean = system.layout.positions(x_start) - system.model.node_position0
        vn = system.layout.positions(v)
        # node by node, how far the structure's lean points the way the mode moves (the shape aside)
        along = float(np.abs(np.einsum("ij,ij->i", vn, lean)).sum()) / (
            float((np.linalg.norm(vn, axis=1) * np.linalg.norm(lean, axis=1)).sum()) or 1.0)
        if along > ALIGNED and not moved:
            return None  # the lean moves the nodes the mode's way: the Newton steps follow it onto its branch
        proj = _dot(vn, lean) / ((float(np.linalg.norm(vn)) * float(np.linalg.norm(lean))) or 1.0)
        if abs(proj) > 1e-6:
            v = np.sign(proj) * v
        step = v.reshape(-1)[free]
        best, best_E = None, E
        for a in span * 2.0 ** (-np.arange(4, 81) / 4.0):
            cand = system.advance(x, free, a * step)
            Ec = system.energy(cand)
            if np.isfinite(Ec) and Ec < best_E and not system.crosses(x, cand):
                best, best_E = cand, Ec
        if best is None:
            break
        x, E, moved = best, best_E, True
    return x if moved else None


def _iterate(system: System, prob, x: np.ndarray, settings: NewtonSettings, hist: list, it0: int,
             step_cap: float, prescribed_motion: bool = True):
    """Newton iterations at fixed targets. Returns (ok, x, iterations, residual, reason, stable)."""
    free = prob.free_flat
    mu = 0.0
    escapes = 0
    # far from equilibrium: no geometric stiffness with bending under prescribed motion (Gauss-Newton: the
    # compressive forces of a rod pushed past buckling mislead), else only its tensile part;
    # Gauss-Newton that stalls (the residual not halved twice running: membrane action, where tension
    # stiffens the structure) switches to the tensile part for the rest of the increment
    far_mode = "none" if system.has_bending and prescribed_motion else "tension"
    slow = 0
    saddle = 0  # iterations in a row with the exact Hessian shifted by SADDLE_SHIFT or more, barely converging
    x_start = x
    exact_pd_at = None  # where the exact Hessian was last positive definite without a shift
    for it in range(settings.max_iter + 1):
        last = it == settings.max_iter  # the state after the last allowed iteration: only tested
        f, scale = system.forces(x)
        res = prob.residual(f, scale)
        if not (np.isfinite(res) and np.isfinite(scale)) or not np.all(np.isfinite(f)):
            return False, x, it, res, "diverged: the forces became non-finite (NaN or inf)", None
        if it and far_mode == "none" and not last:
            slow = slow + 1 if res > 0.5 * hist[-1] else 0
            if slow >= 3:
                far_mode = "tension"
        previous = hist[-1] if it else None
        if not last:
            hist.append(res)
            if settings.observer is not None and settings.record_every and (it0 + it) % settings.record_every == 0:
                settings.observer(it0 + it, x, res)
        if prob.done(res, settings.tol, None if last else previous):
            # an equilibrium of the model may still be no structure (a support moved ten lengths away is an
            # exact equilibrium of linear springs): it is never converged
            guard = strain_guard(system, x)
            if guard:
                return False, x, it, res, IMPLAUSIBLE + guard.split(":")[0], None
            if not settings.check_stability:
                return True, x, it, res, "converged", None
            if exact_pd_at is not None and (float(np.abs(x - exact_pd_at).max())
                                            <= 1e-3 * float(np.abs(x - x_start).max())):
                # the tangent of the last iteration: the exact Hessian, positive definite unshifted, at a
                # point whose distance to here is under 0.1 % of the increment's motion
                return True, x, it, res, "converged", True
            H = system.hessian(x, prob.dof_index)
            if _factor(H, 0.0, None, settings.linear_solver) is not None:
                return True, x, it, res, "converged", True
            if scale <= prob.noise:
                # nothing loaded or stressed beyond round-off: no geometric stiffness, the Hessian is the
                # material stiffness alone (positive semi-definite), so a failed test is a zero-stiffness mode
                # or round-off of an ill-conditioned matrix: neutral at worst, never unstable
                return True, x, it, res, "converged", None
            if escapes >= settings.max_escapes or last:
                return True, x, it, res, "converged", False
            xe = _escape(system, prob, x, H, step_cap, settings.linear_solver)
            escapes += 1
            if xe is None:
                return True, x, it, res, "converged", False
            x = xe
            continue
        if last:
            break
        guard = strain_guard(system, x)
        if guard:
            return False, x, it, res, f"diverged: {guard}", None
        r = f.reshape(-1)[free]
        if settings.geometric_stiffness == "auto":
            mode = far_mode if res > settings.exact_hessian_below else "exact"
        else:
            mode = settings.geometric_stiffness
        H = system.hessian(x, prob.dof_index, mode)
        lu, mu, tries = _shifted_factor(H, mu, settings.linear_solver)
        exact_pd_at = x if (mode == "exact" and mu == 0.0 and lu is not None) else None
        saddle = saddle + 1 if (mode == "exact" and mu >= SADDLE_SHIFT and previous is not None
                                and res > 0.5 * previous) else 0
        if saddle >= 2:
            # near an equilibrium whose Hessian needs a large shift (an unstable one: a saddle) the shifted
            # steps creep towards it (8 % of the residual an iteration): the try fails now, and the
            # increment's fallbacks (branch switching first) take over
            return False, x, it, res, (f"stalled near an unstable equilibrium (the Hessian needs a shift of "
                                       f"{mu:.2g} of its diagonal there)"), None
        if lu is None:
            return False, x, it, res, "failed: no positive definite shift of the Hessian found", None
        dx = lu(r)
        big = float(np.abs(dx).max())
        if big > step_cap:
            dx *= step_cap / big
        if system.contact is not None:
            # never further than continuous collision detection allows (IPC's filtered line search)
            dx *= system.max_step(x, system.advance(x, free, dx))
        slope = _dot(r, dx)
        E0 = system.energy(x)
        tol_E = 1e-12 * (abs(system.internal_energy(x)) + abs(_dot(system.f_ext, x))) + 1e-300
        xn, E1, alpha = _corrected_search(system, x.reshape(-1), free, dx, lu, E0, slope, tol_E, x.shape,
                                          settings.second_order)
        if xn is None:
            return False, x, it, res, "failed: the line search found no decrease of energy", None
        x = xn
    return False, x, settings.max_iter, res, "iteration limit", None


def _clamps_hold(system: System, x: np.ndarray) -> bool:
    """Whether every clamped end already points along its clamp tangent (no clamp is being turned)."""
    c = system.clamps
    if c is not None and float(np.abs(c.p(x)).max(initial=0.0)) > 1e-12 * float(c.l.max()):
        return False
    fr = system.framed
    if fr is not None and fr.any_ghost:
        q = fr.strains(x)[fr.ghost]
        return float(np.abs(q).max(initial=0.0)) <= 1e-12
    return True


def _softened_systems(model: Model, supports: Supports, loads: Loads, settings: NewtonSettings):
    """Copies of the system with soft bars, for axial-stiffness continuation.

    The trouble of Newton's method with nearly inextensible rods is the ratio
    r = E A l^2 / E I of axial to bending stiffness per segment: a step that
    rotates a segment by theta stretches it by l theta^2 / 2, so steps are
    limited to theta ~ r^-1/2. A rod with r ~ 10 turns freely; its equilibrium
    is then a good start for the stiff rod, whose shape differs only by the
    small axial strains. Levels r = 10, 1e3, ... below the model's own r.
    """
    if not settings.axial_continuation or not model.bar_active.any():
        return []
    on_rod = (model.bar_rod >= 0) & model.bar_active
    if model.hinge_count and on_rod.any():
        r = float(np.median(model.bar_EA[on_rod] * model.bar_rest_length[on_rod] ** 2)) / float(np.median(model.hinge_EI))
    else:
        # a cable net or chain: the ratio of E A to the load it carries (its strain is 1 / r)
        load = float(np.abs(loads.external(model)).sum())
        if load <= 0:
            return []
        r = float(np.median(model.bar_EA[model.bar_active])) / load
    levels = [10.0 ** k for k in (1, 3)]
    return _LazySystems([(target / r) for target in levels if 2 * target < r], model, supports, loads)


class _LazySystems:
    """The softened systems, built when first iterated: most solves converge without them, and building
    two Systems per solve was a tenth of a small scene's solve time. True when there is any level."""

    def __init__(self, factors: list[float], model: Model, supports: Supports, loads: Loads):
        self._factors, self._args = factors, (model, supports, loads)
        self._built: list[System] | None = None

    def __bool__(self) -> bool:
        return bool(self._factors)

    def __len__(self) -> int:
        return len(self._factors)

    def __iter__(self):
        if self._built is None:
            model, supports, loads = self._args
            self._built = [System(replace(model, bar_EA=model.bar_EA * f), supports, loads) for f in self._factors]
        return iter(self._built)


def _overlap(system: System, model: Model, x0: np.ndarray, clock: Clock) -> tuple[State, Report] | None:
    """The refusal of a solve with contact whose bodies overlap at its start (IPC needs them apart), or None."""
    clash = system.contact.clearance(x0.reshape(-1, 3), search=0.0)
    if clash["gap"] > 0:
        return None
    reason = (f"failed: contact needs bodies apart at the start, but {clash['rods'][0]} and "
              f"{clash['rods'][1]} overlap by {-clash['gap'] * 1e3:.3g} mm at "
              f"({', '.join(f'{c:.4g}' for c in clash['point'])}) m; separate them or switch contact off")
    report = Report(solver="newton", converged=False, reason=reason, iterations=0, residual=float("nan"),
                    wall_s=clock.elapsed, history={"residual": np.zeros(0)}, increments=0,
                    status=Status.NOT_CONVERGED)
    return final_state(model, x0), report


def _attempt(system: System, guess: System, prob, x: np.ndarray, xt: np.ndarray, x_target: np.ndarray | None,
             targets: np.ndarray, settings: NewtonSettings, fast: NewtonSettings, softened, switching: bool,
             hist: list, iterations: int, step_cap: float, moving: bool) -> tuple:
    """One try at an increment from the last equilibrium ``x`` and its predicted start ``xt`` (``x_target``:
    the unpredicted start, when the increment was predicted; ``targets``: the prescribed dofs' values at
    the increment's end; ``guess``: the system without contact when the increment starts with nothing
    touching and ``settings.contact_first``). Then, where it fails, its fallbacks: branch switching,
    axial-stiffness continuation.

    Returns (ok, xn, iterations, res, why, stable, softened_used); ``iterations`` counts on from the given
    ones. A prescribed motion that would itself carry bodies into each other fails the try at once."""
    apart = guess is not system
    x_pred = xt
    if system.contact is not None and system.crosses(x, xt):
        # the predicted start would carry bodies into each other: move the supports alone
        xt = x.copy()
        xt[prob.fixed] = targets
    if system.contact is not None and system.crosses(x, xt):
        return (False, x, iterations, float("nan"), "the prescribed motion of the increment would carry bodies "
                "into each other (contact)", None, False)
    if apart:
        # the equilibrium without contact first (settings.contact_first): where the straight path to it from
        # the last equilibrium keeps every pair apart (continuous collision detection, every gap above a
        # thousandth of its start) and no frame's twist wraps on the way (System.twist_follows), the solve
        # with contact starts there (done at once when no pair is within the barrier's reach). Newton's
        # iterates would otherwise cross neighbours that never meet in equilibrium, each crossing cut back in
        # turn (a ring of strips in two layers: 632 instead of 18 iterations for one increment of its bend)
        okf, xf, its, res, why, stable = _iterate(guess, prob, x_pred, fast, hist, iterations, step_cap, moving)
        iterations += its
        if okf and system.max_step(x, xf, keep=1e-3) >= 1.0 and system.twist_follows(x, xf):
            xt = xf
    if apart and not okf:
        # as the solve with contact would from the same start, as long as nothing comes near: the
        # increment's fallbacks next (axial continuation, branch switching, a smaller increment)
        ok = False
    else:
        ok, xn, its, res, why, stable = _iterate(system, prob, xt, fast, hist, iterations, step_cap, moving)
        iterations += its
    if not ok and x_target is not None and switching and not why.startswith(IMPLAUSIBLE):
        # the first try failed: again from the predictor stepped onto the branch along the critical mode
        # (its steps followed the structure's lean down an unstable branch; _predictor, _switch_branch)
        xw = _predictor(system, prob, x, x_target, settings.linear_solver, switch=True)
        if xw is not None and not (system.contact is not None and system.crosses(x, xw)):
            ok, xn, its, res, why, stable = _iterate(system, prob, xw, fast, hist, iterations, step_cap, moving)
            iterations += its
    for soft in softened if not ok else ():
        # axial-stiffness continuation: solve with soft bars, then stiffen back in steps
        soft.f_ext = system.f_ext
        oks, xs, its, res, why, _ = _iterate(soft, prob, xt, settings, hist, iterations, step_cap, moving)
        iterations += its
        if not oks:
            continue
        ok, xn, its, res, why, stable = _iterate(system, prob, xs, settings, hist, iterations, step_cap, moving)
        iterations += its
        if ok:
            return True, xn, iterations, res, why, stable, True
    return ok, (xn if ok else x), iterations, res, why, stable, False


def _lag_friction(system: System, prob, x0: np.ndarray, x: np.ndarray, settings: NewtonSettings, hist: list,
                  iterations: int, step_cap: float, moving: bool, still: float) -> tuple:
    """Lagged friction (IPC): the normal forces and tangent planes of the converged state ``x`` define the
    friction of the next solve, from the same start, until the state moves less than ``still`` [m].
    Returns (converged, reason, x, iterations, res, stable)."""
    res, stable = float("nan"), None
    for _ in range(10):
        system.contact.lag(x0, x)
        ok, xn, its, res, why, stable = _iterate(system, prob, x, settings, hist, iterations, step_cap, moving)
        iterations += its
        if not ok:
            return False, f"did not converge with friction lagged from the last state: {why}", x, iterations, res, stable
        change = float(np.abs(system.layout.positions(xn - x)).max())
        x = xn
        if change <= still:
            break
    return True, "", x, iterations, res, stable


def _converged_reason(prob, settings: NewtonSettings, final_res: float, iterations: int, increments: int,
                      cutbacks: int, softs: int, verdict, stable) -> str:
    """The reason of a converged solve: the residual, the path's cost and the stability verdict in words."""
    reason = (f"converged: {prob.describe(final_res, settings.tol)} after {iterations} iterations "
              f"in {increments} increment{'s' if increments != 1 else ''}"
              + (f" ({cutbacks} cut-backs)" if cutbacks else "")
              + (f" ({softs} with axial-stiffness continuation)" if softs else ""))
    if verdict is not None and verdict.verdict != "stable":
        reason += (f"; {verdict.verdict.upper()}: lowest eigenvalue of the free Hessian "
                   f"{verdict.lowest:.3g} N/m (zero within {verdict.threshold:.2g}): {verdict.words}")
    elif stable is False:
        reason += ("; UNSTABLE equilibrium: the Hessian has negative eigenvalues (a straight compressed "
                   "member? give an imperfection to set the buckling direction)")
    return reason


def _finish(system: System, prob, settings: NewtonSettings, x: np.ndarray, converged: bool, reason: str,
            res: float, stable, hist: list, path: dict, clock: Clock) -> tuple[State, Report]:
    """The State and Report of a solve that ended at ``x``: for a converged one the residual, the stability
    verdict (physics.stability) and the plausibility of the state; ``path``: its iterations, increments,
    cut-backs and increments solved with axial-stiffness continuation (softs)."""
    model = system.model
    iterations, increments = path["iterations"], path["increments"]
    f, scale = system.forces(x)
    final_res = prob.residual(f, scale) if converged else res
    verdict = None
    if converged and settings.check_stability:
        # which equilibrium: the spectrum of the free Hessian (physics.stability; one factorisation when
        # the state is stable with a margin, an eigen-solve only when it is not)
        rf = float(np.abs(f.reshape(-1)[prob.free_flat]).max()) if prob.free_count else 0.0
        verdict = stability_of(system, prob, x, rf, settings.linear_solver)
        stable = {"stable": True, "unstable": False}.get(verdict.verdict)
    warnings: list[str] = []
    if converged:
        # the final state itself, whatever path led to it: never a non-finite or absurdly strained one
        failure, warning = trust_check(system, x, f)
        if failure or not np.isfinite(final_res):
            converged = False
            reason = f"diverged: the final state is not plausible: {failure or 'the residual is not finite'}"
        elif warning:
            warnings.append(warning)
    if converged:
        reason = _converged_reason(prob, settings, final_res, iterations, increments, path["cutbacks"],
                                   path["softs"], verdict, stable)
    if settings.observer is not None:
        settings.observer(iterations, x, final_res)
    status = ((Status.ROUND_OFF if final_res > settings.tol else Status.CONVERGED) if converged
              else Status.DIVERGED if reason.startswith("diverged")
              else Status.IMPLAUSIBLE if reason.startswith(IMPLAUSIBLE) else Status.NOT_CONVERGED)
    report = Report(solver="newton", converged=converged, reason=reason, iterations=iterations,
                    residual=final_res, wall_s=clock.elapsed, history={"residual": np.asarray(hist)},
                    diverged=status is Status.DIVERGED, increments=increments, stable=stable,
                    warnings=warnings, stability=verdict, status=status)
    return final_state(model, x), report


def solve(model: Model, supports: Supports, loads: Loads, state: State | None = None,
          settings: NewtonSettings | None = None) -> tuple[State, Report]:
    """Static equilibrium by Newton's method with incremental prescribed motion."""
    settings = settings or NewtonSettings()
    clock = Clock()
    x0 = initial_position(model, state)
    prob = prepare(model, supports, loads, x0, settings)
    system = prob.system
    fixed = prob.fixed
    start, end = x0[fixed], prob.target[fixed]
    f_new = system.f_ext.copy()
    # loads ramp from those in force before (none, unless the caller says otherwise)
    f_old = np.zeros_like(f_new)
    if settings.previous_loads is not None:
        model.layout.positions(f_old)[:] = settings.previous_loads.external(model)
    ramp_loads = not np.array_equal(f_old, f_new)
    # only the loads change (no support moved or turned, no rest length changed): the far-from-equilibrium
    # Hessian keeps the tensile geometric stiffness, which carries the membrane action of a loaded shell
    span = float(np.ptp(np.vstack([model.layout.positions(x0), model.layout.positions(prob.target)]),
                        axis=0).max()) or 1.0
    moving = not (ramp_loads and np.array_equal(start, end) and _clamps_hold(system, x0)
                  and system.internal_energy(x0) <= 1e-9 * float(np.abs(f_new - f_old).sum()) * span)
    step_cap = 0.25 * span

    if system.contact is not None:
        refused = _overlap(system, model, x0, clock)
        if refused is not None:
            return refused
    friction = system.contact is not None and system.contact.has_friction
    if friction:
        system.contact.lag(x0)  # sliding is measured from the start of the solve
    softened = _softened_systems(model, system.supports, loads, settings)
    fast = replace(settings, max_iter=min(settings.max_iter, settings.fast_fail_iter)) if softened else settings
    softs = 0
    hist: list[float] = []
    x = x0.copy()
    x_prev, s_prev = None, 0.0
    s_done, step = 0.0, 1.0
    iterations, increments, cutbacks = 0, 0, 0
    reason = ""
    res = float("nan")
    converged = False
    stable = None
    # branch switching belongs with the escapes from unstable states (max_escapes: 0 turns both off, as
    # the bisection of a limit point does, which must stay on its branch)
    switching = bool(settings.max_escapes and settings.check_stability and prob.free_count)
    while True:
        s_try = min(1.0, s_done + step)
        xt = x.copy()
        if x_prev is not None and s_done > s_prev:
            xt += (s_try - s_done) / (s_done - s_prev) * (x - x_prev)
            xt = system.project(xt)
        xt[fixed] = start + s_try * (end - start)
        predicted = x_prev is None or s_done <= s_prev
        # nothing touches at the increment's start: its equilibrium may first be found without contact
        apart = settings.contact_first and system.contact is not None and not system.in_contact(x)
        guess = system.without_contact() if apart else system
        x_target = None
        if predicted:
            x_target = xt
            xt = _predictor(guess, prob, x, xt, settings.linear_solver)
        system.f_ext = f_old + s_try * (f_new - f_old) if ramp_loads else f_new
        ok, xn, iterations, res, why, stable, soft = _attempt(
            system, guess, prob, x, xt, x_target, start + s_try * (end - start), settings, fast, softened,
            switching, hist, iterations, step_cap, moving)
        softs += soft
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
        if why.startswith(IMPLAUSIBLE):
            # the equilibrium of these targets and loads is itself implausible: a smaller increment would
            # only find it again at the end
            reason = (f"{why} at {100 * s_try:.1f}% of the prescribed change, after {iterations} "
                      f"iterations; a support moved or turned too far, or a load far beyond what the members "
                      f"carry? (the check: |axial strain| <= {STRAIN_LIMIT:g} in every member but cables)")
            break
        cutbacks += 1
        if cutbacks > settings.max_cutbacks:
            reason = (f"did not converge: the increment was cut back {settings.max_cutbacks} times and still failed "
                      f"({why}, relative residual {res:.3g}); reached {100 * s_done:.1f}% of the prescribed change. "
                      f"Check supports (a mechanism?), give an imperfection, or raise max_cutbacks")
            break
        step *= 0.5
    system.f_ext = f_new
    if converged and friction:
        converged, reason, x, iterations, res, stable = _lag_friction(
            system, prob, x0, x, settings, hist, iterations, step_cap, moving, 1e-3 * settings.tol ** 0.5 * span)
    path = dict(iterations=iterations, increments=increments, cutbacks=cutbacks, softs=softs)
    return _finish(system, prob, settings, x, converged, reason, res, stable, hist, path, clock)
