"""Which equilibrium: the stability of a converged state from the spectrum of its Hessian.

An equilibrium is stable when the Hessian H of the total potential energy on
the free degrees of freedom (supports eliminated; a framed rod's director
turns ``l theta`` included, so every entry is in N/m) is positive definite,
neutral when it has a zero eigenvalue (a mechanism: the structure moves
without changing its energy, to second order) and unstable when it has a
negative one (a saddle: the structure leaves it).

"Zero" is measured against the matrix's own scale and the accuracy of the
equilibrium (``threshold``): an eigenvalue ``|lambda| <= tau`` is neutral,
with

    tau = max(NEUTRAL_RTOL * max(diag H), NEUTRAL_FORCE * r / span)

The first term is far above the round-off of a factorisation (about
1e-16 max(diag H)) and far below the softest stiffness of a real structure
that the bundled scenarios have (a 5 m steel strip of 100 segments bending
about its weak axis: about 3e-11 max(diag H), because the axial stiffness
E A / l of a segment dominates the diagonal). The second is the error a
residual force ``r`` [N] leaves in the curvature of a rigid rotation of a
part of size ``span``: a free rotation of a loaded structure that is only
nearly in equilibrium has ``v^T H v = -f . a`` (``a`` the rotation's
centripetal term), about ``r / span``.

Cost: the test ``H - tau I`` positive definite is one factorisation (the
solvers' ``factor_pd``), which decides "stable" with its margin. Only when
it fails are the lowest eigenvalues computed: shift-invert Lanczos
(``scipy.sparse.linalg.eigsh``) about a shift below the whole spectrum,
found by factorising ``H + s I`` for growing ``s`` (one to a few more
factorisations), whose factor then serves every Lanczos step; the count of
negative eigenvalues (the inertia, Sylvester's law) comes from the diagonal
of a symmetric-mode LU of ``H + tau I``.

The mode is described in words (``describe_mode``): which rods move, and
whether the motion is rigid (a translation or a rotation of a part, and if
a rotation, whether about the line through its pins) or a deformation.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import ArpackNoConvergence, LinearOperator, eigsh, splu

from .linalg import factor_pd, one_blas_thread

NEUTRAL_RTOL = 1e-13
"""Eigenvalues within this fraction of the Hessian's largest diagonal entry of zero are neutral (see the
module docstring for why not larger)."""
NEUTRAL_FORCE = 10.0
"""... or within this many times the residual force over the structure's size [N/m]."""
MODES = 4
"""How many of the lowest eigenvalues an analysis computes."""

VERDICTS = ("stable", "mechanism", "unstable")


@dataclass
class Stability:
    """The verdict on one equilibrium.

    verdict: "stable", "mechanism" (a zero eigenvalue: neutral) or "unstable" (a negative one).
    eigenvalues: the lowest eigenvalues found [N/m], ascending (empty when the margin test alone
        showed the state stable: no eigen-solve was needed).
    mode: (rows, 3) coordinates-shaped first mode (node displacements, director turns ``l theta`` in the
        first column of director rows), scaled to max 1; None when stable by the margin test.
    threshold: tau [N/m], the neutral band.
    negative: how many eigenvalues lie below -tau (the inertia), -1 when not counted.
    words: the mode described (rods, rigid motion or twist, what to do); "" when stable.
    """

    verdict: str
    eigenvalues: np.ndarray = field(default_factory=lambda: np.zeros(0))
    mode: np.ndarray | None = None
    threshold: float = 0.0
    negative: int = 0
    words: str = ""
    solves: int = 0
    """Factorisations spent (the margin test included)."""

    @property
    def lowest(self) -> float:
        return float(self.eigenvalues[0]) if self.eigenvalues.size else float("nan")


def threshold(H: sp.spmatrix, residual_force: float = 0.0, span: float = 1.0) -> float:
    """tau [N/m]: eigenvalues with |lambda| <= tau count as zero (see the module docstring)."""
    d = np.abs(H.diagonal())
    scale = float(d.max()) if d.size else 0.0
    return max(NEUTRAL_RTOL * scale, NEUTRAL_FORCE * max(residual_force, 0.0) / max(span, 1e-300), 1e-300)


