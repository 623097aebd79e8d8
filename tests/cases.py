"""Shared model builders and scenario texts for the tests (closed-form cases); tests import these, never
each other."""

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


# the two-bar von Mises truss: apex at height H over a half span A_HALF, bars of axial stiffness EA
A_HALF, TRUSS_H, TRUSS_EA = 1.0, 0.1, 1e6


def von_mises_truss():
    """The truss pinned at both feet: (model, supports); node 1 is the apex."""
    b = ModelBuilder()
    b.add_nodes([[-A_HALF, 0, 0], [0, 0, TRUSS_H], [A_HALF, 0, 0]])
    mat, sec = Material(E=1e11), Section.area_only(TRUSS_EA / 1e11)
    b.add_bar(0, 1, mat, sec)
    b.add_bar(1, 2, mat, sec)
    model = b.finalize()
    return model, Supports.free(model).pin([0, 2])


def von_mises_load(z):
    """The apex load P(z) = 2 E A (L0 - L) / L0 * z / L on the exact path (z the apex height)."""
    L0, Lz = np.hypot(A_HALF, TRUSS_H), np.hypot(A_HALF, z)
    return 2 * TRUSS_EA * (L0 - Lz) / L0 * z / Lz


STEEL = "name: equilibrium\nmaterials:\n  steel: {E: 2.1e11, G: 8.1e10, density: 7850}\n"


def strip_scenario(pin: str, extra_stage: str = "") -> str:
    """A steel strip on edge (50 x 4 mm, L = 1 m, EI2/EI1 = 156) pinned at both ends, pushed to chord 0.7 L."""
    return STEEL + f"""
sections:
  strip: {{type: rectangle, b: 0.05, t: 0.004}}
geometry:
  rods:
    - name: blade
      material: steel
      section: strip
      line: {{start: [0, 0, 0], end: [1, 0, 0]}}
      normal: [0, 1, 0]
      segments: 40
      rest: straight
solver: {{method: newton, tol: 1.0e-9}}
recording: {{record_every: 0}}
stages:
  - name: push
    actions:
      - {{action: pin, nodes: [blade.start, blade.end]{pin}}}
      - {{action: imperfection, nodes: blade, direction: [0, 0, 1], amplitude: 0.01}}
      - {{action: move, nodes: blade.end, by: [-0.3, 0, 0], increments: 4}}
{extra_stage}"""


def run_text(tmp_path, text: str, name: str = "s"):
    """Run a scenario text (written to tmp_path/name.yaml) into tmp_path/name.h5."""
    from sequencer.load import load_scenario
    from sequencer.runner import run

    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    return run(load_scenario(path), tmp_path / f"{name}.h5")


DIVERGING_VERLET = """\
name: div
materials:
  ply: {E: 5.0e9, density: 600}
sections:
  strip: {type: rectangle, b: 0.05, t: 0.004}
geometry:
  rods:
    - {name: arch, material: ply, section: strip, line: {start: [0, 0, 0], end: [1, 0, 0]}, segments: 20,
       rest: straight}
stages:
  - name: pin
    actions:
      - {action: pin, nodes: [arch.start, arch.end]}
  - name: weight
    solver: {method: verlet, options: {dt: 0.1}}
    actions:
      - {action: self_weight}
"""
"""A plywood strip pinned at both ends, then its self-weight by Verlet at a time step (0.1 s) about 5000
times its stability estimate: the second stage diverges."""
