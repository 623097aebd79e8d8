"""The assembled system: active terms of a model under given supports and loads.

``System`` gathers the force terms a scene actually uses (a cable net has no
bending term, a model without links no link term) into one list, ``terms``,
every one behind the protocol of ``physics.terms.protocol`` (energy, gradient,
Hessian values on a declared sparsity), and loops over it. The terms that are
linear in a strain-like vector ``y = B x`` (bars, bending vectors, clamps,
links, guides, end moments) offer the operator form and are evaluated
together, forces ``-B^T g(B x)``: two sparse products per evaluation
(``_StrainBlock``). Sparse Hessians are assembled on a pattern computed once
per model and support set from the declared element dofs of the terms of
sparsity ``"elements"`` (``physics.assembly``: the pattern, the plan of which
entries are constant, their sums; every entry the sum of its element
contributions in the order of the terms and elements, the same to the last
bit). The constant terms (``linear``: bending with a straight rest shape,
clamps, links, guides) are summed once per pattern, an assembly adds only the
changing ones (bars, curved bending, framed rods). The terms of sparsity
``"per call"`` (face links, contact, whose pairs come and go) add their
triplets to the assembled matrix.

Convergence is judged the same way for every solver (``residual``): the
largest out-of-balance force on a free degree of freedom divided by the force
scale of the problem, the largest of |applied force| and |element force|
components.

Coordinates ``X`` are (rows, 3): the node positions, then for a model with
framed rods one director row per frame edge (``Model.coordinate_count``).
A director row has one degree of freedom, its turn about the edge, in the
row's first column (``physics.terms.rods``); ``advance`` is how a step moves
coordinates (plain addition without frames, bit for bit as before).
"""

from __future__ import annotations

import copy
import weakref
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from .assembly import Assembly, Pattern, build_pattern, new_assembly
from .model import Model
from .state import Loads, Supports
from .terms import (AppliedForces, Axial, FaceLinks, Links, PlaneGuides, bending_from_clamps, bending_from_hinges,
                    end_moments, framed_clamps, framed_rods)
from .terms.rods import advance_directors, project_directors


_PATTERN_CACHE: "weakref.WeakKeyDictionary[Model, dict]" = weakref.WeakKeyDictionary()


class _StrainBlock:
    """The terms that offer the operator form (``physics.terms.protocol``), evaluated together: their
    strain-like vectors are ``y = B x`` of one stacked operator, their forces ``-B^T g(y)``: two sparse
    products per evaluation, whatever the number of terms."""

    def __init__(self, terms: list, rows: int):
        self.terms = terms
        self.B = sp.vstack([t.operator(rows) for t in terms]).tocsr()
        self.BT = self.B.T.tocsr()
        counts = np.cumsum([0] + [t.nodes.shape[0] for t in terms])
        self.slices = [slice(int(a), int(b)) for a, b in zip(counts[:-1], counts[1:])]
        self.coef_max = [np.broadcast_to(np.asarray(t.coef_max, float), (t.nodes.shape[0], 1)) for t in terms]

    def energy(self, x: np.ndarray) -> float:
        y = self.B @ x
        return sum(t.energy_from(y[sl]) for t, sl in zip(self.terms, self.slices))

    def forces(self, x: np.ndarray, f: np.ndarray, scale: float) -> tuple[np.ndarray, float]:
        """``f - B^T g(B x)`` and the force scale raised to the terms' largest force on a node."""
        y = self.B @ x
        gs = [t.force_from(y[sl]) for t, sl in zip(self.terms, self.slices)]
        for g, cm in zip(gs, self.coef_max):
            if g.size:
                scale = max(scale, float((np.abs(g) * cm).max()))
        return f - self.BT @ (np.concatenate(gs) if len(gs) > 1 else gs[0]), scale


class _ContactTerm:
    """``physics.contact.Contact`` behind the term protocol: its pairs, so its Hessian's pattern, change
    from call to call."""

    sparsity = "per call"
    linear = False
    work = False

    def __init__(self, contact):
        self.contact = contact

    def energy(self, X: np.ndarray) -> float:
        return self.contact.energy(X)

    def gradient(self, X: np.ndarray) -> tuple[np.ndarray | None, float]:
        g, _, fmax = self.contact.derivatives(X, hessian=False)
        return (g if fmax else None), fmax

    def triplets(self, X: np.ndarray, geometric: str = "exact"):
        return self.contact.derivatives(X)[1]


