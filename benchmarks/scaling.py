"""Scaling with problem size: a gridshell lattice from 1e2 to 1e6 nodes.

The lattice is a flat square grid, side 10 m, of crossing timber laths
(50 x 20 mm, E = 10 GPa, 500 kg/m3): one rod per grid line, built with
``ModelBuilder.add_rod_on_nodes`` over nodes made with ``add_nodes``, so
crossing rods share a node (a pin joint). Refining the grid keeps the
structure and shrinks the segments. The stage solved to convergence: the
boundary nodes are pinned and self-weight acts (the grid sags and carries its
weight partly as a net in tension, partly in bending).

Measured for each size (medians of repeats in this process):

- one force evaluation ``System(model, supports, loads).forces(x)``;
- a memory-bandwidth bound: a numpy copy of as many bytes as the force
  evaluation must at least touch (positions, forces, element node indices and
  per-element parameters); the ratio of the two is reported;
- one Newton step: Hessian assembly, sparse factorisation and a solve with
  the linear solver Newton's "auto" picks at that size (SuperLU or QDLDL up to
  2e4 unknowns, above PARDISO when installed, else CHOLMOD, else QDLDL or
  SuperLU by the factor's fill: ``physics.linalg``),
  called the way Newton calls it (``factor_pd``; the symbolic analysis of
  PARDISO or CHOLMOD, done once per pattern, is its own row);
- time and iterations to convergence of each solver (the explicit ones only
  at small sizes, with a step budget); for Newton also where that time went
  (Hessian assemblies, of which the pattern's one build (the cache of
  patterns is emptied before each stage, as in a fresh run),
  factorisations, solves, the rest).

Every CSV row records the linear solver, the BLAS it runs on and the BLAS
thread count (``_common.run_metadata``).

Fitted exponents (t ~ n^p, least squares over the sizes >= 1e3 nodes) are
printed and stored.

Run::

    python benchmarks/scaling.py                     # up to 1e5 nodes, several minutes on 2 cores
    python benchmarks/scaling.py --quick             # up to 1e4 nodes, under a minute
    python benchmarks/scaling.py --max-nodes 1000000 # 1e6 nodes (long; needs several GB)

Writes ``scaling.csv`` (one row per size and measured quantity) and
``scaling.png`` into ``--out``. The stage to convergence is solved
``--converge-repeats`` times (default 3, each with a fresh pattern and
symbolic analysis, as a fresh run has) and the median reported, with the
range in its detail; ``--linear-solver cholmod`` measures CHOLMOD where
PARDISO is installed.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from physics import Loads, Material, ModelBuilder, Section, Supports, linalg, settings_for, solve
from physics.solvers import newton as _newton
from physics.solvers.common import prepare
from physics import system as _system
from physics.system import System

from _common import fit_exponent, machine, median_time, print_table, run_metadata, write_csv

SIDE = 10.0  # [m]
LATH = Section.rectangle(0.05, 0.02)
TIMBER = Material(E=10e9, density=500.0)
GRID = [10, 32, 100, 316, 1000]  # nodes per side: 1e2 .. 1e6 nodes
COLUMNS = ["nodes", "quantity", "solver", "wall_s", "iterations", "converged", "repeats", "per_node_ns", "detail",
           "linear_solver", "blas", "threads"]


def gridshell(k: int):
    """k x k nodes, 2k rods; returns (model, supports, loads, build seconds)."""
    t0 = time.perf_counter()
    s = np.linspace(0.0, SIDE, k)
    X, Y = np.meshgrid(s, s, indexing="ij")
    b = ModelBuilder()
    ids = b.add_nodes(np.column_stack([X.ravel(), Y.ravel(), np.zeros(k * k)])).reshape(k, k)
    for i in range(k):
        b.add_rod_on_nodes(ids[i, :], TIMBER, LATH, rest="straight", name=f"x{i}")
        b.add_rod_on_nodes(ids[:, i], TIMBER, LATH, rest="straight", name=f"y{i}")
    m = b.finalize()
    edge = np.zeros((k, k), bool)
    edge[[0, -1], :] = True
    edge[:, [0, -1]] = True
    supports = Supports.free(m).pin(ids[edge])
    loads = Loads.none(m).with_gravity()
    return m, supports, loads, time.perf_counter() - t0


def touched_bytes(system: System, x: np.ndarray) -> int:
    """Bytes a force evaluation must at least read or write: x, f, element indices and parameters."""
    total = 2 * x.nbytes + system.f_ext.nbytes
    for t in system.terms:
        if not hasattr(t, "operator"):  # the node terms evaluated in operator form only
            continue
        total += t.nodes.nbytes
        for name in ("rest_length", "k", "coeff", "c"):
            a = getattr(t, name, None)
            if isinstance(a, np.ndarray):
                total += a.nbytes
        if getattr(t, "curved", False):
            total += t.r.nbytes
        if getattr(t, "offset", None) is not None:
            total += t.offset.nbytes
    return int(total)


LINEAR_SOLVER = "auto"
"""Newton's linear solver in every measurement (``--linear-solver``)."""


