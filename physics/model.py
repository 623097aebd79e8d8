"""The frozen model: nodes, rods, bars/cables, bending hinges and links as arrays.

A :class:`ModelBuilder` collects entities one by one and returns indices;
:meth:`ModelBuilder.finalize` freezes them into a :class:`Model` whose fields
are plain numpy arrays named ``<entity>_<quantity>`` (shape and unit in each
docstring). Stage actions never mutate a model: they derive a new one with
:meth:`Model.with_bars`, :meth:`Model.with_links`, :meth:`Model.with_bar_rest_length`
or :meth:`Model.deactivated`; element indices stay stable, removed elements are
marked inactive.

Rods are polylines of nodes joined by axial bars (one per segment) with a
bending hinge at every interior node. The hinge uses the seed's bending vector
(Williams's sketch; Adriaenssens & Barnes 2001, "Tensegrity spline beam and
grid shell structures"): for a hinge ``(A, B, C)`` with rest segment lengths
``l1 = |B-A|``, ``l2 = |C-B|``::

    w = (C - B) / l2 - (B - A) / l1          # = (A + C - 2B) / l for l1 = l2 = l
    kappa = 2 w / (l1 + l2)                  # discrete curvature vector [1/m]
    energy = EI / 2 |kappa|^2 (l1 + l2) / 2 = EI / (l1 + l2) |w|^2

For equal segments ``|A + C - 2B| = 2 l sin(phi/2)`` with ``phi`` the turning
angle, so ``|kappa| = 2 sin(phi/2)/l = phi/l (1 + O(phi^2))``: the discrete
bending energy approximates the elastica's ``EI/2 int kappa^2 ds`` to second
order in the segment length. See ``physics.terms.bending``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np

from .sections import Material, Section

#: Link stiffness as a multiple of the stiffest axial spring at either node.
LINK_STIFFNESS_FACTOR = 10.0


@dataclass(frozen=True, eq=False)
class Model:
    """Static description of the structure (topology and parameters).

    Every array is read-only by convention; derive a new model to change it.
    """

    node_position0: np.ndarray
    """(n, 3) [m] positions as built (the start of the first stage)."""
    node_mass: np.ndarray
    """(n,) [kg] lumped mass: half of each attached element's density * A * L."""

    bar_nodes: np.ndarray
    """(m, 2) int node indices of each axial element (rod segments, bars, cables)."""
    bar_rest_length: np.ndarray
    """(m,) [m] unstressed length L0."""
    bar_EA: np.ndarray
    """(m,) [N] axial rigidity E * A; the spring constant is EA / L0."""
    bar_area: np.ndarray
    """(m,) [m2] cross-section area (for axial stress)."""
    bar_tension_only: np.ndarray
    """(m,) bool: a cable carries no compression."""
    bar_active: np.ndarray
    """(m,) bool: inactive (removed) elements carry no force."""
    bar_rod: np.ndarray
    """(m,) int rod index of a rod segment, -1 for a free-standing bar or cable."""

    hinge_nodes: np.ndarray
    """(h, 3) int nodes (A, B, C) of each bending hinge, B the interior node."""
    hinge_rest_length: np.ndarray
    """(h, 2) [m] rest lengths l1 = |B - A|, l2 = |C - B|."""
    hinge_EI: np.ndarray
    """(h,) [N m2] bending rigidity E * I."""
    hinge_rest_w: np.ndarray
    """(h,) [-] magnitude of the rest bending vector |w0| (0 for a straight rest shape)."""
    hinge_section_modulus: np.ndarray
    """(h,) [m3] elastic section modulus I / c, so sigma = M / (I / c)."""
    hinge_strength: np.ndarray
    """(h,) [Pa] material bending strength, NaN where none was given."""
    hinge_rod: np.ndarray
    """(h,) int rod index of each hinge."""

    link_nodes: np.ndarray
    """(k, 2) int nodes held together by a zero-length penalty spring (a pin joint)."""
    link_stiffness: np.ndarray
    """(k,) [N/m] penalty stiffness of each link."""
    link_active: np.ndarray
    """(k,) bool."""

    rod_names: tuple[str, ...]
    """(r,) rod names."""
    rod_node_list: tuple[np.ndarray, ...]
    """(r,) node indices of each rod in order (ragged)."""
    rod_closed: np.ndarray
    """(r,) bool: the rod is a closed loop."""
    bar_names: tuple[str, ...] = ()
    """(m,) element names ("" for rod segments)."""

    # ------------------------------------------------------------------ sizes
    @property
    def node_count(self) -> int:
        return int(self.node_position0.shape[0])

    @property
    def bar_count(self) -> int:
        return int(self.bar_nodes.shape[0])

    @property
    def hinge_count(self) -> int:
        return int(self.hinge_nodes.shape[0])

    @property
    def link_count(self) -> int:
        return int(self.link_nodes.shape[0])

    @property
    def rod_count(self) -> int:
        return len(self.rod_names)

    @property
    def total_mass(self) -> float:
        """[kg] total lumped mass."""
        return float(self.node_mass.sum())

    def rod_nodes_padded(self) -> np.ndarray:
        """(r, kmax) int node indices of each rod, padded with -1."""
        kmax = max((len(r) for r in self.rod_node_list), default=0)
        out = np.full((self.rod_count, kmax), -1, dtype=np.int64)
        for i, nodes in enumerate(self.rod_node_list):
            out[i, : len(nodes)] = nodes
        return out

    def rod_index(self, name: str) -> int:
        try:
            return self.rod_names.index(name)
        except ValueError:
            raise KeyError(f"no rod named {name!r}; rods are {list(self.rod_names)}") from None

    def rod_end_clamp(self, node: int) -> tuple[int, float, float, np.ndarray]:
        """For a rod end node: (neighbour node, rest segment length, EI, tangent into the rod).

        Raises ValueError when the node is not the end of an open rod.
        """
        for r, nodes in enumerate(self.rod_node_list):
            if self.rod_closed[r] or len(nodes) < 2:
                continue
            if nodes[0] == node:
                nb = int(nodes[1])
            elif nodes[-1] == node:
                nb = int(nodes[-2])
            else:
                continue
            seg = np.flatnonzero((self.bar_rod == r) & (
                ((self.bar_nodes[:, 0] == node) & (self.bar_nodes[:, 1] == nb))
                | ((self.bar_nodes[:, 1] == node) & (self.bar_nodes[:, 0] == nb))))
            l0 = float(self.bar_rest_length[seg[0]])
            hinge = np.flatnonzero(self.hinge_rod == r)
            EI = float(self.hinge_EI[hinge[0]]) if hinge.size else float(self._rod_EI[r])
            t = self.node_position0[nb] - self.node_position0[node]
            return nb, l0, EI, t / np.linalg.norm(t)
        raise ValueError(f"node {node} is not the end of an open rod: only rod ends can be clamped")

    # -------------------------------------------------------------- derivations
    def with_bars(self, nodes: np.ndarray, rest_length: np.ndarray, EA: np.ndarray, area: np.ndarray,
                  tension_only: np.ndarray, names: Sequence[str] | None = None,
                  density: np.ndarray | None = None) -> tuple["Model", np.ndarray]:
        """A new model with extra bars/cables appended; returns (model, new bar indices)."""
        nodes = np.asarray(nodes, dtype=np.int64).reshape(-1, 2)
        k = nodes.shape[0]
        mass = self.node_mass.copy()
        if density is not None:
            seg_mass = np.asarray(density, float) * np.asarray(area, float) * np.asarray(rest_length, float)
            mass += _lump(nodes, seg_mass, self.node_count)
        idx = np.arange(self.bar_count, self.bar_count + k)
        names = tuple(names) if names is not None else ("",) * k
        new = replace(
            self,
            node_mass=mass,
            bar_nodes=np.vstack([self.bar_nodes, nodes]),
            bar_rest_length=np.concatenate([self.bar_rest_length, np.broadcast_to(rest_length, (k,))]).astype(float),
            bar_EA=np.concatenate([self.bar_EA, np.broadcast_to(EA, (k,))]).astype(float),
            bar_area=np.concatenate([self.bar_area, np.broadcast_to(area, (k,))]).astype(float),
            bar_tension_only=np.concatenate([self.bar_tension_only, np.broadcast_to(tension_only, (k,))]).astype(bool),
            bar_active=np.concatenate([self.bar_active, np.ones(k, bool)]),
            bar_rod=np.concatenate([self.bar_rod, np.full(k, -1, np.int64)]),
            bar_names=tuple(self.bar_names) + names,
        )
        return new, idx

    def with_links(self, nodes: np.ndarray, stiffness: np.ndarray | None = None) -> tuple["Model", np.ndarray]:
        """A new model with zero-length penalty links appended; returns (model, new link indices).

        The default stiffness is LINK_STIFFNESS_FACTOR times the stiffest axial
        spring EA/L0 at either node, so a link opens by a tenth of the elastic
        elongation of its neighbouring segments under the same force.
        """
        nodes = np.asarray(nodes, dtype=np.int64).reshape(-1, 2)
        if stiffness is None:
            stiffness = LINK_STIFFNESS_FACTOR * self.node_axial_stiffness()[nodes].max(axis=1)
        k = nodes.shape[0]
        idx = np.arange(self.link_count, self.link_count + k)
        new = replace(
            self,
            link_nodes=np.vstack([self.link_nodes, nodes]),
            link_stiffness=np.concatenate([self.link_stiffness, np.broadcast_to(stiffness, (k,))]).astype(float),
            link_active=np.concatenate([self.link_active, np.ones(k, bool)]),
        )
        return new, idx

    def with_bar_rest_length(self, bars: np.ndarray, rest_length: np.ndarray) -> "Model":
        """A new model with the rest length of the given bars changed (cable shortening)."""
        L0 = self.bar_rest_length.copy()
        L0[np.asarray(bars, dtype=np.int64)] = rest_length
        if not np.all(L0 > 0):
            raise ValueError("rest lengths must stay positive")
        return replace(self, bar_rest_length=L0)

    def deactivated(self, bars: np.ndarray | None = None, links: np.ndarray | None = None) -> "Model":
        """A new model with the given bars and/or links removed (marked inactive)."""
        bar_active, link_active = self.bar_active.copy(), self.link_active.copy()
        if bars is not None:
            bar_active[np.asarray(bars, dtype=np.int64)] = False
        if links is not None:
            link_active[np.asarray(links, dtype=np.int64)] = False
        return replace(self, bar_active=bar_active, link_active=link_active)

    def node_axial_stiffness(self) -> np.ndarray:
        """(n,) [N/m] the stiffest active axial spring EA/L0 attached to each node."""
        k = np.where(self.bar_active, self.bar_EA / self.bar_rest_length, 0.0)
        out = np.zeros(self.node_count)
        np.maximum.at(out, self.bar_nodes[:, 0], k)  # build-time only, not a hot path
        np.maximum.at(out, self.bar_nodes[:, 1], k)
        if not np.any(out > 0):
            return np.ones(self.node_count)
        out[out == 0] = out[out > 0].max()
        return out

    @property
    def _rod_EI(self) -> np.ndarray:
        return np.zeros(self.rod_count)


