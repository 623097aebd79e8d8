"""Joints between rods: what a join of two nodes adds to a model, and the record of it.

A **pinned** joint is a link (a zero-length penalty spring, ``Model.with_links``) between the two nodes,
or, for framed strips joined ``at: faces``, between points half each strip's thickness out along its face
normal (``Model.face_joins``): a bolt, the strips face to face. A **rigid** joint adds what locks the
relative rotation: between two framed rods a frame joint (``Model.with_frame_joints``: a hinge across the
two nodes with the bending and twist rigidities of the stiffer rod, stress-free in the shape it is made
in), between any other rods bracing bars between the joined nodes' rod neighbours.

``join`` builds one and returns the model with it and a :class:`Joint` (the indices of its links, bars
and frame joints), which the sequencer keeps under the join's name so that a later stage can remove it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .model import Model
from .terms import frame_joint_strains

RIGID_BARS_PER_JOIN = 8
"""At most this many bracing bars per pair of a rigid join (between the two nodes' rod neighbours)."""

RIGID_JOIN_FACTOR = 10.0
"""EA of the bars that lock a rigid join, as a multiple of the stiffest rod segment at the joined nodes."""

FRAME_JOINT_FACTOR = 1.0
"""Rigidities of a frame joint (two framed rods joined rigidly) as a multiple of the stiffer rod's: 1 makes
a splice exactly the continuous strip (a hinge like the rod's own over the same Voronoi length); at an
angle the joint converges to a rigid node as the rods are refined. (A factor 10 made each splice a rigid
stretch of 0.9 segment: a first-order error, 6 % in the pavilion's utilisation at 8 segments per piece.)"""


class JointError(ValueError):
    """A joint that cannot be built; ``field`` names what in the join's input is wrong ("at" or "type")."""

    def __init__(self, field: str, message: str):
        super().__init__(message)
        self.field = field


@dataclass(frozen=True)
class Joint:
    """One join: its kind and the model's elements it added (indices of links, bracing bars, frame joints)."""

    kind: str  # "pinned" or "rigid"
    links: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    bars: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    frame_joints: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))


def join(model: Model, x: np.ndarray, directors: np.ndarray | None, a: np.ndarray, b: np.ndarray,
         kind: str = "pinned", at: str = "centrelines") -> tuple[Model, Joint]:
    """The model with nodes ``a[i]`` and ``b[i]`` joined (``kind`` "pinned" or "rigid", ``at`` "centrelines"
    or "faces" for a pinned join of framed strips), at positions ``x`` and directors ``directors``; and the
    Joint. Raises :class:`JointError` where the joint cannot be built."""
    a, b = np.asarray(a, np.int64), np.asarray(b, np.int64)
    edges = offsets = None
    if at == "faces":
        try:
            edges, offsets = model.face_joins(np.column_stack([a, b]), x, directors)
        except ValueError as e:
            raise JointError("at", str(e)) from None
    model, links = model.with_links(np.column_stack([a, b]), edges=edges, offsets=offsets)
    if kind != "rigid":
        return model, Joint(kind, links=links)
    joints = np.zeros(0, np.int64)
    framed = np.zeros(a.size, bool)
    if model.framed:
        model, joints, framed = frame_joints(model, x, directors, a, b)
    # a frame joint locks the relative rotation of two framed rods (both bending axes and twist); bracing
    # bars are for the rest
    model, bars = bracing_bars(model, x, a[~framed], b[~framed])
    return model, Joint(kind, links=links, bars=bars, frame_joints=joints)