class System:
    """Energy, forces and Hessian of a model under supports and loads.

    ``terms`` is the one list of the scene's force terms (``physics.terms.protocol``), in the order
    their contributions are summed: applied forces, bars, bending vectors, clamps, links, plane guides,
    end moments, framed rods, face links, contact (those the scene has). The named handles (``axial``,
    ``bending``, ``clamps``, ``framed``, ``contact``, ...; None when absent) are for the outputs that
    read one term's own quantities.
    """

    def __init__(self, model: Model, supports: Supports, loads: Loads):
        self.model = model
        self.supports = supports
        self.loads = loads
        n = model.node_count
        self.n = n
        self.layout = model.layout
        self.rows = self.layout.rows
        f_ext = loads.external(model)
        if self.layout.framed:
            f_ext = self.layout.join(f_ext, np.zeros((self.layout.director_count, 3)))
        self.applied = AppliedForces(f_ext)
        bars = np.flatnonzero(model.bar_active)
        self.axial_index = bars
        self.axial = (Axial(model.bar_nodes[bars], model.bar_rest_length[bars], model.bar_EA[bars],
                            model.bar_tension_only[bars]) if bars.size else None)
        vector = np.flatnonzero(~model.hinge_framed)
        self.bending_index = vector
        self.bending = (bending_from_hinges(model.hinge_nodes[vector], model.hinge_rest_length[vector],
                                            model.hinge_EI[vector], model.hinge_rest_w[vector]) if vector.size else None)
        plain = np.setdiff1d(np.arange(supports.clamp_count), framed_clamps(supports))  # the framed: framed_rods
        self.clamp_index = plain
        self.clamps = (bending_from_clamps(supports.clamp_nodes[plain], supports.clamp_tangent[plain],
                                           supports.clamp_length[plain], supports.clamp_EI[plain]) if plain.size else None)
        face = model.link_active & np.any(model.link_offset != 0, axis=1)
        links = np.flatnonzero(model.link_active & ~face)
        self.link_index = links
        self.links = Links(model.link_nodes[links], model.link_stiffness[links]) if links.size else None
        self.guides = (PlaneGuides(supports.guide_nodes, supports.guide_normal, supports.guide_point,
                                   supports.guide_stiffness) if supports.guide_count else None)
        self.moments = (end_moments(model, loads.moment_nodes, loads.moment_rods, loads.moment)
                        if loads.moment_count else None)
        self.framed = framed_rods(model, supports) if model.framed else None
        self.face_links = FaceLinks(model, np.flatnonzero(face)) if face.any() else None
        self.contact = _contact_term(model, supports, f_ext)
        self.terms = [t for t in (self.applied, self.axial, self.bending, self.clamps, self.links, self.guides,
                                  self.moments, self.framed, self.face_links,
                                  _ContactTerm(self.contact) if self.contact is not None else None)
                      if t is not None]
        self._sort_terms()
        self._patterns: dict[tuple, Pattern] = _PATTERN_CACHE.setdefault(model, {})
        if len(self._patterns) > 16:
            self._patterns.clear()
        self._linear_hessian: dict[int, np.ndarray] = {}
        self._assemblies: "weakref.WeakKeyDictionary[Pattern, Assembly]" = weakref.WeakKeyDictionary()
        self._last_pattern: tuple | None = None
        self._energy_memo: tuple = (np.zeros(0), 0.0)  # (coordinates, internal energy) of the last call

    @property
    def f_ext(self) -> np.ndarray:
        """(rows, 3) [N] the applied forces (zero on director rows); solvers that ramp loads set it."""
        return self.applied.force

    @f_ext.setter
    def f_ext(self, value: np.ndarray) -> None:
        self.applied.force = value

    # ------------------------------------------------------------- evaluation
    def energy(self, x: np.ndarray) -> float:
        """Total potential energy [J]: strain energy minus the work of the external forces."""
        return self.internal_energy(x) + self.applied.energy(x)

    def internal_energy(self, x: np.ndarray) -> float:
        # the last point's value again, for the same coordinates bit for bit: Newton's next iteration
        # starts from the point its line search accepted (whose energy it has just evaluated), and its
        # energy tolerance evaluates the same point again; not with friction (whose lagged state changes
        # the energy at the same coordinates; contact's barrier alone is a function of them)
        memo = self._energy_memo if self.contact is None or not self.contact.has_friction else None
        xa = np.asarray(x)
        if memo is not None and xa.dtype == np.float64:
            if memo[0].shape == xa.shape and np.array_equal(memo[0].view(np.int64),
                                                             np.ascontiguousarray(xa).view(np.int64)):
                return memo[1]
            e = self._internal_energy(xa)
            self._energy_memo = (xa.copy(), e)
            return e
        return self._internal_energy(x)

    def _internal_energy(self, x: np.ndarray) -> float:
        X = np.asarray(x).reshape(-1, 3)
        e = 0.0
        for t in self._direct:
            e += t.energy(X)
        # the block's part first in the sum, as it always was (the same energy to the last bit)
        return self._block.energy(x) + e if self._block is not None else e

    def element_forces(self, x: np.ndarray) -> np.ndarray:
        """(E, 3) all element node forces of the operator-form terms, in the order of ``_scatter_nodes``."""
        if self._block is None:
            return np.zeros((0, 3))
        return np.concatenate([t.element_forces(x).reshape(-1, 3) for t in self._block.terms])

    @cached_property
    def _scatter_nodes(self) -> np.ndarray:
        if self._block is None:
            return np.zeros(0, np.int64)
        return np.concatenate([t.nodes.ravel() for t in self._block.terms])

    def forces(self, x: np.ndarray) -> tuple[np.ndarray, float]:
        """(rows, 3) [N] net force (internal + external) on every coordinate, and the force scale [N].

        The force scale is the largest component of any applied force or of
        any element's force on one of its coordinates. The operator-form terms
        are computed together (two sparse products, no per-element scatter),
        the others by their own gradients, in the order of ``terms``.
        """
        scale = self.applied.scale
        f = self.f_ext
        if self._block is not None:
            f, scale = self._block.forces(x, f, scale)
        else:
            f = f.copy()
        X = np.asarray(x).reshape(-1, 3)
        for t in self._direct:
            g, s = t.gradient(X)
            if g is not None:
                scale = max(scale, s)
                f = f - g.reshape(f.shape)
        return f, scale

    def forces_by_elements(self, x: np.ndarray) -> np.ndarray:
        """(n, 3) [N] net force from the per-element forces of the operator-form terms (a reference for
        ``forces``)."""
        fe = self.element_forces(x)
        idx = self._scatter_nodes
        f = np.column_stack([np.bincount(idx, weights=fe[:, k], minlength=self.n) for k in range(3)])
        return f + self.f_ext

    @property
    def f_ext_scale(self) -> float:
        return self.applied.scale

    # ---------------------------------------------------------------- Hessian
    @cached_property
    def _element_dofs(self) -> list[np.ndarray]:
        """The declared element dofs of every term with a fixed pattern (``_groups``), in order."""
        return [t.element_dofs() for t in self._groups]

    @property
    def has_bending(self) -> bool:
        """Whether any bending term (bending vector or framed rods) acts."""
        return self.bending is not None or self.framed is not None

    def pattern(self, dof_index: np.ndarray) -> Pattern:
        """Hessian pattern for the reduced system; ``dof_index`` (3n,) maps dofs to rows, -1 to drop.

        Patterns are cached per model (and clamp set), so the increments and
        stages of a run that keep the model share one symbolic assembly. The
        same ``dof_index`` object again (every iteration of a solve) is
        recognised without hashing it; do not change it in place.
        """
        last = self._last_pattern
        if last is not None and last[0] is dof_index:
            return last[1]
        # what the element sets depend on besides the model: supports' clamps, guides and forks, end moments
        key = (self.supports.clamp_nodes.tobytes(), self.supports.guide_nodes.tobytes(),
               self.supports.fork_nodes.tobytes(), dof_index.tobytes(), self.loads.moment_nodes.tobytes(),
               self.loads.moment_rods.tobytes())
        pat = self._patterns.get(key)
        if pat is None:
            pat = self._patterns[key] = self._build_pattern(dof_index)
        self._last_pattern = (dof_index, pat)
        return pat

    def _build_pattern(self, dof_index: np.ndarray) -> Pattern:
        return build_pattern(self._element_dofs, dof_index)

    def _assembly(self, pat: Pattern, x: np.ndarray) -> Assembly:
        asm = self._assemblies.get(pat)
        if asm is None:
            changing = tuple(not t.linear for t in self._groups)
            asm = self._assemblies[pat] = new_assembly(pat, changing, lambda g: self._constant_values(g, x))
        return asm

    def _constant_values(self, g: int, x: np.ndarray) -> np.ndarray:
        h = self._linear_hessian.get(g)
        if h is None:
            h = self._linear_hessian[g] = self._groups[g].hessian_values(x).ravel()
        return h

    def _changing_values(self, g: int, x: np.ndarray, geometric: str) -> np.ndarray:
        return self._groups[g].hessian_values(x, geometric).ravel()

    def hessian(self, x: np.ndarray, dof_index: np.ndarray, geometric: str = "exact") -> sp.csc_matrix:
        """Sparse Hessian [N/m] of the total energy restricted to the dofs with ``dof_index >= 0``.

        geometric: "exact", or "tension"/"none" to drop (part of) the axial
        geometric stiffness (see physics.terms.axial); "none" also gives the
        framed rods' Gauss-Newton matrix (physics.terms.rods).

        A ``csc_matrix`` on the pattern's own index arrays (the pattern is
        symmetric, so they are its CSR arrays too): the factorisations in
        ``physics.linalg`` take it without conversion, sort or hash. Its data
        array may be reused by a later assembly once the matrix and anything
        made from its data are gone.
        """
        pat = self.pattern(dof_index)
        asm = self._assembly(pat, x)
        data = asm.base.copy()
        for g, slots, vals in asm.steps:
            np.add.at(data, slots, self._changing_values(g, x, geometric) if vals is None else vals)
        H = pat.csc.matrix(data[: pat.nnz])
        for t in self._per_call:
            r, c, v = t.triplets(np.asarray(x).reshape(-1, 3), geometric)
            if v.size:
                r, c = dof_index[r], dof_index[c]
                keep = (r >= 0) & (c >= 0)
                H = H + sp.csc_matrix((v[keep], (r[keep], c[keep])), shape=H.shape)
        return H

    def _sort_terms(self, block: bool = True) -> None:
        """The groups of ``terms``: those with the operator form are evaluated together (built again only
        with ``block``), the others one by one; the fixed pattern's element groups; those whose pattern is
        declared per call."""
        if block:
            ops = [t for t in self.terms if hasattr(t, "operator")]
            self._block = _StrainBlock(ops, self.rows) if ops else None
        self._direct = [t for t in self.terms if not hasattr(t, "operator") and not t.work]
        self._groups = [t for t in self.terms if t.sparsity == "elements"]
        self._per_call = [t for t in self.terms if t.sparsity == "per call"]

    def without_contact(self) -> "System":
        """This system with its contact term left out (the same model, supports, loads and terms otherwise,
        sharing their state): for a solve whose result the caller checks for contact itself."""
        if self.contact is None:
            return self
        other = copy.copy(self)
        other.contact = None
        other.terms = [t for t in self.terms if not isinstance(t, _ContactTerm)]
        other._sort_terms(block=False)  # contact is not among the operator-form terms
        other._energy_memo = (np.zeros(0), 0.0)
        return other

    def twist_follows(self, x0: np.ndarray, x1: np.ndarray, samples: int = 16) -> bool:
        """Whether the frames' twists change continuously along the straight path from x0 to x1: no hinge's
        twist angle wraps past pi on the way (a jump of 2 pi between two of ``samples`` points), the way a
        rod would lose whole turns that no continuous motion of a solid rod loses. True without frames."""
        if self.framed is None:
            return True
        X0, X1 = np.asarray(x0).reshape(-1, 3), np.asarray(x1).reshape(-1, 3)
        layout = self.layout
        prev = None
        for t in np.linspace(0.0, 1.0, samples + 1):
            p, d = layout.split(X0 + t * (X1 - X0), copy=False)
            X = layout.join(p, d / np.maximum(np.linalg.norm(d, axis=1), 1e-300)[:, None])
            m = self.framed.strains(X)[:, 2]
            if prev is not None and float(np.abs(m - prev).max(initial=0.0)) > np.pi:
                return False
            prev = m
        return True

    def in_contact(self, x: np.ndarray) -> bool:
        """Whether any pair of bodies (or a body and an obstacle) is within the barrier's reach at x."""
        return self.contact is not None and not self.contact.pairs(np.asarray(x).reshape(-1, 3)).empty

    def max_step(self, x0: np.ndarray, x1: np.ndarray, keep: float = 0.1) -> float:
        """The fraction of the straight path from x0 to x1 that bodies travel without closing a gap below
        ``keep`` times its start (1 without contact; physics.contact.Contact.max_step)."""
        if self.contact is None:
            return 1.0
        return self.contact.max_step(np.asarray(x0).reshape(-1, 3), np.asarray(x1).reshape(-1, 3), keep)

    def crosses(self, x0: np.ndarray, x1: np.ndarray) -> bool:
        """Whether the straight path from x0 to x1 may bring two bodies (or a body and an obstacle) into
        contact beyond the barrier's reach: a step the line search must not take."""
        return self.contact is not None and self.max_step(x0, x1) < 1.0

    # ------------------------------------------------------------ coordinates
    def advance(self, x: np.ndarray, free: np.ndarray, step: np.ndarray) -> np.ndarray:
        """Coordinates moved by ``step`` on the ``free`` flat dofs; the shape of ``x`` is kept.

        Node coordinates add the step. A director row's first-column step is
        the turn ``l theta`` of its director: the director is carried by
        parallel transport from the edge's old tangent to its new one and
        turned by theta (physics.terms.rods.advance_directors).
        """
        out = np.array(x, dtype=float, copy=True)
        flat = out.reshape(-1)
        layout = self.layout
        if not layout.framed:
            flat[free] += step
            return out
        old = flat.reshape(-1, 3)
        turn = np.zeros(flat.size)
        turn[free] = step
        turn = turn.reshape(-1, 3)
        model = self.model
        t_old = model.edge_tangents(old)
        X = layout.join(layout.positions(old) + layout.positions(turn), layout.directors(old))
        t_new = model.edge_tangents(X)
        X[layout.node_count:] = advance_directors(layout.directors(old), t_old, t_new,
                                                  layout.directors(turn)[:, 0] / model.edge_rest_length)
        return X.reshape(x.shape)

    def project(self, x: np.ndarray) -> np.ndarray:
        """Coordinates whose directors are made unit and normal to their edges (after an extrapolation)."""
        layout = self.layout
        if not layout.framed:
            return x
        X = np.array(x, float, copy=True).reshape(-1, 3)
        X[layout.node_count:] = project_directors(layout.directors(X), self.model.edge_tangents(X))
        return X.reshape(np.shape(x))

    def graph_laplacian(self) -> sp.csr_matrix:
        """(n, n) Laplacian of the graph of the node terms' element connections (unit weights)."""
        if self._block is None:
            return sp.csr_matrix((self.n, self.n))
        pairs = []
        for t in self._block.terms:
            nodes = t.nodes
            for a in range(nodes.shape[1] - 1):
                pairs.append(nodes[:, a:a + 2])
        e = np.concatenate(pairs)
        A = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(self.n, self.n))
        A = (A + A.T).tocsr()
        A.data[:] = 1.0
        return (sp.diags(np.asarray(A.sum(axis=1)).ravel()) - A).tocsr()

    def stiffness_row_sum(self, x: np.ndarray) -> np.ndarray:
        """(n, 3) [N/m] Gershgorin bound: sum over columns of |Hessian| for every dof.

        Used for Barnes's fictitious masses and for stable time-step estimates; over the node terms
        (those of the operator form: the explicit solvers take no framed rods).
        """
        out = np.zeros(3 * self.n)
        for t in self._block.terms if self._block is not None else ():
            H = t.element_hessian(x)
            rs = np.abs(H).sum(axis=2).ravel()
            out += np.bincount(t.element_dofs().ravel(), weights=rs, minlength=3 * self.n)
        return out.reshape(self.n, 3)

    # ----------------------------------------------------------------- outputs
    def reactions(self, x: np.ndarray, fixed: np.ndarray) -> np.ndarray:
        """(n, 3) [N] force the supports exert on the structure (zero on free dofs)."""
        f, _ = self.forces(x)
        return np.where(fixed, -f, 0.0)

    def bar_axial_force(self, x: np.ndarray) -> np.ndarray:
        """(m,) [N] axial force of every bar of the model (0 for inactive bars)."""
        out = np.zeros(self.model.bar_count)
        if self.axial is not None:
            out[self.axial_index] = self.axial.axial_force(x)
        return out

    def hinge_moments(self, x: np.ndarray) -> np.ndarray:
        """(h, 3) [N m] at each hinge: bending moment about the first (weak) axis, about the second
        (strong) axis, and the torque. A hinge without a frame has one isotropic moment (first
        column) and no torque."""
        out = np.zeros((self.model.hinge_count, 3))
        if self.bending is not None:
            out[self.bending_index, 0] = self.bending.bending_moment(x)
        fr = self.framed
        if fr is not None:
            out[fr.hinge_index] = fr.hinge_values(fr.moments(x))
        return out

    def joint_moments(self, x: np.ndarray) -> np.ndarray:
        """(k, 3) [N m] at each rigid frame joint (``Model.joint_nodes``; zero where removed): the bending
        moments about the first (weak) and second (strong) axis and the torque, like ``hinge_moments``."""
        return self.joint_values(self.framed.moments(x) if self.framed is not None else None)

    def joint_values(self, element_values: np.ndarray | None) -> np.ndarray:
        """(k, 3) per model joint (zero where removed) of per-element values of the framed term (its
        strains or moments): the active joints are the term's last elements
        (``physics.terms.framed.framed_rods``)."""
        model = self.model
        k = model.joint_count if model.joint_nodes is not None else 0
        out = np.zeros((k, 3))
        active = np.flatnonzero(model.joint_active) if k else np.zeros(0, np.int64)
        if element_values is not None and active.size:
            out[active] = element_values[-active.size:]
        return out

    def hinge_bending_moment(self, x: np.ndarray) -> np.ndarray:
        """(h,) [N m] bending moment at each hinge (the resultant of both axes for framed rods)."""
        M = self.hinge_moments(x)
        out = np.hypot(M[:, 0], M[:, 1])
        vec = self.bending_index
        out[vec] = M[vec, 0]
        return out

    def clamp_bending_moment(self, x: np.ndarray) -> np.ndarray:
        """(c,) [N m] bending moment at each clamped end."""
        out = np.zeros(self.supports.clamp_count)
        if self.clamps is not None:
            out[self.clamp_index] = self.clamps.bending_moment(x)
        fr = self.framed
        if fr is not None:
            M = fr.clamp_values(fr.moments(x))
            out[fr.clamp_index] = np.hypot(M[:, 0], M[:, 1])
        return out


