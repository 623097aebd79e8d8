"""The summary of a sweep: one row per variant read back from its HDF5 file, summary.csv / .parquet, the chart.

Every row is read through :mod:`sequencer.store`, so a re-run and a fresh run give the same numbers.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from sequencer import store

STANDARD_GRAVITY = 9.80665
"""[m/s2] used for the total weight when no stage switches self-weight on."""

METRICS = ("max_displacement_m", "max_utilisation", "total_weight_N", "total_mass_kg", "reaction_x_N",
           "reaction_y_N", "reaction_z_N", "max_reaction_N", "iterations", "wall_s", "elapsed_s")
"""Numeric summary columns (chartable). ``wall_s`` is the solvers' time summed over the stages (from the
file); ``elapsed_s`` the variant's time on its worker, load and write included (for a skipped variant: the
time of the run that made its file, from the earlier summary, if there is one)."""

STATE_METRICS = ("max_displacement_m", "max_utilisation", "reaction_x_N", "reaction_y_N", "reaction_z_N",
                 "max_reaction_N")
"""The metrics read from a stage's final state: left empty (NaN) when that state is not an equilibrium."""

ROW_KEYS = ("variant", "name", "status", "converged", "passed", "reason", "failed_stage", "metrics_stage", "skipped",
            "stages", *METRICS, "file")
"""``failed_stage``: the key of the stage that failed (``01_buckle``), empty when none did. ``metrics_stage``:
the stage whose final state :data:`STATE_METRICS` describe: the last stage of a passed run; the failing stage
when it converged and only an expectation failed (a valid equilibrium that missed a check); empty, and those
metrics NaN, when the failing stage diverged or did not converge (its stored state is no equilibrium and may
be blown up). ``iterations``, ``wall_s`` and the model's mass and weight are kept in every case."""


def _num(v: Any) -> float | int | None:
    if isinstance(v, bool):
        return None
    if isinstance(v, (int, float)):
        return v
    if isinstance(v, str):
        try:
            return float(v)
        except ValueError:
            return None
    return None


def summarize_file(path: str | Path) -> dict:
    """The summary metrics of one stored run (sequencer.store files)."""
    path = Path(path)
    attrs, stages = store.read_run(path)
    row: dict[str, Any] = {"status": "ok" if attrs.get("complete") else "failed", "stages": len(stages)}
    if not stages:
        row.update(converged=False, passed=False, reason="no stage finished", failed_stage=None, metrics_stage=None)
        return row
    a = [s.attrs for s in stages]
    last = stages[-1]
    row["converged"] = all(bool(x["converged"]) for x in a)
    row["passed"] = bool(attrs.get("complete"))
    la = last.attrs
    state_ok = bool(la["converged"])  # a diverged or unconverged stage's final state is no equilibrium
    if row["passed"]:
        row["reason"] = "all stages passed"
        row["failed_stage"] = None
    elif la.get("passed", True):  # stopped after a stage that passed (the run was cut short)
        row["reason"] = f"incomplete: stopped after stage {la['index']} {la['name']!r}"
        row["failed_stage"] = None
    else:
        why = la["reason"] if not la["converged"] else "; ".join(str(la.get("failures", "")).split("\n"))
        row["reason"] = f"stage {la['index']} {la['name']!r} failed: {why}"
        row["failed_stage"] = last.key
    row["metrics_stage"] = last.key if state_ok else None

    def final(key: str) -> dict[str, np.ndarray]:
        names = [f"/stages/{key}/{n}" for n in ("final/positions", "final/reactions", "loads/gravity",
                                                  "model/node_mass")]
        return {n.split("/", 3)[3]: v for n, v in store.read_datasets(path, names).items()}

    fin = final(last.key)
    mass = float(fin["model/node_mass"].sum())
    g = STANDARD_GRAVITY
    for s in reversed(stages):
        grav = final(s.key)["loads/gravity"] if s is not last else fin["loads/gravity"]
        if np.any(grav):
            g = float(np.linalg.norm(grav))
            break
    row["total_mass_kg"] = mass
    row["total_weight_N"] = mass * g
    if state_ok:
        x0 = store.read_datasets(path, ["/model/node_positions0"])["/model/node_positions0"]
        row["max_displacement_m"] = float(np.linalg.norm(fin["final/positions"] - x0, axis=1).max())
        util = [float(x["max_utilisation"]) for x in a if np.isfinite(x["max_utilisation"])]
        row["max_utilisation"] = max(util) if util else math.nan
        rsum = fin["final/reactions"].sum(axis=0)
        row["reaction_x_N"], row["reaction_y_N"], row["reaction_z_N"] = (float(v) for v in rsum)
        row["max_reaction_N"] = max(float(x["max_reaction"]) for x in a)
    else:
        row.update(dict.fromkeys(STATE_METRICS, math.nan))
    row["iterations"] = int(sum(int(x["iterations"]) for x in a))
    row["wall_s"] = float(sum(float(x["wall_s"]) for x in a))
    return row


# -------------------------------------------------------------- outputs
def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)  # empty, not a number, for a metric there is none of
    if isinstance(v, (list, dict)):
        return json.dumps(v)
    return str(v)


def columns(rows: list[dict], keys: Sequence[str]) -> list[str]:
    return ["variant", "name", *keys, *[k for k in ROW_KEYS if k not in ("variant", "name")]]