def frame_joints(model: Model, x: np.ndarray, directors: np.ndarray, a: np.ndarray, b: np.ndarray):
    """(model, frame joint indices, which pairs got one): rigid frame joints (Model.with_frame_joints) for
    the pairs (a, b) where both nodes lie on framed rods.

    At each node the frame edge ending there or the one starting there (reversed) is taken, the
    pair of the two rods' edges that turns least across the joint (so a splice is straight and a
    crossing takes its smaller angle).
    """
    t = model.edge_count
    inc = np.full(model.node_count, -1, np.int64)
    out = np.full(model.node_count, -1, np.int64)
    inc[model.edge_nodes[:, 1]] = np.arange(t)
    out[model.edge_nodes[:, 0]] = np.arange(t)
    X = model.layout.join(x, directors)
    tangent = model.edge_tangents(X)
    # side A (the segment into the joint): inc[a] as it runs (+1), or out[a] reversed (-1); side B (out of
    # it): out[b] (+1) or inc[b] reversed (-1)
    sides_a = [(inc[a], 1.0, 0), (out[a], -1.0, 1)]
    sides_b = [(out[b], 1.0, 1), (inc[b], -1.0, 0)]
    best = np.full(a.size, -np.inf)
    pick = np.zeros((a.size, 6))
    for ea, sa, ca in sides_a:  # four candidate pairs, each vectorised over the joints
        for eb, sb, cb in sides_b:
            ok = (ea >= 0) & (eb >= 0)
            cos = np.where(ok, np.einsum("ij,ij->i", sa * tangent[np.maximum(ea, 0)],
                                         sb * tangent[np.maximum(eb, 0)]), -np.inf)
            better = cos > best
            best = np.where(better, cos, best)
            far_a = model.edge_nodes[np.maximum(ea, 0), ca]
            far_b = model.edge_nodes[np.maximum(eb, 0), cb]
            pick[better] = np.column_stack([ea, np.full(a.size, sa), far_a, eb, np.full(a.size, sb), far_b])[better]
    keep = np.isfinite(best)
    if not keep.any():
        return model, np.zeros(0, np.int64), keep
    if np.any(best[keep] < -0.9):
        raise JointError("type", "a rigid frame joint turns by more than about 155 degrees between its two "
                                 "segments; join the strips where they meet at a smaller angle")
    pick, a, b = pick[keep], a[keep], b[keep]
    ea, sa, far_a, eb, sb, far_b = (pick[:, 0].astype(np.int64), pick[:, 1], pick[:, 2].astype(np.int64),
                                    pick[:, 3].astype(np.int64), pick[:, 4], pick[:, 5].astype(np.int64))
    nodes = np.column_stack([far_a, a, b, far_b])
    L = model.edge_rest_length
    l_bar = 0.5 * (L[ea] + L[eb])
    stiff = FRAME_JOINT_FACTOR * np.maximum(model.rod_stiffness[model.edge_rod[ea]],
                                           model.rod_stiffness[model.edge_rod[eb]])
    # stress-free in the shape it is made in
    rest = frame_joint_strains(model, X, nodes, np.column_stack([ea, eb]), np.column_stack([sa, sb]))
    model, joints = model.with_frame_joints(nodes, np.column_stack([ea, eb]), np.column_stack([sa, sb]), stiff, rest,
                                            l_bar)
    return model, joints, keep


def rod_neighbours(model: Model, node: int) -> list[int]:
    """The nodes next to ``node`` along every rod it lies on."""
    out: list[int] = []
    for r, nodes in enumerate(model.rod_node_list):
        hit = np.flatnonzero(nodes == node)
        for i in hit:
            for j in (i - 1, i + 1):
                if 0 <= j < len(nodes):
                    out.append(int(nodes[j]))
                elif model.rod_closed[r]:
                    out.append(int(nodes[j % len(nodes)]))
    return out


def bracing_bars(model: Model, x: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[Model, np.ndarray]:
    """Stiff bars between the rod neighbours of each joined pair: together with the link they lock rotation."""
    pairs, EA, area = [], [], []
    seg_EA, seg_A = np.zeros(model.node_count), np.zeros(model.node_count)
    rod_bars = model.bar_rod >= 0
    np.maximum.at(seg_EA, model.bar_nodes[rod_bars].ravel(), np.repeat(model.bar_EA[rod_bars], 2))
    np.maximum.at(seg_A, model.bar_nodes[rod_bars].ravel(), np.repeat(model.bar_area[rod_bars], 2))
    for i, j in zip(a, b):  # build-time loop over joints
        na, nb = rod_neighbours(model, int(i)) + [int(i)], rod_neighbours(model, int(j)) + [int(j)]
        for p in na:
            for q in nb:
                if (p, q) in ((int(i), int(j)),) or p == q:
                    continue
                if np.linalg.norm(x[p] - x[q]) > 1e-9:
                    pairs.append((p, q))
                    EA.append(RIGID_JOIN_FACTOR * max(seg_EA[int(i)], seg_EA[int(j)], 1e-300))
                    area.append(max(seg_A[int(i)], seg_A[int(j)], 1e-300))
    if not pairs:
        return model, np.zeros(0, np.int64)
    nodes = np.asarray(pairs, np.int64)
    L = np.linalg.norm(x[nodes[:, 1]] - x[nodes[:, 0]], axis=1)
    return model.with_bars(nodes, L, np.asarray(EA), np.asarray(area), np.zeros(len(L), bool),
                           names=["rigid-join"] * len(L))
