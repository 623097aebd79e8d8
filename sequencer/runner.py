"""The stage loop: apply a stage's actions, solve each increment, check, record.

``run(loaded, out, resume=False, progress=callback)`` runs a validated
scenario (:func:`sequencer.load.load_scenario`) stage by stage with
``physics.solve`` and writes each finished stage to HDF5 (:mod:`sequencer.store`).
The library never prints: progress goes to ``progress(event)``.

Resume: the stages already stored (same scenario hash) are replayed without
solving. Every action is a pure function of the context at the start of its
stage, and that context's positions are the stored final positions of the
stage before, so the replayed model, supports and loads are exactly those of
the original run and the continued run equals an uninterrupted one.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable

import numpy as np

from physics import (DofLayout, Loads, Model, Report, State, Status, Supports, clearance, evaluate, linear_response,
                     settings_for, solve)
from physics.solvers.common import resolved_options
from physics.stability import limit_point

from . import store
from .actions import Context
from .build import stage_context
from .checks import stage_checks
from .errors import Issue, OutputError, ScenarioError
from .schema import LoadedScenario, Stage

MAX_FRAMES = 2000
"""Frames kept per stage; beyond it every second frame is dropped (deterministically)."""


@dataclass
class StageResult:
    index: int
    name: str
    report: Report
    """The stage's solve as one physics Report: the method, its status (``physics.Status``: converged, at
    the round-off floor, diverged, ...) and reason (of the last increment solved, prefixed with it when
    there are several), the iterations and wall time summed over the increments, the last residual, the
    histories joined."""
    frames_positions: np.ndarray
    frames_iteration: np.ndarray
    frames_increment: np.ndarray
    final_positions: np.ndarray
    reactions: np.ndarray
    axial_force: np.ndarray
    bending_moment: np.ndarray
    max_displacement: float
    max_reaction: float
    max_utilisation: float
    supports: Supports
    loads: Loads
    model: Model
    failures: list[str] = field(default_factory=list)
    snapped: int = 0
    """The increment (1-based) in which the stage snapped through, 0 if it did not (see SNAP_FACTOR)."""
    snap_reason: str = ""
    frames_director: np.ndarray | None = None
    """(F, t, 3) material directors of the recorded frames (framed models)."""
    final_director: np.ndarray | None = None
    """(t, 3) material director of each frame edge (rods with a material frame only)."""
    hinge_moment: np.ndarray | None = None
    """(h, 3) [N m] moments about the weak and strong axes and torque at each hinge (framed models)."""
    clamp_moment: np.ndarray | None = None
    """(c,) [N m] the bending moment each clamp exerts on its rod end (supports/clamp_nodes order)."""
    hinge_utilisation: np.ndarray | None = None
    joint_moment: np.ndarray | None = None
    """(k, 3) [N m] at each rigid frame joint (a splice of framed rods), as hinge_moment; None without."""
    joint_utilisation: np.ndarray | None = None
    """(k,) [-] combined normal stress over strength at each rigid frame joint; None without."""
    """(h,) [-] normal stress (axial and bending) over strength at each hinge (NaN without a strength)."""
    frames_axial_force: np.ndarray | None = None
    """(F, m) [N] bar axial force of each recorded frame (tension positive)."""
    frames_bending_moment: np.ndarray | None = None
    """(F, h) [N m] hinge bending moment of each recorded frame."""
    warnings: list[str] = field(default_factory=list)
    """Sentences the user should see about a stage that still passes: a utilisation above 1, a member
    strained beyond its material's elastic range (the solver's ``Report.warnings``), an unstable
    equilibrium, a snap-through, convergence at the round-off floor. Stored with the stage and printed
    by the CLI: the console says what the file says."""
    settings: dict = field(default_factory=dict)
    """Every option of the stage's solver settings as the solve used it, defaults included (resolved)."""
    clearance: dict | None = None
    """The smallest gap between bodies (and obstacles) in the final state and where (physics.clearance);
    None without bodies."""
    contact_force: np.ndarray | None = None
    """(n, 3) [N] contact force on each node in the final state (None when contact is off)."""
    stability: str = ""
    """Which equilibrium the final state is (physics.stability): "stable", "mechanism", "unstable"; "" when
    the solver did not check (not Newton, or check_stability off)."""
    lowest_eigenvalues: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """[N/m] the lowest eigenvalues of the final state's free Hessian (empty: stable with a margin)."""
    stability_threshold: float = 0.0
    """[N/m] eigenvalues within this of zero are neutral."""
    stability_words: str = ""
    """The first mode of a state that is not stable, in words."""
    mode: np.ndarray | None = None
    """(rows, 3) the first mode of a state that is not stable (node displacements, director turns)."""
    buckling_factors: np.ndarray | None = None
    """The stage's lowest linear buckling factors (physics.stability.buckling), ascending; None when not
    asked for (``buckling: true`` or a buckling_factor expectation); empty when none is positive."""
    buckling_modes: np.ndarray | None = None
    """(k, rows, 3) their modes."""
    limit_factor: float = float("nan")
    """The stage load factor (0 to 1 over the stage's change) of the limit point or bifurcation the
    stage passed (NaN: none found)."""
    limit_kind: str = ""
    """"limit point" or "bifurcation" ('' when none was passed)."""
    buckling_note: str = ""
    """Why the buckling factors could not be computed ('' when they were, or were not asked for)."""
    checks: object = None
    """sequencer.checks.StageChecks of the final state: EN 1995-1-1 design utilisation (None without design
    data) and the per-segment summary (bows and strings)."""

    @property
    def max_design_utilisation(self) -> float:
        d = getattr(self.checks, "design", None)
        return d.max_utilisation if d is not None else float("nan")

    @property
    def passed(self) -> bool:
        return self.converged and not self.failures

    # the report's fields, read through (the store and the commands name them on the stage)
    solver = property(lambda self: self.report.solver)
    status = property(lambda self: self.report.status)
    converged = property(lambda self: self.report.converged)
    reason = property(lambda self: self.report.reason)
    iterations = property(lambda self: self.report.iterations)
    residual = property(lambda self: self.report.residual)
    wall_s = property(lambda self: self.report.wall_s)
    increments = property(lambda self: self.report.increments)
    history = property(lambda self: self.report.history)