def inertia(H: sp.spmatrix, shift: float = 0.0) -> int:
    """The number of negative eigenvalues of H + shift I (symmetric-mode SuperLU, diagonal pivots: by
    Sylvester's law the signs of U's diagonal); -1 when the factorisation broke down."""
    n = H.shape[0]
    if n == 0:
        return 0
    A = sp.csc_matrix(H + shift * sp.identity(n, format="csc"))
    try:
        lu = splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    except RuntimeError:
        return -1
    d = lu.U.diagonal()
    if not np.all(np.isfinite(d)) or np.any(d == 0):
        return -1
    # a symmetric-mode LU that had to pivot off the diagonal would break the count: SuperLU keeps
    # the row permutation equal to the column permutation when it did not
    if not np.array_equal(lu.perm_r, lu.perm_c):
        return -1
    return int(np.sum(d < 0))


def lowest_eigenpairs(H: sp.spmatrix, k: int = MODES, start_shift: float = 1.0, backend: str = "auto",
                      ) -> tuple[np.ndarray, np.ndarray, int]:
    """(values (k,), vectors (n, k), factorisations): the k lowest eigenpairs of the symmetric H.

    Shift-invert Lanczos about a shift ``-s`` below the spectrum (``H + s I`` positive definite, s grown
    x10 from ``start_shift``), so the eigenvalues nearest the shift are the lowest ones.
    """
    n = H.shape[0]
    k = max(1, min(k, n))
    if n <= 60:  # small: dense
        w, V = np.linalg.eigh(H.toarray() if sp.issparse(H) else np.asarray(H))
        return w[:k], V[:, :k], 0
    d = np.abs(H.diagonal())
    s = max(start_shift, 1e-300)
    I = sp.identity(n, format="csc")
    solve, tries = None, 0
    top = 2.0 * float(d.max()) * 10 + 1.0  # |lambda| <= max row sum; a safe cap for the search
    while solve is None and s <= top * 1e3:
        solve = factor_pd(H + s * I, backend)
        tries += 1
        if solve is None:
            s *= 10.0
    if solve is None or k >= n - 1:
        w, V = np.linalg.eigh(H.toarray())
        return w[:k], V[:, :k], tries
    op = LinearOperator((n, n), matvec=lambda b: solve(np.asarray(b, float).reshape(-1)), dtype=float)
    v0 = 1.0 + 0.01 * np.cos(np.arange(n))  # deterministic start
    with one_blas_thread():
        w, V = eigsh(sp.csc_matrix(H), k=k, sigma=-s, which="LM", OPinv=op, v0=v0, tol=1e-10,
                     maxiter=max(1000, 20 * n))
    order = np.argsort(w)
    return w[order], V[:, order], tries


def analyse(H: sp.spmatrix, residual_force: float = 0.0, span: float = 1.0, backend: str = "auto",
            k: int = MODES, count: bool = True) -> tuple[str, np.ndarray, np.ndarray | None, float, int, int]:
    """(verdict, eigenvalues, first mode on the free dofs or None, tau, negative count, factorisations)."""
    n = H.shape[0]
    if n == 0:
        return "stable", np.zeros(0), None, 0.0, 0, 0
    tau = threshold(H, residual_force, span)
    I = sp.identity(n, format="csc")
    if factor_pd(H - tau * I, backend) is not None:
        return "stable", np.zeros(0), None, tau, 0, 1
    w, V, tries = lowest_eigenpairs(H, k, start_shift=10.0 * tau, backend=backend)
    negative = inertia(H, tau) if count else -1
    if negative < 0:  # the LU could not count: the eigenvalues found are the best knowledge
        negative = int(np.sum(w < -tau))
    verdict = "unstable" if (w[0] < -tau or negative > 0) else ("mechanism" if w[0] <= tau else "stable")
    return verdict, w, V[:, 0], tau, negative, 1 + tries + (1 if count else 0)


