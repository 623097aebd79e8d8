"""Supports, loads, state and the solver report: the data stage actions change.

Supports and loads are plain data (masks and target arrays). Every method
returns a new object; nothing is changed in place, so a stage's supports can
be recorded exactly as they were.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .model import Model

AXES = {"x": 0, "y": 1, "z": 2}


def axis_mask(axes: str | None) -> np.ndarray:
    """(3,) bool for an axes string such as "xyz", "z" or "xy" (None = all)."""
    if axes is None:
        return np.ones(3, bool)
    mask = np.zeros(3, bool)
    for ch in axes:
        if ch not in AXES:
            raise ValueError(f"unknown axis {ch!r} in {axes!r}; use letters from 'xyz'")
        mask[AXES[ch]] = True
    return mask


@dataclass(frozen=True, eq=False)
class Supports:
    """Which degrees of freedom are prescribed, and where to.

    fixed: (n, 3) bool, a prescribed (pinned) degree of freedom.
    target: (n, 3) [m] prescribed position of fixed degrees of freedom.
    clamp_nodes: (c, 2) int (rod end node, its neighbour in the rod).
    clamp_tangent: (c, 3) unit vector from the end node into the rod.
    clamp_length: (c,) [m] rest length of the end segment.
    clamp_EI: (c,) [N m2] bending rigidity at the clamp.
    guide_nodes, guide_normal, guide_point, guide_stiffness: (g,) nodes held in
        the plane through guide_point with unit normal guide_normal by a
        penalty spring [N/m] (physics.terms.guides); the solvers add them to keep
        a planar part planar.

    A clamp fixes the end node (all axes) and its tangent. The tangent is
    imposed through a ghost node mirrored across the tangent and a half-cell
    hinge at the end (``physics.terms.bending.ClampBending``): the classical
    second-order finite-difference clamp, instead of fixing the neighbour
    node, which moves the clamp half a segment into the rod (a first-order
    error).
    """

    fixed: np.ndarray
    target: np.ndarray
    clamp_nodes: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), np.int64))
    clamp_tangent: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    clamp_length: np.ndarray = field(default_factory=lambda: np.zeros(0))
    clamp_EI: np.ndarray = field(default_factory=lambda: np.zeros(0))
    guide_nodes: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    guide_normal: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    guide_point: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    guide_stiffness: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @classmethod
    def free(cls, model: Model) -> "Supports":
        return cls(fixed=np.zeros((model.node_count, 3), bool), target=model.node_position0.copy())

    @property
    def clamp_count(self) -> int:
        return int(self.clamp_nodes.shape[0])

    @property
    def guide_count(self) -> int:
        return int(self.guide_nodes.shape[0])

    def guided(self, nodes, normal, point, stiffness) -> "Supports":
        """Supports with extra plane guides (see physics.terms.guides)."""
        nodes = np.atleast_1d(np.asarray(nodes, np.int64))
        k = nodes.size
        return replace(
            self,
            guide_nodes=np.concatenate([self.guide_nodes, nodes]),
            guide_normal=np.vstack([self.guide_normal, np.broadcast_to(np.asarray(normal, float), (k, 3))]),
            guide_point=np.vstack([self.guide_point, np.broadcast_to(np.asarray(point, float), (k, 3))]),
            guide_stiffness=np.concatenate([self.guide_stiffness, np.broadcast_to(np.asarray(stiffness, float), (k,))]),
        )

    @property
    def fixed_nodes(self) -> np.ndarray:
        """Indices of nodes with at least one fixed degree of freedom."""
        return np.flatnonzero(self.fixed.any(axis=1))

    def pin(self, nodes, axes: str | None = None, position: np.ndarray | None = None) -> "Supports":
        """Fix ``axes`` of ``nodes`` at ``position`` ((k,3) or (3,); default: where they are in ``target``)."""
        nodes = np.atleast_1d(np.asarray(nodes, dtype=np.int64))
        mask = axis_mask(axes)
        fixed, target = self.fixed.copy(), self.target.copy()
        fixed[np.ix_(nodes, np.flatnonzero(mask))] = True
        if position is not None:
            pos = np.broadcast_to(np.asarray(position, float), (nodes.size, 3))
            target[np.ix_(nodes, np.flatnonzero(mask))] = pos[:, mask]
        return replace(self, fixed=fixed, target=target)

    def release(self, nodes=None, axes: str | None = None) -> "Supports":
        """Free ``axes`` of ``nodes`` (all nodes when None); releasing all axes also drops clamps there."""
        nodes = np.arange(self.fixed.shape[0]) if nodes is None else np.atleast_1d(np.asarray(nodes, np.int64))
        mask = axis_mask(axes)
        fixed = self.fixed.copy()
        fixed[np.ix_(nodes, np.flatnonzero(mask))] = False
        keep = ~np.isin(self.clamp_nodes[:, 0], nodes) if mask.any() else np.ones(self.clamp_count, bool)
        return replace(self, fixed=fixed, clamp_nodes=self.clamp_nodes[keep], clamp_tangent=self.clamp_tangent[keep],
                       clamp_length=self.clamp_length[keep], clamp_EI=self.clamp_EI[keep])

    def clamp(self, model: Model, node: int, tangent: np.ndarray | None = None,
              position: np.ndarray | None = None) -> "Supports":
        """Pin a rod end node in all axes and fix its tangent (default: the tangent as built)."""
        nb, l0, EI, t0 = model.rod_end_clamp(int(node))
        t = t0 if tangent is None else np.asarray(tangent, float)
        norm = np.linalg.norm(t)
        if not norm > 0:
            raise ValueError("clamp tangent must be a non-zero vector")
        s = self.pin([node], None, position)
        keep = s.clamp_nodes[:, 0] != node
        return replace(
            s,
            clamp_nodes=np.vstack([s.clamp_nodes[keep], [[int(node), nb]]]),
            clamp_tangent=np.vstack([s.clamp_tangent[keep], t / norm]),
            clamp_length=np.append(s.clamp_length[keep], l0),
            clamp_EI=np.append(s.clamp_EI[keep], EI),
        )

    def moved(self, nodes, translation: np.ndarray | None = None, rotation: np.ndarray | None = None,
              centre: np.ndarray | None = None) -> "Supports":
        """Move the targets of fixed nodes: ``rotation`` (3x3) about ``centre``, then ``translation``.

        Clamp tangents at moved nodes rotate with them. Only prescribed degrees of
        freedom move; a node's free axes are unaffected.
        """
        nodes = np.atleast_1d(np.asarray(nodes, np.int64))
        target = self.target.copy()
        p = target[nodes]
        tangent = self.clamp_tangent.copy()
        if rotation is not None:
            R = np.asarray(rotation, float)
            c = np.zeros(3) if centre is None else np.asarray(centre, float)
            p = (p - c) @ R.T + c
            hit = np.isin(self.clamp_nodes[:, 0], nodes)
            tangent[hit] = tangent[hit] @ R.T
        if translation is not None:
            p = p + np.asarray(translation, float)
        fix = self.fixed[nodes]
        target[nodes] = np.where(fix, p, target[nodes])
        return replace(self, target=target, clamp_tangent=tangent)

    def interpolate(self, other: "Supports", s: float) -> "Supports":
        """Targets a fraction ``s`` of the way from self to ``other`` (same masks as ``other``)."""
        tangent = other.clamp_tangent
        if self.clamp_count == other.clamp_count and np.array_equal(self.clamp_nodes, other.clamp_nodes):
            tangent = (1 - s) * self.clamp_tangent + s * other.clamp_tangent
            tangent = tangent / np.linalg.norm(tangent, axis=1, keepdims=True)
        return replace(other, target=(1 - s) * self.target + s * other.target, clamp_tangent=tangent)

    def resized(self, n: int) -> "Supports":
        """Supports for a model that has grown to n nodes (new nodes free)."""
        k = n - self.fixed.shape[0]
        if k <= 0:
            return self
        return replace(self, fixed=np.vstack([self.fixed, np.zeros((k, 3), bool)]),
                       target=np.vstack([self.target, np.zeros((k, 3))]))


@dataclass(frozen=True, eq=False)
class Loads:
    """External loads: point forces and a gravity field acting on the lumped masses.

    force: (n, 3) [N] point loads; gravity: (3,) [m/s2], zero when self-weight is off.
    """

    force: np.ndarray
    gravity: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @classmethod
    def none(cls, model: Model) -> "Loads":
        return cls(force=np.zeros((model.node_count, 3)))

    def with_gravity(self, g=(0.0, 0.0, -9.81)) -> "Loads":
        return replace(self, gravity=np.asarray(g, float).copy())

    def with_force(self, nodes, force, mode: str = "add") -> "Loads":
        """Point forces at ``nodes``: mode "add" adds, "set" replaces, "remove" zeroes them."""
        nodes = np.atleast_1d(np.asarray(nodes, np.int64))
        f = self.force.copy()
        F = np.broadcast_to(np.asarray(force, float), (nodes.size, 3)) if mode != "remove" else 0.0
        if mode == "add":
            np.add.at(f, nodes, F)  # build-time, not a hot path; nodes may repeat
        elif mode == "set":
            f[nodes] = F
        elif mode == "remove":
            f[nodes] = 0.0
        else:
            raise ValueError(f"unknown load mode {mode!r}; use 'add', 'set' or 'remove'")
        return replace(self, force=f)

    def external(self, model: Model) -> np.ndarray:
        """(n, 3) [N] total external force: point loads plus self-weight m g."""
        return self.force + model.node_mass[:, None] * self.gravity[None, :]

    @property
    def is_zero(self) -> bool:
        return not (np.any(self.force) or np.any(self.gravity))


@dataclass(frozen=True, eq=False)
class State:
    """Dynamic state: positions (n, 3) [m] and velocities (n, 3) [m/s]."""

    position: np.ndarray
    velocity: np.ndarray | None = None

    @classmethod
    def initial(cls, model: Model) -> "State":
        return cls(position=model.node_position0.copy())


@dataclass
class Report:
    """What a solve did: converged or not, and why, in words.

    residual: the largest out-of-balance force on a free degree of freedom
    divided by the force scale of the problem (see physics.solvers.common).
    history: per-iteration arrays ("residual", and "kinetic_energy" for the
    explicit solvers).
    """

    solver: str
    converged: bool
    reason: str
    iterations: int
    residual: float
    wall_s: float
    history: dict[str, np.ndarray] = field(default_factory=dict)
    diverged: bool = False
    stable_dt: float | None = None
    increments: int = 1
    stable: bool | None = None