def _lump(nodes: np.ndarray, element_mass: np.ndarray, n: int) -> np.ndarray:
    """Half of each two-node element's mass to each of its nodes."""
    half = np.repeat(0.5 * element_mass, 2)
    return np.bincount(nodes.ravel(), weights=half, minlength=n)


def resample_polyline(points: np.ndarray, segments: int) -> np.ndarray:
    """(segments+1, 3) points at equal arclength along a polyline (linear interpolation)."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = np.linspace(0.0, s[-1], segments + 1)
    return np.column_stack([np.interp(t, s, points[:, k]) for k in range(3)])


class ModelBuilder:
    """Collects nodes, rods, bars, cables and links; ``finalize()`` freezes them.

    Entities are stored in blocks of arrays (a rod adds one block of segments
    and one of hinges), so building a lattice of 1e5 nodes costs O(n).

    Example::

        b = ModelBuilder()
        steel = Material(E=210e9, density=7850)
        rod = b.add_rod([[0, 0, 0], [1, 0, 0]], steel, Section.circle(0.01), segments=20)
        model = b.finalize()
        ends = b.rod_nodes(rod)[[0, -1]]
    """

    def __init__(self) -> None:
        self._P = np.zeros((64, 3))
        self._n = 0
        self._extra_mass: list[tuple[int, float]] = []
        self._bars: list[dict] = []
        self._hinges: list[dict] = []
        self._links: list[tuple] = []
        self._rods: list[tuple] = []
        self._rod_names: set[str] = set()
        self._bar_count = 0

    @property
    def node_count(self) -> int:
        return self._n

    def _positions(self) -> np.ndarray:
        return self._P[: self._n]

    def add_node(self, position: Sequence[float], mass: float = 0.0) -> int:
        """Add one node at ``position`` [m] with an extra point mass [kg]; returns its index."""
        p = np.asarray(position, dtype=float).reshape(-1)
        if p.size == 2:
            p = np.append(p, 0.0)
        if p.size != 3 or not np.all(np.isfinite(p)):
            raise ValueError(f"node position must be 2 or 3 finite numbers, got {position!r}")
        idx = int(self.add_nodes(p[None, :])[0])
        if mass:
            self._extra_mass.append((idx, float(mass)))
        return idx

    def add_nodes(self, positions: np.ndarray) -> np.ndarray:
        """Add nodes at (k, 3) positions; returns their (k,) indices."""
        pts = np.atleast_2d(np.asarray(positions, dtype=float))
        if pts.shape[1] == 2:
            pts = np.column_stack([pts, np.zeros(len(pts))])
        if pts.ndim != 2 or pts.shape[1] != 3 or not np.all(np.isfinite(pts)):
            raise ValueError("node positions must be a (k, 2|3) array of finite numbers")
        k = pts.shape[0]
        while self._n + k > self._P.shape[0]:
            self._P = np.vstack([self._P, np.zeros_like(self._P)])
        self._P[self._n: self._n + k] = pts
        idx = np.arange(self._n, self._n + k, dtype=np.int64)
        self._n += k
        return idx

    def add_rod(self, points: Sequence[Sequence[float]], material: Material, section: Section,
                segments: int | None = None, max_segment_length: float | None = None,
                rest: str = "given", closed: bool = False, name: str | None = None) -> int:
        """Add a rod along a polyline; returns the rod index.

        points: (p, 2|3) polyline [m]. segments / max_segment_length: resample to
        that many equal segments (or the fewest no longer than the maximum);
        with neither, the points are the nodes. rest: "given" keeps the
        geometry's curvature as the stress-free shape, "straight" makes the rod
        stress-free only when straight (a strip cut flat and bent on site).
        closed: join the last point back to the first (a ring).
        """
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] not in (2, 3) or pts.shape[0] < 2:
            raise ValueError(f"rod {name!r}: points must be a (p>=2, 2|3) array")
        if pts.shape[1] == 2:
            pts = np.column_stack([pts, np.zeros(len(pts))])
        if not np.all(np.isfinite(pts)):
            raise ValueError(f"rod {name!r}: points must be finite")
        if closed:
            pts = np.vstack([pts, pts[:1]])
        length = float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
        if length <= 0:
            raise ValueError(f"rod {name!r}: zero length")
        if max_segment_length is not None:
            if max_segment_length <= 0:
                raise ValueError(f"rod {name!r}: max_segment_length must be positive")
            segments = max(1, math.ceil(length / max_segment_length - 1e-9))
        if segments is not None:
            if segments < (3 if closed else 1):
                raise ValueError(f"rod {name!r}: needs at least {3 if closed else 1} segments")
            pts = resample_polyline(pts, int(segments))
        if closed:
            pts = pts[:-1]
        nodes = self.add_nodes(pts)
        return self.add_rod_on_nodes(nodes, material, section, rest=rest, closed=closed, name=name)

    def add_rod_on_nodes(self, nodes: Sequence[int], material: Material, section: Section,
                         rest: str = "given", closed: bool = False, name: str | None = None) -> int:
        """Add a rod through existing nodes (rods sharing a node meet in a pin joint)."""
        nodes = np.asarray(nodes, dtype=np.int64)
        if rest not in ("given", "straight"):
            raise ValueError(f"rod {name!r}: rest must be 'given' or 'straight', got {rest!r}")
        if nodes.size < 2:
            raise ValueError(f"rod {name!r}: needs at least two nodes")
        if nodes.min() < 0 or nodes.max() >= self._n:
            raise ValueError(f"rod {name!r}: node index out of range")
        r = len(self._rods)
        name = name if name is not None else f"rod{r}"
        if name in self._rod_names:
            raise ValueError(f"duplicate rod name {name!r}")
        P = self._positions()
        seq = np.append(nodes, nodes[0]) if closed else nodes
        seg_len = np.linalg.norm(np.diff(P[seq], axis=0), axis=1)
        if np.any(seg_len <= 1e-12 * max(1.0, float(seg_len.max()))):
            bad = int(np.argmin(seg_len))
            raise ValueError(f"rod {name!r}: zero-length segment between its nodes {bad} and {bad + 1}")
        k = seg_len.size
        self._bars.append(dict(nodes=np.column_stack([seq[:-1], seq[1:]]), L=seg_len,
                               EA=np.full(k, material.E * section.A), A=np.full(k, section.A),
                               tension=np.zeros(k, bool), rod=np.full(k, r, np.int64),
                               mass=material.density * section.A * seg_len, names=("",) * k))
        self._bar_count += k
        if closed:
            trip = np.column_stack([np.roll(nodes, 1), nodes, np.roll(nodes, -1)])
            l1, l2 = np.roll(seg_len, 1), seg_len
        else:
            trip = np.column_stack([nodes[:-2], nodes[1:-1], nodes[2:]])
            l1, l2 = seg_len[:-1], seg_len[1:]
        if rest == "given" and len(trip):
            w0 = (P[trip[:, 2]] - P[trip[:, 1]]) / l2[:, None] - (P[trip[:, 1]] - P[trip[:, 0]]) / l1[:, None]
            rest_w = np.linalg.norm(w0, axis=1)
            rest_w[rest_w < 1e-12] = 0.0
        else:
            rest_w = np.zeros(len(trip))
        h = len(trip)
        strength = material.strength if material.strength is not None else math.nan
        self._hinges.append(dict(nodes=trip.reshape(-1, 3), l=np.column_stack([l1, l2]).reshape(-1, 2),
                                 EI=np.full(h, material.E * section.I), w=rest_w,
                                 W=np.full(h, section.I / section.c), strength=np.full(h, strength),
                                 rod=np.full(h, r, np.int64)))
        self._rods.append((name, nodes, closed))
        self._rod_names.add(name)
        return r

    def add_bar(self, i: int, j: int, material: Material, section: Section, rest_length: float | None = None,
                tension_only: bool = False, name: str = "") -> int:
        """Add a two-node axial element; rest length defaults to the current distance."""
        if i == j:
            raise ValueError(f"bar {name!r}: both ends are node {i}")
        P = self._positions()
        L = float(np.linalg.norm(P[j] - P[i])) if rest_length is None else float(rest_length)
        if not L > 0:
            raise ValueError(f"bar {name!r}: rest length must be positive, got {L}")
        self._bars.append(dict(nodes=np.array([[i, j]], np.int64), L=np.array([L]),
                               EA=np.array([material.E * section.A]), A=np.array([section.A]),
                               tension=np.array([bool(tension_only)]), rod=np.array([-1], np.int64),
                               mass=np.array([material.density * section.A * L]), names=(name,)))
        self._bar_count += 1
        return self._bar_count - 1

    def add_cable(self, i: int, j: int, material: Material, section: Section, rest_length: float | None = None,
                  name: str = "") -> int:
        """Add a tension-only axial element (carries no compression)."""
        return self.add_bar(i, j, material, section, rest_length, tension_only=True, name=name)

    def add_link(self, i: int, j: int, stiffness: float | None = None) -> int:
        """Hold nodes i and j together (a pin joint between two rods); default stiffness as Model.with_links."""
        if i == j:
            raise ValueError(f"link joins node {i} to itself")
        self._links.append((int(i), int(j), stiffness))
        return len(self._links) - 1

    def rod_nodes(self, rod: int) -> np.ndarray:
        return self._rods[rod][1]

    def finalize(self) -> Model:
        """Freeze everything into a :class:`Model` of arrays."""
        n = self._n
        if n == 0:
            raise ValueError("the model has no nodes")
        pos = self._positions().copy()

        def cat(blocks, key, shape, dtype):
            if not blocks:
                return np.zeros(shape, dtype)
            return np.concatenate([b[key] for b in blocks]).astype(dtype)

        bars, hinges = self._bars, self._hinges
        bar_nodes = cat(bars, "nodes", (0, 2), np.int64).reshape(-1, 2)
        mass = _lump(bar_nodes, cat(bars, "mass", (0,), float), n)
        for i, extra in self._extra_mass:
            mass[i] += extra
        model = Model(
            node_position0=pos,
            node_mass=mass,
            bar_nodes=bar_nodes,
            bar_rest_length=cat(bars, "L", (0,), float),
            bar_EA=cat(bars, "EA", (0,), float),
            bar_area=cat(bars, "A", (0,), float),
            bar_tension_only=cat(bars, "tension", (0,), bool),
            bar_active=np.ones(bar_nodes.shape[0], dtype=bool),
            bar_rod=cat(bars, "rod", (0,), np.int64),
            bar_names=tuple(nm for b in bars for nm in b["names"]),
            hinge_nodes=cat(hinges, "nodes", (0, 3), np.int64).reshape(-1, 3),
            hinge_rest_length=cat(hinges, "l", (0, 2), float).reshape(-1, 2),
            hinge_EI=cat(hinges, "EI", (0,), float),
            hinge_rest_w=cat(hinges, "w", (0,), float),
            hinge_section_modulus=cat(hinges, "W", (0,), float),
            hinge_strength=cat(hinges, "strength", (0,), float),
            hinge_rod=cat(hinges, "rod", (0,), np.int64),
            link_nodes=np.zeros((0, 2), dtype=np.int64),
            link_stiffness=np.zeros(0),
            link_active=np.zeros(0, dtype=bool),
            rod_names=tuple(r[0] for r in self._rods),
            rod_node_list=tuple(np.asarray(r[1], dtype=np.int64) for r in self._rods),
            rod_closed=np.array([r[2] for r in self._rods], dtype=bool),
        )
        if self._links:
            nodes = np.array([(a, b) for a, b, _ in self._links], dtype=np.int64)
            default = LINK_STIFFNESS_FACTOR * model.node_axial_stiffness()[nodes].max(axis=1)
            k = np.array([default[i] if s is None else s for i, (_, _, s) in enumerate(self._links)], float)
            model, _ = model.with_links(nodes, k)
        return model
