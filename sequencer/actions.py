"""Stage actions: an explicit registry of small objects that change the scene.

Every action is a validated scenario mapping (``action: NAME`` plus its
fields) with one method, ``apply(ctx, s) -> ctx``: it returns a new
:class:`Context` (model, supports, loads, start positions, named entities)
and never changes the one it is given. ``s`` in (0, 1] is how far through
the stage's increments the run is; an action with ``increments: N`` (move,
cable, set_length) reaches its target at ``s = 1`` and the others ignore
``s``. A stage is solved in ``max(increments)`` increments; in each, all of
its actions are applied in order to the context at the start of the stage,
so a stage can be replayed exactly without solving (which is how ``--resume``
rebuilds the scene).

Node selectors refer to the geometry as built (see :mod:`sequencer.node_selectors`).
The registry is :data:`ACTIONS`; an unknown action name is refused with the
list of valid names and the closest match.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Annotated, ClassVar, Literal

import numpy as np
from pydantic import AfterValidator, Field, StrictBool, model_validator

from physics import Loads, Material, Model, Section, State, Supports, imperfection, relax
from physics.joints import RIGID_BARS_PER_JOIN, JointError, join
from physics.wind import peak_velocity_pressure, wind_forces

from .errors import FieldError, unknown
from .fields import Direction, Finite, Name, Named, Pos, Selector, Strict, Vec3
from .node_selectors import Resolver

def _unique_axes(v: str) -> str:
    if len(set(v)) != len(v):
        raise ValueError(f"axes {v!r} repeats a letter")
    return v


Axes = Annotated[str, Field(pattern=r"^[xyz]{1,3}$"), AfterValidator(_unique_axes)]
"""Axes as letters, e.g. "xyz" (all), "z", "xy"; each letter at most once."""


@dataclass(frozen=True)
class Entity:
    """Something named that a later ``remove`` or ``set_length`` can refer to."""

    kind: str  # "bar", "cable", "join", "support", "load"
    bars: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    links: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    nodes: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    axes: str | None = None
    joints: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))


@dataclass(frozen=True)
class Context:
    """What actions read and return: the scene at one point of a stage."""

    model: Model
    supports: Supports
    loads: Loads
    position: np.ndarray
    """(n, 3) [m] positions the next solve starts from."""
    resolver: Resolver
    materials: dict[str, Material]
    sections: dict[str, Section]
    entities: dict[str, Entity]
    director: np.ndarray | None = None
    """(t, 3) material directors of the frame edges the next solve starts from (None: as built)."""

    @property
    def directors(self) -> np.ndarray:
        """(t, 3) the current directors (as built when none were solved for yet)."""
        return self.model.edge_director0 if self.director is None else self.director

    def with_entity(self, name: str | None, entity: Entity, fieldname: str = "name") -> "Context":
        if name is None:
            return self
        if name in self.entities:
            raise FieldError(fieldname, f"the name {name!r} is already used by a {self.entities[name].kind}")
        return replace(self, entities={**self.entities, name: entity})

    def material(self, name: str, fieldname: str = "material") -> Material:
        if name not in self.materials:
            raise FieldError(fieldname, unknown("material", name, self.materials))
        return self.materials[name]

    def section(self, name: str, fieldname: str = "section") -> Section:
        if name not in self.sections:
            raise FieldError(fieldname, unknown("section", name, self.sections))
        return self.sections[name]


class Action(Strict):
    """Base of all actions."""

    incremental: ClassVar[bool] = False

    @property
    def steps(self) -> int:
        return int(getattr(self, "increments", 1))

    def apply(self, ctx: Context, s: float) -> Context:  # pragma: no cover - abstract
        raise NotImplementedError


def _pairs(ctx: Context, a, b) -> tuple[np.ndarray, np.ndarray]:
    na, nb = ctx.resolver.nodes(a, "a"), ctx.resolver.nodes(b, "b")
    if na.size != nb.size:
        if nb.size == 1:
            nb = np.repeat(nb, na.size)
        elif na.size == 1:
            na = np.repeat(na, nb.size)
        else:
            raise FieldError("b", f"'a' picks {na.size} nodes and 'b' picks {nb.size}: they must pick the same "
                                  f"number (element k joins a[k] to b[k]) or one of them a single node")
    same = np.flatnonzero(na == nb)
    if same.size:
        raise FieldError("b", f"pair {int(same[0])} joins node {int(na[same[0]])} to itself")
    return na, nb


def rotation_matrix(axis, angle_deg: float) -> np.ndarray:
    """Rodrigues' rotation about ``axis`` by ``angle_deg`` degrees (right-hand rule)."""
    k = np.asarray(axis, float)
    k = k / np.linalg.norm(k)
    a = math.radians(angle_deg)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(a) * K + (1 - math.cos(a)) * (K @ K)


