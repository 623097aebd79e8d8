"""What every solver shares: settings, the free degrees of freedom, the residual measure.

Convergence is measured the same way for all solvers::

    residual = max |f_i| over free dofs i  /  force scale

where f is the net (internal + external) force and the force scale is the
largest component of any applied force or element force. A solve converges
when ``residual <= settings.tol``, or when the out-of-balance force is at the
round-off floor of the stiffest spring (``force_noise``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, fields
from typing import Any, Callable, Literal, get_type_hints

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import splu

from ..model import Model
from ..state import Loads, Report, State, Supports
from ..system import System

Observer = Callable[[int, np.ndarray, float], None]
"""observer(iteration, coordinates (rows,3), residual): called every ``record_every`` iterations; must copy.

The coordinates are the n node positions, then for framed rods one director per frame edge
(``Model.coordinate_count`` rows)."""


def option(default: Any, **bounds: float) -> Any:
    """A settings field a scenario may set (``solver.options``): its default and its allowed range as
    pydantic-style bounds (``ge``, ``gt``, ``le``, ``lt``). The scenario schema is generated from these
    fields (``option_fields``), so the options a file may give are exactly the solvers' own."""
    return field(default=default, metadata={"bounds": bounds})


NOT_OPTIONS = ("observer", "previous_loads", "record_every")
"""Settings fields that are no solver options of a scenario: set by the caller (the stage loop's
recorder and the loads before a stage; ``record_every`` comes from the scenario's recording)."""


def option_fields(cls: type) -> dict[str, tuple[Any, Any, dict]]:
    """{name: (type, default, bounds)} of the options of a settings class (all fields but NOT_OPTIONS).

    ``type`` is the resolved annotation (``float``, ``int``, ``bool``, ``Literal[...]``, ``float | None``),
    ``bounds`` the ``option`` bounds ({} when the field has none)."""
    hints = get_type_hints(cls)
    return {f.name: (hints[f.name], f.default, dict(f.metadata.get("bounds", {})))
            for f in fields(cls) if f.name not in NOT_OPTIONS}


def resolved_options(settings: "Settings") -> dict[str, Any]:
    """{name: value} of every option of a settings object, defaults included (what a solve used)."""
    return {f.name: getattr(settings, f.name) for f in fields(settings) if f.name not in NOT_OPTIONS}


LinearSolver = Literal["auto", "pardiso", "cholmod", "superlu"]
GeometricStiffness = Literal["auto", "exact", "tension", "none"]


@dataclass
class Settings:
    """Settings shared by all solvers.

    tol: convergence threshold on the relative residual, from below round-off to 1 % (looser accepts
        states that are not equilibria, tighter than 1e-15 is below double precision).
    max_iter: iteration budget (Newton iterations or explicit time steps).
    record_every: call ``observer`` every this many iterations (0: only at the end).
    keep_planar: when the scene is planar (all positions, targets, loads and
        clamp tangents in one coordinate plane), keep it planar by fixing the
        out-of-plane axis. Removes out-of-plane zero-energy modes and a third
        of the unknowns.
    """

    tol: float = option(1e-8, ge=1e-15, le=1e-2)
    max_iter: int = option(200, ge=1, le=100_000_000)
    record_every: int = 0
    observer: Observer | None = None
    keep_planar: bool = option(True)