@dataclass
class RunResult:
    stages: list[StageResult]
    ok: bool
    output: Path | None
    resumed_stages: int = 0
    message: str = ""


@dataclass
class Event:
    """A progress report: kind is "resumed", "stage_start", "increment" or "stage_end"."""

    kind: str
    index: int
    name: str
    stage_count: int
    increment: int = 0
    increments: int = 0
    converged: bool | None = None
    iterations: int = 0
    residual: float = float("nan")
    result: StageResult | None = None


class _Recorder:
    """Observer for physics solvers: copies positions (and directors) every ``record_every`` iterations.

    Solvers pass coordinates in the model's layout (physics.DofLayout: the node positions, then for
    framed rods one director per frame edge).
    """

    def __init__(self, layout: DofLayout) -> None:
        self.layout = layout
        self.positions: list[np.ndarray] = []
        self.directors: list[np.ndarray] = []
        self.iteration: list[int] = []
        self.increment: list[int] = []
        self.offset = 0
        self.current = 1
        self.keep_every = 1
        self.seen = 0

    def __call__(self, it: int, x: np.ndarray, res: float) -> None:
        self.seen += 1
        if (self.seen - 1) % self.keep_every:
            return
        position, director = self.layout.split(x)
        self.positions.append(position)
        if director is not None:
            self.directors.append(director)
        self.iteration.append(self.offset + int(it))
        self.increment.append(self.current)
        if len(self.positions) > MAX_FRAMES:
            self.positions, self.iteration, self.increment = (v[::2] for v in
                                                              (self.positions, self.iteration, self.increment))
            self.directors = self.directors[::2]
            self.keep_every *= 2


def _frame_forces(stage: Stage, ctx0: Context, index: int, increments: int, rec: _Recorder,
                  model: Model) -> tuple[np.ndarray, np.ndarray]:
    """(F, m) axial forces and (F, h) bending moments of the recorded frames, each with its increment's model.

    Computed after the stage from the copied positions, so recording only
    observes the solver. Member forces depend on positions and the model
    alone; reactions need equilibrium, so only the final state has them.
    """
    F = len(rec.positions)
    N = np.zeros((F, model.bar_count))
    M = np.zeros((F, model.hinge_count))
    ctxs: dict[int, Context] = {}
    for f, (x, j) in enumerate(zip(rec.positions, rec.increment)):
        if j not in ctxs:
            ctxs[j] = stage_context(stage, ctx0, j / increments, None, index)
        c = ctxs[j]
        res = evaluate(c.model, c.supports, c.loads, State(position=x, director=rec.directors[f])
                       if rec.directors else x)
        N[f, :res.bar_axial_force.size] = res.bar_axial_force
        M[f] = res.hinge_bending_moment
    return N, M


