"""Contact between solid bodies: a barrier on the gap, continuous collision checks, clearance.

Every rod is a solid. A rod of round (or near-square) section is a **tube**
of diameter ``d`` (its section's extent across the first axis, 2 c) around
its centreline; a framed strip of width ``b`` and thickness ``t`` is a
**ribbon**: its mid-surface, the quads between ``fibres`` lines across its
width (offsets along the width axis d2 = tangent x d1, the outer ones at
+-(b - t) / 2), thickened by ``t / 2`` on either side (a slab with rounded
edges). Its contact primitives are its fibres' segments (edges, each a tube
of diameter ``t``) and its faces' triangles, which the vertices of every
other body touch (vertex-face pairs): two ribbons stacked face to face sit
``t`` apart whichever way they are offset, a ribbon on the ground ``t / 2``
above it. Bars and cables are not bodies. Rigid obstacles (``Obstacle``:
plane, cylinder, box) touch the bodies' vertices.

Contact is an energy (Incremental Potential Contact, Li et al. 2020, with
thickness as an offset of the distance as in C-IPC, Li et al. 2021): for
every pair of body segments, of a body vertex and a ribbon's face triangle, and
of a body vertex and an obstacle, with gap
``g = distance - (r_a + r_b)`` below the activation distance ``g_hat``::

    b(g) = -kappa (g - g_hat)^2 ln(g / g_hat)        (0 < g < g_hat; 0 beyond)

which is exactly zero beyond ``g_hat``, C2 at it, and infinite as the gap
closes, so a state the line search accepts never interpenetrates. The
distance of two segments is the minimum over their parameters (s, t); its
gradient is exact by the envelope theorem, and its Hessian is the exact
``F_xx - F_xu F_uu^-1 F_ux`` of that minimum over the parameters that are
not clamped (a point-point, point-segment or segment-segment distance).
Each pair's Hessian is projected to positive semi-definite (as IPC does) so
that contact never makes Newton's matrix indefinite.

The step filter (``max_step``) is additive continuous collision detection
(Li et al. 2021, ACCD): along the straight path of every vertex from one
state to the next, a pair's distance changes no faster than the sum of its
vertices' largest displacements, so advancing by ``(g - g_min) / l_p`` at a
time can never cross; a line search started at that fraction never lets
bodies pass through each other.

Ribbon vertices depend on the twist of their frame edge: their Jacobian is
taken at the current frame (the time-parallel frame of ``physics.terms.rods``
makes it exact to first order), and the Hessian through it is Gauss-Newton
(``J^T H J``). The broad phase is a k-d tree on segment centres
(``scipy.spatial.cKDTree``), so the work follows the pairs that come near.
Where nothing is near, a certificate made at a Newton iterate (``Contact._certify``)
answers the queries without a broad phase: the far pairs it lists and the floor of
their gaps, each rod's windows (its pairs close along it, held apart by its turn),
and anchors (states and straight paths checked in full), against which a query is
one comparison of coordinates (``Contact._nothing_near``); it is conservative (a gap
closes by at most twice the move of a segment end) and never answers for a pair
within its activation distance.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.sparse as sp

OBSTACLE_KINDS = ("plane", "cylinder", "box")


@dataclass(frozen=True, eq=False)
class Obstacle:
    """A rigid, fixed contact partner.

    kind: "plane" (``point`` on it, unit ``normal`` towards the free side), "cylinder" (infinite: ``point``
    on its axis, unit ``normal`` along the axis, ``radius``), or "box" (``point`` its centre,
    ``half_size`` (3,) along its ``axes``, rows of a (3, 3) rotation; the world axes by default).
    """

    kind: str
    point: np.ndarray
    normal: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    radius: float = 0.0
    half_size: np.ndarray = field(default_factory=lambda: np.zeros(3))
    axes: np.ndarray = field(default_factory=lambda: np.eye(3))
    name: str = "obstacle"
    friction: float | None = None
    """Coulomb's coefficient between the bodies and this obstacle (None: the scene's)."""

    def __post_init__(self) -> None:
        if self.kind not in OBSTACLE_KINDS:
            raise ValueError(f"obstacle {self.name!r}: kind must be one of {', '.join(OBSTACLE_KINDS)}, got "
                             f"{self.kind!r}")
        object.__setattr__(self, "point", np.asarray(self.point, float).reshape(3))
        n = np.asarray(self.normal, float).reshape(3)
        size = float(np.linalg.norm(n))
        if not (np.isfinite(size) and size > 0):
            raise ValueError(f"obstacle {self.name!r}: its normal (axis) must be a non-zero vector")
        object.__setattr__(self, "normal", n / size)
        object.__setattr__(self, "half_size", np.asarray(self.half_size, float).reshape(3))
        object.__setattr__(self, "axes", np.asarray(self.axes, float).reshape(3, 3))
        if self.kind == "cylinder" and not self.radius > 0:
            raise ValueError(f"obstacle {self.name!r}: a cylinder needs a positive radius, got {self.radius}")
        if self.kind == "box" and not np.all(self.half_size > 0):
            raise ValueError(f"obstacle {self.name!r}: a box needs positive half sizes, got {self.half_size}")

    def signed_distance(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(s (v,), grad (v, 3), hess (v, 3, 3)): signed distance of points p (v, 3) [m] from the surface
        (negative inside), its gradient and Hessian."""
        v = p.shape[0]
        hess = np.zeros((v, 3, 3))
        if self.kind == "plane":
            s = (p - self.point) @ self.normal
            return s, np.broadcast_to(self.normal, (v, 3)).copy(), hess
        if self.kind == "cylinder":
            q = p - self.point
            a = self.normal
            r = q - np.outer(q @ a, a)
            rho = np.sqrt(np.einsum("ij,ij->i", r, r))
            rho = np.maximum(rho, 1e-300)
            u = r / rho[:, None]
            hess = (np.eye(3) - np.outer(a, a))[None] - u[:, :, None] * u[:, None, :]
            return rho - self.radius, u, hess / rho[:, None, None]
        A = self.axes
        q = (p - self.point) @ A.T
        excess = np.abs(q) - self.half_size
        outside = np.any(excess > 0, axis=1)
        w = np.sign(q) * np.maximum(excess, 0.0)
        dist_out = np.sqrt(np.einsum("ij,ij->i", w, w))
        k = np.argmax(excess, axis=1)
        s = np.where(outside, dist_out, excess[np.arange(v), k])
        g_local = np.zeros((v, 3))
        safe = np.maximum(dist_out, 1e-300)
        g_local[outside] = w[outside] / safe[outside, None]
        inside = ~outside
        g_local[inside, k[inside]] = np.sign(q[inside, k[inside]])
        act = (excess > 0).astype(float)
        h_local = (act[:, :, None] * np.eye(3)[None] - g_local[:, :, None] * g_local[:, None, :]) / safe[:, None, None]
        h_local[inside] = 0.0
        return s, g_local @ A, np.einsum("ai,vab,bj->vij", A, h_local, A)


@dataclass(frozen=True, eq=False)
class ContactBodies:
    """The bodies of a model as contact primitives (built by ``contact_bodies``; frozen arrays).

    Segments: ``segment_nodes`` (s, 2) nodes a, b; ``segment_edge`` (s,) frame edge whose director moves the
    segment (-1 for tubes); ``segment_offset`` (s,) [m] offset along the width axis d2 (0 for tubes and
    centre fibres); ``segment_radius`` (s,) [m]; ``segment_rod`` (s,); ``segment_arc`` (s, 2) [m] the arc
    length of its ends along its rod; ``segment_reach`` (s,) [m] the arc distance along the same rod within
    which two segments never interact (their neighbours in the rod); ``segment_joint`` (s, j) sparse: the
    joints (links, shared nodes, frame joints) a segment lies near, pairs sharing one are excluded.
    Vertices for obstacles: ``vertex_segment`` (v,) and ``vertex_end`` (v,) 0 or 1.
    """

    segment_nodes: np.ndarray
    segment_edge: np.ndarray
    segment_offset: np.ndarray
    segment_radius: np.ndarray
    segment_rod: np.ndarray
    segment_arc: np.ndarray
    segment_reach: np.ndarray
    segment_joint: sp.csr_matrix
    vertex_segment: np.ndarray
    vertex_end: np.ndarray
    segment_chain: np.ndarray = None
    """(s,) int: segments of one chain (a rod's centreline, or one fibre of a ribbon) share a number and
    follow each other in order."""
    segment_open: np.ndarray = None
    """(s,) bool: the segment's rod is not a closed loop."""
    rod_body: tuple[str, ...] = ()
    """(r,) per rod: "tube d=...", "ribbon b x t, k fibres" or "none (...)", in words."""
    element_segments: np.ndarray = None
    """(e, f) int: the elements of the bodies (a tube's segment; a ribbon's frame edge) and their segments
    (a ribbon's fibres), padded with -1; the broad phase finds pairs of elements, then of their parts."""
    element_triangles: np.ndarray = None
    """(e, 2 (f - 1)) int: each element's face triangles, padded with -1."""
    element_vertices: np.ndarray = None
    """(e, 2 f) int: each element's vertices (both ends of each of its segments), padded with -1."""
    element_half_width: np.ndarray = None
    """(e,) [m]: the largest offset of an element's fibres from its centreline (0 for tubes)."""
    segment_element: np.ndarray = None
    """(s,) int: the element of each segment."""
    quad_segments: np.ndarray = None
    """(q, 2) int: the faces of the ribbons, one quad per frame edge between two neighbouring fibres: the
    segments (lo, hi) of those fibres; each quad is two triangles (``triangle_corners``)."""

    @cached_property
    def triangle_corners(self) -> np.ndarray:
        """(t, 3, 2) int: each face triangle's corners as (segment, end): quad k gives triangles 2k
        (lo.0, lo.1, hi.1) and 2k + 1 (lo.0, hi.1, hi.0)."""
        q = self.quad_segments if self.quad_segments is not None else np.zeros((0, 2), np.int64)
        lo, hi = q[:, 0], q[:, 1]
        zero, one = np.zeros_like(lo), np.ones_like(lo)
        t1 = np.stack([np.column_stack([lo, zero]), np.column_stack([lo, one]), np.column_stack([hi, one])], axis=1)
        t2 = np.stack([np.column_stack([lo, zero]), np.column_stack([hi, one]), np.column_stack([hi, zero])], axis=1)
        return np.stack([t1, t2], axis=1).reshape(-1, 3, 2)

    @property
    def triangle_count(self) -> int:
        return int(self.triangle_corners.shape[0])

    @property
    def segment_count(self) -> int:
        return int(self.segment_nodes.shape[0])

    @cached_property
    def joint_table(self) -> np.ndarray:
        """(s, k) the joints each segment lies near, dense and padded with -1 (k is small: a segment is near
        the few joints within its reach)."""
        S = self.segment_joint.tocsr()
        counts = np.diff(S.indptr)
        k = int(counts.max()) if counts.size else 0
        J = np.full((self.segment_count, k), -1, np.int64)
        if k:
            rows = np.repeat(np.arange(self.segment_count), counts)
            col = np.arange(S.indices.size) - np.repeat(S.indptr[:-1], counts)
            J[rows, col] = S.indices
        return J


@dataclass(frozen=True)
class ContactSettings:
    """Contact options of a scene.

    enabled: contact acts (otherwise only the clearance is reported). activation: the barrier's
    activation distance g_hat as a fraction of each pair's contact distance r_a + r_b (the largest error
    of a contact gap). stiffness: barrier stiffness kappa [N/m]; None adapts it to the scene's force
    scale (kappa g_hat = force scale: a contact force of that size sits at about half of g_hat).
    fibres: lines across a ribbon's width (its edges, and between them the lines that divide its faces; 1: a
    ribbon is a tube of diameter t along its centreline). self_contact: a rod touches itself. friction: Coulomb's
    coefficient between bodies (obstacles may have their own). slip: the sliding distance, as a fraction of
    the contact distance, below which friction is smoothed from stick to slip (IPC's epsilon_v h).
    """

    enabled: bool = True
    activation: float = 1e-2
    stiffness: float | None = None
    fibres: int = 2
    self_contact: bool = True
    friction: float = 0.0
    slip: float = 1e-3


def _rod_arc(P: np.ndarray, nodes: np.ndarray, closed: bool) -> tuple[np.ndarray, float]:
    seq = np.append(nodes, nodes[0]) if closed else nodes
    L = np.linalg.norm(np.diff(P[seq], axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(L)]), float(L.sum())


