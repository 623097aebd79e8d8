"""The pavilion's speed against its accuracy: wall time against the error of its key figures over resolution.

``run-scenario pavilion.yaml`` at 4, 8, 12, 16 and 32 segments per strip part (5 parts a strip: 20, 40,
60, 80 and 160 segments per strip; 12 per part, 60 per strip, is the bundled resolution), each run a fresh
process (``--set geometry.rods.<i>.segments=<n>`` for every one of the 10 rod entries: the file's merge
key ``<<: *strip`` copies ``segments`` into each entry, so each is set; the node count of every rod in the
HDF5 file confirms it). The wall time is the process's (imports, loading, build, every stage, output), the
median of ``--repeat`` runs (3 by default; ``--repeat-finest``, 1 by default, for the finest resolution).

The key figures, from each run's HDF5 file:

- height under self-weight [m]: the highest node of the ``self-weight`` stage
- max utilisation of the ``couple`` (bolted), ``self-weight`` and ``service-load`` (lamp) stages (splices
  included: the stage attribute ``max_utilisation``)
- the lamp's deflection [m]: how far the ``service-load`` stage moves the crown (``e3_0@0.5``) from its
  self-weight position
- the buckling factors of ``self-weight`` and ``service-load`` (the lowest linear buckling factor of each
  stage's loads about its start)
- the ``damp`` stage's crown sag [m]: the crowns (mid-nodes of the e3 and o3 parts) lower than under
  self-weight, mean over the 80 crowns; and the largest sag of any node

Error of each figure, both reported: relative to the finest run (160 segments per strip), and relative to
a Richardson estimate from the two finest runs (80 and 160) with the order observed from the three finest
(40, 80, 160): p = log2(|f40 - f80| / |f80 - f160|), f* = f160 + (f160 - f80) / (2^p - 1). Where the two
differences change sign, or shrink by less than 2^(1/2) (p < 1/2), the figure is not in its asymptotic
range and has no Richardson estimate (left empty). The chart plots the error against the Richardson
estimate (solid lines, every level including 160), and for a figure without one the error against the
160-segment run (dashed). For a figure that converges at first order the error against 160 is about
half the error against the estimate.

Contact: the bundled ring cannot run with contact on. Its strips overlap by construction at the inner feet
(160 mm wide, 118 mm apart centre to centre, a bolt joining two centrelines), and a run refuses contact
between bodies that overlap; so there is no contact curve for this ring. ``benchmarks/pavilion_solid.py``
runs a two-layer variant with contact on, but it is another structure (its own figures, its coupled ring
over its strength at 60 segments per strip) and no quick one: at 20 segments per strip it took 208 s
(260 iterations to pull the ring together, 2026-12-16, shared machine, load 4-5) where this ring takes
6 to 18 s (the busier the machine, the longer); its times are left out of this chart.

The machine should be quiet; the load average before and after is printed, with each run's CPU time
(less sensitive to a busy machine than its wall time).

    python benchmarks/pavilion_resolution.py [--segments 4 8 12 16 32] [--repeat 3] [--repeat-finest 1]
        [--out results/pavilion_resolution.csv] [--png docs/img/bench/pavilion_resolution.png]
    python benchmarks/pavilion_resolution.py --from-csv      # errors, tables and chart again from the CSV
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

RODS = 10
"""Rod entries of scenarios/pavilion.yaml (e1..e5, o1..o5), each 40 strips of 5 parts."""
STRIPS, PARTS = 80, 5
FIGURES = {  # key: (label, unit scale, unit)
    "height": ("height under self-weight", 1.0, "m"),
    "util_couple": ("max utilisation, bolted", 1.0, ""),
    "util_self_weight": ("max utilisation, self-weight", 1.0, ""),
    "util_service": ("max utilisation, with the lamp", 1.0, ""),
    "lamp_deflection": ("lamp deflection of the crown", 1e3, "mm"),
    "buckling_self_weight": ("buckling factor, self-weight", 1.0, ""),
    "buckling_service": ("buckling factor, with the lamp", 1.0, ""),
    "damp_sag_mean": ("crown sag after damp, mean", 1e3, "mm"),
    "damp_sag_max": ("sag after damp, max", 1e3, "mm"),
}
MIN_ORDER = 0.5
"""Below this observed order a figure is taken as not in its asymptotic range (no Richardson estimate)."""
COLUMNS = ["segments_per_part", "segments_per_strip", "nodes", "runs", "wall_s", "wall_min_s", "wall_max_s",
           "cpu_s", "iterations", "figure", "value", "rel_err_finest", "order", "richardson",
           "rel_err_richardson"]


def overrides(segments: int) -> list[str]:
    return [f"geometry.rods.{k}.segments={segments}" for k in range(RODS)]


def fresh_run(segments: int, out: Path) -> dict:
    """One ``run-scenario pavilion.yaml`` process at ``segments`` per part: its wall and CPU time."""
    cmd = [sys.executable, "-m", "sequencer.cli", "pavilion.yaml", "-o", str(out), "--quiet"]
    for o in overrides(segments):
        cmd += ["--set", o]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"pavilion.yaml at {segments} segments per part failed (exit {proc.returncode}):\n"
                         f"{proc.stdout[-2000:]}{proc.stderr[-2000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall_s": wall, "cpu_s": cpu}


def key_figures(h5: Path, segments: int) -> dict:
    """The key figures of one run (module docstring), its node count and its Newton iterations; checks that
    every one of the 400 parts has ``segments`` segments (the override reached every rod entry)."""
    from sequencer import store

    _, infos = store.read_run(h5)
    model = store.read_model(h5)
    names = [n.decode() if isinstance(n, bytes) else str(n) for n in model["rod_names"]]
    rods = {n: r[r >= 0] for n, r in zip(names, model["rod_nodes"])}
    counts = {len(r) for r in rods.values()}
    if len(rods) != STRIPS * PARTS or counts != {segments + 1}:
        raise SystemExit(f"{h5}: {len(rods)} parts of {sorted(counts)} nodes; expected {STRIPS * PARTS} of "
                         f"{segments + 1} (the segments override did not reach every rod entry)")
    st = {i.attrs["name"]: i for i in infos}
    x = {name: store.read_stage(h5, st[name].key)["final/positions"] for name in ("self-weight", "service-load",
                                                                                   "damp")}
    lamp = rods["e3_0"][segments // 2]  # crown: e3_0@0.5 (segments per part is even)
    crowns = np.array([r[len(r) // 2] for n, r in rods.items() if n.startswith(("e3_", "o3_"))])
    z0, z1 = x["self-weight"][:, 2], x["damp"][:, 2]
    fig = {
        "height": float(x["self-weight"][:, 2].max()),
        "util_couple": float(st["couple"].attrs["max_utilisation"]),
        "util_self_weight": float(st["self-weight"].attrs["max_utilisation"]),
        "util_service": float(st["service-load"].attrs["max_utilisation"]),
        "lamp_deflection": float(np.linalg.norm(x["service-load"][lamp] - x["self-weight"][lamp])),
        "buckling_self_weight": float(np.min(st["self-weight"].attrs["buckling_factors"])),
        "buckling_service": float(np.min(st["service-load"].attrs["buckling_factors"])),
        "damp_sag_mean": float(np.mean(z0[crowns] - z1[crowns])),
        "damp_sag_max": float(np.max(z0 - z1)),
    }
    nodes = int(model["node_positions0"].shape[0])
    return {"figures": fig, "nodes": nodes, "iterations": int(sum(int(i.attrs["iterations"]) for i in infos))}


def unknowns(nodes: int) -> int:
    """Newton's unknowns: 3 per node and a twist per segment, less the 160 pinned feet (19,920 at 60 per
    strip); what the automatic choice of linear solver goes by."""
    return 3 * nodes + (nodes - STRIPS * PARTS) - 3 * 2 * STRIPS


def richardson(f_coarse: float, f_mid: float, f_fine: float) -> tuple[float, float]:
    """(observed order p, Richardson estimate from f_mid and f_fine) for the segment length halved each step.

    The estimate is NaN where the figure is not in its asymptotic range: the two differences change sign,
    or shrink by less than 2^(1/2) (an observed order below 1/2, which would extrapolate far beyond the
    data); p is then still the observed one where defined.
    """
    d1, d2 = f_coarse - f_mid, f_mid - f_fine
    if d2 == 0.0:
        return float("inf"), f_fine
    if d1 * d2 <= 0.0:
        return float("nan"), float("nan")
    p = math.log2(abs(d1) / abs(d2))
    if p < MIN_ORDER:
        return p, float("nan")
    return p, f_fine + (f_fine - f_mid) / (2.0 ** p - 1.0)


def level_rows(levels: list[dict]) -> list[dict]:
    """CSV rows without the errors: per level and figure its value, the level's times and counts."""
    return [{**lv["meta"], "segments_per_part": lv["segments"], "segments_per_strip": PARTS * lv["segments"],
             "nodes": lv["nodes"], "runs": len(lv["walls"]), "wall_s": statistics.median(lv["walls"]),
             "wall_min_s": min(lv["walls"]), "wall_max_s": max(lv["walls"]), "cpu_s": statistics.median(lv["cpus"]),
             "iterations": lv["iterations"], "figure": k, "value": lv["figures"][k]}
            for lv in levels for k in FIGURES]