_BODIES: "weakref.WeakKeyDictionary[Model, object]" = weakref.WeakKeyDictionary()
_BODIES_BY_INPUT: list = []  # (inputs, bodies) of the last few models, newest first
_BODY_FIELDS = ("node_position0", "rod_thickness", "rod_width", "rod_framed", "rod_closed", "rod_node_list",
                "edge_nodes", "link_nodes", "link_active", "joint_nodes", "joint_active")


def _same_input(a, b) -> bool:
    if a is b:
        return True
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(_same_input(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray) and isinstance(b, np.ndarray):
        return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b)
    return False


def contact_bodies_of(model: Model):
    """The model's contact bodies (physics.contact.contact_bodies), built once per model, and shared by
    models that differ in nothing they are built from (a stage makes a model per increment)."""
    from .contact import ContactSettings, contact_bodies

    if model not in _BODIES:
        settings = model.contact or ContactSettings()
        inputs = (settings.fibres,) + tuple(getattr(model, f) for f in _BODY_FIELDS)
        hit = next((b for key, b in _BODIES_BY_INPUT
                    if key[0] == inputs[0] and all(_same_input(x, y) for x, y in zip(key[1:], inputs[1:]))), False)
        if hit is False:
            hit = contact_bodies(model, settings)
            _BODIES_BY_INPUT.insert(0, (inputs, hit))
            del _BODIES_BY_INPUT[4:]
        _BODIES[model] = hit
    return _BODIES[model]


