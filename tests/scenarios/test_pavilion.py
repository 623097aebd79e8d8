"""The pavilion as built (scenarios/pavilion.yaml), at the test run's resolution (20 segments per strip).

The ring is one system: 80 framed strips, each of 5 spliced segments, bolted to
both neighbours at alternating splices; no plane guides. Here: each strip is
first bent as a pinned elastica (height and thrust against the closed form);
the ring is rotationally symmetric and weighs what its plywood weighs; every
bolt closes; the lamp on one crown deflects the bolted ring by about its linear
response; the coupling is what holds it (the same strip without the bolts
passes a limit point under the same lamp and collapses); relaxing half the
bending prestress lets it sag.

Without the bolts nothing connects the strips (the ties are removed before
the lamp is hung; the scenario has no contact), so the unbolted ring under the
lamp is one free strip under the lamp: the default run solves that strip alone
(a few seconds). A test marked slow solves the whole unbolted ring (its
collapse takes about 900 Newton iterations on 80 strips, one to six minutes)
and checks that its loaded strip is that free strip; another runs the bundled
file at its 60 segments per strip against the figures the README reports.
"""

from __future__ import annotations

import pathlib
from dataclasses import replace

import h5py
import numpy as np
import pytest
import yaml

import scenarios
from conftest import PAVILION_FAST, run_pavilion_fast
from physics import State, linear_response, settings_for, solve
from reference import closed_form
from sequencer import load_scenario, store
from sequencer.build import stage_context
from sequencer.cli import run_scenario_main

YAML = pathlib.Path(scenarios.__file__).parent / "pavilion.yaml"
BOLTS = "      - {action: join, name: bolts, a: even_side, b: odd_side, type: pinned}\n"
NO_SNAP = "      - {check: no_snap}\n"
STRIP = 7.05  # [m] strip length
SPAN = 3.5  # [m] between the feet, after the bend stage
EI = 10.97e9 * 0.16 * 0.0065 ** 3 / 12  # [N m2] weak axis
SMALL = 1e-3  # the fraction of the lamp whose solved response measures the slope


def _free_strip_text() -> str:
    """pavilion.yaml with one strip (even strip 0, the one the lamp hangs from) and without what
    connects it to the others: the ties, the bolts (and the ring's weight check, the lamp's no_snap
    check and the damp stage, which the free strip does not need)."""
    s = yaml.safe_load(YAML.read_text())
    s["geometry"]["rods"] = [dict(r, polar={"count": 1}) for r in s["geometry"]["rods"] if r["name"].startswith("e")]
    ns = s["node_sets"]
    for k in ("inner_feet", "outer_feet", "splice_a", "splice_b"):
        ns[k] = [v for v in ns[k] if v.startswith("e")]
    del ns["even_side"], ns["odd_side"]
    st = {x["name"]: x for x in s["stages"]}
    st["pull-together"]["actions"] = [a for a in st["pull-together"]["actions"] if a["action"] == "clamp"]
    st["self-weight"]["expect"] = [e for e in st["self-weight"]["expect"] if e["check"] != "reaction_sum"]
    st["service-load"]["expect"] = [e for e in st["service-load"]["expect"] if e["check"] != "no_snap"]
    s["stages"] = [x for x in s["stages"] if x["name"] not in ("couple", "damp")]
    return yaml.safe_dump(s, sort_keys=False)


def _unbolted_ring_text() -> str:
    text = YAML.read_text()
    assert BOLTS in text and NO_SNAP in text
    return text.replace(BOLTS, "").replace(NO_SNAP, "")  # it does snap: that is what is measured


def _run_text(text: str, out: pathlib.Path, rods: int = 10) -> pathlib.Path:
    """Run a variant of pavilion.yaml at the test resolution (``rods``: how many rod entries it kept)."""
    src = out.with_suffix(".yaml")
    src.write_text(text)
    return run_pavilion_fast(out, src, PAVILION_FAST[:rods])


@pytest.fixture(scope="module")
def coupled(pavilion_fast):
    return pavilion_fast


@pytest.fixture(scope="module")
def free_strip(tmp_path_factory):
    return _run_text(_free_strip_text(), tmp_path_factory.mktemp("pavilion") / "free_strip.h5", rods=5)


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