def _loads_equal(a: Loads, b: Loads) -> bool:
    return (np.array_equal(a.force, b.force) and np.array_equal(a.gravity, b.gravity)
            and np.array_equal(a.moment_nodes, b.moment_nodes) and np.array_equal(a.moment, b.moment))


def _bounds_failure(label: str, got: float, exp) -> str | None:
    if exp.value is not None:
        off = abs(got - exp.value)
        if not off <= exp.tol:
            return f"{label}: got {got:.6g}, expected {exp.value:.6g} ± {exp.tol:.3g} (off by {off:.3g})"
        return None
    if exp.min is not None and not got >= exp.min:
        return f"{label}: got {got:.6g}, below the minimum {exp.min:.6g} by {exp.min - got:.3g}"
    if exp.max is not None and not got <= exp.max:
        return f"{label}: got {got:.6g}, above the maximum {exp.max:.6g} by {got - exp.max:.3g}"
    return None


def check_expectations(stage: Stage, ctx: Context, r: StageResult) -> list[str]:
    out = []
    for j, exp in enumerate(stage.expect):
        tag = f"expect.{j} ({exp.check}"
        if exp.check == "converged":
            if not r.converged:
                out.append(f"{tag}): the stage did not converge: {r.reason}")
            continue
        if exp.check == "no_snap":
            if r.snapped:
                out.append(f"{tag}): {r.snap_reason}")
            continue
        if exp.check == "buckling_factor":
            if r.buckling_factors is None or not r.buckling_factors.size:
                out.append(f"{tag}): no buckling factor: {r.buckling_note or 'no positive factor'}")
                continue
            msg = _bounds_failure(f"{tag})", float(r.buckling_factors[0]), exp)
            if msg:
                out.append(msg)
            continue
        if exp.check == "no_clash":
            c = r.clearance
            if c is not None and not c["gap"] >= exp.min:
                out.append(f"{tag}): {clash_words(c)}" + (f" (allowed: {exp.min:g} m)" if exp.min else ""))
            continue
        if exp.check == "position":
            node = ctx.resolver.node(exp.node)
            got = float(r.final_positions[node, "xyz".index(exp.axis)])
            msg = _bounds_failure(f"{tag} of node {node} along {exp.axis})", got, exp)
        elif exp.check == "reaction_sum":
            nodes = ctx.resolver.nodes(exp.nodes)
            got = float(r.reactions[nodes, "xyz".index(exp.axis)].sum())
            msg = _bounds_failure(f"{tag} along {exp.axis}) [N]", got, exp)
        elif exp.check == "max_displacement":
            msg = _bounds_failure(f"{tag}) [m]", r.max_displacement, exp)
        elif exp.check == "max_design_utilisation":
            if not np.isfinite(r.max_design_utilisation):
                out.append(f"{tag}): no material of this structure gives design data (k_mod, gamma_M, ...)")
                continue
            msg = _bounds_failure(f"{tag}, {stage.duration})", r.max_design_utilisation, exp)
        else:
            if not np.isfinite(r.max_utilisation):
                out.append(f"{tag}): no material of this structure has a strength")
                continue
            msg = _bounds_failure(f"{tag})", r.max_utilisation, exp)
        if msg:
            out.append(msg)
    return out


def _limit_reason(j: int, N: int, lp, stage_factor: float) -> str:
    """The snap reason of a limit point or bifurcation (physics.stability.LimitPoint) passed in increment j of N."""
    return ((f"increment {j}/{N}: " if N > 1 else "")
            + f"the stable path from the increment's start ends at a {lp.kind} at {100 * lp.factor:.5g} % of its "
              f"load change (stage load factor {stage_factor:.6g}), and the structure "
            + ("snapped through to another equilibrium" if lp.kind == "limit point"
               else "left the branch, which goes on unstable, for another")
            + "; beyond it the path is not traced (an arclength stage traces it)")


def _history(hist: dict[str, list], ends: list[int]) -> dict[str, np.ndarray]:
    """A stage's solver history from its increments' (the residuals, where each increment ends, and the load
    factors of an arc-length path and the kinetic energies of an explicit solver where there are any)."""
    history = {"residual": np.concatenate(hist["residual"]), "increment_end": np.asarray(ends, np.int64)}
    if hist.get("load_factor"):
        history["load_factor"] = np.concatenate(hist["load_factor"])
    ke = np.concatenate(hist["kinetic_energy"])
    if ke.size:
        history["kinetic_energy"] = ke
    return history


