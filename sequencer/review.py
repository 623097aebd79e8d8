"""A stored run as plain arrays, for the review tools (pictures, viewer, XDMF, Rhino export).

Reads through :mod:`sequencer.store` only. Values the tools colour by are
derived here once: bending utilisation per hinge (|M| / (I / c) / strength),
its value per member (the mean of its end nodes' hinges) and member lists
of each stage (rod segments, and the other active bars and cables).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import store


@dataclass
class StageData:
    key: str
    """NN_name, the HDF5 group."""
    name: str
    attrs: dict
    data: dict[str, np.ndarray]
    """Every dataset of the stage ("final/positions", "frames/positions", ...)."""

    @property
    def bars(self) -> np.ndarray:
        """(m,2) node pairs of the stage's bars (all, active or not)."""
        return self.data["model/bar_nodes"]

    @property
    def active(self) -> np.ndarray:
        return self.data["model/bar_active"].astype(bool)

    @property
    def supported(self) -> np.ndarray:
        """Indices of nodes fixed along at least one axis."""
        return np.flatnonzero(self.data["supports/fixed"].any(axis=1))

    @property
    def frame_count(self) -> int:
        return int(self.data["frames/positions"].shape[0])


@dataclass
class Run:
    path: Path
    attrs: dict
    model: dict[str, np.ndarray]
    stages: list[StageData]

    @property
    def rod_names(self) -> list[str]:
        return [n.decode() if isinstance(n, bytes) else str(n) for n in self.model["rod_names"]]

    @property
    def rod_nodes(self) -> list[np.ndarray]:
        return [r[r >= 0] for r in self.model["rod_nodes"]]

    @property
    def node_count(self) -> int:
        return int(self.model["node_positions0"].shape[0])

    def bar_rod(self, stage: StageData) -> np.ndarray:
        """(m,) rod of each of the stage's bars, -1 for bars and cables that belong to no rod."""
        base = self.model["bar_rod"]
        out = np.full(stage.bars.shape[0], -1, np.int64)
        out[:base.size] = base
        return out

    def stage(self, name: str) -> StageData | None:
        for s in self.stages:
            if name in (s.name, s.key):
                return s
        return None


def load_run(path: str | Path) -> Run:
    """Every complete stage of a stored run, in order."""
    path = Path(path)
    attrs, infos = store.read_run(path)
    model = store.read_model(path)
    stages = [StageData(i.key, str(i.attrs["name"]), i.attrs, store.read_stage(path, i.key)) for i in infos]
    return Run(path, attrs, model, stages)


def has_strength(run: Run) -> bool:
    s = run.model.get("hinge_strength")
    return s is not None and bool(np.isfinite(s).any())


def hinge_utilisation(run: Run, moment: np.ndarray) -> np.ndarray:
    """(..., h) bending stress / strength of hinge moments [N m]; NaN where no strength is known."""
    Z = run.model.get("hinge_section_modulus")
    fy = run.model.get("hinge_strength")
    if Z is None or fy is None:
        return np.full(np.shape(moment), np.nan)
    return np.abs(moment) / Z / fy


def member_values(run: Run, stage: StageData, hinge_values: np.ndarray) -> np.ndarray:
    """(..., m) a hinge quantity on members: the mean of its end nodes' values (0 at rod ends).

    Bars that belong to no rod carry no bending and get 0.
    """
    hinge_values = np.nan_to_num(np.asarray(hinge_values, float))
    n = run.node_count
    centre = run.model["hinge_nodes"][:, 1]
    node = np.zeros(hinge_values.shape[:-1] + (n,))
    node[..., centre] = hinge_values  # one hinge per interior rod node
    bars = stage.bars
    out = 0.5 * (node[..., bars[:, 0]] + node[..., bars[:, 1]]) if bars.size else node[..., :0]
    out[..., run.bar_rod(stage) < 0] = 0.0
    return out


def colour_field(run: Run, stage: StageData, moment: np.ndarray) -> tuple[np.ndarray, str]:
    """(member values, label): bending utilisation where the materials have a strength, else |M| [N m]."""
    if has_strength(run):
        return member_values(run, stage, hinge_utilisation(run, moment)), "bending utilisation (stress / strength)"
    return member_values(run, stage, np.abs(moment)), "|bending moment| [N m]"


def pick_frames(count: int, limit: int) -> np.ndarray:
    """At most ``limit`` frame indices spread over ``count``, always with the first and the last."""
    if count <= limit:
        return np.arange(count)
    return np.unique(np.linspace(0, count - 1, limit).round().astype(int))


def frames_or_final(stage: StageData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(F,n,3) positions, (F,m) axial forces, (F,h) moments of a stage's frames, ending with its final state.

    Older files without per-frame forces repeat the final forces.
    """
    d = stage.data
    X = d["frames/positions"]
    F = X.shape[0]
    N = d.get("frames/axial_force")
    M = d.get("frames/bending_moment")
    if N is None or M is None or N.shape[0] != F:
        N = np.repeat(d["final/axial_force"][None], F, axis=0)
        M = np.repeat(d["final/bending_moment"][None], F, axis=0)
    N = np.pad(N, ((0, 0), (0, d["final/axial_force"].size - N.shape[1]))) if N.shape[1] < d[
        "final/axial_force"].size else N
    return (np.concatenate([X, d["final/positions"][None]]),
            np.concatenate([N, d["final/axial_force"][None]]),
            np.concatenate([M, d["final/bending_moment"][None]]))