# ---------------------------------------------------------------- supports
def _end_frames(ctx: Context, n: np.ndarray, fieldname: str = "nodes") -> dict:
    """Rod-end data of nodes (Model.rod_ends), with the current tangent into the rod and director."""
    try:
        ends = ctx.model.rod_ends(n)
    except ValueError as e:
        raise FieldError(fieldname, str(e)) from None
    t = ctx.position[ends["neighbour"]] - ctx.position[n]
    ends["current_tangent"] = t / np.linalg.norm(t, axis=1, keepdims=True)
    framed = ends["edge"] >= 0
    d = np.zeros((n.size, 3))
    d[framed] = ctx.directors[ends["edge"][framed]]
    ends["director"] = d
    return ends


def _check_turn(angle_deg: float, fieldname: str) -> None:
    if abs(angle_deg) >= 180.0:
        raise FieldError(fieldname, f"a turn of {angle_deg:g} degrees in one solve is ambiguous (a frame is known "
                                    f"only up to whole turns): turn by less than 180 degrees per increment, e.g. "
                                    f"with a move's 'turn' and 'increments'")


IMPLIED_TURN_MAX = 179.0
"""[deg] A clamp ``normal`` this far or farther round from the end's face normal is refused: within a degree
of opposite, which way the end turns in one solve is a matter of rounding (as ``turn: 180`` is refused)."""


def _check_implied_turn(t: np.ndarray, now: np.ndarray, held: np.ndarray, n: np.ndarray) -> None:
    """Refuse a clamp normal (k, 3) opposite to the ends' face normals now (k, 3), across tangents t (k, 3)."""
    def across(v):
        v = v - np.einsum("ij,ij->i", v, t)[:, None] * t
        size = np.linalg.norm(v, axis=1, keepdims=True)
        return np.divide(v, size, out=np.zeros_like(v), where=size > 0)

    cos = np.einsum("ij,ij->i", across(now), across(held))
    bad = np.flatnonzero(cos < -math.cos(math.radians(180.0 - IMPLIED_TURN_MAX)))
    if bad.size:
        k = int(bad[0])
        turn = math.degrees(math.acos(max(-1.0, min(1.0, float(cos[k])))))
        raise FieldError("normal", f"node {int(n[k])}: the clamp normal {np.round(held[k], 6).tolist()} is opposite "
                                   f"to the end's face normal now ({np.round(now[k], 6).tolist()}): holding it means a "
                                   f"turn of {turn:.4g} degrees about the tangent in one solve, which is ambiguous "
                                   f"(a frame is known only up to whole turns, as with 'turn: 180'); turn the end "
                                   f"by less than 180 degrees per increment, e.g. with a move's 'turn' and "
                                   f"'increments'")


class Pin(Action):
    """Fix some or all axes of nodes where they are now (a pin, or a roller with fewer axes).

    ```yaml
    - action: pin
      nodes: [strip.start, strip.end]
      axes: xyz          # default; "z" alone is a roller free to slide in x and y
      at: [0, 0, 0]      # optional: pin at this position instead of where the node is
      twist: free        # default; "fixed" holds a framed strip's end against twisting (a fork support)
      name: feet         # optional: lets a later `remove` release exactly this support
    ```
    """

    action: Literal["pin"] = "pin"
    nodes: Selector
    axes: Axes = "xyz"
    at: Vec3 | None = None
    twist: Literal["free", "fixed"] = "free"
    name: Name | None = None

    def apply(self, ctx: Context, s: float) -> Context:
        n = ctx.resolver.nodes(self.nodes, "nodes")
        pos = np.asarray(self.at, float) if self.at is not None else ctx.position[n]
        sup = ctx.supports.pin(n, self.axes, pos)
        if self.twist == "fixed":
            ends = _end_frames(ctx, n)
            if np.any(ends["edge"] < 0):
                bad = int(n[np.flatnonzero(ends["edge"] < 0)[0]])
                raise FieldError("twist", f"node {bad}: 'twist: fixed' needs a rod with a material frame; give "
                                          f"the rod a 'normal' (the direction its face looks)")
            sup = sup.hold_twist(ctx.model, n, ends["current_tangent"], ends["director"])
        return replace(ctx, supports=sup).with_entity(self.name, Entity("support", nodes=n, axes=self.axes))