def add_errors(rows: list[dict]) -> list[dict]:
    """Each row's error against the finest level and, where the levels of a half and a quarter of its
    segments are there too, against the Richardson estimate of the two finest (the order from all three)."""
    value = {(r["segments_per_part"], r["figure"]): r["value"] for r in rows}
    n = max(r["segments_per_part"] for r in rows)
    for r in rows:
        k, fine = r["figure"], value[(n, r["figure"])]
        if (n // 2, k) in value and (n // 4, k) in value and n % 4 == 0:
            p, fr = richardson(value[(n // 4, k)], value[(n // 2, k)], fine)
        else:
            p, fr = float("nan"), float("nan")
        r.update({"rel_err_finest": abs(r["value"] - fine) / abs(fine), "order": p, "richardson": fr,
                  "rel_err_richardson": abs(r["value"] - fr) / abs(fr) if math.isfinite(fr) else float("nan")})
    return rows


def report(rows: list[dict]) -> None:
    """The figures and their errors, one line per level."""
    from benchmarks._common import print_table

    levels = sorted({r["segments_per_part"] for r in rows})
    at = {(r["segments_per_part"], r["figure"]): r for r in rows}
    table = []
    for n in levels:
        first = at[(n, next(iter(FIGURES)))]
        r = {"per strip": PARTS * n, "nodes": first["nodes"], "solver": first.get("linear_solver", ""),
             "wall s": first["wall_s"], "CPU s": first["cpu_s"], "its": first["iterations"]}
        r.update({k: f"{at[(n, k)]['value'] * scale:.5g}" for k, (_, scale, _) in FIGURES.items()})
        table.append(r)
    print_table(table, ["per strip", "nodes", "solver", "wall s", "CPU s", "its", *FIGURES])
    print(f"\nrelative error against {PARTS * levels[-1]} per strip / against the Richardson estimate "
          f"(from {PARTS * levels[-1] // 2} and {PARTS * levels[-1]}, the order observed with "
          f"{PARTS * levels[-1] // 4}; '-': not in the asymptotic range)")
    fmt = lambda v: f"{v:.2g}" if math.isfinite(v) else "-"  # noqa: E731
    table = [{"per strip": PARTS * n, **{k: f"{fmt(at[(n, k)]['rel_err_finest'])} / "
                                         f"{fmt(at[(n, k)]['rel_err_richardson'])}" for k in FIGURES}}
             for n in levels]
    table.append({"per strip": "order", **{k: f"{at[(levels[-1], k)]['order']:.2f}" for k in FIGURES}})
    table.append({"per strip": "estimate", **{k: f"{at[(levels[-1], k)]['richardson'] * scale:.5g}"
                                              for k, (_, scale, _) in FIGURES.items()}})
    print_table(table, ["per strip", *FIGURES])


def write(path: Path, rows: list[dict]) -> None:
    """The CSV; values and estimates at full precision (the errors are recomputed from them)."""
    from benchmarks._common import write_csv

    full = [{**r, **{k: repr(float(r[k])) if math.isfinite(r[k]) else "" for k in ("value", "richardson")},
             **{k: ("" if not math.isfinite(r[k]) else r[k]) for k in ("order", "rel_err_richardson")}}
            for r in rows]
    write_csv(path, full, COLUMNS)


def read_csv(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        for k in ("segments_per_part", "segments_per_strip", "nodes", "runs", "iterations"):
            r[k] = int(float(r[k]))
        for k in ("wall_s", "wall_min_s", "wall_max_s", "cpu_s", "value", "rel_err_finest", "order",
                  "richardson", "rel_err_richardson"):
            r[k] = float(r[k]) if r[k] not in ("", None) else float("nan")
    return rows


def plot(rows: list[dict], png: Path, note: str = "") -> None:
    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    levels = sorted({r["segments_per_strip"] for r in rows})
    finest = levels[-1]
    wall = {r["segments_per_strip"]: r["wall_s"] for r in rows}
    fig, ax = plt.subplots(figsize=(10.5, 5.6))
    markers = "osD^v<>ph"
    for (k, (label, _, _)), m in zip(FIGURES.items(), markers):
        mine = [r for r in rows if r["figure"] == k]
        if all(math.isfinite(r["rel_err_richardson"]) for r in mine):  # against the Richardson estimate
            pts, ls = sorted((r["wall_s"], r["rel_err_richardson"]) for r in mine), "-"
        else:  # not in the asymptotic range: against the finest run
            pts = sorted((r["wall_s"], r["rel_err_finest"]) for r in mine if r["segments_per_strip"] != finest)
            ls, label = "--", f"{label} (against {finest})"
        pts = [(t, e) for t, e in pts if e > 0]
        if pts:
            ax.plot(*zip(*pts), marker=m, ms=5, lw=1.2, ls=ls, label=label)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}"))
    ax.xaxis.set_minor_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}" if f"{v:g}"[0] in "1235"
                                                                 else ""))
    lo, hi = ax.get_ylim()
    for n in levels:
        ax.axvline(wall[n], color="0.75", lw=0.8, ls=":" if n != finest else "--", zorder=0)
        ax.text(wall[n], hi, f"{n}", ha="center", va="bottom",
                fontsize=8, color="0.3")
    ax.axhline(1e-2, color="0.5", lw=0.8, ls="--", zorder=0)
    ax.text(ax.get_xlim()[0], 1e-2, " 1 %", va="bottom", fontsize=8, color="0.3")
    ax.set_ylim(lo, hi)
    ax.set_xlabel("wall time of run-scenario pavilion.yaml [s] (fresh process, median)")
    ax.set_ylabel("relative error of the figure")
    ax.set_title(f"pavilion.yaml: segments per strip (top), wall time and error{note}\nsolid: against the "
                 f"Richardson estimate from {finest // 2} and {finest}; dashed: against {finest}", fontsize=9, pad=14)
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--segments", type=int, nargs="+", default=[4, 8, 12, 16, 32],
                    help="segments per strip part (5 parts a strip; 12 bundled)")
    ap.add_argument("--repeat", type=int, default=3, help="fresh runs per resolution (median)")
    ap.add_argument("--repeat-finest", type=int, default=1, help="fresh runs at the finest resolution")
    ap.add_argument("--out", default=str(ROOT / "results" / "pavilion_resolution.csv"))
    ap.add_argument("--png", default=str(ROOT / "docs" / "img" / "bench" / "pavilion_resolution.png"))
    ap.add_argument("--from-csv", action="store_true",
                    help="no runs: the errors, tables and chart again from the values in --out")
    args = ap.parse_args(argv)
    if args.from_csv:
        rows = add_errors(read_csv(Path(args.out)))
        report(rows)
        write(Path(args.out), rows)
        plot(rows, Path(args.png))
        print(f"\nwrote {args.out}, {args.png}")
        return 0
    from benchmarks._common import machine, run_metadata

    segs = sorted(set(args.segments))
    if any(n < 2 or n % 2 for n in segs):
        raise SystemExit("--segments: even numbers of at least 2 (the crown is the middle node of a part)")
    load_before = os.getloadavg()
    levels = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in segs:
            repeats = args.repeat_finest if n == segs[-1] else args.repeat
            walls, cpus, first = [], [], None
            for k in range(max(repeats, 1)):
                h5 = Path(tmp) / f"pavilion_{n}_{k}.h5"
                t = fresh_run(n, h5)
                walls.append(t["wall_s"])
                cpus.append(t["cpu_s"])
                got = key_figures(h5, n)
                if first is not None and got["figures"] != first:  # a deterministic job: the same figures
                    print(f"  note: repeat {k + 1} at {n} per part differs from the first run")
                first = first or got["figures"]
                h5.unlink()
            meta = run_metadata(unknowns(got["nodes"]))
            levels.append({"segments": n, "walls": walls, "cpus": cpus, "meta": meta, **got})
            print(f"{PARTS * n:4d} segments per strip ({got['nodes']} nodes, {unknowns(got['nodes'])} unknowns, "
                  f"{meta['linear_solver']}; {got['iterations']} iterations): {statistics.median(walls):.2f} s wall "
                  f"({min(walls):.2f}-{max(walls):.2f}, {len(walls)} runs), {statistics.median(cpus):.2f} s CPU",
                  flush=True)
    load_after = os.getloadavg()
    print(f"\n{machine()}")
    print(f"load average (1, 5, 15 min) before {', '.join(f'{v:.2f}' for v in load_before)}; "
          f"after {', '.join(f'{v:.2f}' for v in load_after)} ({os.cpu_count()} cores)\n")
    rows = add_errors(level_rows(levels))
    report(rows)
    write(Path(args.out), rows)
    plot(rows, Path(args.png))
    print(f"\nwrote {args.out}, {args.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
