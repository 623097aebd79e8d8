"""Cut files of a stored run: every strip part's flat outline, its holes and label (DXF, .3dm, CSV).

A *part* is one segment-rod of a framed strip (a rod with a ``normal`` and a section width): the piece
that is cut from the sheet. Strips are the chains of parts spliced end to end by rigid frame joints
(``model/joint_nodes`` of the stages).

Outline. The part is developed (unrolled) from its rest shape, not from a deformed state: arc length
along the centreline (the rod's rest segment lengths, ``/model/bar_rest_length``) and the width across
it. Where the file stores the rest curvatures (``/model/hinge_rest_strain``), the centreline turns at each
node by the rest curvature about the strong axis, phi = -2 atan(kappa2 / 2) (kappa2 = -kb . d1, the
discrete curvature binormal kb = 2 tan(phi / 2) about the face normal d1; Bergou et al. 2008). Rest
curvature about the weak axis and rest twist do not change the flat shape. A file without them (written
before they were stored) is developed from the layout as built, which is its rest shape for
``rest: given`` and for any strip laid out straight in its plane; a strip curved in its plane there is
refused, since its rest shape cannot be told. The flat frame is the part seen from the side its face
normal d1 points to: u along the centreline at the part's start (its first node), v = d1 x u across. The
outline's long edges are the node points offset by width / 2 along the bisector of the neighbouring
segments (chords of the offset curve); collinear vertices are dropped, so a straight part is a rectangle
of its rest length by its width.

Holes, (s, v, d): s the arc length from the part's start, v the offset across (0: the model's
connections are on the centreline), d the drill diameter (``hole_diameter``, 10 mm unless given). A hole
is drilled wherever a pinned link (a bolt) holds one of the part's nodes, where a node is shared with
another rod (a pin joint of crossing rods), and where such a node is spliced to a node of the part: the
model splices end to end, so a bolt at a splice is centred on the two parts' cut ends (a real splice
overlaps or carries a plate; the model does not say which). Every link that is active in any stored
stage counts (a bolt put in and taken out again was still drilled). Splice ends are marked (``splices``:
(s, the other part)).

Mass: the store holds no density, so a part's mass is the sum of the lumped masses of its nodes as built
(``/model/node_mass``: half of each adjacent segment's density x area x rest length), a node shared with
other rods split equally among them. Elements that join the model in later stages (cables, bars) are not in
it.

Sheet: one row per strip, its parts side by side in strip order, rows and parts ``margin`` apart (each
part's bounding box in its flat frame; ``Part.offset`` moves it onto the sheet). Units: metres.

Reads through :mod:`sequencer.store` only; ``ezdxf`` writes the DXF and ``rhino3dm`` the .3dm (both:
``pip install 'bendform[fabrication]'``)."""

from __future__ import annotations

import csv
import errno
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sequencer import store

from . import outfile

HOLE_DIAMETER = 0.010
"""[m] default drill diameter of a bolt hole."""
SHEET_MARGIN = 0.05
"""[m] default gap between parts and between rows on the sheet."""
DISTINCT_TOL = 1e-6
"""[m] two parts are the same cut shape when their outlines and holes agree to this (as rounded to it)."""


class FabricationError(ValueError):
    """A run that cannot give cut files (no strips with a width, a rest shape the file does not say)."""


