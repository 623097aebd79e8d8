"""Golden numbers of a scenario run: extract them from an HDF5 file and compare.

Used by the scenario regression test (tests/scenarios/test_scenarios.py) and by
``run-scenario SCENARIO --check``. Per stage, the physics: the final position
of a probe node (the middle node of the first rod) and the extent of the final
state (its bounding box along x, y, z); the reaction sums along x, y, z, the
largest reaction and the extreme axial forces; the largest bending moment; the
largest utilisation (hinges and rigid frame joints). And how the solve went:
converged, iterations. (No energy is stored in a run file, so none is compared.)

Floats. Runs are deterministic on one machine, but another BLAS, LAPACK, numpy
build or CPU sums in another order, so a converged stage ends at another point
of the ball its solver's residual test accepts. Floats are compared at
relative ``REL`` = 1e-6 of their value, plus an absolute floor of ``f`` times
the run's scale of that quantity::

    f = max(REL, COND * tol)
    positions, extents       f * L    [m]    L: the run's largest extent
    forces (reactions, axial) f * F   [N]    F: the run's largest reaction or axial force
    bending moments          f * M    [N m]  M: the run's largest bending moment
    utilisation              f * U    [-]    U: the run's largest utilisation

``tol`` is the stage's solver tolerance (the relative residual it stopped at:
max |net force| <= tol * force scale). The scales are the run's (the largest
over all stages of the golden file), not the stage's own: a force-free stage
(strips laid flat) has forces and moments that are nothing but round-off
(1e-10 N), which another machine rounds differently; against the forces the
same model carries in its other stages they are zero, as they should be. Why
the terms:

- ``REL * L``: a coordinate is measured from an arbitrary origin, so a
  relative comparison of a coordinate near 0 compares round-off; the
  coordinates of a model of size ``L`` are known to ``REL * L`` at best, like
  every other quantity compared at ``REL``. Likewise a force sum that cancels
  to ~0 is known to ``REL * F``.
- ``COND * tol * L``: the residual test leaves a net force up to
  ``tol * force``; it moves the state by up to ``tol * force / k_min`` along
  the softest mode (stiffness ``k_min``), i.e. by ``kappa * tol * L`` with the
  relative flexibility ``kappa = force / (k_min * L)``. ``kappa`` is not
  known to the golden; ``COND`` = 1e3 is the allowance (the bundled scenarios
  need up to about 300: elastica_drop's drop shape sways, its crown x = 0
  comes out as 4e-8 or 9.3e-8 m at tol 1e-10, span 2 m). Forces, moments and
  utilisation follow the positions, so their floors carry the same factor.

Iterations are compared within a band, never exactly::

    |got - golden| <= max(ITER_ABS, ITER_REL * golden) = max(3, 20 %)

Newton's iteration count is not physics: a line search or a step-size
control near a limit point takes one damped step more or fewer when round-off
moves a trial point across its acceptance test (elastica_drop's first stage
took 29 iterations on one machine and 30 on another, with the same numpy and
scipy wheels and identical physics to 1e-9). Three iterations absorb such
steps in the short stages (a Newton solve of 5-15 iterations); 20 % those of
the long continuations (the pavilion's 61-iteration pull-together). What the
band still catches is what matters: a solver that lost its quadratic
convergence, or a continuation that stopped working, changes the count by a
factor (the pavilion's pull-together takes 282 iterations with the axial
continuation and 94 without it).

``converged`` and the probe node's index are compared exactly.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

REL = 1e-6
COND = 1e3
ITER_ABS = 3
ITER_REL = 0.2
DEFAULT_SCALE = {"tol": 0.0, "span": 1.0}
"""Scales of a stage when none are given (tol 0, span 1 m): the floors are then REL m and REL * force."""

POSITIONS = ("probe_position", "extent")
FORCES = ("reaction_sum", "max_reaction", "axial_min", "axial_max")
FORCE_SCALE = ("max_reaction", "axial_min", "axial_max")
"""The fields whose largest value is the run's force scale F (a reaction sum is compared against F)."""
MOMENTS = ("moment_max_abs",)
UTILISATION = ("max_utilisation",)
EXACT = ("converged", "probe_node")


