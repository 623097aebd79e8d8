"""The sweep file and its variants: a base scenario plus parameter axes, each variant a list of overrides.

A sweep is a base scenario plus parameter axes. Every variant is a list of
``--set``-style overrides (``KEY=VALUE``, dotted path, VALUE as YAML) applied
to the base scenario; all variants are validated with
:func:`sequencer.load_scenario` before anything runs, so an error names the
``--set`` argument or the file, the line and the field.

Sweep file (YAML)::

    name: elastica-sweep             # names the default output folder results/<name>/
    scenario: elastica.yaml          # relative to this file, else a bundled scenario of that name
    set:                             # optional: overrides for every variant
      stages.1.expect: [{check: converged}]
    combine: grid                    # grid (default): every combination; zip: the axes side by side
    axes:
      geometry.rods.0.segments: [12, 16]                       # a list
      stages.1.actions.1.by.0: {start: -0.3, stop: -0.6, num: 4}  # or a range: num (inclusive) or step
    variants:                        # optional: a table of further variants (or instead of axes)
      - {geometry.rods.0.segments: 32, stages.1.actions.1.by.0: -0.5}
    output: results/elastica-sweep   # optional
    chart: {metric: max_utilisation, x: stages.1.actions.1.by.0, series: geometry.rods.0.segments}

:func:`run_sweep` runs the variants on a Dask ``LocalCluster`` (one
single-threaded worker process per core) or on an existing cluster
(``scheduler="tcp://host:8786"``; the output folder must then be on a file
system the workers share). Each variant writes its own HDF5 file named after
its parameters (``by.0=-0.5__segments=16__<hash>.h5``); a variant whose file
is finished (every stage passed, or a stage failed and was stored) and was
written by the same scenario text is not run again, so a sweep can be
re-run after a crash or a lost worker. A failing variant is recorded with
its reason and does not stop the others.

Every summary row is read back from the variant's HDF5 file (through
:mod:`sequencer.store`), so a re-run and a fresh run give the same numbers.
The library never prints: progress goes to ``progress(event)``.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from sequencer.errors import Issue, ScenarioError, unknown
from sequencer.yamlio import load_yaml, read_input

from .summary import METRICS, _num

SWEEP_KEYS = ("name", "description", "scenario", "set", "combine", "axes", "variants", "output", "chart")
CHART_KEYS = ("metric", "x", "series")


# ------------------------------------------------------------------ model
@dataclass
class Variant:
    index: int
    params: dict[str, Any]
    """{dotted key: value} of this variant (its own parameters, not the sweep's fixed ``set``)."""
    overrides: list[str]
    """Every ``--set`` argument of the variant: the sweep's fixed ones first, then its parameters."""
    name: str
    """The file stem, derived from the parameters only (deterministic)."""
    sha256: str = ""
    """Hash of the scenario as the variant runs it (filled by :func:`validate`)."""


@dataclass
class Chart:
    metric: str = "max_displacement_m"
    x: str | None = None
    series: str | None = None


@dataclass
class Sweep:
    name: str
    scenario: str
    """The base scenario: a path, or the file name of a bundled scenario."""
    variants: list[Variant]
    keys: list[str]
    """Every parameter key, in the order first given."""
    fixed: list[str] = field(default_factory=list)
    output: Path | None = None
    chart: Chart = field(default_factory=Chart)
    combine: str = "grid"
    source: str = ""


# ----------------------------------------------------------- value helpers
def yaml_value(v: Any) -> str:
    """A value as ``--set`` VALUE text that parses back (with the scenario rules) to the same value."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            return {math.inf: ".inf", -math.inf: "-.inf"}.get(v, ".nan")
        r = repr(v)
        if "e" in r:
            mant, exp = r.split("e")
            r = (mant if "." in mant else mant + ".0") + "e" + (exp if exp[0] in "+-" else "+" + exp)
        return r
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(yaml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))}: {yaml_value(x)}" for k, x in v.items()) + "}"
    if v is None:
        return "null"
    raise TypeError(f"cannot write {v!r} as a --set value")


def _short_value(v: Any) -> str:
    if isinstance(v, float):
        return format(v, ".6g")
    if isinstance(v, (list, tuple)):
        return ",".join(_short_value(x) for x in v)
    if isinstance(v, dict):
        return ",".join(f"{k}-{_short_value(x)}" for k, x in v.items())
    return str(v)


def short_names(keys: Sequence[str]) -> dict[str, str]:
    """Shortest unique trailing part of each dotted key, ending in a name: ``stages.1.actions.1.by.0`` -> ``by.0``."""
    parts = {k: k.split(".") for k in keys}

    def tail(k: str, n: int) -> str:
        p = parts[k]
        start = max(len(p) - n, 0)
        while start > 0 and p[start].lstrip("-").isdigit():
            start -= 1
        return ".".join(p[start:])

    depth = {k: 1 for k in keys}
    while True:
        names = {k: tail(k, depth[k]) for k in keys}
        clash = [k for k in keys if list(names.values()).count(names[k]) > 1 and names[k] != k]
        if not clash:
            return names
        for k in clash:
            depth[k] += 1


def variant_name(params: dict[str, Any], short: dict[str, str]) -> str:
    """Deterministic file stem: sorted ``short=value`` parts and a hash of the full parameters."""
    items = sorted(params.items())
    digest = hashlib.sha256(json.dumps(items, sort_keys=True, default=str).encode()).hexdigest()[:8]
    slug = "__".join(f"{short[k]}={_short_value(v)}" for k, v in items)
    slug = re.sub(r"[^A-Za-z0-9._=+,-]+", "_", slug)[:100]
    return f"{slug}__{digest}" if slug else digest


def split_values(text: str) -> list[str]:
    """Split ``V1,V2,...`` at top-level commas (not inside [], {} or quotes)."""
    out, depth, quote, cur = [], 0, "", []
    for ch in text:
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            out.append("".join(cur))
            cur = []
            continue
        cur.append(ch)
    out.append("".join(cur))
    return [s.strip() for s in out]


# ------------------------------------------------------------- building
class _Where:
    def __init__(self, source: str, lines: dict):
        self.source, self.lines = source, lines

    def err(self, path: tuple, msg: str) -> ScenarioError:
        line = None
        for k in range(len(path), -1, -1):
            line = self.lines.get(tuple(path[:k]))
            if line is not None:
                break
        return ScenarioError([Issue(self.source, line, ".".join(str(p) for p in path), msg)])


def _axis_values(spec: Any, where: _Where, path: tuple) -> list:
    if isinstance(spec, list):
        if not spec:
            raise where.err(path, "an axis needs at least one value")
        return spec
    if isinstance(spec, dict):
        bad = [k for k in spec if k not in ("start", "stop", "num", "step")]
        if bad:
            raise where.err(path + (bad[0],), unknown("range field", str(bad[0]), ["start", "stop", "num", "step"]))
        for k in ("start", "stop"):
            if k not in spec:
                raise where.err(path, f"a range needs '{k}:' (and 'num:' or 'step:')")
            if _num(spec[k]) is None:
                raise where.err(path + (k,), f"must be a number, got {spec[k]!r}")
        a, b = _num(spec["start"]), _num(spec["stop"])
        if ("num" in spec) == ("step" in spec):
            raise where.err(path, "give exactly one of 'num:' (points, both ends included) or 'step:'")
        ints = isinstance(a, int) and isinstance(b, int)
        if "num" in spec:
            n = spec["num"]
            if not isinstance(n, int) or isinstance(n, bool) or n < 1:
                raise where.err(path + ("num",), f"must be a whole number >= 1, got {n!r}")
            vals = np.linspace(a, b, n) if n > 1 else np.array([a], float)
            ints = ints and all(float(v).is_integer() for v in vals)
        else:
            s = _num(spec["step"])
            if s is None or s == 0 or (b - a) * s < 0:
                raise where.err(path + ("step",), f"must be a non-zero number going from start towards stop, "
                                                  f"got {spec['step']!r}")
            n = int(math.floor((b - a) / s + 1e-9)) + 1
            vals = a + s * np.arange(n)
            ints = ints and isinstance(s, int)
        return [int(round(v)) for v in vals] if ints else [round(float(v), 12) for v in vals]
    raise where.err(path, "an axis is a list of values or a range {start:, stop:, num:} / {start:, stop:, step:}")


def _fixed_overrides(spec: Any, where: _Where) -> list[str]:
    if spec is None:
        return []
    if isinstance(spec, dict):
        return [f"{k}={yaml_value(v)}" for k, v in spec.items()]
    if isinstance(spec, list) and all(isinstance(s, str) and "=" in s for s in spec):
        return list(spec)
    raise where.err(("set",), "a mapping {KEY: VALUE} or a list of 'KEY=VALUE' strings")


def make_sweep(scenario: str, *, name: str, axes: dict[str, list] | None = None,
               variants: list[dict] | None = None, combine: str = "grid", fixed: Sequence[str] = (),
               output: str | Path | None = None, chart: Chart | None = None, source: str = "",
               where: _Where | None = None) -> Sweep:
    """Expand axes (grid or zip) and a table of variants into a :class:`Sweep` (not yet validated)."""
    where = where or _Where(source or "sweep", {})
    axes = dict(axes or {})
    table = list(variants or [])
    if combine not in ("grid", "zip"):
        raise where.err(("combine",), f"must be 'grid' or 'zip', got {combine!r}")
    combos: list[dict] = []
    if axes:
        keys = list(axes)
        if combine == "zip":
            n = {k: len(v) for k, v in axes.items()}
            if len(set(n.values())) > 1:
                k = next(k for k in keys if n[k] != n[keys[0]])
                raise where.err(("axes", k), f"zip needs axes of equal length: {keys[0]} has {n[keys[0]]} values, "
                                             f"{k} has {n[k]}")
            combos = [dict(zip(keys, vals)) for vals in zip(*axes.values())]
        else:
            combos = [dict(zip(keys, vals)) for vals in itertools.product(*axes.values())]
    for j, row in enumerate(table):
        if not isinstance(row, dict) or not row:
            raise where.err(("variants", j), "a variant is a mapping {KEY: VALUE, ...}")
        combos.append(dict(row))
    if not combos:
        raise where.err((), "no variants: give 'axes:' or 'variants:'")
    keys: list[str] = []
    for c in combos:
        for k in c:
            if not isinstance(k, str) or not k.strip(".") or "=" in k:
                raise where.err(("axes",), f"a parameter key is a dotted path like geometry.rods.0.segments, "
                                           f"got {k!r}")
            if k not in keys:
                keys.append(k)
    short = short_names(keys)
    out: list[Variant] = []
    seen: dict[str, int] = {}
    for i, c in enumerate(combos):
        nm = variant_name(c, short)
        if nm in seen:
            raise where.err(("variants",) if i >= len(combos) - len(table) else ("axes",),
                            f"variant {i} repeats variant {seen[nm]} ({', '.join(f'{k}={v}' for k, v in c.items())})")
        seen[nm] = i
        ov = list(fixed) + [f"{k}={yaml_value(v)}" for k, v in c.items()]
        out.append(Variant(i, c, ov, nm))
    return Sweep(name=name, scenario=scenario, variants=out, keys=keys, fixed=list(fixed),
                 output=Path(output) if output else None, chart=chart or Chart(), combine=combine, source=source)


def load_sweep(path: str | Path) -> Sweep:
    """Read a sweep file; every error names the file, the line and the field.

    path: a file, or the name of a bundled sweep (scenarios/sweeps/, ``.yaml`` may be left off) when no file
    of that name is in the current folder, as run-scenario finds bundled scenarios.
    """
    from sequencer import resolve_path

    src = str(path)
    path = resolve_path(path, kind="sweep")
    text = read_input(path, src, what="sweep")
    data, lines = load_yaml(text, src)
    where = _Where(src, lines)
    if not isinstance(data, dict):
        raise where.err((), "a sweep file is a mapping (name:, scenario:, axes:, ...)")
    for k in data:
        if k not in SWEEP_KEYS:
            raise where.err((k,), unknown("key", str(k), SWEEP_KEYS))
    if "scenario" not in data or not isinstance(data["scenario"], str):
        raise where.err(("scenario",), "required: the base scenario file (relative to the sweep file) or the "
                                       "name of a bundled scenario")
    scen = data["scenario"]
    rel = path.parent / scen
    if rel.exists() and rel.resolve() == path.resolve():
        raise where.err(("scenario",), "names this sweep file itself; give the base scenario")
    scenario = _base_scenario(scen, path, where)
    name = data.get("name", path.stem)
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_-]+", name):
        raise where.err(("name",), f"letters, digits, '_' and '-' only, got {name!r}")
    axes_spec = data.get("axes") or {}
    if not isinstance(axes_spec, dict):
        raise where.err(("axes",), "a mapping {dotted.key: [values] or {start:, stop:, num:}}")
    axes = {str(k): _axis_values(v, where, ("axes", k)) for k, v in axes_spec.items()}
    table = data.get("variants") or []
    if not isinstance(table, list):
        raise where.err(("variants",), "a list of mappings {KEY: VALUE, ...}")
    chart_spec = data.get("chart") or {}
    if not isinstance(chart_spec, dict):
        raise where.err(("chart",), "a mapping {metric:, x:, series:}")
    for k in chart_spec:
        if k not in CHART_KEYS:
            raise where.err(("chart", k), unknown("chart field", str(k), CHART_KEYS))
    chart = Chart(**{k: (str(v) if v is not None else None) for k, v in chart_spec.items()})
    output = data.get("output")
    sw = make_sweep(scenario, name=name, axes=axes, variants=table, combine=data.get("combine", "grid"),
                    fixed=_fixed_overrides(data.get("set"), where), output=output, chart=chart, source=src,
                    where=where)
    check_chart(sw, sw.chart, where)
    return sw


def _base_scenario(scen: str, sweep_file: Path, where: "_Where") -> str:
    """The base scenario a sweep file names: a file in the sweep's folder or its subfolders (links followed),
    or one allowed with --allow-files / $BENDFORM_ALLOW_FILES (:func:`sequencer.build.may_read`), else the
    bundled scenario of that bare name. Any other path is refused before it is opened, so a sweep from
    elsewhere neither reads nor tells of files outside its folder (not even whether they exist)."""
    from sequencer import ALLOW_FILES_ENV, may_read

    folder = sweep_file.parent
    rel = folder / scen
    bare = Path(scen).parent == Path(".")
    if may_read(rel, folder):
        if rel.exists() or not bare:
            return str(rel)  # a missing path is reported by the loader ("no such file")
    elif not bare or rel.exists() or rel.is_symlink():  # a link in the folder to elsewhere: refused too
        raise where.err(("scenario",), f"{scen!r} lies outside the sweep's folder ({folder.resolve().name}/): a "
                                       f"sweep reads its base scenario from its own folder and subfolders, or a "
                                       f"bundled scenario by its bare name; allow others with the environment "
                                       f"variable {ALLOW_FILES_ENV}")
    import scenarios

    bundled = Path(scenarios.__file__).parent / scen
    for candidate in (bundled, bundled.with_name(bundled.name + ".yaml")):
        if candidate.is_file():
            return str(candidate)
    return scen  # neither: the loader's message lists the bundled names that are close


def check_chart(sweep: Sweep, chart: Chart, where: _Where | None = None) -> None:
    where = where or _Where(sweep.source or "chart", {})
    if chart.metric not in METRICS:
        raise where.err(("chart", "metric"), unknown("metric", chart.metric, METRICS))
    for k in ("x", "series"):
        v = getattr(chart, k)
        if v is not None and v not in sweep.keys:
            raise where.err(("chart", k), unknown("parameter", v, sweep.keys))


def validate(sweep: Sweep) -> None:
    """Load (validate, build, dry-run) every variant; raises one ScenarioError listing every problem.

    Fills each variant's ``sha256``. Nothing is solved or written.
    """
    from sequencer import load_scenario

    issues: list[Issue] = []
    for v in sweep.variants:
        try:
            v.sha256 = load_scenario(sweep.scenario, v.overrides).sha256
        except ScenarioError as e:
            for i in e.issues:
                if i not in issues:
                    issues.append(i)
    if issues:
        raise ScenarioError(issues[:40])