def _lamp_deflection(h5) -> tuple[float, float, float]:
    """[m] how far the lamp moves the crown: solved, the linear response of the self-weight state (the
    Hessian there, supports eliminated as Newton sees them, against the lamp's 100 N), and the solved
    response to a lamp of ``SMALL`` times 100 N from the self-weight state divided by ``SMALL`` (Newton on
    the full equations: the slope the linear response stands for, found without it)."""
    attrs, infos = store.read_run(h5)
    loaded = load_scenario(str(h5), text=str(attrs["scenario"]))
    ctx, states = loaded.compiled.initial, {}
    for info in sorted(infos, key=lambda i: int(i.attrs["index"])):
        i, name = int(info.attrs["index"]), str(info.attrs["name"])
        before = ctx
        ctx = stage_context(loaded.spec.stages[i], ctx, 1.0, None, i)
        if name == "service-load":
            start = State(position=states["self-weight"]["final/positions"],
                          director=states["self-weight"].get("final/director"))
            u = linear_response(ctx.model, ctx.supports, before.loads, ctx.loads, start)
            small = replace(ctx.loads, force=before.loads.force + SMALL * (ctx.loads.force - before.loads.force))
            end, rep = solve(ctx.model, ctx.supports, small, start, settings_for("newton", tol=1e-10))
            assert rep.converged, rep.reason
        states[name] = d = store.read_stage(h5, info.key)
        ctx = replace(ctx, position=d["final/positions"], director=d.get("final/director"))
    c = _crown(_read(h5)[0])
    solved = states["service-load"]["final/positions"][c] - states["self-weight"]["final/positions"][c]
    slope = (end.position[c] - start.position[c]) / SMALL
    return float(np.linalg.norm(solved)), float(np.linalg.norm(u[c])), float(np.linalg.norm(slope))


def test_each_strip_bends_as_a_pinned_elastica(coupled, free_strip):
    """Before anything couples them, every strip is a pinned elastica of 7.05 m over 3.5 m (the splices are
    rigid: a continuous strip): rise 0.37403 L = 2.6369 m, thrust 13.353 EI/L2 = 10.792 N (closed form).
    The 20-segment discretisation errors are 1.1e-3 (rise) and 1.2 % (thrust), falling at second order (7.5e-5
    and 0.13 % at the bundled 60 segments): checked to 3e-3 and 2 %."""
    e = closed_form.pinned_elastica(SPAN / STRIP)
    for h5 in (coupled, free_strip):
        rods, st, _ = _read(h5)
        x, R = st["bend"]["x"], st["bend"]["R"]
        assert x[:, 2].max() == pytest.approx(e.rise * STRIP, rel=3e-3)
        feet = np.concatenate([[r[0] for n, r in rods.items() if n.startswith(("e1_", "o1_"))],
                               [r[-1] for n, r in rods.items() if n.startswith(("e5_", "o5_"))]])
        thrust = np.linalg.norm(R[feet, :2], axis=1)
        assert thrust.min() == pytest.approx(e.load * EI / STRIP ** 2, rel=0.02)
        assert thrust.max() == pytest.approx(e.load * EI / STRIP ** 2, rel=0.02)
        assert np.abs(R[feet, 2]).max() < 1e-6 * thrust.max()  # no weight yet


def test_ring_is_rotationally_symmetric_and_weighs_its_plywood(coupled):
    rods, st, mass = _read(coupled)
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


def test_every_bolt_closes_and_the_coupling_lowers_the_crowns(coupled):
    """The bolts pull every pair of arches together at their splices (a bulging segment against its
    neighbour's straighter one): the coupled ring stands lower than its free arches, by a few percent
    (4.4 % measured at 20 segments per strip, 4.6 % at 60), not by more than 10 %."""
    rods, st, _ = _read(coupled)
    x = st["couple"]["x"]
    even = np.array([rods[f"e{k}_{i}"][-1] for i in range(40) for k in (1, 3, 2, 4)])
    odd = np.array([rods[f"o{k}_{(i if k in (1, 3) else i - 1) % 40}"][-1] for i in range(40) for k in (1, 3, 2, 4)])
    assert np.linalg.norm(x[even] - x[odd], axis=1).max() < 1e-4  # [m] the penalty links' slip
    free = st["bend"]["x"][:, 2].max()
    assert 0.9 < x[:, 2].max() / free < 1.0


def test_the_lamp_deflects_the_bolted_ring_by_about_its_linear_response(coupled):
    """A 10 kg lamp (100 N) on one crown: the bolted ring carries it without a snap, moving the crown by
    0.12 m at 20 segments per strip (the README's figure, to its two digits), 1.28 times its linear response
    (the large displacement softens it; 1.26 at 60 segments).

    The linear response is the slope of the load-deflection path at the self-weight state: 1000 times the
    solved response to 0.1 % of the lamp, to 0.1 %. (The secant to the whole lamp is 28 % off the slope; to
    0.1 % of it, where the departure grows at least in proportion to the load, at most 0.028 %: measured
    0.022 %.)"""
    solved, linear, slope = _lamp_deflection(coupled)
    assert linear == pytest.approx(slope, rel=1e-3), (linear, slope)
    assert solved == pytest.approx(0.12, abs=0.005)  # [m]
    assert solved / linear == pytest.approx(1.28, abs=0.005), (solved, linear)
    assert not _read(coupled)[1]["service-load"]["snapped"]