def _converged_warnings(r: StageResult, stage, checks, res, model, unstable: list[int], N: int,
                        verdict: str) -> list[str]:
    """A converged stage's warnings on its result: utilisation, design strength, unstable increments, a snap,
    and the stability verdict of its final state."""
    out = utilisation_warnings(r.max_utilisation, res.hinge_utilisation, model, res.joint_utilisation)
    if r.max_design_utilisation > 1.0:
        from .tables import util_text

        out.append(f"max design utilisation {util_text(r.max_design_utilisation)} > 1 "
                   f"(EN 1995-1-1, {stage.duration}, {checks.design.governing}): the design strength is exceeded")
    if unstable:
        out.append(_unstable_warning(unstable, N))
    if r.snapped:
        out.append(f"SNAPPED through: {r.snap_reason}")
    if verdict:
        out.append(verdict)
    return out


def _jump(method: str, before: Context, ctx: Context, start: State, state: State, settings, j: int,
          N: int) -> tuple[str, tuple[float, str] | None]:
    """(snap reason or "", (stage load factor, kind) of a limit point passed or None) of increment j of N,
    solved from ``start`` (the context ``before``) to ``state`` (``ctx``). A Newton load increment's limit
    points and bifurcations: the stable branch from its start, bisected where the Hessian stops being
    positive definite (physics.stability.limit_point); then any stage but a traced (arc-length) path: a
    jump of the state out of proportion to the change (``_snap_through``)."""
    if method == "newton" and _load_change_only(before, ctx):
        lp = limit_point(ctx.model, ctx.supports, before.loads, ctx.loads, start, state, settings)
        if lp is not None:
            factor = (j - 1 + lp.factor) / N
            return _limit_reason(j, N, lp, factor), (factor, lp.kind)
    if method != "arclength":  # a traced path does not jump
        snap = _snap_through(before, ctx, start, state)
        if snap:
            return (f"increment {j}/{N}: " if N > 1 else "") + snap, None
    return "", None


def _floor_words(residual: float, tol: float) -> str:
    """The warning of a stage that converged at the round-off floor of its forces, far above its tol."""
    return (f"converged at the round-off floor of its forces, a relative residual of about {residual:.0e}, not "
            f"at the stage's tol {tol:.0e}: a tighter tol is not reachable in double precision at this resolution")


def _stage_result(index: int, name: str, report: Report, ctx0: Context, ctx: Context, x: np.ndarray, d,
                  res, gap, rec: "_Recorder", snapped: int, snap_reason: str) -> StageResult:
    """The StageResult of a stage solved from ``ctx0`` to ``ctx`` (final positions x, directors d), with the
    outputs ``res`` (physics.evaluate) and clearance ``gap`` of its final state and the recorded frames."""
    disp = np.linalg.norm(x - ctx0.position, axis=1)
    reac = np.linalg.norm(res.reactions, axis=1)
    empty = np.zeros((0, ctx.model.node_count, 3))
    return StageResult(
        index=index, name=name, report=report,
        frames_positions=np.asarray(rec.positions) if rec.positions else empty,
        frames_director=np.asarray(rec.directors) if rec.directors else None,
        frames_iteration=np.asarray(rec.iteration, np.int64), frames_increment=np.asarray(rec.increment, np.int64),
        final_positions=x, reactions=res.reactions, axial_force=res.bar_axial_force,
        bending_moment=res.hinge_bending_moment, max_displacement=float(disp.max()),
        max_reaction=float(reac.max()) if reac.size else 0.0, max_utilisation=res.max_utilisation,
        supports=ctx.supports, loads=ctx.loads, model=ctx.model,
        final_director=d if ctx.model.framed else None,
        hinge_moment=res.hinge_moment if ctx.model.framed else None,
        hinge_utilisation=res.hinge_utilisation, clamp_moment=res.clamp_bending_moment,
        joint_moment=res.joint_moment, joint_utilisation=res.joint_utilisation,
        snapped=snapped, snap_reason=snap_reason, clearance=gap,
        contact_force=res.contact_force if ctx.model.contact is not None and ctx.model.contact.enabled else None)


