"""Curves, a section, a material, supports, support moves and joins -> a scenario (the Kangaroo-like path).

Each curve becomes one strip (a rod with a material frame, its wide face looking along ``normal``), divided
into ``segments`` equal segments with a node added at every support, move and join point that lies on it
(within ``tol``), so the points need not fall on the division. The scenario's stages are the construction
sequence a designer who bends strips has in mind:

1. ``supports``: the support points (and the start points of the moves) pinned; at a strip's end the pin also
   holds the strip's twist (a fork support: an arch pinned at both feet does not fall over about the line
   through them); joins whose two points coincide (strips crossing on the flat lattice) are pinned there.
2. ``move-supports`` (with moves): each moved support pushed from its point to its target in ``increments``
   steps, with an optional imperfection (``hint``, a vector [m]) telling the strips which way to buckle.
3. ``join`` (with joins whose points lie apart): the two nodes pulled together by a stiff link (a bolt).
4. ``self-weight`` (optional).

Nothing here solves: :func:`scenario` returns the scenario as a mapping and as YAML text.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


class StripsError(ValueError):
    """Input that cannot become a scenario; the message names the input and its item."""


@dataclass
class Strips:
    curves: list[np.ndarray]
    """(k, 3) [m] points along each curve (a polyline's vertices, or a dense sampling of a smooth curve)."""
    width: float
    """b [m]."""
    thickness: float
    """t [m]."""
    E: float
    """[Pa]."""
    G: float
    """[Pa]."""
    density: float
    """[kg/m3]."""
    strength: float | None = None
    """[Pa], for the utilisation; None: the utilisation output is |M| [N m]."""
    segments: int = 16
    normal: tuple[float, float, float] = (0.0, 0.0, 1.0)
    supports: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    move_from: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    move_to: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    join_a: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    join_b: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    hint: tuple[float, float, float] | None = None
    increments: int = 8
    self_weight: bool = True
    tol: float = 1e-3
    """[m] how far a support, move or join point may lie from a curve."""


def _project(points: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(distance, arclength) of the closest point of the polyline ``points`` (k,3) to each of ``q`` (p,3)."""
    a, b = points[:-1], points[1:]
    d = b - a
    L = np.linalg.norm(d, axis=1)
    s0 = np.concatenate([[0.0], np.cumsum(L)])[:-1]
    rel = q[:, None, :] - a[None]
    u = np.clip(np.einsum("psk,sk->ps", rel, d) / np.maximum(L * L, 1e-300), 0.0, 1.0)
    dist = np.linalg.norm(rel - u[..., None] * d[None], axis=2)
    best = np.argmin(dist, axis=1)
    rows = np.arange(q.shape[0])
    return dist[rows, best], s0[best] + u[rows, best] * L[best]


def _divide(points: np.ndarray, segments: int, forced: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(nodes (k,3), arclength (k,)) of ``points`` divided into ``segments`` equal parts, with a node at each
    arclength in ``forced``; a division point closer than a third of a segment to a forced one gives way."""
    L_seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(L_seg)])
    length = s[-1]
    h = length / segments
    regular = np.linspace(0.0, length, segments + 1)
    forced = np.unique(np.clip(forced, 0.0, length))
    forced = forced[(forced > 1e-9 * length) & (forced < length * (1 - 1e-9))]
    if forced.size:
        near = np.min(np.abs(regular[:, None] - forced[None]), axis=1) < h / 3
        near[[0, -1]] = False
        regular = regular[~near]
    at = np.unique(np.concatenate([regular, forced]))
    nodes = np.stack([np.interp(at, s, points[:, k]) for k in range(3)], axis=1)
    return nodes, at


def _v(a) -> list[float]:
    return [float(c) for c in a]


def _checked_curves(spec: Strips) -> list[np.ndarray]:
    """The strips' curves as arrays, after the counts and pairs of the inputs are checked."""
    if not spec.curves:
        raise StripsError("Curves: give at least one curve")
    if spec.segments < 1:
        raise StripsError(f"Segments: must be at least 1, got {spec.segments}")
    if spec.increments < 1:
        raise StripsError(f"Increments: must be at least 1, got {spec.increments}")
    for name, a, b in (("MoveFrom and MoveTo", spec.move_from, spec.move_to), ("JoinA and JoinB", spec.join_a,
                                                                                spec.join_b)):
        if len(a) != len(b):
            raise StripsError(f"{name}: give as many points in each ({len(a)} and {len(b)})")
    curves = []
    for k, c in enumerate(spec.curves):
        c = np.asarray(c, float)
        if c.ndim != 2 or c.shape[0] < 2 or not np.isfinite(c).all():
            raise StripsError(f"Curves item {k}: not a curve of at least 2 finite points")
        if np.linalg.norm(c[-1] - c[0]) <= spec.tol:
            raise StripsError(f"Curves item {k}: a closed curve; FormFindStrips takes open strips")
        curves.append(c)
    return curves


def _arclengths(spec: Strips, curves: list[np.ndarray], groups: list[tuple], allq: np.ndarray) -> np.ndarray:
    """on[i, c]: the arclength of point i (of ``allq``, the groups' points in order) on curve c, NaN where it is
    not on it (within ``spec.tol``); a point on no curve is refused, naming its group and item."""
    on = np.full((allq.shape[0], len(curves)), np.nan)
    nearest = np.full(allq.shape[0], np.inf)
    for c, pts in enumerate(curves):
        if allq.shape[0]:
            dist, s = _project(pts, allq)
            on[dist <= spec.tol, c] = s[dist <= spec.tol]
            nearest = np.minimum(nearest, dist)
    start = 0
    for name, q in groups:
        for i in range(q.shape[0]):
            if np.isnan(on[start + i]).all():
                raise StripsError(f"{name} item {i}: the point {np.round(q[i], 6).tolist()} lies on no curve (the "
                                  f"nearest is {nearest[start + i]:.4g} m away; Tolerance is {spec.tol:g} m)")
        start += q.shape[0]
    return on


