"""The pavilion as built (scenarios/pavilion.yaml), at the test run's coarse resolution.

The ring is one system: 80 framed strips, each of 5 spliced segments, bolted to
both neighbours at alternating splices; no plane guides. Here: it is
rotationally symmetric, weighs what its plywood weighs, every bolt closes, the
coupling is what holds it (the same strips without the bolts are several times
softer under the same person on the crown), and relaxing half the bending
prestress lets it sag.
"""

from __future__ import annotations

import pathlib

import h5py
import numpy as np
import pytest

import scenarios
from sequencer.cli import run_scenario_main
from test_scenarios import PAVILION_FAST

YAML = pathlib.Path(scenarios.__file__).parent / "pavilion.yaml"
BOLTS = "      - {action: join, name: bolts, a: even_side, b: odd_side, type: pinned}\n"
NO_SNAP = "      - {check: no_snap}\n"


def _run(text: str, out: pathlib.Path) -> pathlib.Path:
    src = out.with_suffix(".yaml")
    src.write_text(text)
    args = [str(src), "-o", str(out), "--quiet"]
    for s in PAVILION_FAST:
        args += ["--set", s]
    assert run_scenario_main(args) == 0
    return out


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("pavilion")
    text = YAML.read_text()
    assert BOLTS in text and NO_SNAP in text
    unbolted = text.replace(BOLTS, "").replace(NO_SNAP, "")  # it does snap: that is what is measured
    return {"coupled": _run(text, d / "coupled.h5"), "uncoupled": _run(unbolted, d / "uncoupled.h5")}


def _read(h5):
    with h5py.File(h5, "r") as f:
        names = [n.decode() if isinstance(n, bytes) else str(n) for n in f["model/rod_names"][()]]
        nodes = f["model/rod_nodes"][()]
        st = {k.split("_", 1)[1]: {"x": g["final/positions"][()], "R": g["final/reactions"][()],
                                   "util": float(np.max(g["final/hinge_utilisation"][()])),
                                   "snapped": bool(g.attrs.get("snapped", False))}
              for k, g in f["stages"].items()}
        mass = f["model/node_mass"][()]
    rods = {n: nodes[i][nodes[i] >= 0] for i, n in enumerate(names)}
    return rods, st, mass


def _crown(rods):
    r = rods["e3_0"]
    return int(r[len(r) // 2])


def test_ring_is_rotationally_symmetric_and_weighs_its_plywood(runs):
    rods, st, mass = _read(runs["coupled"])
    assert len(rods) == 400
    # 80 strips x 7.05 m x 0.16 m x 6.5 mm x 680 kg/m3
    assert mass.sum() == pytest.approx(80 * 7.05 * 0.16 * 0.0065 * 680, rel=1e-9)
    x = st["self-weight"]["x"]
    assert st["self-weight"]["R"][:, 2].sum() == pytest.approx(9.81 * mass.sum(), rel=1e-7)
    # every pair of strips (9 degrees apart) is the first pair turned about the ring axis
    for family in ("e", "o"):
        ref = np.concatenate([x[rods[f"{family}{k}_0"]] for k in range(1, 6)])
        for i in (1, 13, 39):
            a = -2 * np.pi * i / 40
            rot = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
            xi = np.concatenate([x[rods[f"{family}{k}_{i}"]] for k in range(1, 6)]) @ rot.T
            assert np.abs(xi - ref).max() < 1e-6, f"pair {i} breaks the ring's symmetry"


def test_every_bolt_closes_and_the_ring_stands_up(runs):
    rods, st, _ = _read(runs["coupled"])
    x = st["couple"]["x"]
    even = np.array([rods[f"e{k}_{i}"][-1] for i in range(40) for k in (1, 3, 2, 4)])
    odd = np.array([rods[f"o{k}_{(i if k in (1, 3) else i - 1) % 40}"][-1] for i in range(40) for k in (1, 3, 2, 4)])
    assert np.linalg.norm(x[even] - x[odd], axis=1).max() < 1e-4  # [m] the penalty links' slip
    height = x[:, 2].max()
    assert 2.0 < height < 3.0  # [m] about 2.4 m: the arches rise well above head height


def test_the_coupling_holds_the_ring(runs):
    """A 10 kg lamp (100 N) on one crown: the bolted ring carries it with a deflection of centimetres; the
    same strips clamped at their feet but not bolted together pass a limit point and collapse."""
    defl, snapped = {}, {}
    for k, h5 in runs.items():
        rods, st, _ = _read(h5)
        c = _crown(rods)
        defl[k] = float(np.linalg.norm(st["service-load"]["x"][c] - st["self-weight"]["x"][c]))
        snapped[k] = st["service-load"]["snapped"]
    assert 0.02 < defl["coupled"] < 0.2, defl  # [m]
    assert not snapped["coupled"] and snapped["uncoupled"], snapped
    assert defl["uncoupled"] / defl["coupled"] > 10.0, defl


def test_damp_halves_the_prestress_and_the_ring_sags(runs):
    rods, st, _ = _read(runs["coupled"])
    z0, z1 = st["self-weight"]["x"][:, 2], st["damp"]["x"][:, 2]
    crown = np.array([r[len(r) // 2] for n, r in rods.items() if n.startswith(("e3_", "o3_"))])
    sag = float(np.mean(z0[crown] - z1[crown]))
    assert sag > 0.005  # [m] it visibly sags, as the built pavilion did
    assert st["damp"]["util"] < st["self-weight"]["util"]  # half the bending prestress is gone