def test_the_coupling_holds_the_ring(coupled, free_strip):
    """The same strip, clamped at its feet but not bolted to its neighbours, passes a limit point under the
    same lamp and collapses: it snaps through, moving its crown more than ten times as far."""
    defl, snapped = {}, {}
    for k, h5 in (("coupled", coupled), ("free", free_strip)):
        rods, st, _ = _read(h5)
        c = _crown(rods)
        defl[k] = float(np.linalg.norm(st["service-load"]["x"][c] - st["self-weight"]["x"][c]))
        snapped[k] = st["service-load"]["snapped"]
    assert not snapped["coupled"] and snapped["free"], snapped
    assert defl["free"] / defl["coupled"] > 10.0, defl


@pytest.mark.slow
def test_the_unbolted_ring_is_its_free_strips(coupled, free_strip, tmp_path):
    """The whole ring without the bolts: its loaded strip is the free strip up to the lamp (so the default
    run's stand-in is exact), and under the lamp it snaps through and collapses."""
    ring = _run_text(_unbolted_ring_text(), tmp_path / "unbolted.h5")
    rods, st, _ = _read(ring)
    frods, fst, _ = _read(free_strip)
    # the ring's pull-together differs (its ties pull the strips together); once they are released
    # ("couple" without bolts), each strip is back at its clamped arch, the free strip's pull-together state
    for stage, fs in (("bend", "bend"), ("couple", "pull-together"), ("self-weight", "self-weight")):
        a = np.concatenate([st[stage]["x"][rods[f"e{k}_0"]] for k in range(1, 6)])
        b = np.concatenate([fst[fs]["x"][frods[f"e{k}_0"]] for k in range(1, 6)])
        # [m] two solves of one equilibrium to tol 1e-8 (the golden floor: 1e3 tol L = 7e-5 m; measured 3e-14)
        assert np.abs(a - b).max() < 1e-6, stage
    assert st["service-load"]["snapped"]
    c, cc = _crown(rods), _crown(_read(coupled)[0])
    cst = _read(coupled)[1]
    ring_defl = np.linalg.norm(st["service-load"]["x"][c] - st["self-weight"]["x"][c])
    coupled_defl = np.linalg.norm(cst["service-load"]["x"][cc] - cst["self-weight"]["x"][cc])
    assert ring_defl / coupled_defl > 10.0


@pytest.mark.slow
def test_the_bundled_pavilion_is_what_the_readme_reports(tmp_path):
    """The main job at its bundled 60 segments per strip (about 45 s): the README's figures (its resolution
    table, column 60), each to the digits printed there."""
    out = tmp_path / "pavilion.h5"
    assert run_scenario_main(["pavilion.yaml", "-o", str(out), "--quiet"]) == 0
    rods, st, mass = _read(out)
    with h5py.File(out, "r") as f:
        util = {k.split("_", 1)[1]: float(g.attrs["max_utilisation"]) for k, g in f["stages"].items()}
    assert mass.sum() == pytest.approx(398.9, abs=0.05)  # [kg]
    assert st["self-weight"]["x"][:, 2].max() == pytest.approx(2.491, abs=5e-4)  # [m] height
    for stage, u in (("couple", 0.876), ("self-weight", 0.864), ("service-load", 0.935), ("damp", 0.439)):
        assert util[stage] == pytest.approx(u, abs=5e-4), stage  # splices (frame joints) included
    c = _crown(rods)
    lamp = np.linalg.norm(st["service-load"]["x"][c] - st["self-weight"]["x"][c])
    assert lamp == pytest.approx(0.1028, abs=5e-5)  # [m]
    z0, z1 = st["self-weight"]["x"][:, 2], st["damp"]["x"][:, 2]
    crown = np.array([r[len(r) // 2] for n, r in rods.items() if n.startswith(("e3_", "o3_"))])
    assert np.mean(z0[crown] - z1[crown]) == pytest.approx(0.0136, abs=5e-5)  # [m] mean crown sag
    assert np.max(z0 - z1) == pytest.approx(0.0612, abs=5e-5)  # [m] the largest sag


def test_damp_halves_the_prestress_and_the_ring_sags(coupled):
    rods, st, _ = _read(coupled)
    z0, z1 = st["self-weight"]["x"][:, 2], st["damp"]["x"][:, 2]
    crown = np.array([r[len(r) // 2] for n, r in rods.items() if n.startswith(("e3_", "o3_"))])
    sag = float(np.mean(z0[crown] - z1[crown]))
    assert sag > 0.005  # [m] it visibly sags, as the built pavilion did
    assert st["damp"]["util"] < st["self-weight"]["util"]  # half the bending prestress is gone