@dataclass
class Part:
    id: str
    """The part's rod name (unique in the run, as in the scenario: ``e2_7``)."""
    strip: int
    """Strip number (0, 1, ...): the chain of spliced rods it belongs to."""
    strip_name: str
    """``S000``, ...: the layer it is drawn on."""
    position: int
    """1, 2, ...: its place along the strip."""
    rod: int
    """Index of its rod in the run's ``rod_names``."""
    length: float
    """[m] rest length along the centreline (the developed length)."""
    width: float
    """[m] section width."""
    outline: np.ndarray
    """(p, 2) [m] closed outline polygon (counter-clockwise, first vertex not repeated), flat frame."""
    centreline: np.ndarray
    """(k, 2) [m] the developed node positions, flat frame (the first at the origin, heading +u)."""
    node_s: np.ndarray
    """(k,) [m] arc length of each node from the part's start."""
    holes: np.ndarray
    """(q, 3) [m] (s, v, d) of each hole, by s."""
    hole_to: tuple[str, ...]
    """(q,) what each hole joins: the other parts' ids (``o1_3``; ``+``-joined where several)."""
    splices: tuple[tuple[float, str], ...]
    """(s, the other part's id) of each spliced end (s = 0 or the length)."""
    area: float
    """[m2] area of the outline (holes not subtracted)."""
    mass: float
    """[kg] the lumped masses of its nodes (see the module's docstring)."""
    nodes: np.ndarray
    """(k,) the run's node of each centreline point."""
    offset: np.ndarray = field(default_factory=lambda: np.zeros(2))
    """(2,) [m] where its flat frame sits on the sheet (sheet = flat + offset)."""

    @property
    def label(self) -> str:
        """The text engraved on the part: strip, place along it, and its id."""
        return f"{self.strip_name}-{self.position} {self.id}"

    def point(self, s: np.ndarray | float, v: np.ndarray | float = 0.0) -> np.ndarray:
        """(..., 2) [m] flat-frame position of arc length ``s`` along the centreline and ``v`` across it."""
        s = np.clip(np.asarray(s, float), 0.0, self.length)
        c = self.centreline
        e = np.clip(np.searchsorted(self.node_s, s, side="right") - 1, 0, c.shape[0] - 2)
        seg = self.node_s[e + 1] - self.node_s[e]
        f = ((s - self.node_s[e]) / seg)[..., None]
        p = c[e] + f * (c[e + 1] - c[e])
        t = (c[e + 1] - c[e]) / seg[..., None]
        n = np.stack([-t[..., 1], t[..., 0]], axis=-1)
        return p + np.asarray(v, float)[..., None] * n

    def hole_points(self) -> np.ndarray:
        """(q, 2) [m] flat-frame centres of the holes."""
        return self.point(self.holes[:, 0], self.holes[:, 1]) if self.holes.size else np.zeros((0, 2))


# ------------------------------------------------------------------------------------------ reading
def _names(model: dict) -> list[str]:
    return [n.decode() if isinstance(n, bytes) else str(n) for n in model["rod_names"]]


def _pair_index(pairs: np.ndarray, table: np.ndarray, n: int) -> np.ndarray:
    """(p,) the row of ``table`` (t, 2) holding each node pair of ``pairs`` (p, 2) in either order, -1 if none."""
    key = lambda a: np.minimum(a[:, 0], a[:, 1]) * n + np.maximum(a[:, 0], a[:, 1])
    tk = key(table.astype(np.int64))
    order = np.argsort(tk, kind="stable")
    pk = key(pairs.astype(np.int64))
    pos = np.clip(np.searchsorted(tk[order], pk), 0, max(tk.size - 1, 0))
    if not tk.size:
        return np.full(pk.size, -1, np.int64)
    found = order[pos]
    return np.where(tk[found] == pk, found, -1)