class Clamp(Action):
    """Clamp rod ends: pin all axes and fix the end tangent (Supports.clamp); on a rod with a
    material frame the clamp also holds the strip's face normal, and can turn it about the tangent.

    ```yaml
    - action: clamp
      nodes: arch.start        # rod end nodes only
      tangent: [1, 0, 1]       # optional direction into the rod; default: its current direction
      at: [0, 0, 0]            # optional position; default: where the node is
      normal: [0, 0, 1]        # framed rods: the face normal held; default: the end's current one
      turn: 45                 # framed rods: then turn the end about its tangent [deg], |turn| < 180
      name: left-clamp
    ```
    """

    action: Literal["clamp"] = "clamp"
    nodes: Selector
    tangent: Direction | None = None
    at: Vec3 | None = None
    normal: Direction | None = None
    turn: Finite | None = None
    name: Name | None = None

    def apply(self, ctx: Context, s: float) -> Context:
        n = ctx.resolver.nodes(self.nodes, "nodes")
        if self.tangent is not None and not np.any(self.tangent):
            raise FieldError("tangent", "the tangent must be a non-zero vector")
        ends = _end_frames(ctx, n)
        framed = ends["edge"] >= 0
        for key in ("normal", "turn"):
            if getattr(self, key) is not None and not framed.all():
                bad = int(n[np.flatnonzero(~framed)[0]])
                raise FieldError(key, f"node {bad}: a clamp '{key}' needs a rod with a material frame; give the "
                                      f"rod a 'normal' (the direction its face looks)")
        t = (np.broadcast_to(np.asarray(self.tangent, float), (n.size, 3)) if self.tangent is not None
             else ends["current_tangent"])
        pos = np.broadcast_to(np.asarray(self.at, float), (n.size, 3)) if self.at is not None else ctx.position[n]
        d = np.broadcast_to(np.asarray(self.normal, float), (n.size, 3)) if self.normal is not None else ends["director"]
        if self.normal is not None:
            _check_implied_turn(t, ends["director"], d, n)
        try:
            sup = ctx.supports.clamps(ctx.model, n, tangent=t, position=pos, normal=d if framed.any() else None)
            if self.turn is not None:
                _check_turn(self.turn, "turn")
                sup = sup.turned(n, math.radians(self.turn))
        except ValueError as e:
            raise FieldError("normal" if "normal" in str(e) else "nodes", str(e)) from None
        return replace(ctx, supports=sup).with_entity(self.name, Entity("support", nodes=n, axes=None))


class Release(Action):
    """Free some or all axes of supported nodes (releasing all axes also drops clamps there).

    ```yaml
    - action: release
      nodes: temporary-props   # or "all"
      axes: z                  # default: all axes
    ```

    Releasing one or two axes of a clamped rod end makes it a sliding clamp: the end node moves freely
    along those axes while the clamp keeps holding its tangent (and a framed strip's face normal).

    A release that frees nothing is refused (a FieldError on ``nodes`` naming the nodes and the axes):
    when none of the selected nodes is supported in ``axes`` (a pin or roller fixing one of them, or a
    clamp or twist fork for a release of all axes), the selection is almost surely a mistake. A larger
    selection of which only some nodes are supported (``all``, a rod, a node set) releases those and
    passes over the others silently: "release every support of this rod" is a sensible thing to say.
    """

    action: Literal["release"] = "release"
    nodes: Selector
    axes: Axes | None = None

    def apply(self, ctx: Context, s: float) -> Context:
        n = ctx.resolver.nodes(self.nodes, "nodes")
        sup = ctx.supports
        mask = np.array([self.axes is None or c in self.axes for c in "xyz"])
        held = sup.fixed[np.ix_(n, np.flatnonzero(mask))].any(axis=1)
        if mask.all():
            held |= np.isin(n, sup.clamp_nodes[:, 0]) | np.isin(n, sup.fork_nodes)
        if n.size and not held.any():
            shown = ", ".join(str(int(i)) for i in n[:8]) + (", ..." if n.size > 8 else "")
            what = "in any axis" if self.axes is None else f"in {self.axes!r}"
            raise FieldError("nodes", f"nothing to release: {'node' if n.size == 1 else 'nodes'} {shown} "
                                      f"{'has' if n.size == 1 else 'have'} no support {what} (pin or clamp "
                                      f"{'it' if n.size == 1 else 'them'} first, or check the selection)")
        return replace(ctx, supports=sup.release(n, self.axes))


class Rotation(Strict):
    axis: Direction
    angle: Finite
    """[deg], right-hand rule about ``axis``."""
    centre: Vec3 | None = None
    """Default: the centroid of the moved nodes' targets."""

    @model_validator(mode="after")
    def _axis(self):
        if not any(self.axis):
            raise ValueError("rotate.axis must be a non-zero vector")
        return self


class Scaling(Strict):
    factor: Pos
    """Distances from ``centre`` are multiplied by ``factor`` (along ``axes`` only)."""
    centre: Vec3 = (0.0, 0.0, 0.0)
    axes: Axes | None = None
    """Default: all axes. "xy" pushes nodes radially in or out in plan (a ring of feet)."""