@dataclass
class NewtonSettings(Settings):
    """Static Newton: sparse Hessian, line search, inertia-controlled shift, increment cut-back.

    max_cutbacks: how many times a failed increment may be halved.
    second_order: give each line-search point a second-order correction (see newton._corrected_search).
    geometric_stiffness: "auto" uses, while the residual is above
        ``exact_hessian_below``, the Gauss-Newton matrix (no axial geometric
        stiffness) for scenes with bending and only the tensile geometric
        stiffness for cable nets and trusses, then the exact Hessian; or
        "exact", "tension", "none" throughout.
    check_stability: at convergence, test the exact Hessian for positive
        definiteness (the last iteration's unshifted exact factorisation counts
        when the final correction was under 0.1 % of the increment's motion); an
        unstable equilibrium is left downhill along a negative curvature
        direction up to ``max_escapes`` times. A state with no load and no
        stress is never called unstable (its Hessian is the material stiffness
        alone, positive semi-definite: at worst neutral).
    linear_solver: "auto" (SuperLU up to 2,000 unknowns, QDLDL to 2e4; above, PARDISO, else CHOLMOD when
        installed, else QDLDL to 6e4 unknowns where its factor stays sparse, else SuperLU), "pardiso",
        "cholmod", "qdldl" or "superlu" (see physics.linalg).
    axial_continuation: when an increment fails within ``fast_fail_iter``
        iterations, retry it with softened bars first (see
        newton._softened_systems) before cutting it back.
    contact_first: with contact, an increment that starts with nothing touching
        is first solved without contact, and that equilibrium is kept (as the
        start of the solve with contact) when the straight path to it from the
        last one keeps every pair of bodies apart and no frame's twist wraps:
        for scenes whose bodies move far together and meet little (a ring of
        strips in two layers raised into arches), whose Newton iterates would
        otherwise cross neighbours that never meet in equilibrium. Off by
        default: a path check cannot see every change of topology (a twisted
        rod that snaps may shed turns along a straight path its surfaces never
        cross).
    previous_loads: loads in force before this solve (None: no loads), so a
        failed increment ramps loads as well as prescribed displacements.
    """

    max_iter: int = option(100, ge=1, le=100_000_000)
    max_cutbacks: int = option(12, ge=0, le=60)
    max_increments: int = option(400, ge=1, le=1_000_000)
    second_order: bool = option(True)
    geometric_stiffness: GeometricStiffness = option("auto")
    exact_hessian_below: float = option(1e-3, gt=0, le=1)
    check_stability: bool = option(True)
    max_escapes: int = option(3, ge=0, le=1000)
    axial_continuation: bool = option(True)
    fast_fail_iter: int = option(15, ge=1, le=100_000_000)
    linear_solver: LinearSolver = option("auto")
    contact_first: bool = option(False)
    previous_loads: Loads | None = None


@dataclass
class DynamicRelaxationSettings(Settings):
    """Dynamic relaxation with kinetic damping (Barnes 1999).

    dt: fictitious time step (any positive value: masses scale with dt^2).
    mass_factor: fictitious mass m_i = mass_factor * dt^2 / 4 * sum_j |K_ij|;
        1 is the stability limit by Gershgorin's theorem, 2 is Barnes's rule,
        below 1 the integration may diverge.
    mass_update_every: recompute the masses from the current stiffness at
        kinetic energy peaks at most every this many steps.
    """

    max_iter: int = option(200_000, ge=1, le=100_000_000)
    tol: float = option(1e-6, ge=1e-15, le=1e-2)
    dt: float = option(1.0, gt=0, le=1e6)
    mass_factor: float = option(2.0, gt=0, le=1e6)
    mass_update_every: int = option(200, ge=1, le=100_000_000)


@dataclass
class VerletSettings(Settings):
    """Damped position Verlet with the real lumped masses (the seed's method).

    dt: time step [s]; None = safety * the Gershgorin stability estimate.
    damping: velocity damping per step (0..1), x_{t+1} = x_t + (1 - damping)(x_t - x_{t-1}) + dt^2 a.
    """

    max_iter: int = option(400_000, ge=1, le=100_000_000)
    tol: float = option(1e-6, ge=1e-15, le=1e-2)
    dt: float | None = option(None, gt=0, le=1e6)
    safety: float = option(0.9, gt=0, le=1)
    damping: float = option(0.01, ge=0, lt=1)