def _joints(model, seg_nodes: np.ndarray, seg_rod: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(joint node pairs (j, 2), joint id of each): links, frame joints and nodes shared by two rods'
    segments (a shared node is a joint with itself); joints that share a node are one joint (a bolt through
    a splice joins three or four rods at one place)."""
    pairs = [model.link_nodes[model.link_active]] if model.link_count else []
    if model.joint_nodes is not None and model.joint_count:
        pairs.append(model.joint_nodes[model.joint_active][:, 1:3])
    joint_nodes = np.concatenate(pairs) if pairs else np.zeros((0, 2), np.int64)
    node_rods = np.zeros(model.node_count, np.int64)
    np.add.at(node_rods, np.unique(np.column_stack([seg_nodes.ravel(), np.repeat(seg_rod, 2)]), axis=0)[:, 0], 1)
    shared = np.flatnonzero(node_rods > 1)
    joint_nodes = np.vstack([joint_nodes, np.column_stack([shared, shared])])
    if not joint_nodes.size:
        return joint_nodes, np.zeros(0, np.int64)
    from scipy.sparse.csgraph import connected_components

    graph = sp.coo_matrix((np.ones(joint_nodes.shape[0]), (joint_nodes[:, 0], joint_nodes[:, 1])),
                          shape=(model.node_count, model.node_count))
    _, component = connected_components(graph, directed=False)
    return joint_nodes, component[joint_nodes[:, 0]]


def _element_arrays(elements: list[tuple], segment_vertices: np.ndarray, s: int) -> tuple:
    """(element segments, triangles, half widths, vertices; each segment's element) of the elements (a tube's
    segment, or one frame edge of a ribbon with all its fibres' segments and faces), padded with -1."""
    width_f = max(e[0].shape[1] for e in elements)
    n_tri = max(2 * (width_f - 1), 0)
    el_seg = np.concatenate([np.pad(e[0], ((0, 0), (0, width_f - e[0].shape[1])), constant_values=-1)
                             for e in elements])
    el_tri = np.concatenate([np.pad(e[1], ((0, 0), (0, n_tri - e[1].shape[1])), constant_values=-1)
                             for e in elements])
    el_half = np.concatenate([e[2] for e in elements])
    el_vert = segment_vertices[np.where(el_seg >= 0, el_seg, el_seg[:, :1])].reshape(el_seg.shape[0], -1)
    el_vert = np.where(np.repeat(el_seg >= 0, 2, axis=1), el_vert, -1)
    seg_el = np.zeros(s, np.int64)
    rows = np.repeat(np.arange(el_seg.shape[0]), el_seg.shape[1]).reshape(el_seg.shape)
    seg_el[el_seg[el_seg >= 0]] = rows[el_seg >= 0]
    return el_seg, el_tri, el_half, el_vert, seg_el


def contact_bodies(model, settings: ContactSettings | None = None) -> ContactBodies | None:
    """The contact primitives of a model's rods (None when no rod is a body)."""
    settings = settings or ContactSettings()
    P = model.node_position0
    thickness = model.rod_thickness
    width = model.rod_width
    framed = model.rod_framed
    n = model.node_count
    if model.edge_nodes is not None and model.edge_nodes.size:
        edge_key = model.edge_nodes[:, 0] * n + model.edge_nodes[:, 1]
        edge_order = np.argsort(edge_key)
        edge_sorted = edge_key[edge_order]

    def edges_of(a, b):
        """The frame edge running from node a to node b (-1 for none), vectorised."""
        key = a * n + b
        at = np.minimum(np.searchsorted(edge_sorted, key), edge_sorted.size - 1)
        return np.where(edge_sorted[at] == key, edge_order[at], -1)

    blocks, words, quads, elements = [], [], [], []
    start = quad_start = 0
    for r, nodes in enumerate(model.rod_node_list):
        closed = bool(model.rod_closed[r])
        arc, length = _rod_arc(P, nodes, closed)
        seq = np.append(nodes, nodes[0]) if closed else nodes
        a, b = seq[:-1], seq[1:]
        k = a.size
        t, w = float(thickness[r]), float(width[r])
        ribbon = bool(framed[r]) and w > 1.5 * t
        if ribbon:
            f = max(1, int(settings.fibres))
            offsets = np.linspace(-(w - t) / 2, (w - t) / 2, f) if f > 1 else np.zeros(1)
            edges = edges_of(a, b)
            radius = t / 2
            words.append(f"ribbon {w * 1e3:.4g} x {t * 1e3:.4g} mm ({f} fibre{'s' if f != 1 else ''})")
        else:
            offsets = np.zeros(1)
            edges = np.full(k, -1, np.int64)
            radius = t / 2
            words.append(f"tube d = {t * 1e3:.4g} mm")
        # neighbours along the rod never touch: within pi times its thickness (or width) a rod cannot fold
        # back onto itself, and a segment's neighbour's neighbour is never a contact partner
        seg_len = np.diff(arc)
        reach = max(np.pi * max(2 * radius, w if ribbon else 0.0), 1.5 * float(seg_len.max()), 1e-12)
        f = offsets.size
        segs = start + np.arange(k)[:, None] + k * np.arange(f)[None, :]  # (k, f) the element's fibre segments
        if ribbon and f > 1:
            # the faces between neighbouring fibres (segments start + m k + q and start + (m + 1) k + q)
            lo = start + np.arange((f - 1) * k)
            quads.append(np.column_stack([lo, lo + k]))
            quad = quad_start + np.arange(k)[:, None] + k * np.arange(f - 1)[None, :]
            tris = np.stack([2 * quad, 2 * quad + 1], axis=2).reshape(k, -1)
            quad_start += (f - 1) * k
        else:
            tris = np.zeros((k, 0), np.int64)
        elements.append((segs, tris, np.full(k, float(np.abs(offsets).max()))))
        start += f * k
        for o in offsets:
            blocks.append(dict(chain=np.full(k, len(blocks), np.int64), open=np.full(k, not closed),
                               nodes=np.column_stack([a, b]), edge=edges if ribbon else np.full(k, -1, np.int64),
                               offset=np.full(k, o), radius=np.full(k, radius), rod=np.full(k, r, np.int64),
                               arc=np.column_stack([arc[:-1], arc[1:]]), reach=np.full(k, reach),
                               length=np.full(k, length), closed=np.full(k, closed)))
    if not blocks:
        return None
    cat = {key: np.concatenate([bl[key] for bl in blocks]) for key in blocks[0]}
    seg_nodes = cat["nodes"]
    s = seg_nodes.shape[0]
    joint_nodes, joint_id = _joints(model, seg_nodes, cat["rod"])
    S = _near_joints(seg_nodes, cat, joint_nodes, model.node_count, joint_id)
    verts = _unique_vertices(seg_nodes, cat["edge"], cat["offset"])
    el_seg, el_tri, el_half, el_vert, seg_el = _element_arrays(elements, verts[2], s)
    return ContactBodies(segment_nodes=seg_nodes, segment_edge=cat["edge"], segment_offset=cat["offset"],
                         segment_radius=cat["radius"], segment_rod=cat["rod"], segment_arc=cat["arc"],
                         segment_reach=cat["reach"], segment_joint=S, vertex_segment=verts[0],
                         vertex_end=verts[1], segment_chain=cat["chain"], segment_open=cat["open"],
                         rod_body=tuple(words),
                         quad_segments=np.concatenate(quads).astype(np.int64) if quads else np.zeros((0, 2), np.int64),
                         element_segments=el_seg, element_triangles=el_tri, element_vertices=el_vert,
                         element_half_width=el_half, segment_element=seg_el)


def _near_joints(seg_nodes, cat, joint_nodes, n, joint_id=None) -> sp.csr_matrix:
    """(s, g) incidence: segment lies within its reach (arc length) of a node of joint group g on its own rod
    (``joint_id`` (j,) the group of each joint; default each joint its own)."""
    s = seg_nodes.shape[0]
    if not joint_nodes.size:
        return sp.csr_matrix((s, 0))
    j = joint_nodes.shape[0]
    # every segment touching a joint node, then its arc neighbourhood on the same rod
    rows, cols = [], []
    node_joint = sp.csr_matrix((np.ones(2 * j), (joint_nodes.ravel(), np.repeat(np.arange(j), 2))), shape=(n, j))
    node_joint.data[:] = 1.0
    touch = (sp.csr_matrix((np.ones(s), (np.arange(s), seg_nodes[:, 0])), shape=(s, n))
             + sp.csr_matrix((np.ones(s), (np.arange(s), seg_nodes[:, 1])), shape=(s, n))) @ node_joint
    touch = touch.tocoo()
    seg_t, joint_t = touch.row, touch.col
    if not seg_t.size:
        return sp.csr_matrix((s, j))
    # the arc position of the joint on the touching segment's rod: the end it touches
    ends = cat["arc"][seg_t]
    a_node = seg_nodes[seg_t, 0]
    at_a = (a_node == joint_nodes[joint_t, 0]) | (a_node == joint_nodes[joint_t, 1])
    centre = np.where(at_a, ends[:, 0], ends[:, 1])
    rod = cat["rod"][seg_t]
    # segments of the same rod within reach of that arc position: one sorted key, rods far apart on it
    order = np.lexsort((cat["arc"][:, 0], cat["rod"]))
    rods_sorted = cat["rod"][order]
    arc_sorted = cat["arc"][order]
    reach = cat["reach"][seg_t]
    stride = 2.0 * float(cat["arc"].max() + cat["reach"].max()) + 1.0
    lo = np.searchsorted(rods_sorted * stride + arc_sorted[:, 1], rod * stride + centre - reach, side="left")
    hi = np.searchsorted(rods_sorted * stride + arc_sorted[:, 0], rod * stride + centre + reach, side="right")
    counts = np.maximum(hi - lo, 0)
    idx = np.repeat(lo, counts) + (np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts))
    rows.append(order[idx])
    cols.append(np.repeat(joint_t, counts))
    r = np.concatenate(rows)
    c = np.concatenate(cols)
    if joint_id is not None:
        c = joint_id[c]
        j = int(joint_id.max()) + 1 if joint_id.size else 0
    M = sp.csr_matrix((np.ones(r.size), (r, c)), shape=(s, max(j, 1)))
    M.data[:] = 1.0
    return M


def _unique_vertices(seg_nodes, seg_edge, seg_offset):
    """(segment, end) of one representative per distinct vertex: a tube node once, a ribbon fibre's end
    on each of its segments (each segment's end carries its own director's offset); and (s, 2) the vertex
    of each segment end."""
    s = seg_nodes.shape[0]
    seg = np.repeat(np.arange(s), 2)
    end = np.tile([0, 1], s)
    node = seg_nodes.ravel()
    tube = np.repeat((seg_edge < 0) & (seg_offset == 0), 2)
    key = np.where(tube, node, -1 - np.arange(2 * s))
    _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    order = np.argsort(first)
    rank = np.empty(order.size, np.int64)
    rank[order] = np.arange(order.size)
    first = first[order]
    return seg[first], end[first], rank[inverse.ravel()].reshape(s, 2)


# ---------------------------------------------------------------- geometry of the primitives
def _cross_matrix(v: np.ndarray) -> np.ndarray:
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


class _Frame:
    """Segment end points of the bodies at coordinates X and their Jacobians (s, 2, 3, 7)."""

    def __init__(self, bodies: ContactBodies, X: np.ndarray, n: int, edge_rest_length, jacobian: bool = True):
        a, b = bodies.segment_nodes[:, 0], bodies.segment_nodes[:, 1]
        pa, pb = X[a], X[b]
        off = bodies.segment_offset
        ribbon = bodies.segment_edge >= 0
        self.ends = np.stack([pa, pb], axis=1)
        self.J = None
        if not ribbon.any():
            if jacobian:
                J = np.zeros((a.size, 2, 3, 7))
                J[:, 0, :, 0:3] = np.eye(3)
                J[:, 1, :, 3:6] = np.eye(3)
                self.J = J
            return
        e = bodies.segment_edge[ribbon]
        d1 = X[n + e]
        edge = pb[ribbon] - pa[ribbon]
        length = np.sqrt(np.einsum("ij,ij->i", edge, edge))
        t = edge / length[:, None]
        d2 = np.cross(t, d1)
        o = off[ribbon]
        shift = o[:, None] * d2
        self.ends[ribbon] += shift[:, None, :]
        if not jacobian:
            return
        J = np.zeros((a.size, 2, 3, 7))
        J[:, 0, :, 0:3] = np.eye(3)
        J[:, 1, :, 3:6] = np.eye(3)
        # d(d2) = dt x d1 = -[d1]x P_t (dxb - dxa) / |e|;  d(d2)/d(turn) = -d1 / l_rest
        P_t = np.eye(3)[None] - t[:, :, None] * t[:, None, :]
        K = -(o / length)[:, None, None] * (_cross_matrix(d1) @ P_t)
        dturn = -(o / edge_rest_length[e])[:, None] * d1
        for end in (0, 1):
            J[ribbon, end, :, 0:3] -= K
            J[ribbon, end, :, 3:6] += K
            J[ribbon, end, :, 6] = dturn
        self.J = J


def _segment_dofs(bodies: ContactBodies, n: int) -> np.ndarray:
    """(s, 7) flat coordinate indices of each segment's stencil: node a, node b, its director's turn."""
    a, b = bodies.segment_nodes[:, 0], bodies.segment_nodes[:, 1]
    e = bodies.segment_edge
    dofs = np.column_stack([3 * a, 3 * a + 1, 3 * a + 2, 3 * b, 3 * b + 1, 3 * b + 2,
                            np.where(e >= 0, 3 * (n + e), -1)])
    return dofs


def segment_distance(p0, p1, q0, q1):
    """Closest points of segments p0-p1 and q0-q1 (each (k, 3)): (dist, s, t, free_s, free_t).

    Ericson, Real-Time Collision Detection (2005), 5.1.9, vectorised. free_s / free_t: the parameter lies
    strictly inside (0, 1) and the segments are not parallel (else it is held at its clamped value).
    """
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a = np.einsum("ij,ij->i", d1, d1)
    e = np.einsum("ij,ij->i", d2, d2)
    f = np.einsum("ij,ij->i", d2, r)
    c = np.einsum("ij,ij->i", d1, r)
    bb = np.einsum("ij,ij->i", d1, d2)
    denom = a * e - bb * bb
    parallel = denom <= 1e-10 * a * e
    s = np.where(parallel, 0.0, np.clip((bb * f - c * e) / np.where(parallel, 1.0, denom), 0.0, 1.0))
    t = (bb * s + f) / e
    low, high = t < 0, t > 1
    t = np.clip(t, 0.0, 1.0)
    s = np.where(low, np.clip(-c / a, 0.0, 1.0), np.where(high, np.clip((bb - c) / a, 0.0, 1.0), s))
    delta = (p0 + s[:, None] * d1) - (q0 + t[:, None] * d2)
    dist = np.sqrt(np.einsum("ij,ij->i", delta, delta))
    free_s = (s > 0) & (s < 1) & ~parallel
    free_t = (t > 0) & (t < 1)
    return dist, s, t, free_s, free_t, delta


def _distance_derivatives(p0, p1, q0, q1):
    """(dist (k,), grad (k, 12), hess (k, 12, 12)) of the segment-segment distance over (p0, p1, q0, q1).

    The distance is min over (s, t) of |A(s) - B(t)|; with F = |A - B|^2 and u the parameters strictly inside
    their range, d^2 D/dx^2 = F_xx - F_xu F_uu^-1 F_ux (the envelope of the minimum).
    """
    dist, s, t, fs, ft, delta = segment_distance(p0, p1, q0, q1)
    k = s.size
    ea, eb = p1 - p0, q1 - q0
    w = np.column_stack([1 - s, s, -(1 - t), -t])  # delta = sum_i w_i x_i
    I3 = np.eye(3)
    gradD = 2.0 * (w[:, :, None] * delta[:, None, :]).reshape(k, 12)
    Fxx = 2.0 * np.einsum("ki,kj,ab->kiajb", w, w, I3).reshape(k, 12, 12)
    # F_xu columns: d/dx of dF/ds = 2 delta.ea and of dF/dt = -2 delta.eb
    Fxs = 2.0 * (w[:, :, None] * ea[:, None, :] + np.array([-1.0, 1.0, 0.0, 0.0])[None, :, None] * delta[:, None, :])
    Fxt = -2.0 * (w[:, :, None] * eb[:, None, :] + np.array([0.0, 0.0, -1.0, 1.0])[None, :, None] * delta[:, None, :])
    Fxu = np.stack([Fxs.reshape(k, 12) * fs[:, None], Fxt.reshape(k, 12) * ft[:, None]], axis=2)  # (k, 12, 2)
    aa = np.einsum("ij,ij->i", ea, ea)
    bb = np.einsum("ij,ij->i", eb, eb)
    ab = np.einsum("ij,ij->i", ea, eb)
    Fuu = np.empty((k, 2, 2))
    Fuu[:, 0, 0] = np.where(fs, 2 * aa, 1.0)
    Fuu[:, 1, 1] = np.where(ft, 2 * bb, 1.0)
    Fuu[:, 0, 1] = Fuu[:, 1, 0] = np.where(fs & ft, -2 * ab, 0.0)
    HD = Fxx - Fxu @ np.linalg.solve(Fuu, np.transpose(Fxu, (0, 2, 1)))
    safe = np.maximum(dist, 1e-300)
    grad = gradD / (2 * safe[:, None])
    hess = HD / (2 * safe[:, None, None]) - grad[:, :, None] * grad[:, None, :] / safe[:, None, None]
    return dist, grad, hess


def point_triangle_distance(p, a, b, c):
    """Closest point of triangles a b c to points p (each (k, 3)): (dist, weights (k, 3) of a, b, c, region).

    Ericson, Real-Time Collision Detection (2005), 5.1.5, vectorised. region: 0 inside the face, 1 on edge
    ab, 2 on edge ac, 3 on edge bc, 4 / 5 / 6 at corner a / b / c.
    """
    dot = lambda x, y: np.einsum("ij,ij->i", x, y)
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = dot(ab, ap), dot(ac, ap)
    bp = p - b
    d3, d4 = dot(ab, bp), dot(ac, bp)
    cp = p - c
    d5, d6 = dot(ab, cp), dot(ac, cp)
    vc = d1 * d4 - d3 * d2
    vb = d5 * d2 - d1 * d6
    va = d3 * d6 - d5 * d4
    at_a = (d1 <= 0) & (d2 <= 0)
    at_b = (d3 >= 0) & (d4 <= d3)
    on_ab = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
    at_c = (d6 >= 0) & (d5 <= d6)
    on_ac = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
    on_bc = (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0)
    region = np.select([at_a, at_b, on_ab, at_c, on_ac, on_bc], [4, 5, 1, 6, 2, 3], 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        u_ab = d1 / (d1 - d3)
        v_ac = d2 / (d2 - d6)
        s_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        den = 1.0 / (va + vb + vc)
        v_in, w_in = vb * den, vc * den
    k = p.shape[0]
    W = np.zeros((k, 3))
    W[region == 4, 0] = 1.0
    W[region == 5, 1] = 1.0
    W[region == 6, 2] = 1.0
    m = region == 1
    W[m, 0], W[m, 1] = 1 - u_ab[m], u_ab[m]
    m = region == 2
    W[m, 0], W[m, 2] = 1 - v_ac[m], v_ac[m]
    m = region == 3
    W[m, 1], W[m, 2] = 1 - s_bc[m], s_bc[m]
    m = region == 0
    W[m, 0], W[m, 1], W[m, 2] = 1 - v_in[m] - w_in[m], v_in[m], w_in[m]
    delta = p - (W[:, 0:1] * a + W[:, 1:2] * b + W[:, 2:3] * c)
    return np.sqrt(dot(delta, delta)), W, region, delta


# the free parameters of each region of point_triangle_distance, as the derivative of the weights of
# (p, a, b, c) in delta = p - C with respect to each (at most two; zero rows: not free)
_PT_FREE = np.zeros((7, 2, 4))
_PT_FREE[0, 0] = _PT_FREE[1, 0] = [0, 1, -1, 0]   # u along ab (inside, edge ab)
_PT_FREE[0, 1] = _PT_FREE[2, 1] = [0, 1, 0, -1]   # v along ac (inside, edge ac)
_PT_FREE[3, 0] = [0, 0, 1, -1]                    # along bc


def _point_triangle_derivatives(p, a, b, c):
    """(dist (k,), grad (k, 12), hess (k, 12, 12)) of the point-triangle distance over (p, a, b, c): the
    envelope of min over the triangle's parameters, as in ``_distance_derivatives``."""
    dist, Wt, region, delta = point_triangle_distance(p, a, b, c)
    k = dist.size
    W = np.column_stack([np.ones(k), -Wt])  # delta = sum_i W_i x_i
    X = np.stack([p, a, b, c], axis=1)  # (k, 4, 3)
    I3 = np.eye(3)
    gradD = 2.0 * (W[:, :, None] * delta[:, None, :]).reshape(k, 12)
    Fxx = 2.0 * np.einsum("ki,kj,ab->kiajb", W, W, I3).reshape(k, 12, 12)
    om = _PT_FREE[region]  # (k, 2, 4)
    free = np.any(om != 0, axis=2)  # (k, 2)
    Dm = np.einsum("kmi,kic->kmc", om, X)  # (k, 2, 3): d delta / d q_m
    Fxq = 2.0 * (W[:, None, :, None] * Dm[:, :, None, :] + om[:, :, :, None] * delta[:, None, None, :])
    Fxq = Fxq.reshape(k, 2, 12).transpose(0, 2, 1)  # (k, 12, 2)
    Fqq = 2.0 * np.einsum("kmc,knc->kmn", Dm, Dm)
    Fqq = np.where(free[:, :, None] & free[:, None, :], Fqq, 0.0)
    Fqq[:, 0, 0] = np.where(free[:, 0], Fqq[:, 0, 0], 1.0)
    Fqq[:, 1, 1] = np.where(free[:, 1], Fqq[:, 1, 1], 1.0)
    HD = Fxx - Fxq @ np.linalg.solve(Fqq, np.transpose(Fxq, (0, 2, 1)))
    safe = np.maximum(dist, 1e-300)
    grad = gradD / (2 * safe[:, None])
    hess = HD / (2 * safe[:, None, None]) - grad[:, :, None] * grad[:, None, :] / safe[:, None, None]
    return dist, grad, hess


def barrier(g: np.ndarray, g_hat: np.ndarray, kappa: float, order: int = 0) -> np.ndarray:
    """IPC barrier b(g) = -kappa (g - g_hat)^2 ln(g / g_hat) for 0 < g < g_hat (0 beyond), or its
    first (order 1) or second (order 2) derivative in g; inf (order 0) for g <= 0."""
    if order:
        # a gap closed (a state between two others, which only the energy's infinity may refuse): the
        # derivatives of the nearest open one, huge but finite
        g = np.maximum(g, 1e-9 * g_hat)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = g - g_hat
        lg = np.log(g / g_hat)
        if order == 0:
            out = -kappa * x * x * lg
            out = np.where(g <= 0, np.inf, out)
        elif order == 1:
            out = -kappa * (2 * x * lg + x * x / g)
        else:
            out = -kappa * (2 * lg + 4 * x / g - x * x / (g * g))
    return np.where(g >= g_hat, 0.0, out)


def _relative_motion(D: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """(p,) the largest relative displacement of a point of segment i and a point of segment j when their ends
    move by D (s, 2, 3): the rate at which their distance can change along the path (the largest of the four
    end pairs, by convexity). Segments that move together keep their distance whatever their motion."""
    a, b = D[i], D[j]
    diff = a[:, :, None, :] - b[:, None, :, :]
    return np.sqrt(np.einsum("pabk,pabk->pab", diff, diff).reshape(-1, 4).max(axis=1))


def _maybe_within(ends: np.ndarray, pairs: np.ndarray, reach: np.ndarray) -> np.ndarray:
    """(p,) bool: the segments of a pair may lie within reach_i + reach_j of each other. A cheap bound: two
    segments are no closer than their midpoints' distance less their half lengths."""
    i, j = pairs[:, 0], pairs[:, 1]
    mid = ends.sum(axis=1) * 0.5
    half = 0.5 * np.sqrt(np.einsum("ij,ij->i", ends[:, 1] - ends[:, 0], ends[:, 1] - ends[:, 0]))
    d = mid[i] - mid[j]
    bound = reach[i] + reach[j] + half[i] + half[j]
    return np.einsum("ij,ij->i", d, d) < bound * bound


def _tangent_basis(n: np.ndarray) -> np.ndarray:
    """(p, 3, 2) two unit vectors spanning the plane normal to each unit vector n (p, 3)."""
    a = np.where(np.abs(n[:, :1]) < 0.9, np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]]))
    t1 = np.cross(n, a)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(n, t1)
    return np.stack([t1, t2], axis=2)