class Move(Action):
    """Move pinned nodes: a translation, a target position, a rotation or a scaling, in increments.

    Each increment is solved to equilibrium and recorded. Only fixed axes move,
    so every moved node must be pinned (at least along the direction it moves).

    ```yaml
    - action: move
      nodes: strip.end
      by: [-0.5, 0, 0]         # or  to: [1.5, 0, 0]  (moves the nodes' centroid there)
                               # or  rotate: {axis: [0, 1, 0], angle: 30, centre: [2, 0, 0]}
                               # or  scale: {factor: 0.8, centre: [0, 0, 0], axes: xy}
                               # or  turn: 720   (clamped ends of framed strips about their own
                               #                  tangents [deg]; under 180 per increment)
      increments: 10
    ```

    ``scale`` moves every node by its own vector, towards (factor < 1) or
    away from the centre: the feet of a ring pushed radially inwards.
    """

    action: Literal["move"] = "move"
    incremental: ClassVar[bool] = True
    nodes: Selector
    by: Vec3 | None = None
    to: Vec3 | None = None
    rotate: Rotation | None = None
    scale: Scaling | None = None
    turn: Finite | None = None
    increments: Annotated[int, Field(ge=1, le=10_000)] = 1

    @model_validator(mode="after")
    def _one(self):
        given = [k for k in ("by", "to", "rotate", "scale", "turn") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(f"give exactly one of 'by', 'to', 'rotate', 'scale' or 'turn' (got {given or 'none'})")
        if self.turn is not None and abs(self.turn) / self.increments >= 180.0:
            raise ValueError(f"a turn of {self.turn:g} degrees in {self.increments} increment(s) turns "
                             f"{abs(self.turn) / self.increments:g} degrees per increment; a frame is known only "
                             f"up to whole turns, so use more increments (under 180 degrees each)")
        return self

    def apply(self, ctx: Context, s: float) -> Context:
        n = ctx.resolver.nodes(self.nodes, "nodes")
        fixed = ctx.supports.fixed[n]
        loose = n[~fixed.any(axis=1)]
        if loose.size:
            raise FieldError("nodes", f"node {int(loose[0])} is not pinned ({loose.size} of {n.size} selected nodes "
                                      f"are free); pin it before moving it")
        target = ctx.supports.target[n]
        if self.turn is not None:
            try:
                return replace(ctx, supports=ctx.supports.turned(n, math.radians(s * self.turn)))
            except ValueError as e:
                raise FieldError("nodes", f"{e}: 'turn' turns clamps of rods with a material frame") from None
        if self.rotate is not None:
            if not fixed.all():
                raise FieldError("nodes", "a rotation moves nodes along every axis: pin all axes of the moved nodes")
            c = np.asarray(self.rotate.centre, float) if self.rotate.centre is not None else target.mean(axis=0)
            R = rotation_matrix(self.rotate.axis, s * self.rotate.angle)
            return replace(ctx, supports=ctx.supports.moved(n, rotation=R, centre=c))
        if self.scale is not None:
            axes = self.scale.axes or "xyz"
            mask = np.array([c in axes for c in "xyz"])
            t = (self.scale.factor - 1.0) * (target - np.asarray(self.scale.centre, float)) * mask
            need = np.abs(t) > 0
        else:
            t = np.asarray(self.by, float) if self.by is not None else np.asarray(self.to, float) - target.mean(axis=0)
            if self.to is not None and n.size == 1:
                t = np.where(fixed[0], t, 0.0)  # a roller moved "to" a point moves only along its fixed axes
            need = np.broadcast_to(np.abs(t) > 0, fixed.shape)
        bad = np.flatnonzero((need & ~fixed).any(axis=1))
        if bad.size:
            axes = "".join("xyz"[k] for k in range(3) if need[bad[0], k] and not fixed[bad[0], k])
            raise FieldError("nodes", f"node {int(n[bad[0]])} is not pinned along {axes}: pin that axis before "
                                      f"moving the node along it")
        return replace(ctx, supports=ctx.supports.moved(n, translation=s * t))


# ------------------------------------------------------------------- loads
class SelfWeight(Action):
    """Switch self-weight (gravity on the lumped masses) on or off.

    ```yaml
    - action: self_weight
      on: true                 # default
      g: [0, 0, -9.81]         # default [m/s2]
    ```
    """

    action: Literal["self_weight"] = "self_weight"
    on: StrictBool = True
    g: Vec3 = (0.0, 0.0, -9.81)

    def apply(self, ctx: Context, s: float) -> Context:
        return replace(ctx, loads=ctx.loads.with_gravity(self.g if self.on else (0.0, 0.0, 0.0)))


class Load(Action):
    """Point forces on nodes [N per node], and moments at rod ends [N m]: add to, set, or remove them.

    ```yaml
    - action: load
      nodes: arch@0.5
      force: [0, 0, -200]      # per node [N]
      mode: add                # add (default) | set | remove (force not needed)
      increments: 1            # optional: apply the change in this many solved increments
      name: crown-load         # optional, for a later remove
    - action: load
      nodes: beam.end          # rod ends only
      moment: [0, -8.29, 0]    # [N m] a bending moment, normal to the end segment
    ```

    A moment acts as a couple on the rod's end segment that turns with it (``physics.terms.moments``):
    a bending moment about the same axis all the way, so an end moment of ``2 pi E I / L`` rolls a
    cantilever into a full circle. Only rod ends carry moments (a node inside a rod has no rotation to
    load) and only bending ones (a component along the end segment, a torque, is refused).

    With ``increments`` the change is applied in that many equal steps, each
    solved and recorded, so a load-displacement path is traced; the runner
    flags a stage whose displacement jumps far beyond the linear response to
    its load (a snap-through).
    """

    action: Literal["load"] = "load"
    incremental: ClassVar[bool] = True
    nodes: Selector
    force: Vec3 | None = None
    moment: Vec3 | None = None
    """[N m] a bending moment at each selected rod end (see above)."""
    mode: Literal["add", "set", "remove"] = "add"
    increments: Annotated[int, Field(ge=1, le=10_000)] = 1
    name: Name | None = None

    @model_validator(mode="after")
    def _force(self):
        if self.mode != "remove" and self.force is None and self.moment is None:
            raise ValueError(f"mode {self.mode!r} needs a force [fx, fy, fz] or a moment [mx, my, mz]")
        return self

    def apply(self, ctx: Context, s: float) -> Context:
        n = ctx.resolver.nodes(self.nodes, "nodes")
        loads = ctx.loads
        if self.force is not None or self.mode == "remove":
            loads = loads.with_force(n, self.force if self.force is not None else 0.0, self.mode)
        if self.moment is not None:
            try:
                loads = loads.with_moment(ctx.model, n, self.moment, self.mode, ctx.position)
            except ValueError as e:
                raise FieldError("moment", str(e)) from None
        elif self.mode == "remove":
            loads = loads.without_moments(n)
        if s < 1.0:  # part of the way from the loads before to the loads after
            loads = replace(loads, force=ctx.loads.force + s * (loads.force - ctx.loads.force))
            loads = loads.scaled_moments(ctx.loads, s)
        return replace(ctx, loads=loads).with_entity(self.name, Entity("load", nodes=n))



class Wind(Action):
    """Wind on the faces of framed strips: a quasi-static pressure [Pa] as nodal forces (physics.wind).

    ```yaml
    - action: wind
      direction: [1, 0, 0]     # where the wind blows to
      pressure: 450            # [Pa] the velocity pressure; or, by EN 1991-1-4 eq. 4.8:
      # wind_speed: 25         #   [m/s] basic wind speed v_b
      # terrain: II            #   terrain category 0, I, II, III or IV
      # height: 3.0            #   [m] reference height z
      coefficient: 1.0         # pressure coefficient of the faces (default 1)
      nodes: all               # the strips' segments with both nodes picked (default all)
      increments: 1            # optional: in this many solved increments
      name: wind               # optional, for a later remove
    ```

    Each picked frame edge (width b, length L, face normal d1) carries ``c p (w . d1) d1 b L``, half at
    each end node: the pressure acts normal to the face, scaled by the cosine between the wind and the
    face normal, pushing along the wind. The load is dead: computed from the faces as they are at the
    start of the stage and held while the stage deforms them. ``remove`` of its name removes every
    point force on its nodes (as for a named ``load``). Only rods with a material frame (a
    ``normal``) have faces.
    """

    action: Literal["wind"] = "wind"
    incremental: ClassVar[bool] = True
    direction: Direction
    pressure: Pos | None = None
    wind_speed: Annotated[float, Field(gt=0.0, le=150.0, allow_inf_nan=False, strict=True)] | None = None
    terrain: Literal["0", "I", "II", "III", "IV"] | None = None
    height: Annotated[float, Field(gt=0.0, le=1000.0, allow_inf_nan=False, strict=True)] | None = None
    coefficient: Annotated[float, Field(ge=-10.0, le=10.0, allow_inf_nan=False, strict=True)] = 1.0
    nodes: Selector = Named("all")
    increments: Annotated[int, Field(ge=1, le=10_000)] = 1
    name: Name | None = None

    @model_validator(mode="after")
    def _one_pressure(self):
        code = [k for k in ("wind_speed", "terrain", "height") if getattr(self, k) is not None]
        if self.pressure is not None and code:
            raise ValueError(f"give 'pressure' or wind_speed, terrain and height, not both (got {', '.join(code)})")
        if self.pressure is None and len(code) != 3:
            missing = [k for k in ("wind_speed", "terrain", "height") if getattr(self, k) is None]
            raise ValueError(f"give 'pressure' [Pa], or wind_speed, terrain and height (missing {', '.join(missing)})")
        if not any(self.direction):
            raise ValueError("the wind direction must be a non-zero vector")
        return self

    @property
    def velocity_pressure(self) -> float:
        """[Pa] the pressure given, or EN 1991-1-4's peak velocity pressure q_p(z)."""
        if self.pressure is not None:
            return float(self.pressure)
        return peak_velocity_pressure(self.wind_speed, self.terrain, self.height)

    def apply(self, ctx: Context, s: float) -> Context:
        picked = np.zeros(ctx.model.node_count, bool)
        picked[ctx.resolver.nodes(self.nodes, "nodes")] = True
        en = ctx.model.edge_nodes
        edges = np.flatnonzero(picked[en[:, 0]] & picked[en[:, 1]]) if en.size else np.zeros(0, np.int64)
        if not edges.size:
            raise FieldError("nodes", "no strip segment has both nodes picked: wind acts on the faces of rods with "
                                      "a material frame (give the rods a 'normal')")
        F = wind_forces(ctx.model, ctx.position, ctx.directors, edges, self.velocity_pressure, self.direction,
                        self.coefficient)
        loads = replace(ctx.loads, force=ctx.loads.force + s * F)
        touched = np.unique(en[edges].ravel())
        return replace(ctx, loads=loads).with_entity(self.name, Entity("load", nodes=touched))


# --------------------------------------------------------------- elements
class Join(Action):
    """Couple nodes of different rods: a pin joint (penalty link) or a rigid joint.

    Give explicit pairs with ``a`` and ``b`` (same number of nodes), or
    ``nodes`` plus ``within``: every pair of selected nodes on different rods
    closer than ``within`` [m] (as built) is joined. ``type: rigid`` adds
    stiff bars between the neighbours of the joined nodes, locking their
    relative rotation. Where both rods carry a material frame, a rigid joint instead holds
    their frames together: a hinge across the two joined nodes with the bending and twist
    rigidities of the stiffer rod (physics.joints.FRAME_JOINT_FACTOR), stress-free in the shape it is made
    in (segments spliced end to end, exactly one continuous strip, or two strips screwed
    together where they cross).

    ```yaml
    - action: join
      a: strip_0.end
      b: strip_1.start
      type: pinned             # pinned (default) | rigid
      name: splice
    - action: join
      nodes: all
      within: 0.001
    ```
    """

    action: Literal["join"] = "join"
    a: Selector | None = None
    b: Selector | None = None
    nodes: Selector | None = None
    within: Pos | None = None
    type: Literal["pinned", "rigid"] = "pinned"
    at: Literal["centrelines", "faces"] = "centrelines"
    """Where a pinned join of two framed strips holds them: their centreline nodes (one place), or points half
    their thickness out along their face normals, on the sides facing each other (a bolt: the strips lie face
    to face, t apart)."""
    name: Name | None = None

    @model_validator(mode="after")
    def _form(self):
        if self.at == "faces" and self.type != "pinned":
            raise ValueError("at: faces is for pinned joins (a bolt); a rigid join of framed strips is a frame joint")
        pairs = self.a is not None and self.b is not None
        near = self.nodes is not None and self.within is not None
        if pairs == near or (self.a is None) != (self.b is None) or (self.nodes is None) != (self.within is None):
            raise ValueError("give either 'a' and 'b' (explicit pairs) or 'nodes' and 'within' (coincident nodes)")
        return self

    def _node_pairs(self, ctx: Context) -> tuple[np.ndarray, np.ndarray]:
        if self.a is not None:
            return _pairs(ctx, self.a, self.b)
        from scipy.spatial import cKDTree

        n = ctx.resolver.nodes(self.nodes, "nodes")
        rod_of = ctx.model.node_rod()
        tree = cKDTree(ctx.model.node_position0[n])
        # count the pairs before listing them: 'within: 1e5' over 3,002 nodes lists 4.5 million pairs
        # (and once built 2.25 million links ran out of memory after six minutes)
        from .build import max_nodes

        limit = max_nodes()
        count = (int(tree.count_neighbors(tree, self.within)) - n.size) // 2
        per_pair = 1 + RIGID_BARS_PER_JOIN if self.type == "rigid" else 1
        if ctx.model.node_count + count * per_pair > limit:
            raise FieldError("within", f"{count:,} pairs of the {n.size:,} selected nodes lie within "
                                       f"{self.within:g} m: joining them would add about {count * per_pair:,} "
                                       f"elements ({'a link and bracing bars' if per_pair > 1 else 'a link'} "
                                       f"per pair) to the model's {ctx.model.node_count:,} nodes, above the "
                                       f"limit of {limit:,} nodes and elements; 'within' is for coincident "
                                       f"or nearly coincident nodes (e.g. 0.001 m), or raise the limit with "
                                       f"--max-nodes N")
        pairs = tree.query_pairs(self.within, output_type="ndarray")
        pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))] if len(pairs) else pairs.reshape(0, 2)
        a, b = n[pairs[:, 0]], n[pairs[:, 1]]
        keep = rod_of[a] != rod_of[b]
        if not keep.any():
            raise FieldError("within", f"no two selected nodes of different rods lie within {self.within:g} m")
        return a[keep], b[keep]

    def apply(self, ctx: Context, s: float) -> Context:
        a, b = self._node_pairs(ctx)
        _check_new_links(ctx.model, a, b, "a" if self.a is not None else "nodes")
        if self.type == "rigid":
            _check_rigid_frames(ctx.model, a, b)
        try:
            model, joint = join(ctx.model, ctx.position, ctx.directors, a, b, self.type, self.at)
        except JointError as e:
            raise FieldError(e.field, str(e)) from None
        return replace(ctx, model=model).with_entity(self.name, Entity("join", bars=joint.bars, links=joint.links,
                                                                       joints=joint.frame_joints))