@dataclass
class Problem:
    """A system plus the degrees of freedom a solver moves."""

    system: System
    fixed: np.ndarray  # (n, 3) bool, supports plus the planar lock
    target: np.ndarray  # (n, 3)
    free_flat: np.ndarray  # (3n,) bool
    dof_index: np.ndarray  # (3n,) int, free dofs numbered, -1 fixed
    planar_axis: int | None

    @property
    def free_count(self) -> int:
        return int(self.free_flat.sum())

    noise: float = 0.0  # [N] round-off floor of the net force
    last_scale: float = 0.0

    def residual(self, f: np.ndarray, scale: float) -> float:
        """max |f| over free dofs / force scale."""
        ff = f.reshape(-1)[self.free_flat]
        if ff.size == 0:
            return 0.0
        self.last_scale = scale
        if scale <= self.noise:  # nothing loaded or stressed beyond round-off
            return 0.0
        return float(np.abs(ff).max()) / scale

    def describe(self, res: float, tol: float) -> str:
        if res <= tol:
            return f"residual {res:.2e} <= tol {tol:.0e}"
        return f"residual {res:.2e} (tol {tol:.0e}) at the round-off floor {self.noise:.1e} N of the stiffest spring"

    def done(self, res: float, tol: float, previous: float | None = None) -> bool:
        """Converged: the residual is below tol, or the force at the round-off floor ``noise``.

        With ``previous`` (the last iteration's residual), the floor counts only once the
        residual has stopped falling (less than a quarter off the last one): an iteration that
        still makes progress below the estimated floor goes on, so a small load is not left
        with an error of floor / load.
        """
        if res <= tol:
            return True
        if res * self.last_scale > self.noise:
            return False
        return previous is None or res > 0.25 * previous

    def apply_targets(self, x: np.ndarray) -> np.ndarray:
        return np.where(self.fixed, self.target, x)


def planar_axis(model: Model, supports: Supports, loads: Loads, x: np.ndarray) -> int | None:
    """The axis normal to a coordinate plane that holds the whole scene, or None.

    ``x`` (n, 3) [m] the node positions. The plane holds the scene when the nodes and the fixed nodes'
    targets lie in it and no point load, gravity, clamp tangent or moment about an in-plane axis leaves
    it. The solvers lock that axis (``prepare``); the sequencer's mechanism check needs no support along it.
    """
    span = max(float(np.ptp(x)), 1e-300)
    for k in (2, 1, 0):
        c = x[0, k]
        if np.ptp(x[:, k]) > 1e-12 * span:
            continue
        if np.any(np.abs(supports.target[supports.fixed[:, k], k] - c) > 1e-12 * span):
            continue
        if np.any(loads.force[:, k]) or loads.gravity[k] != 0:
            continue
        if loads.moment_count and np.any(np.delete(loads.moment, k, axis=1)):
            continue  # a moment about an axis in the plane turns the structure out of it
        if supports.clamp_count and np.any(supports.clamp_tangent[:, k]):
            continue
        return k
    return None