def _project_psd(H: np.ndarray) -> np.ndarray:
    """Each symmetric block with its negative eigenvalues set to zero."""
    if not H.size:
        return H
    w, V = np.linalg.eigh(0.5 * (H + np.transpose(H, (0, 2, 1))))
    if np.all(w >= 0):
        return H
    w = np.maximum(w, 0.0)
    return np.einsum("kij,kj,klj->kil", V, w, V)


# ------------------------------------------------------------------------- the term
_NONE_I = np.zeros(0, np.int64)
_NONE_F = np.zeros(0)

@dataclass
class _Pairs:
    """Active pairs at one configuration: segment pairs (i, j) and vertex-obstacle pairs."""

    seg: np.ndarray  # (p, 2)
    gap: np.ndarray  # (p,)
    vert: np.ndarray  # (q,) vertex index
    obst: np.ndarray  # (q,) obstacle index
    vgap: np.ndarray  # (q,)
    pt: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.int64))  # (u, 2) vertex, face triangle
    ptgap: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (u,)

    @property
    def empty(self) -> bool:
        return not (self.seg.size or self.vert.size or self.pt.size)


_EMPTY = _Pairs(np.zeros((0, 2), np.int64), _NONE_F, _NONE_I, _NONE_I, _NONE_F)


def _anchor_distance(anchor: tuple, X: np.ndarray) -> float:
    """max |X - Y| over the coordinates, Y the point of the anchor's path nearest X in the 2-norm (a bound of
    the distance to the path in the max norm)."""
    P0, D, DD = anchor[0], anchor[1], anchor[2]
    Y = np.subtract(X.reshape(-1), P0)
    if D is not None:
        Y -= min(max(float(Y @ D) / DD, 0.0), 1.0) * D
    np.abs(Y, out=Y)
    return float(Y.max()) if Y.size else 0.0


@dataclass
class _CertState:
    """The certificate of a set of bodies (None: none yet), the next one's search radius [m] (0: not chosen)
    and how many chances to make one are left out (``skip``) after one that answered next to nothing."""

    cert: "_Certificate | None" = None
    reach: float = 0.0
    skip: int = 0
    backoff: int = 0
    skin: float = 0.0
    """[m] the skin of the next neighbour list (0: not yet set)."""
    lists: list = field(default_factory=list)
    """The neighbour lists (``Contact._neighbours``)."""


_SHARED: "weakref.WeakKeyDictionary[ContactBodies, dict]" = weakref.WeakKeyDictionary()
_STATIC: "weakref.WeakKeyDictionary[ContactBodies, dict]" = weakref.WeakKeyDictionary()