def _check_new_links(model: Model, a: np.ndarray, b: np.ndarray, fieldname: str) -> None:
    """Refuse a pair of nodes joined twice (in this join or by an active earlier one): a second link
    (and, for a rigid join, a second set of bars or frame joint) would double the joint's stiffness."""
    new = np.sort(np.column_stack([a, b]), axis=1)
    old = np.sort(model.link_nodes[model.link_active].reshape(-1, 2), axis=1)
    both = np.vstack([old, new])
    _, first, counts = np.unique(both, axis=0, return_index=True, return_counts=True)
    twice = first[counts > 1]
    if twice.size:
        p, q = (int(v) for v in both[twice.min()])
        by = "an earlier join" if np.any((old[:, 0] == p) & (old[:, 1] == q)) else "this join twice"
        raise FieldError(fieldname, f"nodes {p} and {q} are already joined (by {by}): a second join of the same "
                                    f"pair would add a second link and double the joint's stiffness; join each "
                                    f"pair once (remove the earlier join by its name to change its type)")


def _check_rigid_frames(model: Model, a: np.ndarray, b: np.ndarray) -> None:
    """Refuse a rigid join between a rod with a material frame and one without: the unframed rod has no
    rotation to lock to the frame, and bracing bars between nearly collinear neighbours hold nothing at first
    order, so the joint would act as a hinge (a rod swung down 1.42 m under 0.01 N)."""
    if not model.framed:
        return
    on_frame = np.zeros(model.node_count, bool)
    on_frame[model.edge_nodes.ravel()] = True
    mixed = np.flatnonzero(on_frame[a] != on_frame[b])
    if mixed.size:
        k = int(mixed[0])
        framed, plain = (a[k], b[k]) if on_frame[a[k]] else (b[k], a[k])
        raise FieldError("type", f"a rigid join of node {int(framed)} (on a rod with a material frame) and node "
                                 f"{int(plain)} (on a rod without one) cannot lock their rotation: it would act as "
                                 f"a hinge; give both rods a 'normal', or join them with type: pinned")


