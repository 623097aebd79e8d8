"""Shared model builders for the physics tests (closed-form cases)."""

from __future__ import annotations

import numpy as np

from physics import Loads, Material, ModelBuilder, Section, State, Supports, imperfection

L = 1.0
EI = 1.0


def rod(segments: int, slenderness: float = 1e7, length: float = L, direction=(1.0, 0.0, 0.0), density=1.0):
    """A straight rod with EI = 1 and EA = slenderness * EI / L^2 (slenderness = EA L^2 / EI)."""
    E = 1e6
    sec = Section(A=slenderness * EI / (E * length**2), I=EI / E, c=0.01)
    b = ModelBuilder()
    end = np.asarray(direction, float) * length
    b.add_rod([[0.0, 0.0, 0.0], end], Material(E=E, density=density), sec, segments=segments, rest="straight")
    model = b.finalize()
    return model, model.rod_node_list[0]


def pinned_elastica(segments: int, chord: float = 0.7, slenderness: float = 1e7, amplitude: float = 1e-3):
    """Pinned-pinned rod whose right end is pushed to ``chord * L``, buckling towards +y."""
    model, nodes = rod(segments, slenderness)
    supports = Supports.free(model).pin(nodes[0]).pin(nodes[-1], position=[chord * L, 0.0, 0.0])
    x = imperfection(model, model.node_position0, nodes, [0.0, 1.0, 0.0], amplitude)
    return model, supports, Loads.none(model), State(x), nodes


def cantilever(segments: int, load: float, slenderness: float = 1e7):
    """Clamped at x = 0, tip load ``load * EI / L^2`` in -y (fixed direction)."""
    model, nodes = rod(segments, slenderness)
    supports = Supports.free(model).clamp(model, nodes[0])
    loads = Loads.none(model).with_force(nodes[-1], [0.0, -load * EI / L**2, 0.0])
    return model, supports, loads, State.initial(model), nodes