def factor(A):
    """The factorisation Newton uses for A (``linalg.factor_pd`` with ``LINEAR_SOLVER``)."""
    return linalg.factor_pd(A, LINEAR_SOLVER)


class _Breakdown:
    """Wall time Newton spends in Hessian assembly, factorisations and solves during one ``solve``."""

    def __init__(self):
        self.t = {"hessian": 0.0, "factorisation": 0.0, "solve": 0.0}
        self.n = {"hessian": 0, "factorisation": 0, "solve": 0}
        self.pattern_t = 0.0  # within "hessian": pattern look-ups, including the one symbolic assembly

    def _add(self, key, t0):
        self.t[key] += time.perf_counter() - t0
        self.n[key] += 1

    def __enter__(self):
        self._factor, self._hessian, self._pattern = _newton.factor_pd, System.hessian, System.pattern
        factor_pd, hessian, pattern = self._factor, self._hessian, self._pattern

        def timed_solve(fn):
            def run(b):
                t0 = time.perf_counter()
                try:
                    return fn(b)
                finally:
                    self._add("solve", t0)
            return run

        def timed_factor(A, backend="auto"):
            t0 = time.perf_counter()
            try:
                out = factor_pd(A, backend)
            finally:
                self._add("factorisation", t0)
            return None if out is None else timed_solve(out)

        def timed_hessian(system, *a, **k):
            t0 = time.perf_counter()
            try:
                return hessian(system, *a, **k)
            finally:
                self._add("hessian", t0)

        def timed_pattern(system, *a, **k):
            t0 = time.perf_counter()
            try:
                return pattern(system, *a, **k)
            finally:
                self.pattern_t += time.perf_counter() - t0

        _newton.factor_pd, System.hessian, System.pattern = timed_factor, timed_hessian, timed_pattern
        return self

    def __exit__(self, *exc):
        _newton.factor_pd, System.hessian, System.pattern = self._factor, self._hessian, self._pattern
        return False