class Cable(Action):
    """Add a temporary tension-only cable from ``a`` to ``b``, pulled to a length in increments.

    The cable starts at its current length (no force) and its rest length goes
    linearly to the target over the increments: this is how bent, coupled
    strip systems are form-found. Give ``length`` [m] or ``contraction``
    (target / current length), or neither to tie the nodes at their distance.

    ```yaml
    - action: cable
      name: tie
      a: strip.start
      b: strip.end
      material: steel
      section: rope
      contraction: 0.7         # or  length: 1.4
      increments: 8
    ```
    """

    action: Literal["cable"] = "cable"
    incremental: ClassVar[bool] = True
    name: Name
    a: Selector
    b: Selector
    material: str
    section: str
    length: Pos | None = None
    contraction: Pos | None = None
    increments: Annotated[int, Field(ge=1, le=10_000)] = 1

    @model_validator(mode="after")
    def _one(self):
        if self.length is not None and self.contraction is not None:
            raise ValueError("give 'length' or 'contraction', not both")
        return self

    def apply(self, ctx: Context, s: float) -> Context:
        a, b = _pairs(ctx, self.a, self.b)
        mat, sec = ctx.material(self.material), ctx.section(self.section)
        L_now = np.linalg.norm(ctx.position[b] - ctx.position[a], axis=1)
        if np.any(L_now <= 1e-12):
            raise FieldError("b", "a cable's ends coincide: its length would be zero")
        if self.length is not None:
            L_end = np.full(a.size, self.length)
        elif self.contraction is not None:
            L_end = self.contraction * L_now
        else:
            L_end = L_now
        L = L_now + s * (L_end - L_now)
        model, bars = ctx.model.with_bars(np.column_stack([a, b]), L, mat.E * sec.A, sec.A,
                                          np.ones(a.size, bool), names=[self.name] * a.size,
                                          density=np.full(a.size, mat.density))
        return replace(ctx, model=model).with_entity(self.name, Entity("cable", bars=bars))