def write_summary(rows: list[dict], csv_path: Path, keys: Sequence[str]) -> tuple[Path, Path | None]:
    """summary.csv (full float precision), and summary.parquet when pyarrow is importable."""
    cols = columns(rows, keys)
    with csv_path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in rows:
            w.writerow([_cell(r.get(c)) for c in cols])
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return csv_path, None
    table = {}
    for c in cols:
        vals = [r.get(c) for r in rows]
        if any(isinstance(v, (list, dict)) for v in vals) or len({type(v) for v in vals if v is not None}) > 1:
            vals = [None if v is None else _cell(v) for v in vals]
        table[c] = vals
    pq_path = csv_path.with_suffix(".parquet")
    pq.write_table(pa.table(table), pq_path)
    return csv_path, pq_path


def read_summary(csv_path: str | Path) -> list[dict[str, str]]:
    with Path(csv_path).open(newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


PATH_UNITS = {"by": "m", "to": "m", "at": "m", "near": "m", "within": "m", "t": "m", "b": "m", "h": "m", "d": "m",
              "width": "m", "thickness": "m", "diameter": "m", "radius": "m", "length": "m", "clearance": "m",
              "force": "N", "moment": "N m", "E": "Pa", "G": "Pa", "strength": "Pa", "density": "kg/m3",
              "gravity": "m/s2", "mass": "kg", "turn": "deg", "angle": "deg"}
"""Units of the scenario fields a sweep axis usually ends in (``sections.strip.t``: m)."""

METRIC_UNITS = {"_m": "m", "_N": "N", "_kg": "kg", "_s": "s"}
VECTOR_FIELDS = {"by", "to", "at", "near", "force", "moment", "normal", "gravity", "direction"}


def axis_label(path: str) -> str:
    """A readable chart label of a sweep axis or metric, with its unit where known: ``stages.1.actions.1.by.0``
    -> "by x (stage 1, action 1) [m]", ``sections.strip.t`` -> "strip t [m]", ``max_displacement_m`` ->
    "max displacement [m]"."""
    for suffix, unit in METRIC_UNITS.items():
        if path in METRICS and path.endswith(suffix):
            return f"{path[:-len(suffix)].replace('_', ' ')} [{unit}]"
    if path in METRICS:
        return path.replace("_", " ")
    parts = path.split(".")
    comp = ""
    if len(parts) > 1 and parts[-1].isdigit() and parts[-2] in VECTOR_FIELDS and int(parts[-1]) < 3:
        comp = " " + "xyz"[int(parts[-1])]
        parts = parts[:-1]
    leaf = parts[-1] if parts else path
    where = []
    k = 0
    rest = parts[:-1]
    while k < len(rest):  # "stages.1" -> "stage 1"; a named entry ("sections.strip") -> its name
        name = rest[k]
        if k + 1 < len(rest) and rest[k + 1].isdigit():
            where.append(f"{name[:-1] if name.endswith('s') else name} {rest[k + 1]}")
            k += 2
            continue
        if k > 0 or len(rest) == 1:
            where.append(name)
        k += 1
    unit = PATH_UNITS.get(leaf, "")
    if where and not any(c.isdigit() for c in " ".join(where)):
        text = f"{' '.join(where)} {leaf}{comp}"
    else:
        text = f"{leaf}{comp}" + (f" ({', '.join(where)})" if where else "")
    return text + (f" [{unit}]" if unit else "")


def _short(path: str) -> str:
    """:func:`axis_label` without its unit."""
    label = axis_label(path)
    return label[:label.rindex(" [")] if label.endswith("]") else label


def _unit(path: str) -> str:
    label = axis_label(path)
    return label[label.rindex("[") + 1:-1] if label.endswith("]") else ""


def plot(rows: list[dict], metric: str, x: str, series: str | None, out: str | Path, title: str = "") -> Path:
    """PNG of ``metric`` against parameter ``x``, one line per value of ``series``; failed variants are grey x."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def num(v):
        n = _num(v)
        return float(n) if n is not None else None

    fig, ax = plt.subplots(figsize=(6.0, 3.8))
    numeric_x = all(num(r[x]) is not None for r in rows)
    cats = sorted({_cell(r[x]) for r in rows}) if not numeric_x else []
    xv = (lambda r: num(r[x])) if numeric_x else (lambda r: cats.index(_cell(r[x])))
    groups: dict[str, list[dict]] = {}
    for r in rows:
        groups.setdefault(_cell(r[series]) if series else "", []).append(r)
    for label, grp in sorted(groups.items(), key=lambda kv: (num(kv[0]) is None, num(kv[0]) or 0, kv[0])):
        pts = sorted((r for r in grp if np.isfinite(r.get(metric, np.nan))), key=xv)
        if not pts:
            continue
        (line,) = ax.plot([xv(r) for r in pts], [r[metric] for r in pts], "-", lw=1.2,
                          label=f"{_short(series)} = {label}{' ' + _unit(series) if _unit(series) else ''}"
                          if series else None)
        for mark, ms, keep in (("o", 4, True), ("x", 8, False)):
            sel = [r for r in pts if (r["status"] == "ok") == keep]
            if sel:
                ax.plot([xv(r) for r in sel], [r[metric] for r in sel], mark, ms=ms, color=line.get_color())
    nbad = sum(r["status"] != "ok" for r in rows)
    if not numeric_x:
        ax.set_xticks(range(len(cats)), cats)
    ax.set_xlabel(axis_label(x))
    ax.set_ylabel(axis_label(metric))
    # the raw paths, small, for --set and the sweep file
    raw = f"x: {x}" + (f", series: {series}" if series else "")
    ax.annotate(raw, (1.0, 0.0), xycoords="figure fraction", xytext=(-4, 3), textcoords="offset points",
                ha="right", va="bottom", fontsize=6, color="0.4")
    ax.grid(True, lw=0.4, alpha=0.5)
    if series:
        ax.legend(fontsize=8)
    ax.set_title((title + ": " if title else "") + axis_label(metric) + (f"  ({nbad} failed: x)" if nbad else ""),
                 fontsize=10)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out