def _joins(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(links (l, 2) active in any stage, deduplicated; joints (k, 4) A, B, B2, C of every stage's splices)."""
    _, infos = store.read_run(path)
    names = []
    for i in infos:
        names += [f"/stages/{i.key}/model/{k}" for k in ("link_nodes", "link_active", "joint_nodes")]
    d = store.read_datasets(path, names)
    links, joints = [np.zeros((0, 2), np.int64)], [np.zeros((0, 4), np.int64)]
    for i in infos:
        ln = d.get(f"/stages/{i.key}/model/link_nodes")
        if ln is not None and ln.size:
            on = d.get(f"/stages/{i.key}/model/link_active", np.ones(ln.shape[0], bool)).astype(bool)
            links.append(np.sort(ln[on].astype(np.int64), axis=1))
        jn = d.get(f"/stages/{i.key}/model/joint_nodes")
        if jn is not None and jn.size:
            joints.append(jn.astype(np.int64))
    links = np.unique(np.vstack(links), axis=0)
    joints = np.unique(np.vstack(joints), axis=0)
    return links, joints


def _turns(path: Path, model: dict, rod: int, seq: np.ndarray, edges: np.ndarray, name: str) -> np.ndarray:
    """(k-2,) [rad] the rest centreline's turn in its plane at each interior node (about d1, seen from d1)."""
    k = seq.size
    if k < 3:
        return np.zeros(0)
    rs = model.get("hinge_rest_strain")
    if rs is not None:
        h = np.flatnonzero(model["hinge_rod"] == rod)
        at = {int(c): int(j) for c, j in zip(model["hinge_nodes"][h, 1], h)}
        rows = np.array([at.get(int(c), -1) for c in seq[1:-1]])
        if np.any(rows < 0):
            raise FabricationError(f"{path}: rod {name}: a node without its hinge")
        return -2.0 * np.arctan(0.5 * rs[rows, 1])
    # an older file: the rest shape is the layout as built where that is straight in its plane
    x = model["node_positions0"]
    t = np.diff(x[seq], axis=0)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    d1 = model["edge_director0"][edges]
    a = 0.5 * (d1[:-1] + d1[1:])
    phi = np.arctan2(np.einsum("ij,ij->i", np.cross(t[:-1], t[1:]), a), np.einsum("ij,ij->i", t[:-1], t[1:]))
    if np.any(np.abs(phi) > 1e-9):
        raise FabricationError(f"{path}: strip part {name} is curved in its plane as laid out and the file does "
                               f"not store its rest curvature (written by an older version): run it again to "
                               f"write cut files")
    return np.zeros(k - 2)


def develop(lengths: np.ndarray, turns: np.ndarray, width: float) -> tuple[np.ndarray, np.ndarray]:
    """(centreline (k, 2), outline (p, 2)) of a strip of segment ``lengths`` (k-1,) turning by ``turns`` (k-2,)."""
    alpha = np.concatenate([[0.0], np.cumsum(turns)])  # direction of each segment
    step = lengths[:, None] * np.column_stack([np.cos(alpha), np.sin(alpha)])
    c = np.vstack([np.zeros((1, 2)), np.cumsum(step, axis=0)])
    ne = np.column_stack([-np.sin(alpha), np.cos(alpha)])  # left normal of each segment
    nn = np.vstack([ne[:1], ne[:-1] + ne[1:], ne[-1:]])  # at the nodes: the bisector
    nn /= np.linalg.norm(nn, axis=1, keepdims=True)
    h = 0.5 * width * nn
    poly = np.vstack([c - h, (c + h)[::-1]])  # right edge forward, left edge back: counter-clockwise
    prev, nxt = np.roll(poly, 1, axis=0), np.roll(poly, -1, axis=0)
    cross = (poly[:, 0] - prev[:, 0]) * (nxt[:, 1] - poly[:, 1]) - (poly[:, 1] - prev[:, 1]) * (nxt[:, 0] - poly[:, 0])
    scale = np.linalg.norm(poly - prev, axis=1) * np.linalg.norm(nxt - poly, axis=1)
    keep = np.abs(cross) > 1e-12 * np.maximum(scale, 1e-300)
    return c, poly[keep]


def _area(p: np.ndarray) -> float:
    x, y = p[:, 0], p[:, 1]
    return float(0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def parts(run_file: str | Path, hole_diameter: float = HOLE_DIAMETER, margin: float = SHEET_MARGIN) -> list[Part]:
    """Every part of the run's framed strips, in strip order, placed on the sheet (see the module's docstring).

    Raises :class:`FabricationError` when the run has no rods with a section width (no ``normal``) or a
    part's rest shape cannot be told, :class:`sequencer.store.DamagedRunError` when the file is unreadable.
    """
    from .rhino import strip_chains
    from .stored import Run, StageData

    path = Path(run_file)
    if not hole_diameter > 0 or not margin >= 0:
        raise FabricationError(f"hole diameter must be > 0 and margin >= 0 (got {hole_diameter}, {margin})")
    model = store.read_model(path)
    framed = model.get("rod_framed")
    if framed is None or "rod_width" not in model or not np.any(framed):
        raise FabricationError(f"{path}: no strips with a section width (rods with a 'normal'): nothing to cut")
    names = _names(model)
    rods = [r[r >= 0].astype(np.int64) for r in model["rod_nodes"]]
    n = int(model["node_positions0"].shape[0])
    links, joints = _joins(path)

    # connections: nodes held by a bolt or shared by two rods, and what holds each
    owners = np.concatenate(rods)
    owner_rod = np.repeat(np.arange(len(rods)), [r.size for r in rods])
    rods_at = np.bincount(owners, minlength=n)
    spliced = {frozenset(p) for p in joints[:, 1:3].tolist()}
    partner: dict[int, set[int]] = {}  # node -> nodes it is bolted to (pinned links, shared nodes)
    for a, b in links.tolist():
        if frozenset((a, b)) not in spliced and a != b:
            partner.setdefault(a, set()).add(b)
            partner.setdefault(b, set()).add(a)
    for node in np.flatnonzero(rods_at > 1).tolist():
        partner.setdefault(node, set()).add(node)
    splice_of: dict[int, set[int]] = {}
    for b, b2 in joints[:, 1:3].tolist():
        splice_of.setdefault(b, set()).add(b2)
        splice_of.setdefault(b2, set()).add(b)
    node_rods: dict[int, list[int]] = {}
    for node, r in zip(owners.tolist(), owner_rod.tolist()):
        node_rods.setdefault(node, []).append(r)

    bar_of = model["bar_nodes"].astype(np.int64)
    edge_nodes = model.get("edge_nodes", np.zeros((0, 2), np.int64)).astype(np.int64)
    mass = np.asarray(model["node_mass"], float) / np.maximum(rods_at, 1)
    stage = StageData("", "", {}, {"model/joint_nodes": joints})
    chains = [[k for k in c if framed[k]] for c in strip_chains(Run(path, {}, model, []), stage)]
    chains = [c for c in chains if c]

    out: list[Part] = []
    for strip, chain in enumerate(chains):
        for pos, r in enumerate(chain, start=1):
            seq = rods[r]
            nb = int(np.count_nonzero(model["bar_rod"] == r))
            closed = nb == seq.size and seq.size > 2
            ring = np.append(seq, seq[0]) if closed else seq
            pairs = np.column_stack([ring[:-1], ring[1:]])
            bars = _pair_index(pairs, bar_of, n)
            edges = _pair_index(pairs, edge_nodes, n)
            if np.any(bars < 0) or np.any(edges < 0):
                raise FabricationError(f"{path}: rod {names[r]}: a segment is no bar or frame edge of the model")
            lengths = np.asarray(model["bar_rest_length"], float)[bars]
            turns = _turns(path, model, r, ring, edges, names[r])
            width = float(model["rod_width"][r])
            centre, outline = develop(lengths, turns, width)
            s = np.concatenate([[0.0], np.cumsum(lengths)])
            holes, hole_to = [], []
            for i, node in enumerate(ring.tolist()):
                if closed and i == ring.size - 1:
                    break
                at = {node} | splice_of.get(node, set())
                other = set().union(*(partner.get(a, set()) for a in at))
                if not other:
                    continue
                through = at | other | set().union(*(splice_of.get(o, set()) for o in other))  # the bolt's parts
                whom = sorted({names[q] for o in through for q in node_rods.get(o, []) if q != r})
                holes.append((s[i], 0.0, hole_diameter))
                hole_to.append("+".join(whom))
            ends = [(0.0, int(ring[0])), (float(s[-1]), int(ring[-1]))] if not closed else []
            splices = tuple((si, "+".join(sorted(names[q] for o in splice_of[node] for q in node_rods.get(o, []))))
                            for si, node in ends if node in splice_of)
            out.append(Part(id=names[r], strip=strip, strip_name=f"S{strip:03d}", position=pos, rod=r,
                            length=float(s[-1]), width=width, outline=outline, centreline=centre, node_s=s,
                            holes=np.array(holes, float).reshape(-1, 3), hole_to=tuple(hole_to),
                            splices=splices, area=_area(outline), mass=float(mass[seq].sum()), nodes=ring))
    _place(out, margin)
    return out


def _place(parts: list[Part], margin: float) -> None:
    """Set each part's sheet offset: one row per strip, parts side by side, ``margin`` apart."""
    y = 0.0
    for strip in sorted({p.strip for p in parts}):
        row = [p for p in parts if p.strip == strip]
        lo = [p.outline.min(axis=0) for p in row]
        hi = [p.outline.max(axis=0) for p in row]
        x = 0.0
        for p, a, b in zip(row, lo, hi):
            p.offset = np.array([x - a[0], y - a[1]])
            x += b[0] - a[0] + margin
        y += max(b[1] - a[1] for a, b in zip(lo, hi)) + margin


# ------------------------------------------------------------------------------------- distinct shapes
def _key(p: Part, tol: float, holes: bool) -> tuple:
    """The part's shape as rounded integers, the same for its copies turned end for end or over."""
    c = p.centreline
    pts, hp = p.outline, p.hole_points()
    d = p.holes[:, 2:3] if holes else np.zeros((0, 1))
    # the frame at the part's end looking back: a part cut the other way round is the same piece
    t = c[-2] - c[-1]
    t /= np.linalg.norm(t)
    R_end = np.array([t, [-t[1], t[0]]])
    best = None
    for R, o in ((np.eye(2), np.zeros(2)), (R_end, c[-1])):
        for flip in (1.0, -1.0):  # seen from either face
            M = np.diag([1.0, flip]) @ R
            q = np.round((pts - o) @ M.T / tol).astype(np.int64)
            h = (np.round(np.column_stack([(hp - o) @ M.T, d]) / tol).astype(np.int64) if holes
                 else np.zeros((0, 3), np.int64))
            key = (tuple(sorted(map(tuple, q.tolist()))), tuple(sorted(map(tuple, h.tolist()))))
            best = key if best is None or key < best else best
    return best


def distinct(parts: list[Part], tol: float = DISTINCT_TOL, holes: bool = True) -> tuple[int, np.ndarray]:
    """(number of geometrically distinct parts, (len(parts),) the shape number of each, 0, 1, ... in order
    of first appearance): outlines (and with ``holes`` the hole centres and diameters) equal when rounded
    to ``tol`` [m], a part turned end for end or over counting as the same."""
    seen: dict[tuple, int] = {}
    idx = np.array([seen.setdefault(_key(p, tol, holes), len(seen)) for p in parts], np.int64)
    return len(seen), idx


@dataclass
class Summary:
    parts: int
    strips: int
    distinct_outlines: int
    distinct_parts: int
    """Outline and holes."""
    length: float
    """[m] all parts."""
    area: float
    """[m2]."""
    mass: float
    """[kg]."""


def summary(parts: list[Part], tol: float = DISTINCT_TOL) -> Summary:
    return Summary(len(parts), len({p.strip for p in parts}), distinct(parts, tol, holes=False)[0],
                   distinct(parts, tol)[0], float(sum(p.length for p in parts)),
                   float(sum(p.area for p in parts)), float(sum(p.mass for p in parts)))


# ------------------------------------------------------------------------------------------- writing
def _text_height(p: Part) -> float:
    return min(0.03, 0.25 * p.width)


def _label_place(p: Part) -> tuple[np.ndarray, float]:
    """(sheet position, rotation [deg]) of the part's label: on the centreline, along it, in the middle of
    the longest stretch between its ends and holes (so it is not engraved over a hole)."""
    stops = np.unique(np.concatenate([[0.0, p.length], p.holes[:, 0]]))
    k = int(np.argmax(np.diff(stops)))
    s = 0.5 * (stops[k] + stops[k + 1])
    a, b = p.point(s - 1e-3), p.point(s + 1e-3)
    return p.point(s) + p.offset, float(np.degrees(np.arctan2(b[1] - a[1], b[0] - a[0])))


def _splice_ticks(p: Part) -> list[tuple[np.ndarray, np.ndarray]]:
    """A short line on the centreline from each spliced end inwards (sheet coordinates)."""
    tick = min(0.25 * p.width, 0.5 * p.length)
    out = []
    for s, _ in p.splices:
        inward = tick if s < 0.5 * p.length else -tick
        out.append((p.point(s) + p.offset, p.point(s + inward) + p.offset))
    return out


def write_dxf(parts: list[Part], path: str | Path) -> Path:
    """One layer per strip: outlines as closed LWPOLYLINEs, holes as CIRCLEs (red), labels as TEXT, splice
    ends as short LINEs on the centreline (green); units metres ($INSUNITS = 6)."""
    try:
        import ezdxf
        from ezdxf.enums import TextEntityAlignment
    except ImportError:
        raise FabricationError("writing DXF needs the optional ezdxf package: pip install 'bendform[fabrication]'") \
            from None
    doc = ezdxf.new("R2010")
    doc.header["$INSUNITS"] = 6
    doc.header["$MEASUREMENT"] = 1
    msp = doc.modelspace()
    for name in sorted({p.strip_name for p in parts}):
        doc.layers.add(name)
    for p in parts:
        lay = {"layer": p.strip_name}
        msp.add_lwpolyline((p.outline + p.offset).tolist(), close=True, dxfattribs=lay)
        for (x, y), d in zip((p.hole_points() + p.offset).tolist(), p.holes[:, 2].tolist()):
            msp.add_circle((x, y), 0.5 * d, dxfattribs={**lay, "color": 1})
        for a, b in _splice_ticks(p):
            msp.add_line(a.tolist(), b.tolist(), dxfattribs={**lay, "color": 3})
        at, rot = _label_place(p)
        msp.add_text(p.label, height=_text_height(p), rotation=rot, dxfattribs=lay).set_placement(
            at.tolist(), align=TextEntityAlignment.MIDDLE_CENTER)
    path = Path(path)
    with outfile.replacing(path) as work:  # whole or not at all (OutputError on a full disk)
        doc.saveas(work)
    return path


def write_3dm(parts: list[Part], path: str | Path) -> Path:
    """One layer per strip: outlines as closed polylines, holes as circles, labels as text dots, splice ends
    as short lines; every object named after its part. Units metres."""
    try:
        import rhino3dm as r3
    except ImportError:
        raise FabricationError("writing .3dm files needs the optional rhino3dm package: "
                               "pip install 'bendform[fabrication]'") from None
    model = r3.File3dm()
    model.Settings.ModelUnitSystem = r3.UnitSystem.Meters
    layer: dict[str, int] = {}
    for name in sorted({p.strip_name for p in parts}):
        lay = r3.Layer()
        lay.Name = name
        layer[name] = model.Layers.Add(lay)
    P = lambda q: r3.Point3d(float(q[0]), float(q[1]), 0.0)
    for p in parts:
        a = r3.ObjectAttributes()
        a.LayerIndex = layer[p.strip_name]
        a.Name = p.id
        ring = p.outline + p.offset
        model.Objects.AddPolyline(r3.Polyline([P(q) for q in np.vstack([ring, ring[:1]])]), a)
        for q, d in zip(p.hole_points() + p.offset, p.holes[:, 2]):
            model.Objects.AddCircle(r3.Circle(P(q), 0.5 * float(d)), a)
        for u, w in _splice_ticks(p):
            model.Objects.AddLine(P(u), P(w), a)
        model.Objects.AddTextDot(p.label, P(_label_place(p)[0]), a)
    path = Path(path)
    with outfile.replacing(path) as work:
        if not model.Write(str(work), 7):
            raise OSError(errno.EIO, "rhino3dm could not write the file")
    return path


CSV_COLUMNS = ("id", "strip", "position", "label", "shape", "length_m", "width_m", "area_m2", "mass_kg",
               "holes", "hole_to", "splices", "sheet_x_m", "sheet_y_m", "outline")
"""holes: ``s v d`` of each hole [m], ``;``-separated; hole_to: what each joins, ``;``-separated; splices:
``s other`` of each spliced end; sheet_x/y: the part's flat-frame origin on the sheet; outline: ``u v`` of
each vertex in the part's flat frame, ``;``-separated."""


def _f(v: float) -> str:
    return f"{float(v):.17g}"


def write_parts_csv(parts: list[Part], path: str | Path, tol: float = DISTINCT_TOL) -> Path:
    """The parts list: a ``#`` summary line (parts, strips, distinct outlines and parts, totals), then one row
    per part (:data:`CSV_COLUMNS`), numbers in metres, square metres and kilograms at full precision."""
    s = summary(parts, tol)
    _, shape = distinct(parts, tol)
    path = Path(path)
    with outfile.replacing(path) as work, work.open("w", newline="") as fh:
        fh.write(f"# {s.parts} parts in {s.strips} strips; {s.distinct_outlines} distinct outlines, "
                 f"{s.distinct_parts} distinct parts (outline and holes, to {tol:g} m, turned end for end or "
                 f"over the same); total length {s.length:.6g} m, area {s.area:.6g} m2, mass {s.mass:.6g} kg\n")
        w = csv.writer(fh)
        w.writerow(CSV_COLUMNS)
        for p, k in zip(parts, shape):
            w.writerow([p.id, p.strip, p.position, p.label, int(k), _f(p.length), _f(p.width), _f(p.area),
                        _f(p.mass), ";".join(" ".join(map(_f, h)) for h in p.holes), ";".join(p.hole_to),
                        ";".join(f"{_f(si)} {o}" for si, o in p.splices), _f(p.offset[0]), _f(p.offset[1]),
                        ";".join(f"{_f(u)} {_f(v)}" for u, v in p.outline)])
    return path


def write_cut_files(parts: list[Part], folder: str | Path) -> dict[str, Path]:
    """``parts.dxf``, ``parts.3dm`` and ``parts.csv`` in ``folder`` (created), each written whole or not at
    all (:class:`sequencer.errors.OutputError` when it cannot be)."""
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:  # a file of that name, no permission
        raise outfile.error(folder, e) from None
    return {"dxf": write_dxf(parts, folder / "parts.dxf"), "3dm": write_3dm(parts, folder / "parts.3dm"),
            "csv": write_parts_csv(parts, folder / "parts.csv")}