class SetLength(Action):
    """Change the rest length of a named bar or cable (geometry or an earlier ``cable``), in increments.

    ```yaml
    - action: set_length
      name: tie
      length: 1.2              # [m]  or  factor: 0.9 (times the current rest length)
      increments: 4
    ```
    """

    action: Literal["set_length"] = "set_length"
    incremental: ClassVar[bool] = True
    name: Name
    length: Pos | None = None
    factor: Pos | None = None
    increments: Annotated[int, Field(ge=1, le=10_000)] = 1

    @model_validator(mode="after")
    def _one(self):
        if (self.length is None) == (self.factor is None):
            raise ValueError("give exactly one of 'length' or 'factor'")
        return self

    def apply(self, ctx: Context, s: float) -> Context:
        ent = ctx.entities.get(self.name)
        if ent is None or ent.kind not in ("bar", "cable"):
            valid = [k for k, e in ctx.entities.items() if e.kind in ("bar", "cable")]
            raise FieldError("name", unknown("bar or cable", self.name, valid))
        L0 = ctx.model.bar_rest_length[ent.bars]
        L1 = np.full(L0.shape, self.length) if self.length is not None else self.factor * L0
        return replace(ctx, model=ctx.model.with_bar_rest_length(ent.bars, L0 + s * (L1 - L0)))