def run_stage(loaded: LoadedScenario, index: int, ctx0: Context,
              progress: Callable[[Event], None] | None = None) -> tuple[StageResult, Context]:
    """Solve one stage from the context at its start; returns its result and the context at its end."""
    stage = loaded.spec.stages[index]
    plan = loaded.compiled.stages[index]
    N = plan.increments
    rec = _Recorder(ctx0.model.layout)
    x = None
    d = ctx0.director
    prev_loads = ctx0.loads
    iterations, wall, converged, reason, residual, status = 0, 0.0, True, "no increments", 0.0, Status.CONVERGED
    hist: dict[str, list] = {"residual": [], "kinetic_energy": []}
    ends: list[int] = []
    warnings: list[str] = []
    floor_said = False  # the round-off floor warning given
    ctx = ctx0
    snapped, snap_reason = 0, ""
    unstable: list[int] = []  # increments whose equilibrium the solver found unstable
    stab = None  # the stability of the last converged increment (physics.stability.Stability)
    limit = (float("nan"), "")  # (stage load factor, kind) of a limit point or bifurcation passed
    resolved: dict = {}
    before = ctx0
    good = (ctx0.position, ctx0.director, 0)  # the last converged state: (positions, directors, increment)
    for j in range(1, N + 1):
        ctx = stage_context(stage, ctx0, j / N, None, index)
        start = ctx.position if x is None else x
        settings = settings_for(plan.method, **plan.settings, record_every=plan.record_every, observer=rec)
        if plan.method in ("newton", "arclength") and not _loads_equal(prev_loads, ctx.loads):
            settings.previous_loads = prev_loads
        resolved = {**resolved_options(settings), "record_every": settings.record_every}
        rec.offset, rec.current = iterations, j
        with _numeric_warnings(warnings):
            state, rep = solve(ctx.model, ctx.supports, ctx.loads,
                               State(position=np.array(start, copy=True), director=d), settings, method=plan.method)
        iterations += rep.iterations
        wall += rep.wall_s
        hist["residual"].append(np.asarray(rep.history.get("residual", []), float))
        hist["kinetic_energy"].append(np.asarray(rep.history.get("kinetic_energy", []), float))
        if "load_factor" in rep.history:  # an arc-length path: the load factor of every recorded point
            hist.setdefault("load_factor", []).append(np.asarray(rep.history["load_factor"], float))
        ends.append(sum(len(h) for h in hist["residual"]))
        if rep.converged and not snapped:
            snap_reason, lf = _jump(plan.method, before, ctx, State(position=np.array(start, copy=True), director=d),
                                    state, settings, j, N)
            snapped, limit = (j if snap_reason else 0), (lf or limit)
        before = ctx
        if rep.converged:
            good = (state.position, state.director, j)
            stab = getattr(rep, "stability", None)
            if getattr(rep, "stable", None) is False and j < N:  # the final state's verdict is judged below
                unstable.append(j)
        elif rep.diverged or not np.all(np.isfinite(state.position)):
            # never store a blown-up state as the stage's result: keep the last converged one
            state = State(position=good[0], director=good[1])
            rep.reason += (f"; the stored final state is the last converged one "
                           f"({'increment ' + str(good[2]) if good[2] else 'the stage start'})")
        x, d, prev_loads = state.position, state.director, ctx.loads
        converged, reason, residual, status = rep.converged, rep.reason, rep.residual, rep.status
        if N > 1:
            reason = f"increment {j}/{N}: {reason}"
        for w in getattr(rep, "warnings", ()):
            warnings.append(f"increment {j}/{N}: {w}" if N > 1 else w)
        if rep.status is Status.ROUND_OFF and rep.residual > 100 * settings.tol and not floor_said:
            # said once per stage: the tol asked for is far below what the forces can resolve
            floor_said = True
            warnings.append(_floor_words(rep.residual, settings.tol))
        if progress:
            progress(Event("increment", index, stage.name, len(loaded.spec.stages), increment=j, increments=N,
                           converged=rep.converged, iterations=rep.iterations, residual=rep.residual))
        if not rep.converged:
            break
    with _numeric_warnings(warnings):
        res = evaluate(ctx.model, ctx.supports, ctx.loads, State(position=x, director=d))
        gap = clearance(ctx.model, ctx.supports, State(position=x, director=d))
        checks = stage_checks(loaded.spec, stage, ctx.model, res)
    if converged:
        bad = _non_finite(x, res)
        if bad:  # whatever the solver said: a non-finite result is never a converged stage
            converged, reason, status = False, f"diverged: the final state has non-finite {bad} (NaN or inf)", \
                Status.DIVERGED
    report = Report(solver=plan.method, converged=bool(converged), reason=reason, iterations=int(iterations),
                    residual=float(residual), wall_s=float(wall), history=_history(hist, ends), increments=N,
                    diverged=status is Status.DIVERGED, status=status)
    r = _stage_result(index, stage.name, report, ctx0, ctx, x, d, res, gap, rec, snapped, snap_reason)
    r.limit_factor, r.limit_kind = limit
    r.checks = checks
    r.frames_axial_force, r.frames_bending_moment = _frame_forces(stage, ctx0, index, N, rec, ctx.model)
    if converged and (getattr(stage, "buckling", False) or any(e.check == "buckling_factor" for e in stage.expect)):
        _buckling(r, ctx0, ctx, x, d, settings)
    r.failures = check_expectations(stage, ctx, r) if converged else []
    verdict = _stability_verdict(r, stab if converged else None, stage.accept)
    if converged:
        r.warnings = _dedupe(warnings) + _converged_warnings(r, stage, checks, res, ctx.model, unstable, N, verdict)
    if gap is not None and gap["gap"] < 0:
        r.warnings.append(clash_words(gap) + ("" if ctx.model.contact is not None and ctx.model.contact.enabled
                                              else " (contact is off for this scene)"))
    r.settings = resolved
    return r, replace(ctx, position=x, director=d)