def planar_parts(model: Model, supports: Supports, loads: Loads, x: np.ndarray) -> list[tuple]:
    """Connected parts of the structure that lie, with their supports and loads, in one plane.

    Returns (nodes, unit normal, point) for each such part of three or more
    nodes. A part is planar when its nodes and the targets of its fixed nodes
    lie in a plane (relative tolerance 1e-9), and its point loads, gravity and
    clamp tangents have no component normal to that plane.
    """
    edges = [model.bar_nodes[model.bar_active], model.hinge_nodes[:, :2], model.hinge_nodes[:, 1:],
             model.link_nodes[model.link_active]]
    e = np.concatenate([a.reshape(-1, 2) for a in edges])
    n = model.node_count
    if e.size == 0:
        return []
    graph = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    count, label = connected_components(graph, directed=False)
    f = loads.force
    g = loads.gravity
    clamp_part = label[supports.clamp_nodes[:, 0]] if supports.clamp_count else np.zeros(0, np.int64)
    order = np.argsort(label, kind="stable")
    bounds = np.searchsorted(label[order], np.arange(count + 1))
    out = []
    for c in range(count):  # a loop over parts, not over nodes
        nodes = order[bounds[c]:bounds[c + 1]]
        if nodes.size < 3:
            continue
        fixed = supports.fixed[nodes].any(axis=1)
        pts = np.vstack([x[nodes], supports.target[nodes[fixed]]])
        centre = pts.mean(axis=0)
        _, sv, vt = np.linalg.svd(pts - centre, full_matrices=False)
        if sv.size < 3 or sv[1] <= 1e-9 * sv[0] or sv[2] > 1e-9 * sv[0]:
            continue  # collinear (no unique plane) or not planar
        normal = vt[2]
        fn = f[nodes] @ normal
        if np.any(np.abs(fn) > 1e-12 * max(np.abs(f[nodes]).max(), 1e-300)):
            continue
        if abs(float(g @ normal)) > 1e-12 * max(float(np.abs(g).max()), 1e-300) and model.node_mass[nodes].any():
            continue
        tangents = supports.clamp_tangent[clamp_part == c] if clamp_part.size else np.zeros((0, 3))
        if tangents.size and np.any(np.abs(tangents @ normal) > 1e-9):
            continue
        if getattr(loads, "moment_count", 0):  # a moment must be about the normal to keep the part planar
            M = loads.moment[np.isin(loads.moment_nodes, nodes)]
            if np.any(np.linalg.norm(M - np.outer(M @ normal, normal), axis=1) > 1e-12 * np.abs(M).max(initial=0)):
                continue
        out.append((nodes, normal, centre))
    return out


def prepare(model: Model, supports: Supports, loads: Loads, x: np.ndarray, settings: Settings) -> Problem:
    """The System and the free degrees of freedom of a solve.

    With ``settings.keep_planar``, a scene lying in a coordinate plane has its
    out-of-plane axis fixed; otherwise each planar part (``planar_parts``) is
    kept in its plane: by fixing that axis when the plane is a coordinate
    plane, else by plane guides (physics.terms.guides) with a stiffness of
    1e-3 of the part's stiffest axial spring.
    """
    fixed = supports.fixed.copy()
    target = supports.target.copy()
    xn = model.layout.positions(x)
    # a rod with a material frame decides for itself whether it stays in a plane (a strip pushed with
    # its wide face vertical buckles sideways): no planar lock where frames are
    axis = planar_axis(model, supports, loads, xn) if settings.keep_planar and not model.framed else None
    if axis is not None:
        unfixed = ~fixed[:, axis]
        fixed[:, axis] = True
        target[unfixed, axis] = xn[unfixed, axis]
    elif settings.keep_planar:
        k_axial = model.node_axial_stiffness()
        for nodes, normal, point in planar_parts(model, supports, loads, xn):
            if model.framed and np.isin(nodes, model.edge_nodes).any():
                continue
            k = int(np.argmax(np.abs(normal)))
            if abs(normal[k]) > 1.0 - 1e-12:  # a coordinate plane: fix that axis, exactly
                loose = nodes[~fixed[nodes, k]]
                fixed[loose, k] = True
                target[loose, k] = xn[loose, k]
            else:
                free = nodes[~fixed[nodes].all(axis=1)]
                supports = supports.guided(free, normal, point, 1e-3 * float(k_axial[nodes].max()))
    system = System(model, supports, loads)
    free_flat = ~fixed.reshape(-1)
    layout = model.layout
    if layout.framed:
        # director rows: never prescribed; one degree of freedom each, the turn in the first column
        fixed = np.vstack([fixed, np.zeros((layout.director_count, 3), bool)])
        target = np.vstack([target, layout.directors(x)])
        free_flat = np.concatenate([free_flat, ~layout.director_fixed().reshape(-1)])
    dof_index = np.full(free_flat.size, -1, np.int64)
    dof_index[free_flat] = np.arange(int(free_flat.sum()))
    return Problem(system, fixed, target, free_flat, dof_index, axis, noise=force_noise(model, xn))