def golden_dir() -> Path:
    """tests/golden/ of the repository that holds the bundled scenarios folder."""
    import scenarios

    return Path(scenarios.__file__).resolve().parent.parent / "tests" / "golden"


def golden_path(scenario_file: str | Path) -> Path:
    """The committed golden file of a scenario: tests/golden/<file stem>.json."""
    return golden_dir() / (Path(scenario_file).stem + ".json")


def _finite_or_none(v: float) -> float | None:
    return float(v) if math.isfinite(float(v)) else None


def key_numbers(h5: str | Path) -> dict:
    """The key numbers of every stage of a run (a JSON-able dict), read through the store."""
    from . import store

    rod_nodes = store.read_model(h5)["rod_nodes"][0]
    rod_nodes = rod_nodes[rod_nodes >= 0]
    probe = int(rod_nodes[len(rod_nodes) // 2])
    _, infos = store.read_run(h5)
    stages = {}
    for info in sorted(infos, key=lambda i: i.key):
        d = store.read_stage(h5, info.key)
        x = d["final/positions"]
        R, N, M = d["final/reactions"], d["final/axial_force"], d["final/bending_moment"]
        stages[info.key] = {
            "converged": bool(info.attrs["converged"]),
            "iterations": int(info.attrs["iterations"]),
            "probe_node": probe,
            "probe_position": [float(v) for v in x[probe]],
            "extent": [float(v) for v in np.ptp(x, axis=0)] if x.size else [0.0, 0.0, 0.0],
            "reaction_sum": [float(v) for v in R.sum(axis=0)],
            "max_reaction": float(np.abs(R).max()) if R.size else 0.0,
            "axial_min": float(N.min()) if N.size else 0.0,
            "axial_max": float(N.max()) if N.size else 0.0,
            "moment_max_abs": float(np.abs(M).max()) if M.size else 0.0,
            # hinges and rigid frame joints; None when no material has a strength
            "max_utilisation": _finite_or_none(info.attrs["max_utilisation"]),
        }
    return {"stages": stages}


def stage_scales(h5: str | Path) -> dict[str, dict]:
    """{stage key: {"tol": solver tolerance, "span": largest extent of the final state [m]}} of a run.

    The tolerance is the one the stage ran with: its stored resolved settings
    (:func:`store.read_stage_settings`); for a file written before settings
    were stored, re-read from the scenario text stored in the file (the stage's
    ``solver.tol``, else the scenario's, else the solver's default).
    """
    from . import store

    attrs, infos = store.read_run(h5)
    loaded = None
    out = {}
    for info in infos:
        stored = store.read_stage_settings(h5, info.key)
        if stored is not None and isinstance(stored.get("tol"), (int, float)):
            tol = float(stored["tol"])
        else:
            if loaded is None:
                from .load import load_scenario

                loaded = load_scenario(str(h5), text=str(attrs["scenario"]), compile=False)
            tol = _tol_from_text(loaded, int(info.attrs["index"]))
        x = store.read_stage(h5, info.key)["final/positions"]
        span = float(np.ptp(x, axis=0).max()) if x.size else 0.0
        out[info.key] = {"tol": tol, "span": span}
    return out


def _tol_from_text(loaded, i: int) -> float:
    """Stage ``i``'s tol from a scenario re-read from its text (files without stored settings)."""
    from physics import SOLVERS

    from .build import stage_settings

    method, kw, _ = stage_settings(loaded.spec, loaded.spec.stages[i], loaded.source, i)
    return float(kw.get("tol", SOLVERS[method][1]().tol))


def floor_factor(tol: float) -> float:
    """The relative floor max(REL, COND * tol) of a stage solved to ``tol`` (see the module docstring)."""
    return max(REL, COND * float(tol))


def iteration_band(golden_iterations: int) -> int:
    """How far a stage's iteration count may lie from its golden count: max(ITER_ABS, ITER_REL * golden)."""
    return max(ITER_ABS, int(math.floor(ITER_REL * golden_iterations)))


def _values(stage: dict, fields: tuple[str, ...]) -> list[float]:
    out = []
    for f in fields:
        v = stage.get(f)
        if v is not None:
            out.extend(abs(float(a)) for a in np.atleast_1d(v))
    return out


def run_scales(numbers: dict, scales: dict[str, dict] | None = None) -> dict[str, float]:
    """The run's scales L [m], F [N], M [N m], U of a key-number dict (the largest over its stages).

    ``scales`` (:func:`stage_scales`) adds the spans of the stored states (for golden files without
    extents)."""
    def run_max(fields):
        return max((v for s in numbers["stages"].values() for v in _values(s, fields)), default=0.0)

    L = max(run_max(("extent",)), max((s["span"] for s in (scales or {}).values()), default=0.0))
    return {"L": L if L > 0 else DEFAULT_SCALE["span"], "F": run_max(FORCE_SCALE), "M": run_max(MOMENTS),
            "U": run_max(UTILISATION)}


def diff(got: dict, exp: dict, scales: dict[str, dict] | None = None) -> list[str]:
    """Readable list of mismatches between two key-number dicts ([] when equal within the tolerances).

    ``scales``: :func:`stage_scales` of the run behind ``got`` (without it, tol 0 and a span of 1 m).
    ``exp`` is the golden side: the run's scales are taken from it.
    """
    lines = []
    gs, es = got["stages"], exp["stages"]
    run = run_scales(exp, scales)
    unit = {**{f: run["L"] for f in POSITIONS}, **{f: run["F"] for f in FORCES},
            **{f: run["M"] for f in MOMENTS}, **{f: run["U"] for f in UTILISATION}}
    for k in sorted(set(gs) | set(es)):
        if k not in gs or k not in es:
            lines.append(f"{k}: stage {'missing' if k not in gs else 'not in golden'}")
            continue
        g, e = gs[k], es[k]
        rel_floor = floor_factor((scales or {}).get(k, DEFAULT_SCALE)["tol"])
        for f in sorted(set(g) | set(e)):
            gv, ev = g.get(f), e.get(f)
            if f not in g or f not in e:
                lines.append(f"{k}.{f}: {'missing' if f not in g else 'not in golden'}")
            elif f == "iterations":
                band = iteration_band(int(ev))
                if abs(int(gv) - int(ev)) > band:
                    lines.append(f"{k}.{f}: got {gv}, golden {ev} (band +-{band})")
            elif f in EXACT or f not in unit:
                if gv != ev:
                    lines.append(f"{k}.{f}: got {gv}, golden {ev}")
            elif gv is None or ev is None:  # no strength: utilisation undefined on both sides or a change
                if gv is not ev:
                    lines.append(f"{k}.{f}: got {gv}, golden {ev}")
            else:
                atol = rel_floor * unit[f]
                gv_, ev_ = np.atleast_1d(np.asarray(gv, float)), np.atleast_1d(np.asarray(ev, float))
                if gv_.shape != ev_.shape or not np.allclose(gv_, ev_, rtol=REL, atol=atol):
                    lines.append(f"{k}.{f}: got {gv}, golden {ev} (rtol {REL:g}, atol {atol:.3g})")
    return lines


def write(path: str | Path, numbers: dict) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(numbers, indent=1, sort_keys=True) + "\n")


def read(path: str | Path) -> dict:
    """A golden file's numbers; ValueError when it is not JSON (UnicodeDecodeError is one) or not a golden
    file (a JSON object with a "stages" object), so a list or a run's settings are never compared."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except RecursionError:
        raise ValueError("not a golden file: JSON nested too deeply") from None
    if not isinstance(data, dict) or not isinstance(data.get("stages"), dict):
        raise ValueError('not a golden file: expected {"stages": {...}}')
    made_with = data.get("overrides", [])
    if not isinstance(made_with, list) or not all(isinstance(o, str) for o in made_with):
        raise ValueError('not a golden file: "overrides" must be a list of KEY=VALUE texts')
    return data