@dataclass
class _Certificate:
    """That nothing is near (``Contact._certify``): at ``X`` every pair but the windows' was at least ``floor``
    apart, and a segment end moves at most ``mf`` times max |dX|; the windows: elements ``win`` (k,), the last
    element of each's window ``win_end`` and its first beyond reach ``win_kept``."""

    X: np.ndarray
    floor: float
    mf: float
    win: np.ndarray
    win_end: np.ndarray
    win_kept: np.ndarray
    anchors: list = field(default_factory=list)
    """[(P0 (m,) flat, D (m,) or None, D.D, floor, move factor), ...] newest first: at every point of the
    path P0 + a D (0 <= a <= 1; P0 alone without D) every pair was at least floor apart."""
    reach: float = 0.0
    """[m] its broad phase's radius: a pair it did not find was more than twice that apart."""
    seg: np.ndarray = None
    """(p, 2) the segment pairs it found, and (u, 2) the vertex-face pairs."""
    pt: np.ndarray = None
    every: bool = False
    """It found every pair that is not excluded."""
    all: tuple | None = None
    """(segment pairs, vertex-face pairs): every pair that is not excluded, the windows' too (None: too many
    to list)."""
    hits: int = 0
    """The queries it answered."""
    short: bool = False
    """A query failed on the far floor (the bodies moved too far for it)."""
    by_radius: bool = False
    """The floor is the broad phase's radius (not a pair's gap): a wider search would raise it."""