def _buckling(r: StageResult, ctx0: Context, ctx: Context, x: np.ndarray, d, settings) -> None:
    """The stage's linear buckling factors, from its start to its end, onto ``r``."""
    from physics.stability import buckling

    if ctx0.model.node_count != ctx.model.node_count:
        r.buckling_factors, r.buckling_note = np.zeros(0), "the stage changed the model's nodes"
        return
    out = buckling(ctx.model, ctx.supports, ctx.loads, State(position=ctx0.position, director=ctx0.director),
                   State(position=x, director=d), settings, start_loads=ctx0.loads)
    if out is None:
        r.buckling_factors = np.zeros(0)
        r.buckling_note = "neither the stage's start nor its end is stable (no positive definite stiffness)"
        return
    r.buckling_factors, r.buckling_modes = np.asarray(out[0], float), out[1]
    if not r.buckling_factors.size:
        r.buckling_note = "no load factor makes the stiffness singular (the stage's change only stiffens)"


def _stability_verdict(r: StageResult, stab, accept: list[str]) -> str:
    """Record the final state's stability on ``r``; a state that is not stable fails the stage unless the
    stage accepts it (``accept: [mechanism]``). Returns the warning sentence of an accepted one ('')."""
    if stab is None:
        return ""
    r.stability, r.lowest_eigenvalues = stab.verdict, np.asarray(stab.eigenvalues, float)
    r.stability_threshold, r.stability_words, r.mode = float(stab.threshold), stab.words, stab.mode
    if stab.verdict == "stable":
        return ""
    what = {"mechanism": "a MECHANISM (neutral: a zero eigenvalue)",
            "unstable": f"UNSTABLE ({stab.negative} negative eigenvalue{'s' if stab.negative != 1 else ''})"}
    text = (f"the final state is {what[stab.verdict]}: lowest eigenvalue of the free Hessian {stab.lowest:.3g} N/m "
            f"(zero within {stab.threshold:.2g} N/m); {stab.words}")
    if stab.verdict in accept:
        return f"{text} (accepted by the stage: accept: [{stab.verdict}])"
    r.failures.append(f"stability: {text}; if this is meant, say so with `accept: [{stab.verdict}]` on the stage")
    return ""


def _unstable_warning(increments: list[int], N: int) -> str:
    """One sentence for the increments of a stage that ended at an unstable equilibrium."""
    where = ""
    if N > 1:
        where = (f" at the end of increment {increments[0]}/{N}" if len(increments) == 1
                 else f" at the end of {len(increments)} of {N} increments ({', '.join(map(str, increments[:5]))}"
                      f"{', ...' if len(increments) > 5 else ''})")
    return (f"UNSTABLE equilibrium{where}: the Hessian has negative eigenvalues, the state is a saddle of the "
            f"energy (a straight compressed member? give an imperfection to set the buckling direction)")