_BENDING_SCALE: "weakref.WeakKeyDictionary[Model, float]" = weakref.WeakKeyDictionary()


def _contact_term(model: Model, supports: Supports, f_ext: np.ndarray):
    """The contact term of a scene whose contact is enabled and that has bodies, else None."""
    settings = model.contact
    if settings is None or not settings.enabled:
        return None
    bodies = contact_bodies_of(model)
    if bodies is None:
        return None
    from .contact import Contact

    # the force scale the barrier stiffness is set from: the larger of the applied forces (weights included)
    # and the bodies' bending forces (E I over a segment length squared), so that the barrier is stiff beside
    # the bodies it holds apart: a rigid ground, not an elastic foundation that spreads a point reaction
    scale = float(np.abs(f_ext).max()) if f_ext.size else 0.0
    if model not in _BENDING_SCALE:
        on_rod = model.bar_rod >= 0
        _BENDING_SCALE[model] = 0.0
        if model.rod_count and on_rod.any():
            seg = float(np.median(model.bar_rest_length[on_rod]))
            _BENDING_SCALE[model] = float(np.median(model.rod_stiffness[:, 0])) / seg ** 2
    scale = max(scale, _BENDING_SCALE[model])
    return Contact(model, bodies, supports.obstacles, settings, force_scale=max(scale, 1e-9),
                   fixed=supports.fixed)