# ------------------------------------------------------------------ words
def _rod_of_nodes(model) -> np.ndarray:
    """(n,) rod index of each node (-1 for nodes on no rod)."""
    out = np.full(model.node_count, -1, np.int64)
    for r, nodes in enumerate(model.rod_node_list):  # build-time loop over rods, not nodes
        out[np.asarray(nodes, np.int64)] = r
    return out


def _rigid_fit(x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Least-squares rigid motion u ~ a + w x (x - c): (a, w, c, relative misfit)."""
    c = x.mean(axis=0)
    r = x - c
    m = r.shape[0]
    # u_i = a + w x r_i = a - [r_i]x w
    A = np.zeros((3 * m, 6))
    A[:, :3] = np.tile(np.eye(3), (m, 1))
    Rx = np.zeros((m, 3, 3))
    Rx[:, 0, 1], Rx[:, 0, 2] = r[:, 2], -r[:, 1]
    Rx[:, 1, 0], Rx[:, 1, 2] = -r[:, 2], r[:, 0]
    Rx[:, 2, 0], Rx[:, 2, 1] = r[:, 1], -r[:, 0]
    A[:, 3:] = Rx.reshape(3 * m, 3)
    sol, *_ = np.linalg.lstsq(A, u.reshape(-1), rcond=None)
    fit = A @ sol
    size = float(np.linalg.norm(u)) or 1.0
    return sol[:3], sol[3:], c, float(np.linalg.norm(fit - u.reshape(-1))) / size


def mode_rows(mode_free: np.ndarray, free_flat: np.ndarray, rows: int) -> np.ndarray:
    """The mode on the free dofs as a (rows, 3) coordinates-shaped array, scaled to max |.| = 1."""
    full = np.zeros(free_flat.size)
    full[free_flat] = mode_free
    big = float(np.abs(full).max())
    if big > 0:
        full /= big
        # a deterministic sign: the largest entry positive
        if full[int(np.argmax(np.abs(full)))] < 0:
            full = -full
    return full.reshape(rows, 3)


def describe_mode(model, x: np.ndarray, mode: np.ndarray, fixed: np.ndarray, verdict: str) -> str:
    """The mode (rows, 3) at coordinates x in words: which rods move, rigid or not, and what to do."""
    layout = model.layout
    n = layout.node_count
    u, d = layout.positions(mode), layout.directors(mode)
    turn = d[:, 0] if d is not None else np.zeros(0)  # a director row's one dof: its turn l theta
    node_rod = _rod_of_nodes(model)
    share = np.bincount(node_rod[node_rod >= 0], weights=np.sum(u[node_rod >= 0] ** 2, axis=1),
                        minlength=model.rod_count)
    if turn.size:
        share += np.bincount(model.edge_rod, weights=turn ** 2, minlength=model.rod_count)
    total = float(share.sum()) or 1.0
    order = np.argsort(-share)
    moving = [int(r) for r in order if share[r] >= 0.1 * share[order[0]]] if model.rod_count else []
    names = [model.rod_names[r] for r in moving[:4]]
    who = (("rod " + names[0]) if len(names) == 1 else ("rods " + ", ".join(names))) if names else "the structure"
    if len(moving) > 4:
        who += f" and {len(moving) - 4} more"
    s = "" if len(moving) > 1 else "s"
    xn = layout.positions(x)
    nodes = np.flatnonzero(np.isin(node_rod, moving)) if moving else np.arange(n)
    node_part = float(np.sum(u[nodes] ** 2))
    twist_part = float(np.sum(turn[np.isin(model.edge_rod, moving)] ** 2)) if turn.size else 0.0
    span = float(np.ptp(xn[nodes], axis=0).max()) if nodes.size else 1.0
    if node_part <= 1e-6 * (node_part + twist_part):
        return (f"{who} twist{s} in place (the frame turns, the axis does not move): hold the twist "
                f"at a support (`twist: fixed`) or clamp")
    a, w, c, misfit = _rigid_fit(xn[nodes], u[nodes])
    if misfit < 1e-3:
        wn = float(np.linalg.norm(w))
        if wn * span <= 1e-3 * float(np.linalg.norm(a)):
            d = a / (np.linalg.norm(a) or 1.0)
            return (f"{who} translate{s} rigidly along ({d[0]:.3g}, {d[1]:.3g}, {d[2]:.3g}) "
                    f"(a rigid-body translation): support it along that direction")
        axis = w / wn
        # the point of the axis: u = a + w x r is zero on the axis where a is normal to w
        p = c + np.cross(w, a) / wn ** 2
        pinned = np.flatnonzero(layout.positions(fixed)[nodes].all(axis=1))
        near = []
        if pinned.size:
            r = xn[nodes][pinned] - p
            dist = np.linalg.norm(r - (r @ axis)[:, None] * axis, axis=1)
            near = pinned[dist <= 1e-3 * max(span, 1e-300)]
        ax = f"({axis[0]:.3g}, {axis[1]:.3g}, {axis[2]:.3g})"
        if len(near) >= 2 and float(np.ptp(xn[nodes][near], axis=0).max()) <= 1e-6 * span:
            return (f"{who} turn{s} rigidly about its pins, which coincide (axis {ax}): support it at a "
                    f"second point or clamp")
        if len(near) >= 2:
            return (f"{who} turn{s} freely about the line through its pins (axis {ax}): hold the twist "
                    f"at a support (`twist: fixed`) or brace it")
        if len(near) == 1:
            return (f"{who} turn{s} rigidly about its single pin (axis {ax}): support it at a second "
                    f"point or clamp")
        return (f"{who} turn{s} rigidly about an axis {ax} through ({p[0]:.3g}, {p[1]:.3g}, {p[2]:.3g}) "
                f"(a rigid-body rotation): support or brace it")
    shape = f"deform{s} and twist{s}" if twist_part > 0.05 * (node_part + twist_part) else f"deform{s}"
    return (f"{who} {shape} ({100 * float(share[moving].sum()) / total:.0f} % of the mode)"
            + (": a buckling mode; give an imperfection to set the direction, or brace it"
               if verdict == "unstable" else ": brace it or add a support"))


def check(system, prob, x: np.ndarray, residual_force: float = 0.0, backend: str = "auto",
          count: bool = True, k: int = MODES) -> Stability:
    """The stability of coordinates x (an equilibrium of ``system`` on ``prob``'s free dofs)."""
    model = system.model
    H = system.hessian(x, prob.dof_index)
    xn = model.layout.positions(x)
    span = float(np.ptp(xn, axis=0).max()) or 1.0
    verdict, w, v, tau, negative, solves = analyse(H, residual_force, span, backend, k, count)
    if v is None:
        return Stability(verdict, w, None, tau, negative, "", solves)
    mode = mode_rows(v, prob.free_flat, system.rows)
    words = describe_mode(model, x, mode, prob.fixed, verdict) if verdict != "stable" else ""
    return Stability(verdict, np.asarray(w, float), mode, tau, negative, words, solves)


# ------------------------------------------------------------ buckling
def buckling_factors(H0: sp.spmatrix, H1: sp.spmatrix, dG: sp.spmatrix | None = None, k: int = 3,
                     backend: str = "auto"):
    """(factors (<= k,), modes (n, <= k)): the lowest load factors lambda > 0 at which the stiffness
    ``H(lambda)`` of a change from a start (lambda = 0, Hessian H0) to an end (lambda = 1, H1) becomes
    singular, or None when neither end is positive definite.

    ``H(lambda) = H1 + (lambda - 1) dG`` with dG the change of the geometric stiffness (the part of the
    Hessian proportional to the members' forces) from start to end: the classical linear buckling
    analysis ``K_0 + lambda K_G`` about the end's geometry, with the material stiffness of the end. Without
    dG, ``H1 - H0`` (the secant form): the same for a pre-buckling state that does not change shape (a
    straight column), but a structure that moves turns its axial stiffness E A / l with it, and that
    change would swamp the geometric one.
    The pencil is solved about the end, which a checked stage reaches stable (H1 positive definite):
    ``-dG phi = nu H1 phi``, ``lambda = 1 + 1 / nu`` for the largest ``nu > 0``; about the start
    (``H0 + lambda dG``, ``lambda = 1 / mu``) when only that is positive definite.
    """
    n = H0.shape[0]
    if n == 0 or H0.shape != H1.shape:
        return None
    dH = sp.csc_matrix(H1 - H0) if dG is None else sp.csc_matrix(dG)
    base, solve = H1, factor_pd(H1, backend)
    if solve is None:
        base, solve = H0, factor_pd(H0, backend)
        if solve is None:
            return None
    about_end = base is H1
    k = max(1, min(k, n - 2)) if n > 3 else 1
    if n <= 60:
        import scipy.linalg as sl

        mu, V = sl.eigh(-dH.toarray(), base.toarray())
        order = np.argsort(-mu)
        mu, V = mu[order][:k], V[:, order][:, :k]
    else:
        op = LinearOperator((n, n), matvec=lambda b: solve(np.asarray(b, float).reshape(-1)), dtype=float)
        v0 = 1.0 + 0.01 * np.cos(np.arange(n))
        try:
            with one_blas_thread():
                mu, V = eigsh(-dH, k=k, M=sp.csc_matrix(base), Minv=op, which="LA", v0=v0, tol=1e-12,
                              maxiter=max(2000, 20 * n))
        except ArpackNoConvergence as e:  # keep what converged (none: no answer)
            mu, V = e.eigenvalues, e.eigenvectors
            if mu is None or not np.size(mu):
                return None
        order = np.argsort(-mu)
        mu, V = mu[order], V[:, order]
    keep = mu > 0
    mu, V = mu[keep], V[:, keep]
    lam = 1.0 + 1.0 / mu if about_end else 1.0 / mu
    order = np.argsort(lam)
    return lam[order], V[:, order]


def load_stiffness(system, x: np.ndarray, dof_index: np.ndarray, loads=None) -> sp.spmatrix:
    """The free Hessian at x of the loads whose work depends on the shape: the end moments
    (physics.terms.moments, a couple that turns with its end segment), of ``loads`` when given, else of
    the system's own. Proportional to the moments: part of the geometric stiffness of a load change."""
    from .terms.moments import end_moments

    nf = int(np.max(dof_index, initial=-1)) + 1
    if loads is None:
        term = system.moments
    else:
        term = end_moments(system.model, loads.moment_nodes, loads.moment_rods, loads.moment) \
            if loads.moment_count else None
    if term is None:
        return sp.csc_matrix((nf, nf))
    X = np.asarray(x).reshape(-1, 3)
    dofs = (3 * term.nodes[:, :, None] + np.arange(3)).reshape(term.nodes.shape[0], -1)  # (k, 6) flat dofs
    K = term.element_hessian(X).reshape(dofs.shape[0], dofs.shape[1], dofs.shape[1])
    flat = np.asarray(dof_index).reshape(-1)
    r = flat[np.repeat(dofs, dofs.shape[1], axis=1)].ravel()
    c = flat[np.tile(dofs, (1, dofs.shape[1]))].ravel()
    keep = (r >= 0) & (c >= 0)
    return sp.csc_matrix((K.ravel()[keep], (r[keep], c[keep])), shape=(nf, nf))


def geometric_stiffness(system, x: np.ndarray, dof_index: np.ndarray, loads=None) -> sp.spmatrix:
    """The geometric part of the free Hessian at x, linear in the members' forces and the loads: the exact
    Hessian minus its Gauss-Newton form (no axial geometric stiffness, the framed rods' first-order terms
    only), with the load stiffness of the end moments (``load_stiffness``: of ``loads`` when given, which
    the Gauss-Newton form keeps too, so the difference alone would leave it out)."""
    G = system.hessian(x, dof_index).copy() - system.hessian(x, dof_index, "none").copy()
    if system.moments is None and (loads is None or not loads.moment_count):
        return G
    return G + load_stiffness(system, x, dof_index, loads)


def stage_buckling(system, prob, x0: np.ndarray, x1: np.ndarray, k: int = 3, backend: str = "auto",
                   start_loads=None):
    """(factors, modes (k, rows, 3)) of the change from coordinates x0 to x1 on ``prob``'s free dofs
    (``buckling_factors`` with the change of the geometric stiffness); None when it cannot be computed.

    ``system`` carries the loads of the end; ``start_loads`` are those at x0 (default: the same). They
    differ in the load stiffness of end moments: a moment applied by the change is in its geometric
    stiffness, scaled with the factor, and not in the start's stiffness."""
    if np.shape(x0) != np.shape(x1):
        return None
    x0, x1 = np.asarray(x0, float), np.asarray(x1, float)
    di = prob.dof_index
    H0 = system.hessian(x0, di).copy()
    H1 = system.hessian(x1, di).copy()
    if start_loads is not None and (system.moments is not None or start_loads.moment_count):
        # the start's stiffness and geometric part with the start's moments, not the end's
        H0 = H0 - load_stiffness(system, x0, di) + load_stiffness(system, x0, di, start_loads)
        dG = geometric_stiffness(system, x1, di) - geometric_stiffness(system, x0, di, start_loads)
    else:
        dG = geometric_stiffness(system, x1, di) - geometric_stiffness(system, x0, di)
    out = buckling_factors(H0, H1, dG, k, backend)
    if out is None:
        return None
    lam, V = out
    modes = np.stack([mode_rows(V[:, j], prob.free_flat, system.rows) for j in range(V.shape[1])]) \
        if V.shape[1] else np.zeros((0, system.rows, 3))
    return lam, modes


def buckling(model, supports, loads, start, end, settings=None, k: int = 3, start_loads=None):
    """The linear (secant) buckling factors of the change from State ``start`` to State ``end`` under
    the supports and loads of the end: (factors, modes (k, rows, 3)), or None (see ``buckling_factors``).
    ``start_loads``: the loads at the start (default: the end's; they matter for end moments, whose load
    stiffness belongs to the change).

    A factor lambda says the change (a stage's loads) times lambda makes the structure's stiffness
    singular, measured from the start: 1.8 is a margin of 80 % on the stage's loads."""
    from .solvers.common import NewtonSettings, initial_position, prepare

    settings = settings if settings is not None else NewtonSettings()
    x0, x1 = initial_position(model, start), initial_position(model, end)
    prob = prepare(model, supports, loads, x1, settings)
    if prob.free_count == 0:
        return None
    return stage_buckling(prob.system, prob, x0, x1, k, getattr(settings, "linear_solver", "auto"), start_loads)


# ------------------------------------------------------------ limit points on a load path
def _loads_at(loads0, loads1, s: float):
    """Loads a fraction s of the way from loads0 to loads1 (forces, gravity and moments)."""
    from dataclasses import replace

    out = replace(loads1, force=loads0.force + s * (loads1.force - loads0.force),
                  gravity=loads0.gravity + s * (loads1.gravity - loads0.gravity))
    return out.scaled_moments(loads0, s) if (loads0.moment_count or loads1.moment_count) else out


def _segment_stable(system, prob, xa: np.ndarray, xb: np.ndarray, backend: str,
                    points=(0.25, 0.5, 0.75, 1.0)) -> bool:
    """Whether the Hessian is positive definite at points of the straight segment from xa to xb: a
    continuous step along a stable branch; a step that crossed a limit point (or left an unstable
    branch) passes through states where it is not."""
    for t in points:
        x = system.project(xa + t * (xb - xa))
        if factor_pd(system.hessian(x, prob.dof_index), backend) is None:
            return False
    return True


@dataclass
class LimitPoint:
    """A limit point or bifurcation found on a load path between two equilibria.

    factor: the fraction of the load change where it lies (the midpoint of ``bracket``).
    bracket: (a, b) the last fraction solved on the stable branch and the first that left it.
    kind: "limit point" (the branch folds back: the structure snaps to another equilibrium) or
        "bifurcation" (the branch goes on unstable, another stable one branches off): told apart by the
        critical mode, which does work on the load change at a limit point (|phi . df| > 1e-6 |df|) and
        none at a bifurcation.
    solves: Newton solves spent bisecting.
    """

    factor: float
    bracket: tuple[float, float]
    kind: str
    solves: int


def limit_point(model, supports, loads0, loads1, start, end, settings=None, tol: float = 1e-6,
                max_solves: int = 60, max_iterations: int = 1500) -> LimitPoint | None:
    """The limit point (or bifurcation) a load change from ``loads0`` to ``loads1`` crossed between the
    stable equilibrium ``start`` and ``end`` (States), or None when the path stayed on one stable branch.

    The test: the Hessian positive definite along the straight segment from start to end (four
    factorisations), or, where it is not, a linear buckling factor of the change above 1. When neither, the load fraction where the stable branch ends is bisected: solve
    (Newton) from the last state on the branch to the midpoint fraction; the step is on the branch when
    the Hessian is positive definite along it, else the midpoint lies beyond. Down to ``tol`` of the load
    change (about 20 solves of small steps for 1e-6). A solve that does not converge is retried with a
    shorter step before its fraction counts as beyond the branch.
    """
    from dataclasses import replace

    from .solvers.common import NewtonSettings, initial_position, prepare
    from .solvers.newton import solve as newton
    from .state import State

    settings = settings if isinstance(settings, NewtonSettings) else NewtonSettings()
    backend = settings.linear_solver
    x0, x1 = initial_position(model, start), initial_position(model, end)
    prob = prepare(model, supports, loads1, x0, settings)
    system = prob.system
    if prob.free_count == 0 or factor_pd(system.hessian(x0, prob.dof_index), backend) is None:
        return None  # no stable branch to follow
    if _segment_stable(system, prob, x0, x1, backend):
        return None
    # a straight segment between two equilibria shortens the members that turn (a chord is shorter than
    # its arc), and the compression that puts into stiff bars can make the Hessian indefinite between two
    # states of one stable branch; the linear buckling factor of the change says whether the stiffness
    # stays positive past the end (a factor above 1), which a step across a limit point does not show
    lin = stage_buckling(system, prob, x0, x1, 1, backend, loads0)
    if lin is not None and lin[0].size and lin[0][0] > 1.0:
        return None
    quiet = replace(settings, observer=None, record_every=0, check_stability=False, max_escapes=0)
    spent = 0  # Newton iterations of the bisection, at most ``max_iterations``: a coarser bracket beyond
    a, xa, b = 0.0, x0, 1.0
    solves = 0
    frac = 0.5  # where in (a, b) the next fraction lies: halved towards a when a solve fails to converge
    while b - a > tol and solves < max_solves and spent < max_iterations:
        s = a + frac * (b - a)
        la, ls = _loads_at(loads0, loads1, a), _loads_at(loads0, loads1, s)
        position, director = model.layout.split(xa)
        st, rep = newton(model, supports, ls, State(position=position, director=director),
                         replace(quiet, previous_loads=la))
        solves += 1
        spent += rep.iterations
        xs = initial_position(model, st)
        if rep.converged and _segment_stable(system, prob, xa, xs, backend):
            a, xa, frac = s, xs, 0.5
        elif rep.converged or frac < 0.1:
            b, frac = s, 0.5  # off the branch (or no equilibrium near it even for a short step)
        else:
            frac *= 0.5  # Newton's own trouble at this load (it happens): a shorter step first
    if a >= 1.0 - 2 * tol:
        return None  # the whole change stayed on the branch (the segment test was only cautious)
    # which kind: the critical mode (the lowest of the last state on the branch) does work on the load
    # change at a limit point and none at a bifurcation (a symmetric structure's sideways mode)
    Ha = system.hessian(xa, prob.dof_index)
    d = np.abs(Ha.diagonal())
    _, V, _ = lowest_eigenpairs(Ha, 1, start_shift=1e-6 * float(d.max()) + 1e-300, backend=backend)
    df = np.zeros_like(x0)
    model.layout.positions(df)[:] = loads1.external(model) - loads0.external(model)
    rhs = df.reshape(-1)[prob.free_flat]
    work = abs(float(V[:, 0] @ rhs)) / (float(np.linalg.norm(rhs)) or 1.0)
    kind = "limit point" if work > 1e-6 else "bifurcation"
    return LimitPoint(0.5 * (a + b), (a, b), kind, solves)
