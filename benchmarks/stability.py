"""Stability map of the explicit solvers: time step against slenderness.

For ``verlet`` the time step is ``f * stable_dt`` with ``stable_dt`` the
solver's own Gershgorin estimate (``Report.stable_dt`` of a first, one-step
run). For ``dynamic_relaxation`` the time step is fixed by the fictitious
masses ``m = mass_factor dt^2 / 4 sum_j |K_ij|``: the step is ``f = 1 /
sqrt(mass_factor)`` times the stability estimate (``mass_factor`` 1 is the
limit, the default 2 is f = 0.71). Slenderness ``S = E A L^2 / E I`` from 1e2
to 1e8 (thin plywood strips are near the top).

Each cell is marked converged, diverged (the solver said so) or not converged
(step budget used up). A cell whose result is non-finite or absurd but not
reported as diverged would be a silent blow-up; the script counts them
(``silent`` column) and it must stay 0.

Run::

    python benchmarks/stability.py [--quick] [--case pinned|cantilever] [--out results/]

Writes ``stability_<case>.csv`` and ``stability_<case>.png``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from physics import settings_for, solve

from _common import cantilever_case, machine, pinned_elastica_case, write_csv

SLENDERNESS_FULL = [1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8]
FACTORS_FULL = [0.25, 0.5, 0.71, 0.9, 1.0, 1.1, 1.25, 1.5, 2.0, 3.0]
SLENDERNESS_QUICK = [1e2, 1e4, 1e6, 1e8]
FACTORS_QUICK = [0.5, 0.71, 0.9, 1.5, 3.0]
SOLVERS = ["verlet", "dynamic_relaxation"]
CASES = {"pinned": pinned_elastica_case, "cantilever": cantilever_case}
COLUMNS = ["case", "solver", "slenderness", "dt_factor", "mass_factor", "dt", "status", "iterations",
           "residual", "silent", "wall_s", "reason"]


def run_cell(case_name: str, solver: str, segments: int, S: float, f: float, max_iter: int, tol: float) -> dict:
    case = CASES[case_name](segments, slenderness=S)
    args = (case.model, case.supports, case.loads, case.state)
    mass_factor = ""
    if solver == "verlet":
        _, first = solve(*args, settings_for("verlet", max_iter=1), method="verlet")
        dt = f * first.stable_dt
        s = settings_for("verlet", dt=dt, tol=tol, max_iter=max_iter)
    else:
        mass_factor = 1.0 / f**2
        dt = 1.0
        s = settings_for("dynamic_relaxation", mass_factor=mass_factor, tol=tol, max_iter=max_iter)
    t0 = time.perf_counter()
    state, rep = solve(*args, s, method=solver)
    wall = time.perf_counter() - t0
    status = "converged" if rep.converged else "diverged" if rep.diverged else "not converged"
    x = state.position
    span = 2.0  # the rods are 1 long: anything beyond this is a blow-up
    silent = int(not rep.diverged and (not np.all(np.isfinite(x)) or np.abs(x).max() > span))
    return dict(case=case_name, solver=solver, slenderness=S, dt_factor=f, mass_factor=mass_factor, dt=dt,
                status=status, iterations=rep.iterations, residual=rep.residual, silent=silent, wall_s=wall,
                reason=rep.reason)


def plot(rows: list[dict], path: Path, title: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    style = {"converged": ("o", "tab:green"), "diverged": ("X", "tab:red"), "not converged": ("s", "tab:orange")}
    fig, axes = plt.subplots(1, len(SOLVERS), figsize=(6 * len(SOLVERS), 4.4), squeeze=False)
    for ax, solver in zip(axes[0], SOLVERS):
        rs = [r for r in rows if r["solver"] == solver]
        for status, (marker, colour) in style.items():
            sel = [r for r in rs if r["status"] == status]
            ax.scatter([r["dt_factor"] for r in sel], [r["slenderness"] for r in sel], marker=marker, c=colour,
                       s=60, label=status)
        default = 0.9 if solver == "verlet" else 1 / np.sqrt(2.0)
        ax.axvline(default, color="0.4", ls=":", lw=1)
        ax.axvline(1.0, color="k", ls="--", lw=0.8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("time step / stability estimate" + (" (= 1/sqrt(mass_factor))"
                                                          if solver == "dynamic_relaxation" else ""))
        ax.set_ylabel("slenderness E A L^2 / E I")
        ax.set_title(f"{solver} (dotted: default, dashed: estimate)", fontsize=9)
        ax.legend(fontsize=8, loc="upper left")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results")
    ap.add_argument("--quick", action="store_true", help="4 x 5 map, 3000 steps per cell (about half a minute)")
    ap.add_argument("--case", default="pinned", choices=sorted(CASES))
    ap.add_argument("--segments", type=int, default=10)
    ap.add_argument("--max-iter", type=int, default=None, help="step budget per cell (default 20000, quick 3000)")
    ap.add_argument("--tol", type=float, default=1e-6)
    args = ap.parse_args(argv)
    S_list = SLENDERNESS_QUICK if args.quick else SLENDERNESS_FULL
    f_list = FACTORS_QUICK if args.quick else FACTORS_FULL
    max_iter = args.max_iter or (3000 if args.quick else 20000)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(f"# stability map ({'quick' if args.quick else 'full'}), case {args.case}, {args.segments} segments, "
          f"{max_iter} steps per cell, tol {args.tol:g}; {machine()}")
    t0 = time.perf_counter()
    rows = []
    for solver in SOLVERS:
        for S in S_list:
            for f in f_list:
                rows.append(run_cell(args.case, solver, args.segments, S, f, max_iter, args.tol))
    stem = f"stability_{args.case}"
    write_csv(out / f"{stem}.csv", rows, COLUMNS)
    plot(rows, out / f"{stem}.png", f"explicit solvers, {args.case}, {args.segments} segments, "
         f"{max_iter} steps; {machine()}")
    code = {"converged": "C", "diverged": "D", "not converged": "."}
    for solver in SOLVERS:
        print(f"\n{solver}: C converged, D diverged, . not converged (columns: time step / estimate)")
        print("S \\ f    " + " ".join(f"{f:5.2f}" for f in f_list))
        for S in S_list:
            cells = [next(r for r in rows if r["solver"] == solver and r["slenderness"] == S and r["dt_factor"] == f)
                     for f in f_list]
            print(f"{S:8.0e} " + " ".join(f"{code[c['status']]:>5s}" for c in cells))
    silent = sum(r["silent"] for r in rows)
    unreported = [r for r in rows if r["status"] == "diverged" and "stability" not in r["reason"]]
    print(f"\n# silent blow-ups (not reported as diverged): {silent}")
    print(f"# diverged cells whose reason does not name the stability estimate: {len(unreported)}")
    for r in unreported[:5]:
        print(f"#   {r['solver']} S={r['slenderness']:g} f={r['dt_factor']}: {r['reason'][:140]}")
    print(f"# wrote {out / (stem + '.csv')} and {out / (stem + '.png')} ({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