def _converge_rows(m, supports, loads, n: int, explicit: bool, explicit_steps: int, converge_repeats: int,
                   solver: str) -> list[dict]:
    """Rows of the solves to convergence at one size (Newton, the median of ``converge_repeats`` fresh stages
    with where its time went; the explicit solvers once, with a step budget)."""
    rows = []
    methods = ["newton"] + (["dynamic_relaxation", "verlet"] if explicit else [])
    for method in methods:
        s = (settings_for(method, linear_solver=LINEAR_SOLVER) if method == "newton"
             else settings_for(method, max_iter=explicit_steps))
        runs = []
        for _ in range(converge_repeats if method == "newton" else 1):
            linalg._SYMBOLIC.clear()
            linalg._PARDISO.clear()
            _system._PATTERN_CACHE.pop(m, None)  # the stage builds its pattern and analysis, as a run does
            with _Breakdown() as bd:
                t0 = time.perf_counter()
                state, rep = solve(m, supports, loads, None, s, method=method)
                wall = time.perf_counter() - t0
            runs.append((wall, bd, state, rep))
        runs.sort(key=lambda r: r[0])
        wall, bd, state, rep = runs[len(runs) // 2]  # the median run (its own breakdown)
        spread = f"; {len(runs)} runs {runs[0][0]:.3g}-{runs[-1][0]:.3g} s, median" if len(runs) > 1 else ""
        sag = float(-state.position[:, 2].min())
        rows.append(dict(nodes=n, quantity="converge", solver=method, wall_s=wall, iterations=rep.iterations,
                         converged=rep.converged, repeats=len(runs), per_node_ns=1e9 * wall / n,
                         detail=f"sag {sag:.4g} m; {rep.reason.split(';')[0][:110]}{spread}"))
        if method == "newton":
            for key, what in [("hessian", "Hessian assemblies"),
                              ("factorisation", f"factorisations ({solver}, symbolic analysis included)"),
                              ("solve", "solves")]:
                rows.append(dict(nodes=n, quantity=f"converge_{key}", solver=method, wall_s=bd.t[key],
                                 iterations=bd.n[key], repeats=1, per_node_ns=1e9 * bd.t[key] / n,
                                 detail=f"{bd.n[key]} {what} in the median stage"))
            rows.append(dict(nodes=n, quantity="converge_pattern", solver=method, wall_s=bd.pattern_t, repeats=1,
                             per_node_ns=1e9 * bd.pattern_t / n,
                             detail="of the assemblies: pattern look-ups and its one build "
                                    "(once per model and support set)"))
            rest = wall - sum(bd.t.values())
            rows.append(dict(nodes=n, quantity="converge_rest", solver=method, wall_s=rest, repeats=1,
                             per_node_ns=1e9 * rest / n, detail="forces, line search, bookkeeping"))
    return rows


def measure_size(k: int, explicit: bool, explicit_steps: int, converge: bool, repeats: int,
                 converge_repeats: int = 3) -> list[dict]:
    m, supports, loads, t_build = gridshell(k)
    n = m.node_count
    rows = [dict(nodes=n, quantity="build", solver="", wall_s=t_build, repeats=1,
                 detail=f"{m.bar_count} bars, {m.hinge_count} hinges, {m.rod_count} rods")]
    t0 = time.perf_counter()
    system = System(m, supports, loads)
    rows.append(dict(nodes=n, quantity="system_init", solver="", wall_s=time.perf_counter() - t0, repeats=1))
    rng = np.random.default_rng(0)
    x = m.node_position0 + 1e-3 * rng.standard_normal((n, 3))  # a generic, not-flat state
    reps = max(3, min(200, int(2e6 / n)))
    t_f, _, c = median_time(lambda: system.forces(x), reps)
    rows.append(dict(nodes=n, quantity="forces", solver="", wall_s=t_f, repeats=c, per_node_ns=1e9 * t_f / n))
    B = touched_bytes(system, x)
    src, dst = np.ones(B // 8), np.empty(B // 8)
    t_c, _, c = median_time(lambda: np.copyto(dst, src), reps)
    rows.append(dict(nodes=n, quantity="copy_bound", solver="", wall_s=t_c, repeats=c, per_node_ns=1e9 * t_c / n,
                     detail=f"{B / 1e6:.2f} MB copied ({B / n:.0f} B/node); forces / copy = {t_f / t_c:.1f}"))
    del src, dst

    prob = prepare(m, supports, loads, x, settings_for("newton"))
    system = prob.system
    nrep = max(1, min(repeats, int(2e5 / n)))
    _system._PATTERN_CACHE.pop(m, None)
    t0 = time.perf_counter()
    pat = system.pattern(prob.dof_index)  # the pattern, computed once per model and support set
    t_p = time.perf_counter() - t0
    rows.append(dict(nodes=n, quantity="hessian_pattern", solver="newton", wall_s=t_p, repeats=1,
                     per_node_ns=1e9 * t_p / n, detail=f"{pat.size} dofs, {pat.nnz} nonzeros, "
                     f"{sum(s.size for s in pat.slots)} element entries (System.pattern, once per model and supports)"))
    system.hessian(x, prob.dof_index)  # first assembly (constant terms summed once per pattern); not timed
    t_h, H, c = median_time(lambda: system.hessian(x, prob.dof_index), nrep)
    rows.append(dict(nodes=n, quantity="hessian_assembly", solver="newton", wall_s=t_h, repeats=c,
                     per_node_ns=1e9 * t_h / n, detail=f"{H.shape[0]} dofs, {H.nnz} nonzeros"))
    meta = run_metadata(H.shape[0], LINEAR_SOLVER)
    solver = meta["linear_solver"]
    _, mu, _ = _newton._shifted_factor(H, 0.0, LINEAR_SOLVER)  # Newton's shift making H positive definite (untimed)
    if mu:
        D = np.abs(H.diagonal())
        D[D == 0] = D.max()
        H = (H + sp.diags(mu * D)).tocsr()
    linalg._SYMBOLIC.clear()
    linalg._PARDISO.clear()
    t0 = time.perf_counter()
    lu = factor(H)  # CHOLMOD / PARDISO: symbolic analysis (once per pattern) + numeric factorisation
    t_first = time.perf_counter() - t0
    t_lu, lu, c = median_time(lambda: factor(H), nrep)
    if solver in ("cholmod", "pardiso"):
        rows.append(dict(nodes=n, quantity="symbolic_analysis", solver="newton", wall_s=max(t_first - t_lu, 0.0),
                         repeats=1, per_node_ns=1e9 * max(t_first - t_lu, 0.0) / n,
                         detail=f"{solver}: ordering (METIS) and symbolic factorisation, once per Hessian pattern"))
    rows.append(dict(nodes=n, quantity="factorisation", solver="newton", wall_s=t_lu, repeats=c,
                     per_node_ns=1e9 * t_lu / n, detail=f"{solver} (linalg.factor_pd, {LINEAR_SOLVER}); shift {mu:.3g}"))
    r = system.forces(x)[0].reshape(-1)[prob.free_flat]
    t_s, _, c = median_time(lambda: lu(r), nrep)
    rows.append(dict(nodes=n, quantity="triangular_solve", solver="newton", wall_s=t_s, repeats=c,
                     per_node_ns=1e9 * t_s / n, detail=solver))
    rows.append(dict(nodes=n, quantity="newton_step", solver="newton", wall_s=t_h + t_lu + t_s, repeats=nrep,
                     per_node_ns=1e9 * (t_h + t_lu + t_s) / n,
                     detail=f"assembly + factorisation + solve ({solver})"))
    del lu

    if converge:
        rows += _converge_rows(m, supports, loads, n, explicit, explicit_steps, converge_repeats, solver)
    for r in rows:
        for key, value in meta.items():
            r.setdefault(key, value)
    return rows


def plot(rows: list[dict], exps: dict, path: Path, title: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.6))
    for q, style in [("forces", "o-"), ("copy_bound", "s--"), ("hessian_assembly", "^-"), ("factorisation", "v-"),
                     ("triangular_solve", "d-"), ("newton_step", "D-")]:
        rs = [r for r in rows if r["quantity"] == q]
        if rs:
            used = sorted({r.get("linear_solver", "") for r in rs} - {""})
            label = q + (f" [{'/'.join(used)}]" if q in ("factorisation", "triangular_solve", "newton_step") else "")
            solver = rs[0]["solver"]
            ax1.plot([r["nodes"] for r in rs], [r["wall_s"] for r in rs], style,
                     label=f"{label} (p={exps.get((q, solver), float('nan')):.2f})")
    ax1.set_title("per evaluation (median)", fontsize=9)
    for solver, colour in [("newton", "C0"), ("dynamic_relaxation", "C1"), ("verlet", "C2")]:
        rs = [r for r in rows if r["quantity"] == "converge" and r["solver"] == solver]
        if not rs:
            continue
        n = np.array([r["nodes"] for r in rs])
        t = np.array([r["wall_s"] for r in rs])
        ok = np.array([bool(r["converged"]) for r in rs])
        ax2.plot(n, t, "-", color=colour, label=f"{solver} (p={exps.get(('converge', solver), float('nan')):.2f})")
        ax2.plot(n[ok], t[ok], "o", color=colour)
        ax2.plot(n[~ok], t[~ok], "o", mfc="none", color=colour)
    ax2.set_title("stage to convergence: pinned edges + self-weight (open = not converged)", fontsize=9)
    for ax in (ax1, ax2):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("nodes")
        ax.set_ylabel("wall time [s]")
        ax.legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results")
    ap.add_argument("--quick", action="store_true", help="up to 1e4 nodes, explicit solvers at 1e2 only")
    ap.add_argument("--max-nodes", type=float, default=None, help="largest lattice (default 1e5, quick 1e4)")
    ap.add_argument("--explicit-max-nodes", type=float, default=None, help="default 1e3, quick 1e2")
    ap.add_argument("--explicit-steps", type=int, default=None, help="step budget (default 20000, quick 5000)")
    ap.add_argument("--no-converge", action="store_true", help="only per-evaluation timings")
    ap.add_argument("--converge-repeats", type=int, default=3,
                    help="Newton stages to convergence per size (the median is reported; default 3)")
    ap.add_argument("--linear-solver", default="auto", choices=list(linalg.BACKENDS),
                    help="Newton's linear solver (default auto: PARDISO, else CHOLMOD above 2e4 unknowns)")
    args = ap.parse_args(argv)
    global LINEAR_SOLVER
    LINEAR_SOLVER = args.linear_solver
    max_nodes = args.max_nodes or (1e4 if args.quick else 1e5)
    explicit_max = args.explicit_max_nodes or (1e2 if args.quick else 1.1e3)
    steps = args.explicit_steps or (5000 if args.quick else 20000)
    repeats = 3 if args.quick else 5
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(f"# scaling ({'quick' if args.quick else 'full'}) up to {max_nodes:.0e} nodes; explicit solvers up to "
          f"{explicit_max:.0e} nodes, {steps} steps; {machine()}")
    t_all = time.perf_counter()
    solve(*gridshell(6)[:3], None, settings_for("newton"))  # warm-up: imports and caches
    rows = []
    for k in GRID:
        if k * k > max_nodes * 1.001:
            break
        new = measure_size(k, k * k <= explicit_max, steps, not args.no_converge, repeats, args.converge_repeats)
        rows += new
        f = next(r for r in new if r["quantity"] == "forces")
        c = next(r for r in new if r["quantity"] == "copy_bound")
        st = next(r for r in new if r["quantity"] == "newton_step")
        conv = [r for r in new if r["quantity"] == "converge"]
        print(f"  n={k * k:8d}  forces {1e3 * f['wall_s']:9.3f} ms ({f['per_node_ns']:.0f} ns/node, "
              f"{f['wall_s'] / c['wall_s']:.1f}x copy)  newton step {st['wall_s']:.3g} s ({st['linear_solver']}, "
              f"{st['blas']}, {st['threads']} threads)  "
              + "  ".join(f"{r['solver']} {r['wall_s']:.3g} s/{r['iterations']} it"
                          f"{'' if r['converged'] else ' (NOT CONVERGED)'}" for r in conv), flush=True)
    # exponents over the sizes >= 1e3 (smaller ones are dominated by per-call overhead)
    exps = {}
    keys = sorted({(r["quantity"], r["solver"]) for r in rows})
    for q, s in keys:
        rs = [r for r in rows if r["quantity"] == q and r["solver"] == s and r["nodes"] >= 1000
              and (q != "converge" or r.get("converged"))]
        exps[(q, s)] = fit_exponent([r["nodes"] for r in rs], [r["wall_s"] for r in rs])
    for r in rows:
        p = exps.get((r["quantity"], r["solver"]), float("nan"))
        r["detail"] = (r.get("detail", "") + (f"; fitted exponent {p:.2f}" if math.isfinite(p) else "")).strip("; ")
    write_csv(out / "scaling.csv", rows, COLUMNS)
    plot(rows, exps, out / "scaling.png", f"gridshell scaling, {machine()}")
    print()
    print_table(rows, ["nodes", "quantity", "solver", "wall_s", "iterations", "converged", "per_node_ns",
                       "linear_solver", "blas", "threads", "detail"])
    print("\n# fitted exponents t ~ n^p (sizes >= 1e3 nodes):")
    for (q, s), p in exps.items():
        if math.isfinite(p):
            print(f"#   {q:18s} {s:18s} p = {p:.2f}")
    print(f"# wrote {out / 'scaling.csv'} and {out / 'scaling.png'} ({time.perf_counter() - t_all:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
