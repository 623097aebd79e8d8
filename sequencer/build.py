"""Build the physics model from a validated scenario, and dry-run its stages.

:func:`compile_scenario` turns a :class:`~sequencer.schema.Scenario` into a
``physics.Model`` plus the initial :class:`~sequencer.actions.Context`, then
applies every stage's actions without solving to find, before any solving:
selectors that match nothing, moves of unpinned nodes, unknown names, bad
solver options, and stages that leave a part of the structure free to fly
away. :func:`stage_context` is the same replay the runner and ``--resume``
use, so what was checked is what runs.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import warnings
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from physics import SOLVERS, Loads, Material, Model, ModelBuilder, Section, Supports
from physics.solvers.common import planar_axis

from .actions import Context, Entity, rotation_matrix
from .errors import FieldError, Issue, ScenarioError, suggest, unknown
from .node_selectors import Resolver
from .schema import LENGTH_MAX, LoadedScenario, RodSpec, Scenario, Source, Stage, raise_at
from .yamlio import read_input

DEFAULT_SEGMENTS = 16

EXPLICIT_METHODS = ("dynamic_relaxation", "verlet")
"""Solvers that integrate node positions only: they refuse rods with a material frame (directors)."""

MAX_NODES = 800_000
"""Models estimated above this many nodes (about 16 GB by BYTES_PER_NODE) are refused before building; a
1e6-node gridshell ran out of memory in Newton's first iteration at 20.4 GB resident under a 21 GiB limit on
this 24 GiB machine (the factor's fill grows faster than n, so 20 kB/node is a floor there). They are
refused because a scenario may come from elsewhere, e.g. a shared sweep service: ``max_segment_length: 1e-4`` on long rods, or ``segments: 100000``
on 80 rods, would otherwise allocate gigabytes and run for hours. Raise it per run with
``run-scenario --max-nodes N``, or for every run (sweeps, library callers) with the environment variable
``BENDFORM_MAX_NODES``; within Python, ``with build.node_limit(N): load_scenario(...)``."""

MAX_NODES_ENV = "BENDFORM_MAX_NODES"

BYTES_PER_NODE = 20_000
"""[B] rough peak memory of a Newton solve per node (3 unknowns): the sparse Hessian and its
pattern, the factor, assembly buffers and the recorded stage. Measured: 8.1 GB peak for a 399,424-node
gridshell with PARDISO (20 kB/node; a lattice's factor fills more than a rod's: about 8 kB/node on a
1e5-node rod model), more than 20.4 GB at 1e6 nodes; the estimate printed with a refusal."""

_node_limit: ContextVar[int | None] = ContextVar("bendform_node_limit", default=None)


@contextmanager
def node_limit(nodes: int | None):
    """Within the block, scenarios are built with at most ``nodes`` nodes (None: the default limit)."""
    token = _node_limit.set(nodes)
    try:
        yield
    finally:
        _node_limit.reset(token)


def max_nodes() -> int:
    """The node limit in force: ``node_limit``, else $BENDFORM_MAX_NODES, else ``MAX_NODES``."""
    n = _node_limit.get()
    if n is not None:
        return int(n)
    env = os.environ.get(MAX_NODES_ENV, "").strip()
    if env:
        try:
            f = float(env)
            value = int(f)  # OverflowError for inf (1e999), ValueError for nan
        except (ValueError, OverflowError):
            value, f = None, math.nan
        if value is None or value != f or value < 1:
            raise ScenarioError([Issue(MAX_NODES_ENV, None, "", f"must be a whole number of nodes, at least 1, "
                                                               f"got {env[:40]!r}")]) from None
        return value
    return MAX_NODES


@dataclass
class StagePlan:
    """What a stage does, as checked at load time."""

    index: int
    name: str
    increments: int
    method: str
    settings: dict
    record_every: int


@dataclass
class Compiled:
    model: Model
    initial: Context
    stages: list[StagePlan]
    imported_files: list[Path] = field(default_factory=list)


# ------------------------------------------------------------------ parts
def make_material(name: str, spec) -> Material:
    return Material(E=spec.E, density=spec.density, strength=spec.strength, name=name,
                    G=getattr(spec, "G", None), nu=getattr(spec, "nu", None))


def make_section(name: str, spec) -> Section:
    if spec.type == "circle":
        return Section.circle(spec.d, name=name)
    if spec.type == "tube":
        return Section.tube(spec.d, spec.t, name=name)
    if spec.type == "rectangle":
        return Section.rectangle(spec.b, spec.t, name=name)
    return Section.area_only(spec.A, name=name)


def _arc_points(arc, segments: int | None, max_len: float | None, where: tuple) -> np.ndarray:
    c, r, e1, e2, t0, t1 = _arc_frame(arc, where)
    segments = _arc_segments(r * abs(t1 - t0), segments, max_len)
    t = np.linspace(t0, t1, segments + 1)
    return c + r * (np.cos(t)[:, None] * e1 + np.sin(t)[:, None] * e2)


def _arc_segments(length: float, segments: int | None, max_len: float | None) -> int:
    if segments is None:
        segments = max(1, math.ceil(length / max_len - 1e-9)) if max_len is not None else DEFAULT_SEGMENTS
    return segments


def _arc_frame(arc, where: tuple) -> tuple:
    """(centre, radius, e1, e2, start angle, end angle) of an arc."""
    if arc.through is not None:
        p0, p1, p2 = (np.asarray(p, float) for p in arc.through)
        a, b = p1 - p0, p2 - p0
        n = np.cross(a, b)
        nn = float(n @ n)
        if nn <= 1e-24 * max(float(a @ a) * float(b @ b), 1e-300):
            raise FieldError(where + ("through",), "the three points are collinear (or coincide): no arc")
        c = p0 + (float(a @ a) * np.cross(b, n) + float(b @ b) * np.cross(n, a)) / (2 * nn)
        r = float(np.linalg.norm(p0 - c))
        if not r <= LENGTH_MAX:
            raise FieldError(where + ("through",), f"the three points are nearly collinear: the arc through them "
                                                   f"would have a radius of {r:.3g} m, beyond the plausible "
                                                   f"{LENGTH_MAX:g} m (give a line or points instead)")
        e1 = (p0 - c) / r
        e2 = np.cross(n / math.sqrt(nn), e1)
        d = p2 - c
        sweep = math.atan2(float(d @ e2), float(d @ e1)) % (2 * math.pi)
        t0, t1 = 0.0, sweep
    else:
        c = np.asarray(arc.centre, float)
        r = float(arc.radius)
        axes = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}[arc.plane]
        e1, e2 = np.zeros(3), np.zeros(3)
        e1[axes[0]], e2[axes[1]] = 1.0, 1.0
        t0, t1 = math.radians(arc.start_angle), math.radians(arc.end_angle)
    return c, r, e1, e2, t0, t1


ALLOW_FILES_ENV = "BENDFORM_ALLOW_FILES"
"""Files or folders (separated by ``os.pathsep``) a scenario may read besides its own folder."""

_allowed_files: ContextVar[tuple[str, ...]] = ContextVar("bendform_allowed_files", default=())


@contextmanager
def allow_files(paths):
    """Within the block, scenarios may also read these files, or the files under these folders."""
    token = _allowed_files.set(tuple(str(p) for p in (paths or ())))
    try:
        yield
    finally:
        _allowed_files.reset(token)


def allowed_roots(folder: Path) -> list[Path]:
    """Where a file from ``folder`` (a scenario's, a sweep's) may read: that folder and its subfolders, then
    ``allow_files`` and $BENDFORM_ALLOW_FILES (each a file, or a folder with everything under it)."""
    extra = list(_allowed_files.get()) + [p for p in os.environ.get(ALLOW_FILES_ENV, "").split(os.pathsep) if p]
    return [Path(folder).resolve()] + [Path(p).expanduser().resolve() for p in extra]


def _within(path: Path, root: Path) -> bool:
    return path == root or root in path.parents


def may_read(path: Path, folder: Path) -> bool:
    """Whether a file in ``folder`` may read ``path`` (resolved, links followed): see :func:`allowed_roots`."""
    path = Path(path).resolve()
    return any(_within(path, root) for root in allowed_roots(folder))


def import_path(given: str, source: Source, where: tuple) -> Path:
    """The resolved path of a file a scenario names (relative to the scenario's folder).

    A scenario may come from elsewhere (a sweep service, a colleague's folder): it reads only files in
    its own folder and subfolders (symbolic links followed), or those allowed with ``allow_files`` /
    $BENDFORM_ALLOW_FILES; any other path is refused before it is opened, so the refusal says nothing of
    the file (not even whether it exists)."""
    path = (source.directory / given).resolve()
    if not may_read(path, source.directory):
        raise FieldError(where, f"{given!r} lies outside the scenario's folder ({source.directory.name}/): a "
                                f"scenario reads files only from its own folder and its subfolders; allow others "
                                f"with run-scenario --allow-files PATH or the environment variable "
                                f"{ALLOW_FILES_ENV}")
    if not path.is_file():
        raise FieldError(where, f"no such file {given!r} (looked in {source.directory.name}/)")
    return path


def _number_rows(pts, name: str) -> list:
    """``pts`` (parsed JSON) as a list of points of numbers; ValueError naming the first bad point."""
    if not isinstance(pts, list):
        raise ValueError(f"{name} must hold a list of points [[x, y, z], ...] (or {{\"points\": [...]}})")
    for k, p in enumerate(pts):
        if not isinstance(p, list) or not p:
            raise ValueError(f"point {k} of {name} is not a list of coordinates [x, y, z]")
        for c in p:
            if isinstance(c, bool):
                raise ValueError(f"point {k} of {name}: a boolean ({str(c).lower()}) where a number is expected")
            if not isinstance(c, (int, float)):
                raise ValueError(f"point {k} of {name}: a {type(c).__name__} where a number is expected")
            if isinstance(c, int) and abs(c) > 1e300:
                raise ValueError(f"point {k} of {name}: a number of {len(str(abs(c)))} digits")
    return pts


def _file_points(spec, source: Source, where: tuple, imported: list[Path]) -> np.ndarray:
    path = import_path(spec.path, source, where + ("path",))
    inside = _within(path, source.directory.resolve())  # only then may a refusal quote the file
    imported.append(path)
    try:
        text = read_input(path, spec.path, "geometry")
    except ScenarioError as e:
        raise FieldError(where + ("path",), e.issues[0].message) from None
    try:
        if path.suffix.lower() == ".json":
            try:
                obj = json.loads(text)
            except RecursionError:
                raise ValueError("nested too deeply") from None
            pts = obj["points"] if isinstance(obj, dict) else obj
            arr = np.asarray(_number_rows(pts, spec.path), dtype=float)
        else:
            rows = []
            for k, line in enumerate(text.splitlines()):
                line = line.strip()
                if not line or line.startswith("#"):
                    continue
                try:
                    rows.append([float(v) for v in line.replace(";", ",").split(",")])
                except ValueError:
                    if rows or k > 0:
                        shown = f": {line[:80]!r}" if inside else ""
                        raise ValueError(f"line {k + 1} of {spec.path} is not numbers{shown}") from None
            arr = np.asarray(rows, dtype=float)
    except (ValueError, TypeError, KeyError, OverflowError, json.JSONDecodeError) as e:
        raise FieldError(where + ("path",), f"cannot read a polyline from {spec.path!r}: {e}") from None
    if arr.ndim != 2 or arr.shape[1] not in (2, 3) or arr.shape[0] < 2:
        raise FieldError(where + ("path",), f"{spec.path!r} must hold at least 2 points of 2 or 3 coordinates")
    if arr.shape[1] == 2:
        arr = np.column_stack([arr, np.zeros(len(arr))])
    if not np.all(np.isfinite(arr)):
        raise FieldError(where + ("path",), f"{spec.path!r} holds NaN or infinite coordinates")
    arr = arr * spec.scale
    big = float(np.abs(arr).max())
    if not big <= LENGTH_MAX:
        raise FieldError(where + ("path",), f"{spec.path!r} holds a coordinate of {big:g} m (times scale), outside "
                                            f"the plausible range |value| <= {LENGTH_MAX:g} m")
    return arr


def _rhino_curves(rod: RodSpec, source: Source, imported: list[Path]) -> list[tuple[str, np.ndarray, bool]]:
    """[(rod name, points, sampled)] of a ``rhino:`` source: one rod per curve (NAME_0, NAME_1, ... if several)."""
    from . import rhino

    spec = rod.rhino
    where = ("rhino",)
    path = import_path(spec.path, source, where + ("path",))
    imported.append(path)
    try:
        curves = rhino.read_curves(path, spec.layer, spec.object, spec.scale)
    except FieldError as e:
        raise FieldError(where + tuple(e.path), e.message) from None
    if len(curves) > 1 and (rod.array is not None or rod.polar is not None):
        raise FieldError(where, f"{len(curves)} curves match: array and polar copy a single curve only")
    names = [rod.name] if len(curves) == 1 else [f"{rod.name}_{k}" for k in range(len(curves))]
    return [(n, pts, sampled) for n, (pts, _, sampled) in zip(names, curves)]


def _rod_polyline(rod: RodSpec, source: Source, imported: list[Path],
                  given: np.ndarray | None = None, sampled: bool = False) -> tuple[np.ndarray, int | None, float | None]:
    """(points, segments, max_segment_length) to hand to ModelBuilder.add_rod.

    ``given``: points already read (a curve of a ``rhino:`` source); a
    ``sampled`` smooth curve needs a segment count (default 16).
    """
    seg, maxl = rod.segments, rod.max_segment_length
    if given is not None:
        pts = given
        if sampled and seg is None and maxl is None:
            seg = DEFAULT_SEGMENTS
        if len(pts) < 2:
            raise FieldError(("rhino",), "a rod needs a curve of at least 2 points")
    elif rod.points is not None:
        pts = np.asarray(rod.points, float)
        if len(pts) < 2:
            raise FieldError(("points",), "a rod needs at least 2 points")
    elif rod.line is not None:
        pts = np.asarray([rod.line.start, rod.line.end], float)
        if seg is None and maxl is None:
            seg = DEFAULT_SEGMENTS
    elif rod.arc is not None:
        return _arc_points(rod.arc, seg, maxl, ("arc",)), None, None
    else:
        pts = _file_points(rod.file, source, ("file",), imported)
    d = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    span = max(float(np.ptp(pts, axis=0).max()), 1e-300)
    bad = np.flatnonzero(d <= 1e-12 * span)
    if bad.size and seg is None and maxl is None:
        where = ("points", int(bad[0]) + 1) if rod.points is not None else (
            ("line",) if rod.line else ("file",) if rod.file else ("rhino",))
        raise FieldError(where, f"zero-length segment: point {int(bad[0]) + 1} repeats point {int(bad[0])}")
    if d.sum() <= 1e-12 * max(span, 1.0) or not np.any(d > 0):
        raise FieldError(("line",) if rod.line is not None else ("points",), "the rod has zero length")
    return pts, seg, maxl


def _copies(rod: RodSpec) -> list[tuple[str, np.ndarray | None, np.ndarray]]:
    """(name, rotation or None, translation) of each copy of an arrayed rod."""
    if rod.array is not None:
        return [(f"{rod.name}_{k}", None, k * np.asarray(rod.array.step, float)) for k in range(rod.array.count)]
    if rod.polar is not None:
        p = rod.polar
        if not any(p.axis):
            raise FieldError(("polar", "axis"), "the polar axis must be a non-zero vector")
        full = abs(abs(p.angle) - 360.0) < 1e-9
        step = p.angle / p.count if full or p.count == 1 else p.angle / (p.count - 1)
        c = np.asarray(p.centre, float)
        out = []
        for k in range(p.count):
            R = rotation_matrix(p.axis, p.start + k * step)
            out.append((f"{rod.name}_{k}", R, c - R @ c))
        return out
    return [(rod.name, None, np.zeros(3))]


def _grid(b: ModelBuilder, g, mat: Material, sec: Section) -> list[str]:
    u, v, o = (np.asarray(w, float) for w in (g.u, g.v, g.origin))
    if np.linalg.norm(np.cross(u, v)) <= 1e-12 * max(float(np.linalg.norm(u) * np.linalg.norm(v)), 1e-300):
        raise FieldError(("v",), "u and v must be non-zero and not parallel")
    nu, nv, k = g.rods_u, g.rods_v, g.segments_between
    cross = np.empty((nv, nu), np.int64)  # crossing (i along u, j along v)
    for i in range(nv):
        for j in range(nu):
            cross[i, j] = b.add_node(o + (i / (nv - 1)) * u + (j / (nu - 1)) * v)
    names = []
    for j in range(nu):  # rods along u, at v-parameter j/(nu-1)
        nodes = [int(cross[0, j])]
        for i in range(nv - 1):
            for s in range(1, k):
                a = (i + s / k) / (nv - 1)
                nodes.append(b.add_node(o + a * u + (j / (nu - 1)) * v))
            nodes.append(int(cross[i + 1, j]))
        names.append(f"{g.name}_u{j}")
        b.add_rod_on_nodes(nodes, mat, sec, rest=g.rest, name=names[-1])
    for i in range(nv):  # rods along v
        nodes = [int(cross[i, 0])]
        for j in range(nu - 1):
            for s in range(1, k):
                a = (j + s / k) / (nu - 1)
                nodes.append(b.add_node(o + (i / (nv - 1)) * u + a * v))
            nodes.append(int(cross[i, j + 1]))
        names.append(f"{g.name}_v{i}")
        b.add_rod_on_nodes(nodes, mat, sec, rest=g.rest, name=names[-1])
    return names


# ------------------------------------------------------- the model's size
def _polyline_nodes(pts: np.ndarray, segments: int | None, max_len: float | None, closed: bool) -> int:
    """Nodes ModelBuilder.add_rod makes of a polyline (see there), computed without resampling."""
    if segments is None and max_len is not None:
        p = np.vstack([pts, pts[:1]]) if closed else pts
        length = float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
        segments = max(1, math.ceil(length / max_len - 1e-9))
    if segments is None:
        return len(pts)
    return int(segments) + (0 if closed else 1)


def _copy_count(rod: RodSpec) -> int:
    return rod.array.count if rod.array is not None else rod.polar.count if rod.polar is not None else 1


def _rod_estimate(rod: RodSpec) -> tuple[int, str] | None:
    """(nodes of one copy, the field that sets them) of a rod from its spec alone; None for file and rhino
    sources (counted when read)."""
    seg, maxl = rod.segments, rod.max_segment_length
    field_name = "segments" if seg is not None else "max_segment_length" if maxl is not None else None
    if rod.arc is not None:
        try:
            _, r, _, _, t0, t1 = _arc_frame(rod.arc, ("arc",))
        except FieldError:
            return None  # reported when built
        n = _arc_segments(r * abs(t1 - t0), seg, maxl) + 1
        return n, field_name or "arc"
    if rod.line is not None:
        pts = np.asarray([rod.line.start, rod.line.end], float)
        return _polyline_nodes(pts, seg if seg is not None or maxl is not None else DEFAULT_SEGMENTS, maxl,
                               rod.closed), field_name or "line"
    if rod.points is not None:
        return _polyline_nodes(np.asarray(rod.points, float), seg, maxl, rod.closed), field_name or "points"
    return None


def _grid_nodes(g) -> int:
    nu, nv, k = g.rods_u, g.rods_v, g.segments_between
    return nu * nv + (k - 1) * ((nv - 1) * nu + (nu - 1) * nv)


def size_refusal(source: Source, total: int, where: tuple, what: str, limit: int) -> ScenarioError:
    gib = total * BYTES_PER_NODE / 2**30
    return source.error(where, f"the model would have about {total:,} nodes ({what}), about {gib:.3g} GiB for a "
                               f"Newton solve, above the limit of {limit:,} nodes: give fewer segments or a "
                               f"longer max_segment_length, or raise the limit with --max-nodes N (or the "
                               f"environment variable {MAX_NODES_ENV})")


def check_model_size(spec: Scenario, source: Source, limit: int | None = None) -> int:
    """The node count estimated from the scenario before anything is built; ScenarioError above the limit.

    Rods given by a line, an arc or points and grids are counted from their fields (segments,
    max_segment_length, copies, grid size); rods read from files are counted as they are read
    (``build_model``). The refusal names the field of the largest contributor.
    """
    limit = max_nodes() if limit is None else limit
    parts: list[tuple[int, tuple, str]] = []  # (nodes, field path, description)
    for i, rod in enumerate(spec.geometry.rods):
        est = _rod_estimate(rod)
        if est is None:
            continue
        n, fname = est
        copies = _copy_count(rod)
        desc = f"rod {rod.name!r}: {n:,} nodes" + (f" x {copies} copies" if copies > 1 else "")
        parts.append((n * copies, ("geometry", "rods", i, fname), desc))
    for i, g in enumerate(spec.geometry.grids):
        parts.append((_grid_nodes(g), ("geometry", "grids", i, "segments_between"),
                      f"grid {g.name!r}: {g.rods_u} x {g.rods_v} rods, {g.segments_between} segments between "
                      f"crossings"))
    total = sum(p[0] for p in parts)
    if total > limit:
        n, where, desc = max(parts, key=lambda p: p[0])
        raise size_refusal(source, total, where, f"{desc}, estimated before building", limit)
    return total


# -------------------------------------------------------------- the model
def _rod_parts(rod, source: Source, imported: list[Path], where: tuple) -> list[tuple]:
    """The parts a rod entry makes: (name, rotation or None, translation, points, segments,
    max_segment_length) per copy (``array``/``polar``) and per curve of a Rhino source."""
    try:
        if rod.rhino is not None:
            parts = []
            for cname, cpts, sampled in _rhino_curves(rod, source, imported):
                pts, seg, maxl = _rod_polyline(rod, source, imported, cpts, sampled)
                copies = _copies(rod) if rod.array is not None or rod.polar is not None else [
                    (cname, None, np.zeros(3))]
                parts += [(n, R, t, pts, seg, maxl) for n, R, t in copies]
            return parts
        pts, seg, maxl = _rod_polyline(rod, source, imported)
        return [(n, R, t, pts, seg, maxl) for n, R, t in _copies(rod)]
    except FieldError as e:
        raise raise_at(source, where, e) from None


def _add_parts(b: ModelBuilder, rod, parts: list[tuple], mat, sec, where: tuple, source: Source,
               rod_where: dict[str, tuple]) -> None:
    """Add a rod entry's parts (``_rod_parts``) to the builder, each name once (``rod_where``: where each
    rod name was given)."""
    for name, R, t, pts, seg, maxl in parts:
        if name in rod_where:
            raise source.error(where + ("name",), f"duplicate rod name {name!r} (also at "
                               f"{'.'.join(map(str, rod_where[name]))})")
        rod_where[name] = where
        p = pts if R is None else pts @ R.T
        normal = None
        if rod.normal is not None:
            normal = np.asarray(rod.normal, float) if R is None else R @ np.asarray(rod.normal, float)
        elif sec.I > sec.I2 * (1 + 1e-9):
            raise source.error(where + ("section",), f"section {rod.section!r} is thicker (t) than it is wide "
                               f"(b), so its weak axis is not the one a strip bends about: give the rod a "
                               f"'normal' (the direction its b x t face looks) to model both axes")
        try:
            b.add_rod(p + t, mat, sec, segments=seg, max_segment_length=maxl, rest=rod.rest,
                      closed=rod.closed, name=name, normal=normal)
        except ValueError as e:
            field = ("normal",) if "normal" in str(e) else (("material",) if "shear modulus" in str(e) else ())
            raise source.error(where + field, str(e)) from None


def _geometry_bars(spec: Scenario, source: Source, model, resolver, materials: dict, sections: dict,
                   mat_sec) -> tuple:
    """The model with the scenario's ``geometry.bars`` and ``geometry.cables`` and their entities by name."""
    from .actions import _pairs

    entities: dict[str, Entity] = {}
    for kind, items in (("bar", spec.geometry.bars), ("cable", spec.geometry.cables)):
        for i, bar in enumerate(items):
            where = ("geometry", kind + "s", i)
            if bar.name in entities or bar.name in model.rod_names:
                raise source.error(where + ("name",), f"duplicate name {bar.name!r}")
            mat, sec = mat_sec(bar, where)
            try:
                ctx0 = Context(model, Supports.free(model), Loads.none(model), model.node_position0, resolver,
                               materials, sections, {})
                a, c = _pairs(ctx0, bar.a, bar.b)
            except FieldError as e:
                raise raise_at(source, where, e) from None
            L = np.linalg.norm(model.node_position0[c] - model.node_position0[a], axis=1)
            if bar.rest_length is not None:
                L = np.full(a.size, bar.rest_length)
            elif np.any(L <= 1e-12):
                raise source.error(where + ("b",), "zero-length element: its end nodes coincide")
            model, idx = model.with_bars(np.column_stack([a, c]), L, mat.E * sec.A, sec.A,
                                         np.full(a.size, kind == "cable"), names=[bar.name] * a.size,
                                         density=np.full(a.size, mat.density))
            entities[bar.name] = Entity(kind, bars=idx)
    return model, entities


def build_model(spec: Scenario, source: Source) -> tuple[Context, list[Path]]:
    materials = {k: make_material(k, m) for k, m in spec.materials.items()}
    sections = {k: make_section(k, s) for k, s in spec.sections.items()}

    def mat_sec(obj, where):
        if obj.material not in materials:
            raise source.error(where + ("material",), unknown("material", obj.material, materials))
        if obj.section not in sections:
            raise source.error(where + ("section",), unknown("section", obj.section, sections))
        return materials[obj.material], sections[obj.section]

    limit = max_nodes()
    total = check_model_size(spec, source, limit)  # before anything is built
    b = ModelBuilder()
    imported: list[Path] = []
    rod_where: dict[str, tuple] = {}
    for i, rod in enumerate(spec.geometry.rods):
        where = ("geometry", "rods", i)
        mat, sec = mat_sec(rod, where)
        parts = _rod_parts(rod, source, imported, where)
        if _rod_estimate(rod) is None:  # a file or rhino source: counted now it is read, before it is built
            n = sum(_polyline_nodes(pts, seg, maxl, rod.closed) for _, _, _, pts, seg, maxl in parts)
            total += n
            if total > limit:
                key = "segments" if rod.segments is not None else (
                    "max_segment_length" if rod.max_segment_length is not None else ("rhino" if rod.rhino else "file"))
                raise size_refusal(source, total, where + (key,), f"rod {rod.name!r}: {n:,} nodes", limit)
        _add_parts(b, rod, parts, mat, sec, where, source, rod_where)
    for i, g in enumerate(spec.geometry.grids):
        where = ("geometry", "grids", i)
        mat, sec = mat_sec(g, where)
        try:
            names = _grid(b, g, mat, sec)
        except FieldError as e:
            raise raise_at(source, where, e) from None
        except ValueError as e:
            raise source.error(where, str(e)) from None
        for name in names:
            if name in rod_where:
                raise source.error(where + ("name",), f"duplicate rod name {name!r}")
            rod_where[name] = where
    model = b.finalize()

    resolver = Resolver(model)
    for name, sel in spec.node_sets.items():
        if name in model.rod_names or name == "all":
            raise source.error(("node_sets", name), f"duplicate name {name!r}: a rod is already called that")
        try:
            resolver.sets[name] = resolver.nodes(sel)
        except FieldError as e:
            raise raise_at(source, ("node_sets", name), e) from None

    model, entities = _geometry_bars(spec, source, model, resolver, materials, sections, mat_sec)
    model, supports = _contact(spec, source, model)
    resolver.model = model
    ctx = Context(model, supports, Loads.none(model), model.node_position0.copy(), resolver,
                  materials, sections, entities)
    return ctx, imported


def _contact(spec: Scenario, source: Source, model):
    """The scene's contact settings on the model and its obstacles in the first supports."""
    from dataclasses import replace as _replace

    from physics import ContactSettings, Obstacle

    c = spec.contact
    settings = ContactSettings(enabled=c.enabled, activation=c.activation, stiffness=c.stiffness, fibres=c.fibres,
                               self_contact=c.self_contact, friction=c.friction, slip=c.slip)
    model = _replace(model, contact=settings)
    obstacles = []
    names = set()
    for i, o in enumerate(c.obstacles):
        where = ("contact", "obstacles", i)
        if o.name in names or o.name in model.rod_names:
            raise source.error(where + ("name",), f"duplicate name {o.name!r}")
        names.add(o.name)
        try:
            if o.type == "plane":
                ob = Obstacle("plane", o.point, o.normal or (0.0, 0.0, 1.0), name=o.name, friction=o.friction)
            elif o.type == "cylinder":
                ob = Obstacle("cylinder", o.point, o.axis, radius=o.radius, name=o.name, friction=o.friction)
            else:
                ob = Obstacle("box", o.point, half_size=np.asarray(o.size, float) / 2, name=o.name,
                              friction=o.friction)
        except ValueError as e:
            raise source.error(where, str(e)) from None
        obstacles.append(ob)
    return model, Supports.free(model).with_obstacles(*obstacles)


# --------------------------------------------------------------- stages
def stage_settings(spec: Scenario, stage: Stage, source: Source, index: int) -> tuple[str, dict, int]:
    """(method, settings fields, record_every) of a stage, checked against the solver's settings class."""
    base = spec.solver
    method, tol, max_iter, options = base.method, base.tol, base.max_iter, dict(base.options)
    where = ("solver", "options")
    o = stage.solver
    if o is not None:
        if o.method is not None and o.method != method:
            method, options = o.method, {}
        tol = o.tol if o.tol is not None else tol
        max_iter = o.max_iter if o.max_iter is not None else max_iter
        if o.options is not None:
            options.update(o.options)
            where = ("stages", index, "solver", "options")
    cls = SOLVERS[method][1]
    valid = [f.name for f in dataclasses.fields(cls) if f.name not in ("observer", "previous_loads", "record_every")]
    for key, value in options.items():
        if key not in valid:
            raise source.error(where + (key,), f"unknown option {key!r} of solver {method!r}"
                                               f"{suggest(key, valid)} (valid: {', '.join(valid)})")
        if isinstance(value, (dict, list)) or value is None and key != "dt":
            raise source.error(where + (key,), f"option {key!r} must be a number or a boolean")
    kw = dict(options)
    if tol is not None:
        kw["tol"] = tol
    if max_iter is not None:
        kw["max_iter"] = max_iter
    try:
        cls(**kw)
    except (TypeError, ValueError) as e:
        raise source.error(where, f"invalid solver settings: {e}") from None
    record = stage.record_every if stage.record_every is not None else spec.recording.record_every
    return method, kw, record


def stage_increments(stage: Stage) -> int:
    return max([a.steps for a in stage.actions if a.incremental] or [1])


def stage_context(stage: Stage, ctx0: Context, s: float, source: Source | None, index: int) -> Context:
    """Apply every action of a stage, at fraction ``s``, to the context at the start of the stage."""
    ctx = ctx0
    for j, action in enumerate(stage.actions):
        try:
            ctx = action.apply(ctx, s)
        except FieldError as e:
            if source is None:
                raise
            raise raise_at(source, ("stages", index, "actions", j), e) from None
        except ValueError as e:  # a physics refusal (e.g. rest lengths must stay positive)
            if source is None:
                raise
            raise source.error(("stages", index, "actions", j), str(e)) from None
    return ctx


def mechanism_issue(ctx: Context) -> str | None:
    """Why the structure could fly away, or None.

    Every connected part (through active bars, hinges, links) needs supports
    that fix each axis somewhere in it (the in-plane axes only, for a planar
    scene). This rules out free rigid translations, the failure users hit;
    it does not prove there is no rotational mechanism.
    """
    m, sup = ctx.model, ctx.supports
    edges = [m.bar_nodes[m.bar_active], m.hinge_nodes[:, :2], m.hinge_nodes[:, 1:], m.link_nodes[m.link_active],
             sup.clamp_nodes]
    e = np.concatenate([np.asarray(x, np.int64).reshape(-1, 2) for x in edges])
    n = m.node_count
    A = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    count, label = connected_components(A, directed=False)
    fixed_axes = np.zeros((count, 3), bool)
    np.logical_or.at(fixed_axes, label, sup.fixed)
    settings = m.contact
    if settings is not None and settings.enabled:
        # contact holds parts too: a plane obstacle along the axes its normal has, any other obstacle along
        # every axis, and bodies bear on one another (so the parts with bodies count as one). A part that
        # then falls or slides off its partners is the solver's to report (the spectrum's verdict)
        for ob in sup.obstacles:
            fixed_axes |= (np.abs(ob.normal) > 1e-3) if ob.kind == "plane" else True
        if m.rod_node_list:
            body = np.zeros(count, bool)
            body[np.unique(label[np.concatenate(m.rod_node_list)])] = True
            if body.sum() > 1:
                fixed_axes[body] = fixed_axes[body].any(axis=0)
    need = np.ones(3, bool)
    k = planar_axis(m, sup, ctx.loads, ctx.position)
    if k is not None:
        need[k] = False
    bad = np.flatnonzero((~fixed_axes & need[None, :]).any(axis=1))
    if not bad.size:
        return None
    comp = int(bad[0])
    nodes = np.flatnonzero(label == comp)
    rods = [name for name, rn in zip(m.rod_names, m.rod_node_list) if np.isin(rn, nodes).any()]
    axes = "".join("xyz"[a] for a in range(3) if need[a] and not fixed_axes[comp, a])
    what = f"rod{'s' if len(rods) != 1 else ''} {', '.join(rods[:5])}" if rods else f"nodes {nodes[:5].tolist()}"
    more = f" and {len(bad) - 1} more part(s)" if len(bad) > 1 else ""
    return (f"the structure is a mechanism in this stage: {what}{more} ({nodes.size} nodes) "
            f"{'have' if len(rods) != 1 else 'has'} no support along {axes} and would fly away; "
            f"pin at least one node along {axes}")


@contextmanager
def _numerics(source: Source, where: list):
    """numpy's RuntimeWarnings (overflow, invalid value) while building or dry-running become a clean
    ScenarioError at ``where[0]`` (the part being built): printed as warnings they name files of the
    installation and let absurd numbers through."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        try:
            yield
        except RuntimeWarning as w:
            raise source.error(where[0], f"a numerical overflow or invalid value while building ({w}): some "
                                         f"magnitude here is beyond what double precision holds") from None


def compile_scenario(loaded: LoadedScenario) -> Compiled:
    where: list = [("geometry",)]
    with _numerics(loaded.source, where):
        return _compile(loaded, where)


def _compile(loaded: LoadedScenario, where: list) -> Compiled:
    spec, source = loaded.spec, loaded.source
    names = [s.name for s in spec.stages]
    for i, n in enumerate(names):
        if n in names[:i]:
            raise source.error(("stages", i, "name"), f"duplicate stage name {n!r}")
    ctx, imported = build_model(spec, source)
    initial = ctx
    plans = []
    for i, stage in enumerate(spec.stages):
        where[0] = ("stages", i)
        method, kw, record = stage_settings(spec, stage, source, i)
        if method in EXPLICIT_METHODS and ctx.model.framed:
            framed = [n for n, f in zip(ctx.model.rod_names, ctx.model.rod_framed) if f]
            at = (("stages", i, "solver", "method") if stage.solver is not None and stage.solver.method
                  else ("solver", "method"))
            raise source.error(at, f"stage {stage.name!r}: {method} integrates node positions only, and "
                                      f"rod{'s' if len(framed) > 1 else ''} {', '.join(framed[:3])}"
                                      f"{', ...' if len(framed) > 3 else ''} carr{'y' if len(framed) > 1 else 'ies'} "
                                      f"a material frame (a 'normal'), solved statically: use method newton")
        N = stage_increments(stage)
        ctx = stage_context(stage, ctx, 1.0, source, i)
        why = mechanism_issue(ctx)
        if why:
            raise source.error(("stages", i), f"stage {stage.name!r}: {why}")
        for j, exp in enumerate(stage.expect):
            sel = getattr(exp, "node", None) if exp.check == "position" else getattr(exp, "nodes", None)
            if sel is None:
                continue
            try:
                (ctx.resolver.node if exp.check == "position" else ctx.resolver.nodes)(
                    sel, "node" if exp.check == "position" else "nodes")
            except FieldError as e:
                raise raise_at(source, ("stages", i, "expect", j), e) from None
        plans.append(StagePlan(i, stage.name, N, method, kw, record))
    return Compiled(initial.model, initial, plans, imported)

