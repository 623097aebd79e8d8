"""Post-processing of an equilibrium state, and the buckling-direction hint."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model import Model
from .state import Loads, State, Supports
from .system import System


@dataclass
class Results:
    """Forces of a state, in SI units.

    reactions: (n, 3) [N] force the supports exert on the structure.
    bar_axial_force: (m,) [N], positive in tension.
    bar_axial_stress: (m,) [Pa].
    hinge_bending_moment: (h,) [N m] EI times the change of curvature.
    hinge_curvature: (h,) [1/m].
    hinge_bending_stress: (h,) [Pa] |M| / (I / c).
    hinge_utilisation: (h,) [-] bending stress / strength (NaN without a strength).
    clamp_bending_moment: (c,) [N m] at clamped ends.
    residual: relative out-of-balance force on free dofs.
    """

    reactions: np.ndarray
    bar_axial_force: np.ndarray
    bar_axial_stress: np.ndarray
    hinge_bending_moment: np.ndarray
    hinge_curvature: np.ndarray
    hinge_bending_stress: np.ndarray
    hinge_utilisation: np.ndarray
    clamp_bending_moment: np.ndarray
    residual: float

    @property
    def max_utilisation(self) -> float:
        u = self.hinge_utilisation
        u = u[np.isfinite(u)]
        return float(u.max()) if u.size else float("nan")


def evaluate(model: Model, supports: Supports, loads: Loads, state: State | np.ndarray) -> Results:
    """Reactions, member forces, bending moments and stresses at a state."""
    x = state.position if isinstance(state, State) else np.asarray(state, float)
    system = System(model, supports, loads)
    f, scale = system.forces(x)
    free = ~supports.fixed
    res = float(np.abs(f[free]).max()) / max(scale, 1e-300) if free.any() else 0.0
    N = system.bar_axial_force(x)
    M = system.hinge_bending_moment(x)
    kappa = system.bending.curvature(x) if system.bending is not None else np.zeros(0)
    sigma = np.abs(M) / model.hinge_section_modulus if M.size else np.zeros(0)
    return Results(
        reactions=np.where(supports.fixed, -f, 0.0),
        bar_axial_force=N,
        bar_axial_stress=N / model.bar_area,
        hinge_bending_moment=M,
        hinge_curvature=kappa,
        hinge_bending_stress=sigma,
        hinge_utilisation=sigma / model.hinge_strength if M.size else np.zeros(0),
        clamp_bending_moment=system.clamp_bending_moment(x),
        residual=res,
    )


def imperfection(model: Model, x: np.ndarray, nodes: np.ndarray, direction, amplitude: float,
                 shape: str = "sine") -> np.ndarray:
    """Positions with a small buckling hint: ``nodes`` (in order along a rod) offset along ``direction``.

    shape "sine" offsets by ``amplitude * sin(pi s)`` with s the arclength
    fraction (the first Euler mode of a pinned column; zero at the ends), so
    a perfectly straight compressed rod leaves its unstable equilibrium the way
    the designer intends. "uniform" offsets every node by ``amplitude``.
    """
    nodes = np.asarray(nodes, np.int64)
    d = np.asarray(direction, float)
    d = d / np.linalg.norm(d)
    out = np.array(x, float, copy=True)
    if shape == "uniform":
        out[nodes] += amplitude * d
        return out
    if shape != "sine":
        raise ValueError(f"unknown imperfection shape {shape!r}; use 'sine' or 'uniform'")
    seg = np.linalg.norm(np.diff(x[nodes], axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    s = s / s[-1] if s[-1] > 0 else s
    out[nodes] += amplitude * np.sin(np.pi * s)[:, None] * d[None, :]
    return out