def force_noise(model: Model, x: np.ndarray) -> float:
    """[N] round-off floor of a net force.

    A spring force k (L - L0) with k = E A / L0 is computed from coordinates
    that carry an absolute error of about eps |x|, so its own error is about
    eps k |x| (which exceeds eps E A by the ratio |x| / L0 of a finely
    divided rod far from the origin); and some hundred terms of size E A
    meet at a node. The floor is the larger of the two estimates.
    """
    eps = np.finfo(float).eps
    ea = float(model.bar_EA[model.bar_active].max()) if model.bar_active.any() else 0.0
    span = float(np.ptp(x, axis=0).max()) if x.size else 0.0
    kl = float(model.link_stiffness[model.link_active].max()) * span if model.link_active.any() else 0.0
    reach = 0.0
    if model.bar_active.any():
        bars = model.bar_nodes[model.bar_active]
        size = np.abs(x).max(axis=1)
        k = model.bar_EA[model.bar_active] / model.bar_rest_length[model.bar_active]
        reach = 4.0 * float((k * np.maximum(size[bars[:, 0]], size[bars[:, 1]])).max())
    return eps * max(100.0 * max(ea, kl), reach)


class Clock:
    def __init__(self) -> None:
        self.t0 = time.perf_counter()

    @property
    def elapsed(self) -> float:
        return time.perf_counter() - self.t0


def initial_position(model: Model, state: State | None) -> np.ndarray:
    """(rows, 3) coordinates to start from: positions, then the directors of framed rods."""
    x = model.node_position0 if state is None else state.position
    d = None
    if model.framed:
        d = model.edge_director0 if state is None or state.director is None else state.director
    return model.layout.join(x, d)


def final_state(model: Model, x: np.ndarray) -> State:
    """The State of coordinates x (positions and, for framed rods, directors)."""
    position, director = model.layout.split(x)
    return State(position=position, velocity=np.zeros((model.node_count, 3)), director=director)


STRAIN_LIMIT = 2.0
"""[-] The largest |axial strain| of a plausible state. A member stretched to three times its length (or
pushed through itself) is no structure: a solver whose state goes beyond it has diverged, and an
equilibrium found beyond it (a support moved ten lengths away is an exact equilibrium of linear springs)
is never reported as converged. Cables are left out: one shortened towards zero length may be
stretched many times over."""

ELASTIC_STRAIN = 0.05
"""[-] |axial strain| beyond which no structural material the tool models is still elastic (steel about
0.2 %, timber 0.5 %, GFRP 2-3 %), used where a rod's material has no strength; with a strength, the
material's own elastic strain strength / E. A converged state beyond it, but within ``STRAIN_LIMIT``,
is reported with a warning (``Report.warnings``): the linear-elastic model is outside its range."""


def _member_strain(system: System, x: np.ndarray) -> np.ndarray:
    """|axial strain| of every member but cables (in ``system.axial`` order; empty without bars)."""
    if system.axial is None:
        return np.zeros(0)
    eps = np.abs(system.axial.strain(x))
    eps[system.axial.tension_only] = 0.0
    return eps


def strain_guard(system: System, x: np.ndarray, limit: float = STRAIN_LIMIT) -> str | None:
    """A cause in words when the geometry has blown up (non-finite or absurd strain)."""
    if not np.all(np.isfinite(x)):
        return "positions became non-finite (NaN or inf)"
    eps = _member_strain(system, x)
    worst = float(eps.max()) if eps.size else 0.0
    if not np.isfinite(worst):
        return "axial strain became non-finite (NaN or inf)"
    if worst > limit:
        return f"axial strain reached {worst:.3g} (limit {limit:g}): the structure blew up"
    return None