def clash_words(c: dict) -> str:
    """A clearance (physics.clearance) that is negative, in words: which bodies overlap, by how much, where."""
    if c is None or not c["gap"] < 0:
        return "no bodies interpenetrate" + (f" (clearance {c['gap'] * 1e3:.3g} mm)" if c and np.isfinite(c["gap"])
                                             else "")
    a, b = c["rods"]
    pairs = c.get("pairs_below_zero", 1)
    where = ", ".join(f"{v:.4g}" for v in c["point"])
    return (f"CLASH: {a} and {b} interpenetrate by {-c['gap'] * 1e3:.3g} mm at ({where}) m"
            + (f"; {pairs} overlapping pairs of segments in all" if pairs > 1 else ""))


SNAP_FACTOR = 5.0
"""A load increment whose largest node displacement exceeds this many times the largest displacement
of its linear response (and 1 % of the structure's size) has passed a limit point: it snapped through."""


def _load_change_only(before: Context, after: Context) -> bool:
    """Whether the step from ``before`` to ``after`` changes the loads and nothing else."""
    return (before.model is after.model and np.array_equal(before.supports.target, after.supports.target)
            and np.array_equal(before.supports.fixed, after.supports.fixed)
            and not _loads_equal(before.loads, after.loads))


def _snap_through(before: Context, after: Context, start: State, end: State) -> str:
    """Why a solved increment snapped through, in words ('' if it did not, or is not driven by loads alone).

    Only increments that change the loads and nothing else are judged (a prescribed motion that
    buckles a strip is meant to jump). A large-deflection response stays within a few times its linear
    response (a cantilever under P L^2/EI = 2 moves 0.73 times it); a snap-through moves many times
    more, onto another branch. The linear response is computed only when the motion is large.
    """
    if (before.model is not after.model or not np.array_equal(before.supports.target, after.supports.target)
            or not np.array_equal(before.supports.fixed, after.supports.fixed)
            or _loads_equal(before.loads, after.loads)
            or not (np.array_equal(before.loads.moment_nodes, after.loads.moment_nodes)
                    and np.array_equal(before.loads.moment, after.loads.moment))):
        return ""  # (moments: their linear response is not computed; limit points are found by the inertia)
    x0, x1 = start.position, end.position
    span = float(np.ptp(x0, axis=0).max()) or 1.0
    jump = float(np.abs(x1 - x0).max())
    if jump <= 0.01 * span:
        return ""
    u = linear_response(after.model, after.supports, before.loads, after.loads, start)
    if u is None:
        return ""
    lin = float(np.abs(u).max())
    if jump <= SNAP_FACTOR * lin:
        return ""
    return (f"a node moved {jump:.3g} m, {jump / lin:.0f} times the linear response {lin:.3g} m to the load "
            f"change (limit {SNAP_FACTOR:g}x): the structure passed a limit point (or lost stability) and "
            f"jumped to another equilibrium; the load-displacement path between them is not traced "
            f"(smaller load increments locate the limit load)")


def _non_finite(x: np.ndarray, res) -> str:
    """Which of a stage's final arrays hold NaN or inf ('' when none does)."""
    named = [("positions", x), ("reactions", res.reactions), ("axial forces", res.bar_axial_force),
             ("bending moments", res.hinge_bending_moment)]
    return ", ".join(name for name, a in named if not np.all(np.isfinite(np.asarray(a, float))))


@contextlib.contextmanager
def _numeric_warnings(into: list[str]):
    """RuntimeWarnings within the block (numpy's overflow, invalid value, divide by zero) become the stage's
    warnings, each distinct one once, in words: never printed by Python with a file of the installation.
    Other warnings pass on as they were."""
    import warnings as pywarnings

    with pywarnings.catch_warnings(record=True) as seen:
        pywarnings.simplefilter("always", RuntimeWarning)
        try:
            yield
        finally:
            others = [w for w in seen if not issubclass(w.category, RuntimeWarning)]
            for w in seen:
                if issubclass(w.category, RuntimeWarning):
                    line = f"a numerical warning while solving: {w.message}"
                    if line not in into:
                        into.append(line)
    for w in others:
        pywarnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


def _dedupe(lines: list[str]) -> list[str]:
    return list(dict.fromkeys(lines))