class Relax(Action):
    """Relax the bending prestress: creep or moisture move each hinge's rest curvature (and, on a
    framed strip, its rest twist) the fraction ``factor`` of the way to its value now, then the
    stage re-solves (physics.relax). factor 1 makes the current shape stress-free in bending.

    ```yaml
    - action: relax
      nodes: all               # the hinges at these nodes (rod interior nodes)
      factor: 0.5              # 0..1
    ```
    """

    action: Literal["relax"] = "relax"
    nodes: Selector
    factor: Annotated[float, Field(ge=0.0, le=1.0, strict=False)]

    def apply(self, ctx: Context, s: float) -> Context:
        n = ctx.resolver.nodes(self.nodes, "nodes")
        m = ctx.model
        hinges = np.flatnonzero(np.isin(m.hinge_nodes[:, 1], n))
        # rigid frame joints (splices) at the selected nodes creep like the strip they join
        joints = (np.flatnonzero(np.isin(m.joint_nodes[:, 1], n) | np.isin(m.joint_nodes[:, 2], n))
                  if m.joint_nodes is not None and m.joint_count else np.zeros(0, np.int64))
        if not hinges.size and not joints.size:
            raise FieldError("nodes", "no rod hinge (interior rod node) among the selected nodes: nothing to relax")
        state = State(position=ctx.position, director=ctx.director)
        return replace(ctx, model=relax(m, state, hinges, self.factor, joints=joints))


class Remove(Action):
    """Remove named things added earlier: bars and cables, joins, supports (pin/clamp ``name``) or loads.

    Rods cannot be removed.

    ```yaml
    - action: remove
      name: [tie, temporary-props]   # one name or a list
    ```
    """

    action: Literal["remove"] = "remove"
    name: Name | list[Name]

    def apply(self, ctx: Context, s: float) -> Context:
        names = [self.name] if isinstance(self.name, str) else list(self.name)
        for i, name in enumerate(names):
            ent = ctx.entities.get(name)
            where = "name" if isinstance(self.name, str) else f"name.{i}"
            if ent is None:
                raise FieldError(where, unknown("name to remove", name, ctx.entities))
            if ent.kind in ("bar", "cable", "join"):
                model = ctx.model.deactivated(bars=ent.bars if ent.bars.size else None,
                                              links=ent.links if ent.links.size else None,
                                              joints=ent.joints if ent.joints.size else None)
                ctx = replace(ctx, model=model)
            elif ent.kind == "support":
                ctx = replace(ctx, supports=ctx.supports.release(ent.nodes, ent.axes))
            elif ent.kind == "load":
                ctx = replace(ctx, loads=ctx.loads.with_force(ent.nodes, 0.0, "remove").without_moments(ent.nodes))
            ctx = replace(ctx, entities={k: v for k, v in ctx.entities.items() if k != name})
        return ctx


class Imperfection(Action):
    """Offset nodes (in order along a rod) by a small buckling hint before the stage is solved.

    ```yaml
    - action: imperfection
      nodes: strip              # a rod (its nodes in order) or any ordered selection
      direction: [0, 0, 1]
      amplitude: 0.01           # [m]
      shape: sine               # sine (first Euler mode, zero at the ends) | uniform
      each_rod: false           # true: the hint for every rod met by the selection (e.g. nodes: all)
    ```
    """

    action: Literal["imperfection"] = "imperfection"
    nodes: Selector
    direction: Direction
    amplitude: Finite
    shape: Literal["sine", "uniform"] = "sine"
    each_rod: StrictBool = False
    """Apply the hint to every rod met by the selection separately (its nodes in rod order)."""

    @model_validator(mode="after")
    def _dir(self):
        if not any(self.direction):
            raise ValueError("direction must be a non-zero vector")
        return self

    def apply(self, ctx: Context, s: float) -> Context:
        n = ctx.resolver.nodes(self.nodes, "nodes")
        if not self.each_rod:
            return replace(ctx, position=imperfection(ctx.model, ctx.position, n, self.direction, self.amplitude,
                                                      self.shape))
        x = ctx.position
        chosen = np.zeros(ctx.model.node_count, bool)
        chosen[n] = True
        for rod in ctx.model.rod_node_list:  # a loop over rods, at build time
            if chosen[rod].any():
                x = imperfection(ctx.model, x, rod, self.direction, self.amplitude, self.shape)
        return replace(ctx, position=x)


ACTIONS: dict[str, type[Action]] = {
    cls.model_fields["action"].default: cls
    for cls in (Pin, Clamp, Move, Release, SelfWeight, Load, Wind, Join, Cable, SetLength, Relax, Remove, Imperfection)
}
"""The registry: action name -> action class."""