def elastic_strain(model: Model, bars: np.ndarray) -> np.ndarray:
    """(len(bars),) [-] the elastic strain limit of each bar: its rod's strength / E, else ``ELASTIC_STRAIN``."""
    out = np.full(bars.size, ELASTIC_STRAIN)
    rod = model.bar_rod[bars]
    on_rod = rod >= 0
    if on_rod.any() and model.hinge_count:
        strength = np.full(int(model.bar_rod.max()) + 1, np.nan)
        ok = np.isfinite(model.hinge_strength) & (model.hinge_rod >= 0)
        np.fmax.at(strength, model.hinge_rod[ok], model.hinge_strength[ok])
        E = model.bar_EA[bars] / np.where(model.bar_area[bars] > 0, model.bar_area[bars], np.nan)
        lim = strength[np.where(on_rod, rod, 0)] / E
        use = on_rod & np.isfinite(lim) & (lim > 0)
        out[use] = lim[use]
    return out


def trust_check(system: System, x: np.ndarray, f: np.ndarray | None = None) -> tuple[str | None, str | None]:
    """(failure, warning) of a state a solver is about to call converged, each a sentence or None.

    failure: positions, forces or strains non-finite, or an axial strain beyond ``STRAIN_LIMIT`` (such a
    state is never converged). warning: a member strained beyond its material's elastic range.
    """
    guard = strain_guard(system, x)
    if guard:
        return guard, None
    if f is not None and not np.all(np.isfinite(f)):
        return "forces became non-finite (NaN or inf)", None
    eps = _member_strain(system, x)
    if not eps.size:
        return None, None
    lim = elastic_strain(system.model, system.axial_index)
    over = eps > lim
    if not over.any():
        return None, None
    k = int(np.argmax(np.where(over, eps / lim, 0.0)))
    bar = int(system.axial_index[k])
    return None, (f"axial strain {eps[k]:.3g} in bar {bar} is beyond the elastic range of its material "
                  f"({lim[k]:.3g}; {int(over.sum())} member{'s' if over.sum() != 1 else ''} beyond): the "
                  f"linear-elastic model does not hold there")


def harmonic_spread(system: System, prob: Problem, x: np.ndarray, xt: np.ndarray) -> np.ndarray:
    """Spread a jump of the prescribed dofs (from x to xt) into the structure.

    Every free node moves by the average of its neighbours' moves (a
    graph-Laplacian solve per axis), so a support pushed by more than a
    segment length compresses the rod evenly instead of inverting the
    segment next to it. Parts not connected to a support along an axis stay.
    """
    layout = system.layout
    jump = layout.positions(xt) - layout.positions(x)
    if not np.any(jump):
        return xt
    L = system.graph_laplacian()
    out = xt.copy()
    for k in range(3):
        if not np.any(jump[:, k]):
            continue
        free = ~layout.positions(prob.fixed)[:, k]
        if not free.any():
            continue
        rhs = -(L[free][:, ~free] @ jump[~free, k])
        try:
            out[np.flatnonzero(free), k] += splu(L[free][:, free].tocsc()).solve(rhs)
        except RuntimeError:  # singular: a free part connected to no support along k
            pass
    return system.project(out)


def stable_time_step(row_sum: np.ndarray, mass: np.ndarray, damping: float = 0.0) -> float:
    """Stability estimate of (damped) Verlet: dt <= sqrt(2 (2 - damping) / lambda_max).

    lambda_max <= max_i (sum_j |K_ij|) / m_i by Gershgorin's theorem.
    """
    lam = float(np.max(row_sum / mass)) if row_sum.size else 0.0
    if lam <= 0:
        return float("inf")
    return float(np.sqrt(2.0 * (2.0 - damping) / lam))


__all__ = ["option", "option_fields", "resolved_options", "NOT_OPTIONS",
           "Settings", "NewtonSettings", "DynamicRelaxationSettings", "VerletSettings", "Problem", "prepare",
           "Observer", "Report", "State", "Clock", "field"]