class Contact:
    """The contact energy of a model's bodies and the obstacles of its supports (see the module docstring).

    ``energy``, ``gradient`` (flat, over the coordinates X) and ``hessian`` (sparse triplets over flat
    coordinates) at coordinates X (rows, 3); ``max_step`` the collision-free fraction of a step;
    ``clearance`` the smallest gap and where.
    """

    def __init__(self, model, bodies: ContactBodies, obstacles: tuple = (), settings: ContactSettings | None = None,
                 force_scale: float = 1.0, fixed: np.ndarray | None = None):
        self.model = model
        # a vertex on a node held in every axis (a tube's) takes no part in obstacle contact: nothing can move
        # it, and a barrier force there would only appear as a reaction of the support
        self.vertex_held = np.zeros(bodies.vertex_segment.size, bool)
        if fixed is not None:
            seg, end = bodies.vertex_segment, bodies.vertex_end
            node = bodies.segment_nodes[seg, end]
            self.vertex_held = fixed[node].all(axis=1) & (bodies.segment_edge[seg] < 0)
        self.bodies = bodies
        self.obstacles = tuple(obstacles)
        self.settings = settings or ContactSettings()
        self.n = model.node_count
        self.edge_rest_length = model.edge_rest_length if model.edge_rest_length is not None else np.zeros(0)
        # what follows from the bodies alone, made once for them (a solve makes a system, so a contact term,
        # per increment)
        static = _STATIC.setdefault(bodies, {})
        if (self.n, self.settings.self_contact) not in static:
            static[(self.n, self.settings.self_contact)] = self._static()
        self.__dict__.update(static[(self.n, self.settings.self_contact)])
        r = bodies.segment_radius
        self.r_max = float(r.max()) if r.size else 0.0
        self.g_hat_rel = float(self.settings.activation)
        self.kappa = (float(self.settings.stiffness) if self.settings.stiffness is not None
                      else max(force_scale, 1e-12) / (self.g_hat_rel * 2 * max(self.r_max, 1e-12)))
        self.project = True
        """Project each pair's Hessian to positive semi-definite (off only to test the exact Hessian)."""
        self._cache_key = None
        self._cache = None
        self._cache_obstacle_gap = np.inf
        self._joints = bodies.joint_table
        # neighbour lists (Verlet's skin): the segment pairs within ``skin`` of touching at a reference
        # configuration, each valid while no segment end has moved more than a quarter of the skin since;
        # the last few are kept, since a line search evaluates points on both sides of where it started
        self.skin_min = max(2.0 * self.r_max, self.skin_seg, 1e-12)
        # nothing near: a certificate (``_certify``) that no pair can be within its activation distance,
        # checked by a comparison of coordinates and the turn of the rods (``_nothing_near``); it and the
        # neighbour lists are shared by the contact terms of one set of bodies with the same obstacles and
        # options
        key = (self.g_hat_rel, self.settings.self_contact, self.vertex_held.tobytes(),
               tuple((o.kind, o.point.tobytes(), o.normal.tobytes(), o.radius, o.half_size.tobytes(),
                      o.axes.tobytes()) for o in self.obstacles))
        self._cs = _SHARED.setdefault(bodies, {}).setdefault(key, _CertState())
        if not self._cs.skin:
            self._cs.skin = self.skin_min
        self._lists: list[tuple[np.ndarray, np.ndarray, float]] = self._cs.lists
        self.list_skin = self.skin
        """The skin of the neighbour list last returned by ``_neighbours``."""
        self.list_floor = -np.inf
        """[m] a lower bound of every gap of that list's pairs at the ends it was last asked for."""
        self.list_pt = np.zeros((0, 2), np.int64)
        """The (vertex, face triangle) pairs of that list."""
        self.list_moved = 0.0
        """[m] how far a segment end has moved at most from that list's reference."""
        self._obstacle_gap = np.inf
        self._turn_cache: dict = {}

    @property
    def skin(self) -> float:
        """[m] the skin of the next neighbour list."""
        return self._cs.skin

    @skin.setter
    def skin(self, value: float) -> None:
        self._cs.skin = value

    # ------------------------------------------------------------ pairs
    def _broad(self, ends: np.ndarray, reach: np.ndarray, straight: bool = True,
               window: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Segment pairs (p, 2) and (vertex, face triangle) pairs (u, 2) whose boxes over the segment ends
        ``ends`` (s, m, 3: one configuration, or two side by side for a swept path), grown by ``reach`` (s,),
        overlap and that are not excluded. The search runs over elements (a tube's segment, a ribbon's frame
        edge with all its fibres and faces), then over the parts of the element pairs it finds. ``straight``:
        leave out the pairs of one chain that the chain's turn holds apart (``_straight_enough``; one
        configuration only); ``window`` (e,): leave out the pairs of elements e < f <= window[e] of one rod."""
        from scipy.spatial import cKDTree

        b = self.bodies
        S = b.element_segments
        valid = S >= 0
        Sc = np.where(valid, S, S[:, :1])
        seg_lo, seg_hi = ends.min(axis=1) - reach[:, None], ends.max(axis=1) + reach[:, None]
        lo, hi = seg_lo[Sc].min(axis=1), seg_hi[Sc].max(axis=1)  # (e, 3) the element's box
        none = (np.zeros((0, 2), np.int64), np.zeros((0, 2), np.int64))
        if lo.shape[0] < 2:
            return none
        centre = 0.5 * (lo + hi)
        half = 0.5 * np.sqrt(np.einsum("ij,ij->i", hi - lo, hi - lo))
        tree = cKDTree(centre)
        E = tree.query_pairs(2.0 * float(half.max()), output_type="ndarray").astype(np.int64)
        if E.size:
            ea, eb = E[:, 0], E[:, 1]
            E = E[np.all((lo[ea] <= hi[eb]) & (lo[eb] <= hi[ea]), axis=1)]
        rep = S[:, 0]
        if E.size and window is not None:
            # not the pairs of elements e < f <= window[e] of one rod (the certificate's windows)
            lo_e, hi_e = E.min(axis=1), E.max(axis=1)
            E = E[(self.el_rod[lo_e] != self.el_rod[hi_e]) | (hi_e > window[lo_e])]
        if E.size:
            E = E[self._keep(rep[E[:, 0]], rep[E[:, 1]])]
        if E.size and ends.shape[1] == 2 and straight:
            # the rule of straight chains on the centrelines, with the elements' half widths (of one
            # configuration only: along a path from one to another a chain straight at both ends may fold)
            centre_ends = (ends[Sc] * valid[:, :, None, None]).sum(axis=1) / valid.sum(axis=1)[:, None, None]
            ends_c = ends.copy()
            ends_c[rep] = centre_ends
            reach_c = reach.copy()
            reach_c[rep] = reach[rep] + b.element_half_width
            E = self._straight_enough(ends_c, np.column_stack([rep[E[:, 0]], rep[E[:, 1]]]), reach_c)
            E = b.segment_element[E] if E.size else np.zeros((0, 2), np.int64)
        # an element's own faces against its own vertices never touch (excluded as neighbours), so only
        # element pairs count; the parts of each pair whose boxes overlap
        if not E.size:
            return none
        ea, eb = E[:, 0], E[:, 1]
        F = S.shape[1]
        i = np.repeat(S[ea], F, axis=1).ravel()
        j = np.tile(S[eb], (1, F)).ravel()
        ok = (i >= 0) & (j >= 0)
        i, j = i[ok], j[ok]
        ok = np.all((seg_lo[i] <= seg_hi[j]) & (seg_lo[j] <= seg_hi[i]), axis=1)
        seg_pairs = np.column_stack([i[ok], j[ok]])
        if not b.triangle_count:
            return seg_pairs, none[1]
        V, T = b.element_vertices, b.element_triangles
        nv, nt = V.shape[1], T.shape[1]
        v = np.concatenate([np.repeat(V[ea], nt, axis=1).ravel(), np.repeat(V[eb], nt, axis=1).ravel()])
        t = np.concatenate([np.tile(T[eb], (1, nv)).ravel(), np.tile(T[ea], (1, nv)).ravel()])
        ok = (v >= 0) & (t >= 0)
        v, t = v[ok], t[ok]
        if v.size:
            ok = self._vertex_face_boxes_meet(ends, v, t, reach)
            key = np.unique(v[ok] * b.triangle_count + t[ok])
            pt = np.column_stack([key // b.triangle_count, key % b.triangle_count])
        else:
            pt = none[1]
        return seg_pairs, pt

    def _straight_enough(self, ends: np.ndarray, pairs: np.ndarray, reach: np.ndarray) -> np.ndarray:
        """Drop pairs of one chain of segments (a rod's centreline or one fibre) that cannot come within
        reach: where the tangent turns by T < 90 degrees in all between them, every tangent lies within T
        of the first, so two points an arc s apart are at least s cos T apart."""
        b = self.bodies
        chain = b.segment_chain
        if not pairs.size:
            return pairs
        i, j = pairs[:, 0], pairs[:, 1]
        same = (chain[i] == chain[j]) & b.segment_open[i]
        if not same.any():
            return pairs
        t = ends[:, 1] - ends[:, 0]
        t /= np.sqrt(np.einsum("ij,ij->i", t, t))[:, None]
        cos = np.einsum("ij,ij->i", t[:-1], t[1:])
        turn = np.where(chain[:-1] == chain[1:], np.arccos(np.clip(cos, -1.0, 1.0)), 0.0)
        C = np.concatenate([[0.0], np.cumsum(turn)])
        lo_, hi_ = np.minimum(i, j), np.maximum(i, j)
        T = C[hi_] - C[lo_]
        arc = b.segment_arc
        s = np.maximum(arc[hi_, 0] - arc[lo_, 1], 0.0)
        far = same & (T < 0.5 * np.pi * 0.99) & (s * np.cos(np.minimum(T, 0.5 * np.pi)) > reach[i] + reach[j])
        return pairs[~far]

    def _exclude(self, pairs: np.ndarray) -> np.ndarray:
        return pairs[self._keep(pairs[:, 0], pairs[:, 1])]

    def _keep(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        """(p,) bool: segments i and j (p,) may touch (not neighbours on one rod, not at one joint)."""
        b = self.bodies
        nodes_i, nodes_j = b.segment_nodes[i], b.segment_nodes[j]
        share = ((nodes_i[:, :1] == nodes_j) | (nodes_i[:, 1:] == nodes_j)).any(axis=1)
        same = b.segment_rod[i] == b.segment_rod[j]
        ai, aj = b.segment_arc[i], b.segment_arc[j]
        gap = np.maximum(np.maximum(ai[:, 0], aj[:, 0]) - np.minimum(ai[:, 1], aj[:, 1]), 0.0)
        if self.model.rod_closed.any():
            # a closed rod: the arc gap the other way round
            length = np.zeros(self.model.rod_count)
            np.maximum.at(length, b.segment_rod, b.segment_arc[:, 1])
            closed = self.model.rod_closed[b.segment_rod[i]]
            span = np.maximum(ai[:, 1], aj[:, 1]) - np.minimum(ai[:, 0], aj[:, 0])
            gap = np.where(closed, np.minimum(gap, np.maximum(length[b.segment_rod[i]] - span, 0.0)), gap)
        near = same & (gap <= b.segment_reach[i])
        if not self.settings.self_contact:
            near |= same
        keep = ~(share | near)
        J = self._joints
        if J.shape[1]:
            other = keep & ~same
            ii, jj = i[other], j[other]
            ja, jb = J[ii], J[jj]
            hit = ((ja[:, :, None] == jb[:, None, :]) & (ja[:, :, None] >= 0)).any(axis=(1, 2))
            keep[np.flatnonzero(other)[hit]] = False
        return keep

    # ------------------------------------------------------------ faces: vertices against triangles
    def _corners(self, ends: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        T = self.bodies.triangle_corners[t]
        return ends[T[:, 0, 0], T[:, 0, 1]], ends[T[:, 1, 0], T[:, 1, 1]], ends[T[:, 2, 0], T[:, 2, 1]]

    def _pt_gap(self, ends: np.ndarray, pt: np.ndarray, D: np.ndarray | None = None,
                at: np.ndarray | None = None) -> np.ndarray:
        """(u,) the gaps of vertex-triangle pairs at segment ends ``ends`` (moved by ``at`` (u,) times D)."""
        b = self.bodies
        v, t = pt[:, 0], pt[:, 1]
        p = ends[b.vertex_segment[v], b.vertex_end[v]]
        corners = self._corners(ends, t)
        if D is not None:
            p = p + at[:, None] * D[b.vertex_segment[v], b.vertex_end[v]]
            corners = [c + at[:, None] * dc for c, dc in zip(corners, self._corners(D, t))]
        dist = point_triangle_distance(p, *corners)[0]
        r = b.segment_radius
        return dist - r[b.vertex_segment[v]] - r[b.triangle_corners[t, 0, 0]]

    def _pt_motion(self, D: np.ndarray, pt: np.ndarray) -> np.ndarray:
        """(u,) the largest displacement of a pair's vertex relative to its triangle's corners under end
        displacements D (s, 2, 3): a bound of the rate its distance changes along the path (convexity)."""
        b = self.bodies
        v, t = pt[:, 0], pt[:, 1]
        dp = D[b.vertex_segment[v], b.vertex_end[v]]
        out = np.zeros(v.size)
        for dc in self._corners(D, t):
            rel = dp - dc
            out = np.maximum(out, np.sqrt(np.einsum("ij,ij->i", rel, rel)))
        return out

    def _pt_stencil(self, fr, pt: np.ndarray):
        """(J (u, 12, 21), dofs (u, 21)) of vertex-triangle pairs: the vertex's segment, then the face's two
        fibre segments (lo, hi)."""
        b = self.bodies
        v, t = pt[:, 0], pt[:, 1]
        sv, ev = b.vertex_segment[v], b.vertex_end[v]
        lo, hi = b.quad_segments[t // 2, 0], b.quad_segments[t // 2, 1]
        T = b.triangle_corners[t]
        k = v.size
        J = np.zeros((k, 12, 21))
        J[:, 0:3, 0:7] = fr.J[sv, ev]
        for c in range(3):
            Jc = fr.J[T[:, c, 0], T[:, c, 1]]
            on_lo = (T[:, c, 0] == lo)[:, None, None]
            J[:, 3 + 3 * c:6 + 3 * c, 7:14] = np.where(on_lo, Jc, 0.0)
            J[:, 3 + 3 * c:6 + 3 * c, 14:21] = np.where(on_lo, 0.0, Jc)
        return J, np.concatenate([self.dofs[sv], self.dofs[lo], self.dofs[hi]], axis=1)

    def _seg_stencil(self, fr, i: np.ndarray, j: np.ndarray):
        """(J (p, 12, 14), dofs (p, 14)) of segment pairs."""
        k = i.size
        J = np.zeros((k, 12, 14))
        J[:, 0:6, 0:7] = fr.J[i].reshape(k, 6, 7)
        J[:, 6:12, 7:14] = fr.J[j].reshape(k, 6, 7)
        return J, np.concatenate([self.dofs[i], self.dofs[j]], axis=1)

    def pairs(self, X: np.ndarray, certify: bool = False) -> _Pairs:
        """The pairs closer than their activation distance at X; ``certify``: where none is, a new certificate
        of that (asked for at Newton's iterates, whose derivatives are taken, not at every point a line
        search tries: the next iterates lie near the last, a point tried and refused may lie far off)."""
        if self._nothing_near(X):
            return _EMPTY  # nothing within reach, known from the certificate
        key = X.tobytes() if X.size < 4096 else None
        if key is not None and key == self._cache_key:
            if certify and self._cache.empty and (self._cs.cert is None or self._cs.cert.X.shape != X.shape
                                                  or not np.array_equal(self._cs.cert.X, X)):
                self._certify(X, _Frame(self.bodies, X, self.n, self.edge_rest_length, jacobian=False).ends,
                              self._cache_obstacle_gap)
            return self._cache
        fr = _Frame(self.bodies, X, self.n, self.edge_rest_length, jacobian=False)
        out = self._pairs_at(fr.ends)
        if certify and not out.empty:
            self._cs.cert = None  # an iterate in contact: no certificate asked about until one is clear again
        elif certify:
            # a lower bound of every gap at X from the neighbour list (its pairs above its floor, the others
            # beyond its skin less twice the move since it was made) and the obstacles'
            c = self._cs.cert
            floor = (self._obstacle_gap if c is not None and c.all is not None  # (no list was asked)
                     else min(self.list_floor, self.list_skin - 2.0 * self.list_moved, self._obstacle_gap))
            if self._cs.skip:
                self._cs.skip -= 1
            elif floor > 20.0 * self.g_hat_rel * self.r_max:
                # (not where a pair is nearly within reach: a certificate there would answer next to nothing)
                self._certify(X, fr.ends, self._obstacle_gap)
        if key is not None:
            self._cache_key, self._cache, self._cache_obstacle_gap = key, out, self._obstacle_gap
        return out

    # ------------------------------------------------------------ nothing near: the certificate
    def _static(self) -> dict:
        """The attributes that follow from the bodies (and the node count, and whether a rod touches itself):
        the stencils' dofs, the segments' typical length and the elements' chains (``_chain_setup``)."""
        b = self.bodies
        seg = b.segment_arc[:, 1] - b.segment_arc[:, 0]
        before = dict(self.__dict__)
        self.dofs = _segment_dofs(b, self.n)
        self.skin_seg = 0.1 * float(np.median(seg)) if seg.size else 0.0
        self._chain_setup()
        return {k: v for k, v in self.__dict__.items() if k not in before}

    def _chain_setup(self) -> None:
        """The elements of each rod in order (a tube's segment, a ribbon's frame edge: its centreline nodes) for
        the windows of the certificate: ``el_kept`` the first element beyond the reach of each (the first a
        pair with it is not excluded; after its rod's last element: none), ``el_last`` the last element a
        window may reach (its rod's last; itself on a closed rod, whose pairs the far floor covers)."""
        b = self.bodies
        first = b.element_segments[:, 0]
        rod = b.segment_rod[first]
        ne = first.size
        self.el_nodes = b.segment_nodes[first]
        self.el_rod = rod
        self.el_next = np.zeros(max(ne - 1, 0), bool)
        if ne > 1:
            self.el_next = rod[:-1] == rod[1:]
        arc = b.segment_arc[first]
        reach = b.segment_reach[first]
        stride = 2.0 * float(arc.max() + reach.max()) + 1.0 if ne else 1.0
        key = rod * stride + arc[:, 0]
        # the first element whose arc gap to e exceeds the reach (one at the reach within round-off counts too)
        self.el_kept = np.searchsorted(key, rod * stride + arc[:, 1] + reach - 1e-9 * stride, side="right")
        last = np.searchsorted(rod, rod, side="right") - 1
        closed = np.asarray(self.model.rod_closed, bool)[rod] if ne else np.zeros(0, bool)
        ordered = bool(np.all(np.diff(key) > 0)) if ne > 1 else True
        self.el_last = np.where(closed | (not ordered) | (not self.settings.self_contact), np.arange(ne), last)
        # a pair of one rod's fibre points is no closer than their centreline points less both offsets
        self.el_floor = 2.0 * b.element_half_width + 2.0 * b.segment_radius[first]
        self.el_ribbon = b.element_half_width > 0
        self.offset_max = float(np.abs(b.segment_offset).max(initial=0.0))

    def _turns(self, X: np.ndarray):
        """(t (e, 3) unit tangents, L (e,) lengths, C (e,) the turn summed along each rod from its start) of
        the elements' centrelines at X; the last few kept (a line search returns to the points it left)."""
        key = X.tobytes() if X.size < 4096 else None
        hit = self._turn_cache.get(key) if key is not None else None
        if hit is not None:
            return hit
        P = X[self.el_nodes]
        e = P[:, 1] - P[:, 0]
        L = np.sqrt(np.einsum("ij,ij->i", e, e))
        t = e / np.maximum(L, 1e-300)[:, None]
        c = np.einsum("ij,ij->i", t[:-1], t[1:])
        turn = np.where(self.el_next, np.arccos(np.clip(c, -1.0, 1.0)), 0.0)
        out = (t, L, np.concatenate([[0.0], np.cumsum(turn)]))
        if key is not None:
            if len(self._turn_cache) >= 4:
                self._turn_cache.pop(next(iter(self._turn_cache)))
            self._turn_cache[key] = out
        return out

    def _move_factor(self, L: np.ndarray) -> float:
        """How far a segment end moves at most per unit of max |dX| from a state with element lengths L: sqrt(3)
        with its nodes, and a ribbon's offset o turns with its director (sqrt(3)) and its tangent (by at most
        2 |d edge| / l, |d edge| <= 2 sqrt(3)), so o sqrt(3) (1 + 4 / l), l its shortest element."""
        if not self.offset_max:
            return float(np.sqrt(3.0))
        l_min = float(L[self.el_ribbon].min(initial=np.inf))
        return float(np.sqrt(3.0) * (1.0 + self.offset_max * (1.0 + 4.0 / max(l_min, 1e-300))))

    def _window_gap(self, cert: "_Certificate", L: np.ndarray, phi: np.ndarray) -> float:
        """A lower bound of the gaps of the certificate's window pairs (two elements e < f <= w(e) of one
        rod): where the tangents of e..w(e) all lie within phi (< 90 degrees) of e's (the turn summed over
        them), two points of e and f are at least their arc apart times cos phi (the arc of the elements
        between e and its first element beyond reach, lengths L), less both offsets and radii."""
        if not cert.win.size:
            return np.inf
        A = np.concatenate([[0.0], np.cumsum(L)])
        s = A[cert.win_kept] - A[cert.win + 1]
        bound = np.where(phi < 0.5 * np.pi, s * np.cos(np.minimum(phi, 0.5 * np.pi)), -np.inf)
        return float((bound - self.el_floor[cert.win]).min())

    def _nothing_near(self, X: np.ndarray, X1: np.ndarray | None = None) -> bool:
        """Whether the certificate shows that no pair is within its activation distance at X (or anywhere on
        the straight path from X to X1).

        First against its anchors: states (or straight paths between two states) where every gap was at
        least a floor; a gap closes by at most twice the move of a segment end, at most ``_move_factor`` d for
        d = max |X - Y| from the nearest point Y of the anchor (along a path: the larger of its two ends',
        the distance to a segment being convex). Then in full: the far pairs by the floor of the
        certificate's state less twice the move from it, or else by their gaps measured (``_listed_gap``; the
        unlisted ones by twice the broad phase's radius less twice the move), and the pairs of one rod close
        along it (its windows) by the rod's turn at X (along a path:
        the turn at either end plus twice the largest turn of an element's tangent from one end to the other,
        a tangent moving along the arc between its two ends' directions). A state or path checked in full
        becomes an anchor (the last few are kept): a line search tries points along the path just checked."""
        c = self._cs.cert
        if c is None or c.X.shape != X.shape:
            return False
        act = 2.0 * self.g_hat_rel * self.r_max
        for k, anchor in enumerate(c.anchors):
            d = _anchor_distance(anchor, X)
            if X1 is not None:
                d = max(d, _anchor_distance(anchor, X1))
            if anchor[3] - 2.0 * anchor[4] * d > act:
                if k:
                    c.anchors.insert(0, c.anchors.pop(k))
                c.hits += 1
                return True
        if c.all is not None:
            # every pair is listed (a few small bodies): measured
            gap = self._listed_gap(c, X, X1, pairs=c.all)
            if gap <= act:
                return False
            if not self.offset_max:
                return self._anchor(c, X, X1, gap, c.mf)
            L = self._turns(X)[1] if X1 is None else self._path_lengths(X, X1)[0]
            return self._anchor(c, X, X1, gap, self._move_factor(L))
        d = float(np.abs(X - c.X).max(initial=0.0))
        if X1 is not None:
            d = max(d, float(np.abs(X1 - c.X).max(initial=0.0)))
        far = c.floor - 2.0 * c.mf * d
        if far <= act:
            # the far pairs the certificate's broad phase found, measured (the others were more than twice its
            # radius apart at its state; with every pair listed, none)
            unlisted = np.inf if c.every else 2.0 * c.reach - 2.0 * c.mf * d
            if unlisted <= act:
                c.short = True
                return False
            far = min(unlisted, self._listed_gap(c, X, X1))
            if far <= act:
                return False
        if X1 is None:
            _, L, C0 = self._turns(X)
            phi = C0[c.win_end] - C0[c.win]
        else:
            L, phi = self._path_lengths(X, X1, c)
        gw = self._window_gap(c, L, phi) if phi is not None else -np.inf
        if gw <= act:
            return False
        return self._anchor(c, X, X1, min(far, gw), self._move_factor(L))

    def _path_lengths(self, X0: np.ndarray, X1: np.ndarray, c: "_Certificate | None" = None):
        """(lengths, turns): a lower bound of each element's length anywhere on the straight path from X0 to
        X1 (the shorter end's times cos(theta / 2), theta the turn of its tangent from one end to the
        other), and a bound of the turn over each of the certificate's windows on the way (None where an
        element turns by 45 degrees or more)."""
        t0, L0, C0 = self._turns(X0)
        t1, L1, C1 = self._turns(X1)
        theta = np.arccos(np.clip(np.einsum("ij,ij->i", t0, t1), -1.0, 1.0))
        L = np.minimum(L0, L1) * np.cos(0.5 * theta)
        if c is None:
            return L, None
        big = float(theta.max(initial=0.0))
        if big >= 0.25 * np.pi:
            return L, None
        return L, np.minimum(C0[c.win_end] - C0[c.win], C1[c.win_end] - C1[c.win]) + 2.0 * big

    @staticmethod
    def _anchor(c: "_Certificate", X: np.ndarray, X1: np.ndarray | None, floor: float, mf: float) -> bool:
        """Keep X (or the path from X to X1) as the certificate's newest anchor with its floor; True."""
        P0 = np.array(X, dtype=float, copy=True).reshape(-1)
        D = None if X1 is None else np.asarray(X1, float).reshape(-1) - P0
        DD = 0.0 if D is None else float(D @ D)
        c.anchors.insert(0, (P0, D if DD > 0 else None, DD, floor, mf))
        del c.anchors[3:]
        c.hits += 1
        return True

    def _listed_gap(self, c: "_Certificate", X: np.ndarray, X1: np.ndarray | None = None,
                    pairs: tuple | None = None) -> float:
        """A lower bound of the gaps at X of the certificate's listed pairs and of the obstacles (a cheap one
        first: the distance of two segments' midpoints less their half lengths, then their distance where that
        is within reach); with X1, along the straight path from X to X1: at X less the largest relative move
        of the two segments' ends (by convexity; the vertices move straight, as in ``max_step``). ``pairs``:
        (segment pairs, vertex-face pairs) instead of the listed ones."""
        b = self.bodies
        r = b.segment_radius
        if self.offset_max:
            ends = _Frame(b, X, self.n, self.edge_rest_length, jacobian=False).ends
            D = None if X1 is None else _Frame(b, X1, self.n, self.edge_rest_length, jacobian=False).ends - ends
        else:  # tubes: the segments' ends are their nodes
            ends = X[b.segment_nodes]
            D = None if X1 is None else X1[b.segment_nodes] - ends
        seg, pt = (c.seg, c.pt) if pairs is None else pairs
        out = np.inf
        if seg.size:
            i, j = seg[:, 0], seg[:, 1]
            # first a cheap bound (midpoints' distance less half lengths), then the distance where it is low
            mid = 0.5 * (ends[:, 0] + ends[:, 1])
            half = 0.5 * np.sqrt(np.einsum("ij,ij->i", ends[:, 1] - ends[:, 0], ends[:, 1] - ends[:, 0]))
            dm = mid[i] - mid[j]
            g = np.sqrt(np.einsum("ij,ij->i", dm, dm)) - half[i] - half[j] - r[i] - r[j]
            if D is not None:
                g -= _relative_motion(D, i, j)
            low = np.flatnonzero(g <= 2.0 * self.g_hat_rel * self.r_max)
            if low.size:
                il, jl = i[low], j[low]
                gl = segment_distance(ends[il, 0], ends[il, 1], ends[jl, 0], ends[jl, 1])[0] - r[il] - r[jl]
                g[low] = gl if D is None else gl - _relative_motion(D, il, jl)
            out = float(g.min())
        if pt.size:
            g = self._pt_gap(ends, pt)
            out = min(out, float((g if D is None else g - self._pt_motion(D, pt)).min()))
        if self.obstacles:
            p = ends[b.vertex_segment, b.vertex_end][~self.vertex_held]
            rv = r[b.vertex_segment][~self.vertex_held]
            move = 0.0 if D is None else np.sqrt(np.einsum("ij,ij->i", *(2 * [D[b.vertex_segment, b.vertex_end]])))
            move = move if D is None else move[~self.vertex_held]
            for ob in self.obstacles:
                out = min(out, float((ob.signed_distance(p)[0] - rv - move).min(initial=np.inf)))
        return out

    def _certify(self, X: np.ndarray, ends: np.ndarray, obstacle_gap: float) -> None:
        """A new certificate at X, where no pair is within its activation distance: each rod's windows (from
        every element e the elements after it while the rod turns by at most 45 degrees, so that the turn
        stays below 90 degrees in the states near X), and the other pairs (the far ones) that a broad phase
        of radius ``_CertState.reach`` finds, listed with the floor of their gaps at X: their smallest, or
        twice the radius (a pair whose boxes, grown by their radii and the radius, do not meet was further
        apart). The radius starts at half the bodies' extent (every pair), and is narrowed while it lists more
        than 16 pairs per segment, widened when the bodies moved further than it reached."""
        b = self.bodies
        act = 2.0 * self.g_hat_rel * self.r_max
        cs = self._cs
        c = cs.cert
        lo, hi = ends.min(axis=(0, 1)), ends.max(axis=(0, 1))
        diag = max(float(np.linalg.norm(hi - lo)), self.skin_min)
        ne = self.el_rod.size
        if not cs.reach:
            # every pair, unless the bodies have many elements (then a narrower one; it widens as needed)
            cs.reach = 0.5 * diag * min(1.0, 64.0 / max(ne, 1))
        elif c is not None and c.short and c.by_radius:
            cs.reach = min(2.0 * cs.reach, 0.5 * diag)  # the bodies moved further than it reached: wider
        _, L, C = self._turns(X)
        w = np.minimum(np.searchsorted(C, C + 0.25 * np.pi, side="right") - 1, self.el_last)
        w = np.maximum(w, np.arange(ne))
        win = np.flatnonzero(self.el_kept <= w)
        if win.size:
            # an element whose window holds no pair apart at X has none (its pairs are far ones)
            A = np.concatenate([[0.0], np.cumsum(L)])
            s = A[self.el_kept[win]] - A[win + 1]
            ok = s * np.cos(C[w[win]] - C[win]) - self.el_floor[win] > act
            w[win[~ok]] = win[~ok]
            win = win[ok]
        cert = _Certificate(X=np.array(X, copy=True), floor=np.inf, mf=self._move_factor(L), win=win,
                            win_end=w[win], win_kept=self.el_kept[win])
        r = b.segment_radius
        cap = 16 * max(b.segment_count, 1)
        while True:
            R = cs.reach
            cand, pt = self._broad(ends, r + R, straight=False, window=w)
            count = cand.shape[0] + pt.shape[0]
            if count <= cap or R <= self.skin_min:
                break
            # a long list: a narrower search (the pairs grow at least as fast as the radius)
            cs.reach = max(R * max(0.05, 0.9 * cap / count), self.skin_min)
        floor = 2.0 * R
        if cand.size:
            i, j = cand[:, 0], cand[:, 1]
            gap = segment_distance(ends[i, 0], ends[i, 1], ends[j, 0], ends[j, 1])[0] - r[i] - r[j]
            floor = min(floor, float(gap.min()))
        if pt.size:
            floor = min(floor, float(self._pt_gap(ends, pt).min()))
        cert.by_radius = floor >= 2.0 * R
        # a radius of half the bodies' extent finds every pair that is not excluded
        cert.reach, cert.seg, cert.pt, cert.every = R, cand, pt, 2.0 * R >= diag
        if cert.every and win.size and ne <= 300:
            # and with the windows' pairs, when they are few: measured where a rod turns too far for them
            every = self._broad(ends, r + R, straight=False)
            if every[0].shape[0] + every[1].shape[0] <= 16 * max(b.segment_count, 1):
                cert.all = every
        elif cert.every:
            cert.all = (cand, pt)
        cert.floor = min(floor, obstacle_gap)
        self._anchor(cert, X, None, min(cert.floor, self._window_gap(cert, L, C[cert.win_end] - C[cert.win])),
                     cert.mf)
        cert.hits = 0
        # a certificate that answered next to nothing (the bodies move further between iterates than it
        # reaches): the next ones made less often, since each costs a broad phase
        cs.backoff = 0 if c is None or c.hits >= 4 else min(2 * cs.backoff + 1, 32)
        cs.skip = cs.backoff
        cs.cert = cert

    def _neighbours(self, ends: np.ndarray) -> np.ndarray:
        """The candidate segment pairs for gaps below the activation distance: the neighbour list, rebuilt
        when a segment end has moved more than a quarter of its skin since it was built."""
        nearest = np.inf
        for k, (ref, pairs, skin, gmin, pt) in enumerate(self._lists):
            d = ends - ref
            moved2 = np.einsum("ijk,ijk->ij", d, d)
            big2 = float(moved2.max(initial=0.0))
            nearest = min(nearest, big2)
            if big2 <= (0.25 * skin) ** 2:
                if k:
                    self._lists.insert(0, self._lists.pop(k))
                self.list_skin = skin
                self.list_pt = pt
                # no listed pair can have closed its gap below this (each end moved at most sqrt(big2))
                self.list_floor = gmin - 2.0 * np.sqrt(big2)
                self.list_moved = float(np.sqrt(big2))
                return pairs
        r = self.bodies.segment_radius
        lo, hi = ends.min(axis=(0, 1)), ends.max(axis=(0, 1))
        # never wider than a few times the narrowest skin: a list over a quarter of a ring of strips that
        # move together (the pavilion's bend) held millions of pairs
        largest = min(max(0.25 * float(np.linalg.norm(hi - lo)), self.skin_min), 4.0 * self.skin_min)
        if np.isfinite(nearest):
            # the bodies move further than the lists reach between evaluations: a wider skin (a longer list
            # costs little while its pairs stay apart: see list_floor)
            self.skin = min(max(self.skin, 8.0 * np.sqrt(nearest)), largest)
        reach = r + self.g_hat_rel * 2 * r + 0.5 * self.skin
        pairs, pt = self._broad(ends, reach)
        gmin = np.inf
        if pairs.size:
            i, j = pairs[:, 0], pairs[:, 1]
            gmin = float((segment_distance(ends[i, 0], ends[i, 1], ends[j, 0], ends[j, 1])[0] - r[i] - r[j]).min())
        if pt.size:
            gmin = min(gmin, float(self._pt_gap(ends, pt).min()))
        self._lists.insert(0, (ends.copy(), pairs, self.skin, gmin, pt))
        del self._lists[4:]
        self.list_skin = self.skin
        self.list_pt = pt
        self.list_floor = gmin
        self.list_moved = 0.0

        # the next list: a wider skin while nothing is near (fewer rebuilds as the bodies move), a narrower
        # one when the list grows long
        if not pairs.size and not pt.size:
            self.skin = min(2.0 * self.skin, largest)
        elif pairs.shape[0] + pt.shape[0] > 16 * self.bodies.segment_count:
            self.skin = max(0.5 * self.skin, self.skin_min)
        return pairs

    def _boxes_meet(self, ends: np.ndarray, pairs: np.ndarray, pt: np.ndarray, grow: float):
        """(p,), (u,) bool: the listed segment and vertex-face pairs whose boxes over ``ends`` (s, m, 3: one
        configuration, or two side by side for a path), each grown by its radius and ``grow / 2``, overlap.
        A pair whose boxes do not is more than ``grow`` apart (a gap); cheaper than its distance."""
        b = self.bodies
        rr = b.segment_radius + 0.5 * grow
        lo, hi = ends.min(axis=1) - rr[:, None], ends.max(axis=1) + rr[:, None]
        ms = np.ones(0, bool)
        if pairs.size:
            i, j = pairs[:, 0], pairs[:, 1]
            ms = np.all((lo[i] <= hi[j]) & (lo[j] <= hi[i]), axis=1)
        mp = self._vertex_face_boxes_meet(ends, pt[:, 0], pt[:, 1], rr) if pt.size else np.ones(0, bool)
        return ms, mp

    def _vertex_face_boxes_meet(self, ends: np.ndarray, v: np.ndarray, t: np.ndarray, grow: np.ndarray):
        """(u,) bool: the boxes of vertices v and face triangles t over ``ends`` (s, m, 3: one configuration,
        or two side by side for a path), each grown by ``grow`` (s,) of its segment, overlap; the boxes of
        every vertex and triangle are made once, then gathered per pair."""
        b = self.bodies
        vs, ve = b.vertex_segment, b.vertex_end
        configs = range(ends.shape[1] // 2)
        vbox = np.stack([ends[vs, ve + 2 * m] for m in configs], axis=1)
        vlo, vhi = vbox.min(axis=1) - grow[vs][:, None], vbox.max(axis=1) + grow[vs][:, None]
        Tc = b.triangle_corners
        cb = np.concatenate([np.stack([ends[Tc[:, c, 0], Tc[:, c, 1] + 2 * m] for c in range(3)], axis=1)
                             for m in configs], axis=1)
        gt = grow[Tc[:, 0, 0]][:, None]
        tlo, thi = cb.min(axis=1) - gt, cb.max(axis=1) + gt
        return np.all((vlo[v] <= thi[t]) & (tlo[t] <= vhi[v]), axis=1)

    def _pairs_at(self, ends: np.ndarray, extra: float = 0.0) -> _Pairs:
        b = self.bodies
        r = b.segment_radius
        g_hat_seg = self.g_hat_rel * 2 * r
        c = self._cs.cert
        if extra == 0.0 and c is not None and c.all is not None:
            # the certificate lists every pair that is not excluded (a few bodies): no neighbour list needed
            cand, pt = c.all
        elif extra == 0.0:
            cand = self._neighbours(ends)
            pt = self.list_pt
            if self.list_floor > 2.0 * self.g_hat_rel * self.r_max:
                cand, pt = cand[:0], pt[:0]  # every listed pair is still further apart than any activation distance
            else:
                # only the pairs whose gap may be below the activation distance
                ms, mp = self._boxes_meet(ends, cand, pt, 2.0 * self.g_hat_rel * self.r_max)
                cand, pt = cand[ms], pt[mp]
        else:
            cand, pt = self._broad(ends, r + g_hat_seg + extra)
        ptgap = np.zeros(0)
        if pt.size:
            ptgap = self._pt_gap(ends, pt)
            b_ = self.bodies
            rr = r[b_.vertex_segment[pt[:, 0]]] + r[b_.triangle_corners[pt[:, 1], 0, 0]]
            active = ptgap < self.g_hat_rel * rr + extra
            pt, ptgap = pt[active], ptgap[active]
        if cand.size:
            cand = cand[_maybe_within(ends, cand, r + g_hat_seg + 0.5 * extra)]
        if cand.size:
            i, j = cand[:, 0], cand[:, 1]
            dist, *_ = segment_distance(ends[i, 0], ends[i, 1], ends[j, 0], ends[j, 1])
            gap = dist - r[i] - r[j]
            active = gap < self.g_hat_rel * (r[i] + r[j]) + extra
            cand, gap = cand[active], gap[active]
        else:
            gap = np.zeros(0)
        self._obstacle_gap = np.inf
        if not self.obstacles:
            return _Pairs(cand, gap, _NONE_I, _NONE_I, _NONE_F, pt, ptgap)
        verts, obst, vgap = [], [], []
        if self.obstacles:
            p = ends[b.vertex_segment, b.vertex_end]
            rv = r[b.vertex_segment]
            for k, ob in enumerate(self.obstacles):  # a handful of obstacles, each vectorised over vertices
                s_dist, _, _ = ob.signed_distance(p)
                g = s_dist - rv
                free = g[~self.vertex_held]
                self._obstacle_gap = min(self._obstacle_gap, float(free.min(initial=np.inf)))
                hit = np.flatnonzero((g < self.g_hat_rel * 2 * rv + extra) & ~self.vertex_held)
                verts.append(hit)
                obst.append(np.full(hit.size, k, np.int64))
                vgap.append(g[hit])
        cat = (lambda a, dt: np.concatenate(a).astype(dt) if a else np.zeros(0, dt))
        return _Pairs(cand, gap, cat(verts, np.int64), cat(obst, np.int64), cat(vgap, float), pt, ptgap)

    # ------------------------------------------------------------ friction (lagged)
    @property
    def has_friction(self) -> bool:
        mus = [self.settings.friction] + [o.friction for o in self.obstacles if o.friction is not None]
        return any(m > 0 for m in mus)

    def lag(self, X_slide: np.ndarray, X_forces: np.ndarray | None = None) -> float:
        """Fix friction's lagged state (Li et al. 2020, sec. 5: lagged dissipative potential): the contacts
        active at X_forces (default X_slide), their normal forces, closest points and tangent planes; sliding
        is measured from X_slide. Returns the largest normal force [N] (0 without friction or contact)."""
        self.friction = None
        if not self.has_friction:
            return 0.0
        Xf = X_slide if X_forces is None else X_forces
        pr = self.pairs(Xf)
        if pr.empty:
            return 0.0
        b = self.bodies
        r = b.segment_radius
        E = _Frame(b, Xf, self.n, self.edge_rest_length, jacobian=False).ends
        E0 = _Frame(b, X_slide, self.n, self.edge_rest_length, jacobian=False).ends
        out = {}
        if pr.seg.size and self.settings.friction > 0:
            i, j = pr.seg[:, 0], pr.seg[:, 1]
            dist, s_, t_, _, _, delta = segment_distance(E[i, 0], E[i, 1], E[j, 0], E[j, 1])
            g_hat = self.g_hat_rel * (r[i] + r[j])
            lam = np.abs(barrier(dist - r[i] - r[j], g_hat, self.kappa, 1))
            w = np.column_stack([1 - s_, s_, -(1 - t_), -t_])
            ref = np.concatenate([E0[i], E0[j]], axis=1)  # (p, 4, 3)
            out["seg"] = (i, j, w, _tangent_basis(delta / np.maximum(dist, 1e-300)[:, None]), lam,
                          np.full(i.size, self.settings.friction), ref, self.settings.slip * (r[i] + r[j]))
        if pr.pt.size and self.settings.friction > 0:
            v, t = pr.pt[:, 0], pr.pt[:, 1]
            sv, ev = b.vertex_segment[v], b.vertex_end[v]
            dist, Wt, _, delta = point_triangle_distance(E[sv, ev], *self._corners(E, t))
            rr = r[sv] + r[b.triangle_corners[t, 0, 0]]
            lam = np.abs(barrier(dist - rr, self.g_hat_rel * rr, self.kappa, 1))
            w = np.column_stack([np.ones(v.size), -Wt])
            ref = np.stack([E0[sv, ev], *self._corners(E0, t)], axis=1)  # (u, 4, 3)
            out["pt"] = (pr.pt.copy(), w, _tangent_basis(delta / np.maximum(dist, 1e-300)[:, None]), lam,
                         np.full(v.size, self.settings.friction), ref, self.settings.slip * rr)
        if pr.vert.size:
            mu = np.array([self.obstacles[k].friction if self.obstacles[k].friction is not None
                           else self.settings.friction for k in pr.obst])
            keep = mu > 0
            v, k_ob = pr.vert[keep], pr.obst[keep]
            seg, end = b.vertex_segment[v], b.vertex_end[v]
            p = E[seg, end]
            normal = np.zeros((v.size, 3))
            for k in np.unique(k_ob):
                m = k_ob == k
                normal[m] = self.obstacles[k].signed_distance(p[m])[1]
            lam = np.abs(barrier(pr.vgap[keep], self.g_hat_rel * 2 * r[seg], self.kappa, 1))
            out["vert"] = (seg, end, _tangent_basis(normal), lam, mu[keep], E0[seg, end], self.settings.slip * 2 * r[seg])
        self.friction = out
        lams = [o[4] for k, o in out.items() if k == "seg"] + [o[3] for k, o in out.items() if k in ("vert", "pt")]
        return float(max((float(l.max()) for l in lams if l.size), default=0.0))

    def _friction(self, X: np.ndarray, fr, grad: np.ndarray | None, trip: list | None) -> float:
        """The lagged friction potential at X (and its gradient into ``grad``, Hessian triplets into ``trip``)."""
        f = getattr(self, "friction", None)
        if not f:
            return 0.0
        e = 0.0
        if "seg" in f:
            i, j, w, T, lam, mu, ref, eps = f["seg"]
            ends = np.concatenate([fr.ends[i], fr.ends[j]], axis=1)
            delta = np.einsum("pa,pak->pk", w, ends - ref)
            e += self._slide(delta, T, lam * mu, eps, w, fr, lambda: self._seg_stencil(fr, i, j), grad, trip)
        if "pt" in f:
            pt, w, T, lam, mu, ref, eps = f["pt"]
            b = self.bodies
            pts = np.stack([fr.ends[b.vertex_segment[pt[:, 0]], b.vertex_end[pt[:, 0]]],
                            *self._corners(fr.ends, pt[:, 1])], axis=1)
            delta = np.einsum("pa,pak->pk", w, pts - ref)
            e += self._slide(delta, T, lam * mu, eps, w, fr, lambda: self._pt_stencil(fr, pt), grad, trip)
        if "vert" in f:
            seg, end, T, lam, mu, ref, eps = f["vert"]
            delta = fr.ends[seg, end] - ref
            e += self._slide(delta, T, lam * mu, eps, None, fr, (seg, end), grad, trip)
        return e

    def _slide(self, delta, T, force, eps, w, fr, where, grad, trip) -> float:
        """IPC's smoothed sliding potential force * f0(|T^T delta|) of each contact, with its derivatives
        chained through the contact's stencil (two segments with weights w, or one segment end)."""
        u = np.einsum("pkc,pk->pc", T, delta)  # (p, 2) sliding in the tangent plane
        y = np.sqrt(np.einsum("pc,pc->p", u, u))
        small = y < eps
        f0 = np.where(small, -y ** 3 / (3 * eps ** 2) + y ** 2 / eps + eps / 3, y)
        e = float((force * f0).sum())
        if grad is None and trip is None:
            return e
        f1_over_y = np.where(small, -y / eps ** 2 + 2 / eps, 1.0 / np.maximum(y, 1e-300))
        g_slide = (force * f1_over_y)[:, None] * np.einsum("pkc,pc->pk", T, u)  # (p, 3) on the relative point
        # M (2x2) = (f1' - f1 / y) uu^T + f1 / y I with uu the unit sliding direction: positive semi-definite
        # both below eps (f1' - f1 / y = -y / eps^2) and beyond it (-1 / y: (I - uu^T) / y)
        uu = np.where(y[:, None] > 0, u / np.maximum(y, 1e-300)[:, None], 0.0)
        corr = np.where(small, -y / eps ** 2, -1.0 / np.maximum(y, 1e-300))
        M = force[:, None, None] * (corr[:, None, None] * uu[:, :, None] * uu[:, None, :]
                                    + f1_over_y[:, None, None] * np.eye(2)[None])
        H3 = np.einsum("pkc,pcd,pld->pkl", T, M, T)  # (p, 3, 3)
        if w is not None:
            J, dofs = where()
            k = J.shape[0]
            ge = (w[:, :, None] * g_slide[:, None, :]).reshape(k, 12)
            if grad is not None:
                self._scatter(grad, dofs, np.einsum("kab,ka->kb", J, ge))
            if trip is not None:
                He = np.einsum("pa,pb,pkl->pakbl", w, w, H3).reshape(k, 12, 12)
                self._triplets(*trip, dofs, np.einsum("kai,kab,kbj->kij", J, He, J))
        else:
            seg, end = where
            J = fr.J[seg, end]
            dofs = self.dofs[seg]
            if grad is not None:
                self._scatter(grad, dofs, np.einsum("kab,ka->kb", J, g_slide))
            if trip is not None:
                self._triplets(*trip, dofs, np.einsum("kai,kab,kbj->kij", J, H3, J))
        return e

    # ------------------------------------------------------------ energy and derivatives
    def energy(self, X: np.ndarray) -> float:
        e_fric = 0.0
        if getattr(self, "friction", None):
            e_fric = self._friction(X, _Frame(self.bodies, X, self.n, self.edge_rest_length, jacobian=False),
                                    None, None)
        pr = self.pairs(X)
        if pr.empty:
            return e_fric
        r = self.bodies.segment_radius
        e = 0.0
        if pr.seg.size:
            i, j = pr.seg[:, 0], pr.seg[:, 1]
            e += float(barrier(pr.gap, self.g_hat_rel * (r[i] + r[j]), self.kappa).sum())
        if pr.vert.size:
            rv = r[self.bodies.vertex_segment[pr.vert]]
            e += float(barrier(pr.vgap, self.g_hat_rel * 2 * rv, self.kappa).sum())
        if pr.pt.size:
            rr = r[self.bodies.vertex_segment[pr.pt[:, 0]]] + r[self.bodies.triangle_corners[pr.pt[:, 1], 0, 0]]
            e += float(barrier(pr.ptgap, self.g_hat_rel * rr, self.kappa).sum())
        return e + e_fric

    def derivatives(self, X: np.ndarray, hessian: bool = True):
        """(gradient (rows*3,) flat, (rows, cols, values) of the Hessian's triplets or None, max force [N])."""
        pr = self.pairs(X, certify=True)
        size = X.size
        grad = np.zeros(size)
        friction = bool(getattr(self, "friction", None))
        if pr.empty and not friction:
            return grad, (None if not hessian else (np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0))), 0.0
        b = self.bodies
        fr = _Frame(b, X, self.n, self.edge_rest_length)
        r = b.segment_radius
        rows, cols, vals = [], [], []
        fmax = 0.0
        if friction:
            g0 = grad.copy()
            self._friction(X, fr, grad, (rows, cols, vals) if hessian else None)
            fmax = float(np.abs(grad - g0).max(initial=0.0))
        if pr.seg.size:
            i, j = pr.seg[:, 0], pr.seg[:, 1]
            E = fr.ends
            dist, gd, hd = _distance_derivatives(E[i, 0], E[i, 1], E[j, 0], E[j, 1])
            g = dist - r[i] - r[j]
            g_hat = self.g_hat_rel * (r[i] + r[j])
            b1 = barrier(g, g_hat, self.kappa, 1)
            fmax = max(fmax, float(np.abs(b1).max()))
            J, dofs = self._seg_stencil(fr, i, j)
            gp = np.einsum("kab,ka->kb", J, b1[:, None] * gd)
            self._scatter(grad, dofs, gp)
            if hessian:
                b2 = barrier(g, g_hat, self.kappa, 2)
                Hp = b2[:, None, None] * gd[:, :, None] * gd[:, None, :] + b1[:, None, None] * hd
                Hp = _project_psd(Hp) if self.project else Hp
                Hq = np.einsum("kai,kab,kbj->kij", J, Hp, J)
                self._triplets(rows, cols, vals, dofs, Hq)
        if pr.pt.size:
            v, t = pr.pt[:, 0], pr.pt[:, 1]
            E = fr.ends
            sv = b.vertex_segment[v]
            dist, gd, hd = _point_triangle_derivatives(E[sv, b.vertex_end[v]], *self._corners(E, t))
            rr = r[sv] + r[b.triangle_corners[t, 0, 0]]
            g = dist - rr
            g_hat = self.g_hat_rel * rr
            b1 = barrier(g, g_hat, self.kappa, 1)
            fmax = max(fmax, float(np.abs(b1).max()))
            J, dofs = self._pt_stencil(fr, pr.pt)
            self._scatter(grad, dofs, np.einsum("kab,ka->kb", J, b1[:, None] * gd))
            if hessian:
                b2 = barrier(g, g_hat, self.kappa, 2)
                Hp = b2[:, None, None] * gd[:, :, None] * gd[:, None, :] + b1[:, None, None] * hd
                Hp = _project_psd(Hp) if self.project else Hp
                self._triplets(rows, cols, vals, dofs, np.einsum("kai,kab,kbj->kij", J, Hp, J))
        if pr.vert.size:
            seg, end = b.vertex_segment[pr.vert], b.vertex_end[pr.vert]
            p = fr.ends[seg, end]
            rv = r[seg]
            sd = np.zeros(p.shape[0])
            gs = np.zeros((p.shape[0], 3))
            hs = np.zeros((p.shape[0], 3, 3))
            for k_ob, ob in enumerate(self.obstacles):
                m = pr.obst == k_ob
                if m.any():
                    sd[m], gs[m], hs[m] = ob.signed_distance(p[m])
            g = sd - rv
            g_hat = self.g_hat_rel * 2 * rv
            b1 = barrier(g, g_hat, self.kappa, 1)
            fmax = max(fmax, float(np.abs(b1).max()))
            J = fr.J[seg, end]  # (q, 3, 7)
            dofs = self.dofs[seg]
            self._scatter(grad, dofs, np.einsum("kab,ka->kb", J, b1[:, None] * gs))
            if hessian:
                b2 = barrier(g, g_hat, self.kappa, 2)
                Hp = b2[:, None, None] * gs[:, :, None] * gs[:, None, :] + b1[:, None, None] * hs
                Hp = _project_psd(Hp) if self.project else Hp
                self._triplets(rows, cols, vals, dofs, np.einsum("kai,kab,kbj->kij", J, Hp, J))
        if not hessian:
            return grad, None, fmax
        cat = (lambda a, dt: np.concatenate(a).astype(dt) if a else np.zeros(0, dt))
        return grad, (cat(rows, np.int64), cat(cols, np.int64), cat(vals, float)), fmax

    @staticmethod
    def _scatter(grad: np.ndarray, dofs: np.ndarray, values: np.ndarray) -> None:
        keep = dofs >= 0
        grad += np.bincount(dofs[keep], weights=values[keep], minlength=grad.size)

    @staticmethod
    def _triplets(rows, cols, vals, dofs, H):
        p = dofs.shape[1]
        r = np.repeat(dofs, p, axis=1).ravel()
        c = np.tile(dofs, (1, p)).ravel()
        v = H.ravel()
        keep = (r >= 0) & (c >= 0)
        rows.append(r[keep])
        cols.append(c[keep])
        vals.append(v[keep])

    # ------------------------------------------------------------ continuous collision detection
    def max_step(self, X0: np.ndarray, X1: np.ndarray, keep: float = 0.1) -> float:
        """The largest fraction in [0, 1] of the straight path from X0 to X1 along which no gap closes
        below ``keep`` times its value at X0 (additive CCD; conservative)."""
        if self._nothing_near(X0, X1):
            return 1.0  # no pair comes within its activation distance on the way
        b = self.bodies
        V0 = _Frame(b, X0, self.n, self.edge_rest_length, jacobian=False).ends
        V1 = _Frame(b, X1, self.n, self.edge_rest_length, jacobian=False).ends
        D = V1 - V0
        move = np.sqrt(np.einsum("ijk,ijk->ij", D, D)).max(axis=1)  # (s,) largest end displacement
        if not np.any(move > 0):
            return 1.0
        r = b.segment_radius
        big = float(move.max())
        if self._free_path(V0, big, D):
            return 1.0
        alpha = 1.0
        self._neighbours(V0)
        if big < 0.2 * self.list_skin:
            # every pair that can come near within this step is in the neighbour list (see _free_path)
            cand = self._neighbours(V0)
            pt = self.list_pt
            # and of those, the pairs whose boxes over the path come within the activation distance (a pair
            # that stays further apart all along neither touches nor passes through)
            ms, mp = self._boxes_meet(np.concatenate([V0, V1], axis=1), cand, pt, 2.0 * self.g_hat_rel * self.r_max)
            cand, pt = cand[ms], pt[mp]
        else:
            cand, pt = self._broad(np.concatenate([V0, V1], axis=1), r + self.g_hat_rel * 2 * r)
        if pt.size:
            lp_pt = self._pt_motion(D, pt)

            def pt_gap_at(t, sel):
                return self._pt_gap(V0, pt[sel], D, t[sel])

            rr = r[b.vertex_segment[pt[:, 0]]] + r[b.triangle_corners[pt[:, 1], 0, 0]]
            alpha = min(alpha, _accd(pt_gap_at, lp_pt, keep, pt.shape[0], 0.5 * self.g_hat_rel * rr))
        if cand.size:
            i, j = cand[:, 0], cand[:, 1]
            lp = _relative_motion(D, i, j)
            rs = r[i] + r[j]

            def gap_at(t, sel):
                ii, jj = i[sel], j[sel]
                Ei, Ej = (V0[ii] + t[sel][:, None, None] * D[ii]), (V0[jj] + t[sel][:, None, None] * D[jj])
                return segment_distance(Ei[:, 0], Ei[:, 1], Ej[:, 0], Ej[:, 1])[0] - rs[sel]

            alpha = min(alpha, _accd(gap_at, lp, keep, i.size, 0.5 * self.g_hat_rel * rs))
        if self.obstacles:
            p0 = V0[b.vertex_segment, b.vertex_end]
            dp = D[b.vertex_segment, b.vertex_end]
            lp = np.sqrt(np.einsum("ij,ij->i", dp, dp))
            rv = r[b.vertex_segment]
            for ob in self.obstacles:
                g0 = ob.signed_distance(p0)[0] - rv
                near = np.flatnonzero(g0 < lp + 2 * self.g_hat_rel * rv)
                if not near.size:
                    continue

                def vgap(t, sel, ob=ob, near=near):
                    q = p0[near[sel]] + t[sel][:, None] * dp[near[sel]]
                    return ob.signed_distance(q)[0] - rv[near[sel]]

                alpha = min(alpha, _accd(vgap, lp[near], keep, near.size, self.g_hat_rel * rv[near]))
        return alpha

    def _free_path(self, V0: np.ndarray, big: float, D: np.ndarray | None = None) -> bool:
        """Whether no segment end moving at most ``big`` from ends V0 can close any gap below a tenth of
        itself. A pair outside the neighbour list valid at V0 is more than half a skin apart (the list holds
        every pair within a skin of its reference, which lies within a quarter skin of V0), and a step
        closes a gap by at most twice its largest move: below a fifth of the skin only listed pairs count."""
        b = self.bodies
        r = b.segment_radius
        cand = self._neighbours(V0)
        pt = self.list_pt
        if big >= 0.2 * self.list_skin:
            return False
        if self.list_floor * 0.9 > 2 * big:
            cand, pt = cand[:0], pt[:0]
        # pairs whose gap surely exceeds what the step can close (more than 2.4 times its largest move) need
        # no distance
        ms, mp = self._boxes_meet(V0, cand, pt, 2.4 * big)
        cand, pt = cand[ms], pt[mp]
        if pt.size:
            closing = self._pt_motion(D, pt) if D is not None else np.full(pt.shape[0], 2 * big)
            if np.any(self._pt_gap(V0, pt) * 0.9 <= closing):
                return False
        if cand.size:
            i, j = cand[:, 0], cand[:, 1]
            dist, *_ = segment_distance(V0[i, 0], V0[i, 1], V0[j, 0], V0[j, 1])
            closing = _relative_motion(D, i, j) if D is not None else 2 * big
            if np.any((dist - r[i] - r[j]) * 0.9 <= closing):
                return False
        if self.obstacles:
            p = V0[b.vertex_segment, b.vertex_end]
            rv = r[b.vertex_segment]
            for ob in self.obstacles:
                if float((ob.signed_distance(p)[0] - rv).min()) * 0.9 <= big:
                    return False
        return True

    def clearance(self, X: np.ndarray, search: float | None = None) -> dict:
        """The smallest gap between bodies (and with obstacles) at X and where: a dict with ``gap`` [m]
        (inf when nothing is within ``search`` [m], default the largest body diameter), the two rods
        (or the rod and the obstacle), their nodes and the point."""
        b = self.bodies
        ends = _Frame(b, X, self.n, self.edge_rest_length, jacobian=False).ends
        r = b.segment_radius
        reach = 2 * self.r_max if search is None else search
        out = {"gap": np.inf, "contacts": []}
        cand, pt = self._broad(ends, r + reach)
        if cand.size:
            i, j = cand[:, 0], cand[:, 1]
            dist, s, t, _, _, _ = segment_distance(ends[i, 0], ends[i, 1], ends[j, 0], ends[j, 1])
            gap = dist - r[i] - r[j]
            k = int(np.argmin(gap))
            if gap[k] < out["gap"]:
                point = 0.5 * (ends[i[k], 0] + s[k] * (ends[i[k], 1] - ends[i[k], 0])
                               + ends[j[k], 0] + t[k] * (ends[j[k], 1] - ends[j[k], 0]))
                names = self.model.rod_names
                out = {"gap": float(gap[k]), "rods": (names[b.segment_rod[i[k]]], names[b.segment_rod[j[k]]]),
                       "nodes": (b.segment_nodes[i[k]].tolist(), b.segment_nodes[j[k]].tolist()),
                       "point": point.tolist(), "pairs_below_zero": int((gap < 0).sum()), "contacts": []}
        if pt.size:
            gap = self._pt_gap(ends, pt)
            k = int(np.argmin(gap))
            if gap[k] < out["gap"]:
                v, t = pt[k]
                sv, sf = b.vertex_segment[v], b.triangle_corners[t, 0, 0]
                names = self.model.rod_names
                below = int((gap < 0).sum()) + int(out.get("pairs_below_zero", 0))
                out = {"gap": float(gap[k]), "rods": (names[b.segment_rod[sv]], names[b.segment_rod[sf]]),
                       "nodes": (b.segment_nodes[sv].tolist(), b.segment_nodes[sf].tolist()),
                       "point": ends[sv, b.vertex_end[v]].tolist(), "pairs_below_zero": below, "contacts": []}
        out["contacts"] = self._touching(ends) if self.settings.enabled else []
        if self.obstacles:
            p = ends[b.vertex_segment, b.vertex_end]
            rv = r[b.vertex_segment]
            for ob in self.obstacles:
                g = ob.signed_distance(p)[0] - rv
                k = int(np.argmin(g))
                if g[k] < out["gap"]:
                    seg = b.vertex_segment[k]
                    out = {"gap": float(g[k]), "rods": (self.model.rod_names[b.segment_rod[seg]], ob.name),
                           "nodes": ([int(b.segment_nodes[seg, b.vertex_end[k]])], []), "point": p[k].tolist(),
                           "pairs_below_zero": int((g < 0).sum()), "contacts": out["contacts"]}
        return out

    def _touching(self, ends: np.ndarray) -> list:
        """[[body, body or obstacle, pairs], ...]: which bodies touch (a gap within the activation distance)."""
        pr = self._pairs_at(ends)
        names = self.model.rod_names
        rods = self.bodies.segment_rod
        out: dict = {}
        for a, b_ in zip(rods[pr.seg[:, 0]], rods[pr.seg[:, 1]]):
            key = (names[min(a, b_)], names[max(a, b_)])
            out[key] = out.get(key, 0) + 1
        for a, b_ in zip(rods[self.bodies.vertex_segment[pr.pt[:, 0]]],
                         rods[self.bodies.triangle_corners[pr.pt[:, 1], 0, 0]]):
            key = (names[min(a, b_)], names[max(a, b_)])
            out[key] = out.get(key, 0) + 1
        for v, k in zip(pr.vert, pr.obst):
            key = (names[rods[self.bodies.vertex_segment[v]]], self.obstacles[k].name)
            out[key] = out.get(key, 0) + 1
        return [[a, b_, n] for (a, b_), n in sorted(out.items())]


def _accd(gap_at, lp: np.ndarray, keep: float, count: int, floor: np.ndarray | float = 0.0,
          iterations: int = 50) -> float:
    """Additive CCD over ``count`` pairs: the largest t in [0, 1] such that no pair's gap (``gap_at(t, sel)``,
    Lipschitz in t with constant ``lp``) falls below ``keep`` times its start value, or below ``floor``
    (per pair: half the barrier's reach) when that is smaller: a pair far apart may come into the barrier's
    reach in one step, where the next one sees it, instead of closing by ``1 - keep`` a step."""
    t = np.zeros(count)
    sel_all = np.ones(count, bool)
    g0 = gap_at(t, sel_all)
    if np.any(g0 <= 0):
        return 0.0
    floor = np.broadcast_to(np.asarray(floor, float), g0.shape)
    g_min = np.where(floor > 0, np.minimum(keep * g0, floor), keep * g0)
    done = lp <= 0
    t[done] = 1.0
    g = g0.copy()
    for _ in range(iterations):
        live = ~done
        if not live.any():
            break
        step = (g[live] - g_min[live]) / lp[live]
        t_new = np.minimum(t[live] + step, 1.0)
        t[live] = t_new
        idx = np.flatnonzero(live)
        finished = t_new >= 1.0
        done[idx[finished]] = True
        sel = np.zeros(count, bool)
        sel[idx[~finished]] = True
        if sel.any():
            g[sel] = gap_at(t, sel)
            # within a relative 1e-3 of the floor: stop advancing this pair here
            stuck = sel & (g <= g_min * 1.001 + 1e-15)
            done |= stuck
    return float(t.min()) if count else 1.0