def scenario(spec: Strips) -> tuple[dict, str]:
    """(the scenario as a mapping, its YAML text); :class:`StripsError` for input that cannot be one."""
    import yaml

    curves = _checked_curves(spec)
    groups = [("Supports", np.asarray(spec.supports, float).reshape(-1, 3)),
              ("MoveFrom", np.asarray(spec.move_from, float).reshape(-1, 3)),
              ("JoinA", np.asarray(spec.join_a, float).reshape(-1, 3)),
              ("JoinB", np.asarray(spec.join_b, float).reshape(-1, 3))]
    targets = np.asarray(spec.move_to, float).reshape(-1, 3)
    allq = np.concatenate([q for _, q in groups])
    on = _arclengths(spec, curves, groups, allq)

    rods, divisions = [], []
    for c, pts in enumerate(curves):
        forced = on[:, c][np.isfinite(on[:, c])]
        nodes, at = _divide(pts, spec.segments, forced)
        divisions.append(at)
        rods.append({"name": f"strip_{c}", "material": "strip", "section": "strip",
                     "points": [_v(p) for p in nodes], "rest": "straight", "normal": _v(spec.normal)})

    def nodes_at(i: int) -> list[tuple[int, int, bool]]:
        """(curve, node index, is an end) of every strip point ``i`` of allq lies on."""
        out = []
        for c in np.flatnonzero(np.isfinite(on[i])):
            k = int(np.argmin(np.abs(divisions[c] - on[i, c])))
            out.append((int(c), k, k in (0, divisions[c].size - 1)))
        return out

    sel = lambda c, k: f"strip_{c}.{k}"  # noqa: E731
    n_sup, n_move, n_join = (groups[0][1].shape[0], groups[1][1].shape[0], groups[2][1].shape[0])
    first_actions, ends, inner, moved = [], [], [], []
    for i in list(range(n_sup)) + list(range(n_sup, n_sup + n_move)):
        for c, k, end in nodes_at(i):
            s = sel(c, k)
            if s not in ends and s not in inner:
                (ends if end else inner).append(s)
    if ends:
        first_actions.append({"action": "pin", "nodes": ends, "twist": "fixed", "name": "supports"})
    if inner:
        first_actions.append({"action": "pin", "nodes": inner, "name": "inner-supports"})
    crossing, apart = [], []
    for j in range(n_join):
        ia, ib = n_sup + n_move + j, n_sup + n_move + n_join + j
        a_nodes, b_nodes = nodes_at(ia), nodes_at(ib)
        pair = next(((a, b) for a in a_nodes for b in b_nodes if a[0] != b[0]), None)
        if pair is None:
            raise StripsError(f"JoinA and JoinB item {j}: both points lie on the same strip only; a join couples "
                              f"two strips")
        (a, b) = pair
        (crossing if np.linalg.norm(allq[ia] - allq[ib]) <= spec.tol else apart).append(
            (sel(a[0], a[1]), sel(b[0], b[1])))
    if crossing:
        first_actions.append({"action": "join", "a": [a for a, _ in crossing], "b": [b for _, b in crossing],
                              "name": "crossings"})
    stages = [{"name": "supports", "actions": first_actions}] if first_actions else []
    for i in range(n_move):
        moved.append({"action": "move", "nodes": [sel(c, k) for c, k, _ in nodes_at(n_sup + i)],
                      "to": _v(targets[i]), "increments": int(spec.increments)})
    if moved:
        actions = []
        if spec.hint is not None and np.linalg.norm(spec.hint) > 0:
            h = np.asarray(spec.hint, float)
            actions.append({"action": "imperfection", "nodes": [f"strip_{c}" for c in range(len(curves))],
                            "direction": _v(h / np.linalg.norm(h)), "amplitude": float(np.linalg.norm(h))})
        stages.append({"name": "move-supports", "actions": actions + moved})
    if apart:
        stages.append({"name": "join", "actions": [{"action": "join", "a": [a for a, _ in apart],
                                                    "b": [b for _, b in apart], "name": "joins"}]})
    if spec.self_weight:
        stages.append({"name": "self-weight", "actions": [{"action": "self_weight", "g": [0.0, 0.0, -9.81]}]})
    if not stages:
        raise StripsError("Supports: give supports (or moves, joins or self-weight): there is nothing to solve")
    material = {"E": float(spec.E), "G": float(spec.G), "density": float(spec.density)}
    if spec.strength is not None:
        material["strength"] = float(spec.strength)
    data = {
        "name": "form-find-strips",
        "description": f"{len(curves)} strip(s) from Grasshopper (FormFindStrips), metres",
        "materials": {"strip": material},
        "sections": {"strip": {"type": "rectangle", "b": float(spec.width), "t": float(spec.thickness)}},
        "geometry": {"rods": rods},
        "solver": {"method": "newton"},
        "stages": stages,
    }
    text = ("# Built by bendform-hops (FormFindStrips) from Grasshopper curves; units: metres, newtons, pascals.\n"
            + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=120))
    return data, text