def utilisation_warnings(u: float, util: np.ndarray, model: Model, joint_util: np.ndarray | None = None) -> list[str]:
    """A sentence when a stage's maximum utilisation ``u`` exceeds 1 (a material's strength is exceeded);
    ``util`` is each hinge's utilisation (NaN without a strength), ``joint_util`` each rigid frame joint's."""
    if not (np.isfinite(u) and u > 1.0):
        return []
    where = ""
    util = np.asarray(util, float)
    ju = np.asarray(joint_util, float) if joint_util is not None else np.zeros(0)
    if ju.size and np.isfinite(ju).any() and (not util.size or not np.isfinite(util).any()
                                              or np.nanmax(ju) > np.nanmax(util)):
        k = int(np.nanargmax(ju))
        rods = sorted({model.rod_names[int(model.edge_rod[e])] for e in model.joint_edges[k]})
        where = f" at rigid joint {k} of {' and '.join(rods)}"
    elif util.size and np.isfinite(util).any():
        h = int(np.nanargmax(util))
        rod = int(model.hinge_rod[h])
        over = int(np.sum(util > 1.0))
        where = (f" at hinge {h}" + (f" of rod {model.rod_names[rod]}" if rod >= 0 else "")
                 + f" ({over} hinge{'s' if over != 1 else ''} above 1)")
    from .tables import util_text  # enough digits that 1.003 does not print as 1

    return [f"max utilisation {util_text(u)} > 1{where}: the stress exceeds the material's strength"]


def _resume_context(loaded: LoadedScenario, out: Path) -> tuple[Context, int]:
    name = str(out)
    try:
        store.check_run(out)  # a damaged, truncated or foreign file is refused, never completed
    except OutputError as e:
        why = "; ".join(i.message for i in e.issues)
        raise OutputError(out, f"cannot resume: {why}; run without --resume to start over (the file is replaced "
                               f"only after the first stage)") from None
    attrs, stored = store.read_run(out)
    if attrs.get("scenario_sha256") != loaded.sha256:
        raise ScenarioError([Issue(name, None, "", "cannot resume: the file was written by a different scenario "
                                                   "(scenario_sha256 differs); run without --resume to start over")])
    ctx = loaded.compiled.initial
    done = 0
    for info in stored:
        i = int(info.attrs["index"])
        if i != done or not info.attrs.get("passed") or i >= len(loaded.spec.stages):
            break
        data = store.read_stage(out, info.key)
        ctx = stage_context(loaded.spec.stages[i], ctx, 1.0, None, i)
        if not (np.array_equal(data["model/bar_rest_length"], ctx.model.bar_rest_length)
                and np.array_equal(data["supports/target"], ctx.supports.target)
                and np.array_equal(data["loads/force"], ctx.loads.force)):
            raise ScenarioError([Issue(name, None, "", f"cannot resume: replaying stage {info.key} does not "
                                                       f"reproduce the stored model; run without --resume")])
        ctx = replace(ctx, position=data["final/positions"], director=data.get("final/director"))
        done += 1
    return ctx, done


def run(loaded: LoadedScenario, out: str | Path | None = None, resume: bool = False,
        progress: Callable[[Event], None] | None = None, version: str = "") -> RunResult:
    """Run every stage (from the first not yet stored, with ``resume``); write to ``out`` if given."""
    if not version:
        from importlib.metadata import PackageNotFoundError, version as _v
        try:
            version = _v("bendform")
        except PackageNotFoundError:
            version = "unknown"
    out = Path(out) if out is not None else None
    stages = loaded.spec.stages
    ctx, done = loaded.compiled.initial, 0
    if resume and out is not None and out.exists():
        ctx, done = _resume_context(loaded, out)
        writer = store.RunWriter(out, scenario_text=loaded.text, sha256=loaded.sha256, version=version,
                                 model=loaded.compiled.model, keep_stages=done)
        if progress:
            progress(Event("resumed", done, stages[done - 1].name if done else "", len(stages)))
    elif out is not None:
        writer = store.RunWriter(out, scenario_text=loaded.text, sha256=loaded.sha256, version=version,
                                 model=loaded.compiled.model)
    else:
        writer = None
    results: list[StageResult] = []
    try:
        for i in range(done, len(stages)):
            if progress:
                progress(Event("stage_start", i, stages[i].name, len(stages),
                               increments=loaded.compiled.stages[i].increments))
            r, ctx = run_stage(loaded, i, ctx, progress)
            if writer is not None:
                writer.write_stage(r)
            results.append(r)
            if progress:
                progress(Event("stage_end", i, r.name, len(stages), converged=r.converged, iterations=r.iterations,
                               residual=r.residual, result=r))
            if not r.passed:
                why = r.reason if not r.converged else "; ".join(r.failures)
                return RunResult(results, False, out, done, f"stage {i} {r.name!r} failed: {why}")
        if writer is not None:
            writer.finish()
    finally:
        if writer is not None:
            writer.close()
    return RunResult(results, True, out, done, "all stages passed")
