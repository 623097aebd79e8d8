"""Which equilibrium: the stability of converged states from the spectrum of the free Hessian.

physics.stability classifies every converged Newton state as stable, a
mechanism (a zero eigenvalue within the neutral band ``tau``) or unstable (a
negative eigenvalue below ``-tau``), describes the first mode in words, and
the runner fails a stage whose final state is not stable unless the stage
says ``accept: [mechanism]`` (or ``unstable``).
"""

from __future__ import annotations

import h5py
import numpy as np
import pytest
import scipy.sparse as sp

from cases import STEEL, TRUSS_H, run_text, strip_scenario, von_mises_load, von_mises_truss
from physics import stability
from sequencer.cli import run_scenario_main
from sequencer.load import load_scenario

def rod_scenario(stages: str, segments: int = 20, options: str = "") -> str:
    """A round steel rod (d = 10 mm, L = 1 m, no material frame) along x, in the plane x-z."""
    return STEEL + f"""
sections:
  round: {{type: circle, d: 0.01}}
geometry:
  rods:
    - name: rod
      material: steel
      section: round
      line: {{start: [0, 0, 0], end: [1, 0, 0]}}
      segments: {segments}
      rest: straight
solver: {{method: newton, tol: 1.0e-10{options}}}
recording: {{record_every: 0}}
stages:
{stages}"""


def test_neutral_band_is_relative_to_the_matrix_and_the_residual():
    H = sp.diags([1e9, 2.0, 1.0])
    assert stability.threshold(H) == pytest.approx(stability.NEUTRAL_RTOL * 1e9)
    assert stability.threshold(H, residual_force=1e-3, span=2.0) == pytest.approx(
        max(stability.NEUTRAL_RTOL * 1e9, stability.NEUTRAL_FORCE * 1e-3 / 2.0))


@pytest.mark.parametrize("factor, verdict", [(5.0, "stable"), (0.1, "mechanism"), (-0.1, "mechanism"),
                                             (-5.0, "unstable")])
def test_verdict_against_the_neutral_band(factor, verdict):
    # a lowest eigenvalue of factor * tau, the others from 1 to 1e9; |lambda| <= tau is neutral
    n = 80
    Q, _ = np.linalg.qr(np.random.default_rng(0).standard_normal((n, n)))

    def matrix(lowest):
        A = (Q * np.concatenate([[lowest], np.linspace(1.0, 1e9, n - 1)])) @ Q.T
        return sp.csc_matrix((A + A.T) / 2)

    tau = stability.threshold(matrix(0.0))
    assert tau == pytest.approx(stability.NEUTRAL_RTOL * np.abs(matrix(0.0).diagonal()).max())
    lowest = factor * tau
    got, eig, v, tau_got, negative, _ = stability.analyse(matrix(lowest))
    assert tau_got == pytest.approx(tau, rel=1e-9)
    assert got == verdict
    if verdict != "stable":
        assert eig[0] == pytest.approx(lowest, rel=1e-2)
        assert abs(abs(float(v @ Q[:, 0])) - 1.0) < 1e-6
        assert negative == (1 if verdict == "unstable" else 0)


def test_pinned_strip_on_edge_without_forks_is_a_mechanism_naming_the_mode(tmp_path, capsys):
    path = tmp_path / "arch.yaml"
    path.write_text(strip_scenario(""))
    assert run_scenario_main([str(path), "-o", str(tmp_path / "arch.h5"), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "MECHANISM" in err and "rod blade turns freely about the line through its pins" in err
    assert "twist: fixed" in err and "accept: [mechanism]" in err
    with h5py.File(tmp_path / "arch.h5") as f:
        g = f["stages/00_push"]
        assert g.attrs["stability"] == "mechanism" and not g.attrs["passed"]
        lam = g.attrs["lowest_eigenvalues"]
        assert abs(lam[0]) <= g.attrs["stability_threshold"] < lam[1]
        mode = g["final/mode"][()]
        x = g["final/positions"][()]
    n = x.shape[0]
    # the mode is the rigid turn about the chord (the x axis through the pins): u = w x r
    u = mode[:n]
    assert np.abs(u[:, 0]).max() < 1e-6 * np.abs(u).max()
    w = np.cross(np.array([1.0, 0, 0]), x)
    assert np.abs(u - w * (np.vdot(u, w) / np.vdot(w, w))).max() < 1e-6 * np.abs(u).max()


def test_the_same_strip_with_forks_is_stable(tmp_path):
    res = run_text(tmp_path, strip_scenario(", twist: fixed"))
    (r,) = res.stages
    assert res.ok and r.stability == "stable" and r.passed
    assert r.lowest_eigenvalues.size == 0 or r.lowest_eigenvalues[0] > r.stability_threshold


def test_an_accepted_mechanism_passes_with_a_warning(tmp_path):
    res = run_text(tmp_path, strip_scenario("").replace("  - name: push\n", "  - name: push\n    accept: [mechanism]\n"))
    (r,) = res.stages
    assert res.ok and r.stability == "mechanism"
    assert any("MECHANISM" in w and "accepted" in w for w in r.warnings)


def test_a_free_rod_under_gravity_is_refused_before_solving(tmp_path, capsys):
    path = tmp_path / "free.yaml"
    path.write_text(rod_scenario("  - name: fall\n    actions:\n      - {action: self_weight}\n"))
    assert run_scenario_main([str(path), "-o", str(tmp_path / "free.h5"), "--quiet"]) == 2
    assert "free" in capsys.readouterr().err.lower()
    assert not (tmp_path / "free.h5").exists()


def test_a_rod_held_by_one_pin_is_a_rigid_rotation(tmp_path):
    res = run_text(tmp_path, rod_scenario("  - name: hold\n    actions:\n      - {action: pin, nodes: rod.start}\n"))
    (r,) = res.stages
    assert not res.ok and r.stability == "mechanism"
    assert "rod rod turns rigidly about its single pin" in r.failures[0]
    # the planar scene keeps y: one rotation in the plane x-z, the zero eigenvalue is simple
    assert r.lowest_eigenvalues[1] > r.stability_threshold


def test_a_straight_column_past_euler_held_straight_is_unstable(tmp_path):
    # pinned-pinned, P = 1.2 P_E axially, no imperfection, no escape along the negative mode
    EI = 2.1e11 * np.pi * 0.01 ** 4 / 64
    P = 1.2 * np.pi ** 2 * EI
    stages = f"""  - name: support
    actions:
      - {{action: pin, nodes: rod.start}}
      - {{action: pin, nodes: rod.end, axes: yz}}
  - name: push
    actions:
      - {{action: load, nodes: rod.end, force: [{-P}, 0, 0]}}
"""
    res = run_text(tmp_path, rod_scenario(stages, options=", options: {max_escapes: 0}"))
    first, push = res.stages
    assert first.passed and first.stability == "stable"
    assert push.converged and push.stability == "unstable" and not res.ok
    assert np.abs(push.final_positions[:, 2]).max() < 1e-9  # held straight
    # one negative eigenvalue: the first Euler mode; lambda_1 about -(P - P_E) (pi / L)^2 / (segments) per dof
    assert push.lowest_eigenvalues[0] < -push.stability_threshold < push.lowest_eigenvalues[1]
    assert "UNSTABLE (1 negative eigenvalue)" in push.failures[0]
    assert "rod rod deforms" in push.failures[0]


def test_an_unloaded_pinned_rod_is_not_unstable(tmp_path):
    res = run_text(tmp_path, rod_scenario("  - name: pin\n    actions:\n"
                                          "      - {action: pin, nodes: [rod.start, rod.end]}\n"))
    (r,) = res.stages
    assert res.ok and r.stability == "stable"


# ------------------------------------------------------------------ linear buckling
EULER_SUPPORTS = {
    1: "      - {action: clamp, nodes: rod.start}\n",
    2: "      - {action: pin, nodes: rod.start}\n      - {action: pin, nodes: rod.end, axes: yz}\n",
    3: "      - {action: clamp, nodes: rod.start}\n      - {action: pin, nodes: rod.end, axes: yz}\n",
    # the top end a sliding clamp: clamped, then released along the column's axis
    4: "      - {action: clamp, nodes: [rod.start, rod.end]}\n      - {action: release, nodes: rod.end, axes: x}\n",
}


@pytest.mark.parametrize("case", [1, 2, 3, 4])
def test_euler_cases_as_buckling_factors(tmp_path, case):
    from reference.closed_form import euler_critical_load

    EI = 2.1e11 * np.pi * 0.01 ** 4 / 64
    P_cr = euler_critical_load(case) * EI  # L = 1 m
    P = 0.5 * P_cr
    stages = f"""  - name: support
    actions:
{EULER_SUPPORTS[case]}  - name: load
    buckling: true
    actions:
      - {{action: load, nodes: rod.end, force: [{-P}, 0, 0]}}
    expect:
      - {{check: buckling_factor, min: 1.99, max: 2.01}}
"""
    res = run_text(tmp_path, rod_scenario(stages, segments=100))
    assert res.ok, res.message
    load = res.stages[1]
    assert load.stability == "stable"
    lam = load.buckling_factors
    assert lam[0] * P == pytest.approx(P_cr, rel=1e-3)
    assert lam.size < 2 or lam[1] > 1.5 * lam[0]  # the first mode alone (the next is a higher one)
    mode = load.buckling_modes[0][: load.model.node_count]
    # sideways in the scene's plane (the planar lock holds the other transverse axis), unit amplitude
    side = np.abs(mode[:, 1:]).max(axis=0)
    assert side.max() == pytest.approx(1.0) and side.min() == 0.0
    with h5py.File(tmp_path / "s.h5") as f:
        g = f["stages/01_load"]
        assert np.allclose(g.attrs["buckling_factors"], lam)
        assert g["final/buckling_modes"].shape == (lam.size, load.model.node_count, 3)


def test_the_buckling_factor_is_in_the_stage_table_and_its_mode_is_drawn(tmp_path, capsys):
    from review.cli import main as history_main

    EI = 2.1e11 * np.pi * 0.01 ** 4 / 64
    stages = f"""  - name: support
    actions:
{EULER_SUPPORTS[2]}  - name: load
    buckling: true
    actions:
      - {{action: load, nodes: rod.end, force: [{-0.5 * np.pi ** 2 * EI}, 0, 0]}}
"""
    path = tmp_path / "col.yaml"
    path.write_text(rod_scenario(stages, segments=40))
    assert run_scenario_main([str(path), "-o", str(tmp_path / "col.h5")]) == 0
    printed = capsys.readouterr().out
    assert history_main([str(tmp_path / "col.h5"), "--plot-mode", str(tmp_path / "mode.png")]) == 0
    history = capsys.readouterr().out
    for out in (printed, history):
        lines = out.splitlines()
        head = next(i for i, line in enumerate(lines) if line.startswith("stage "))
        cells = {line.split()[0]: line.split()[-1] for line in lines[head + 2: head + 4]}
        assert lines[head].split()[-1] == "buckling"
        assert cells["support"] == "-" and float(cells["load"]) == pytest.approx(2.0, rel=1e-3)
    png = tmp_path / "mode.png"
    assert "wrote " + str(png) in history and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # a stage without a stored mode is refused by name
    assert history_main([str(tmp_path / "col.h5"), "--stage", "support", "--plot-mode", str(tmp_path / "m.png")]) == 2
    assert "no stage '00_support' with a stored mode" in capsys.readouterr().err


def test_a_buckling_factor_below_the_minimum_fails_the_stage(tmp_path):
    EI = 2.1e11 * np.pi * 0.01 ** 4 / 64
    stages = f"""  - name: support
    actions:
{EULER_SUPPORTS[2]}  - name: load
    actions:
      - {{action: load, nodes: rod.end, force: [{-0.5 * np.pi ** 2 * EI}, 0, 0]}}
    expect:
      - {{check: buckling_factor, min: 2.5}}
"""
    res = run_text(tmp_path, rod_scenario(stages, segments=40))
    assert not res.ok and "buckling_factor" in res.message and "below the minimum 2.5" in res.message


def test_a_sliding_clamp_keeps_its_tangent():
    from physics import Supports

    loaded = load_scenario("euler.yaml")
    model = loaded.compiled.model
    rod = model.rod_node_list[model.rod_names.index("case4")]
    sup = Supports.free(model).clamps(model, [rod[0], rod[-1]]).release(rod[-1], "x")
    assert sup.clamp_count == 2 and not sup.fixed[rod[-1], 0] and sup.fixed[rod[-1], 1:].all()
    assert sup.release(rod[-1]).clamp_count == 1  # all axes: the clamp goes


# ------------------------------------------------------------------ moments
def roll_scenario(moment: str, node: str = "rod.end", increments: int = 8) -> str:
    # a slender rod (d = 2 mm): the isotropic bending vector compresses a bent rod by E I kappa^2 (its
    # energy is that of x'', not of the curvature), which shortens the stout 10 mm rod's circle by 2.5e-4 L
    return rod_scenario(f"""  - name: clamp
    actions:
      - {{action: clamp, nodes: rod.start}}
  - name: roll
    actions:
      - {{action: load, nodes: {node}, moment: {moment}, increments: {increments}}}
""", segments=100).replace("d: 0.01}", "d: 0.002}").replace("solver:", "contact: {enabled: false}   # the tip meets the root\nsolver:")


def test_an_end_moment_of_2_pi_EI_over_L_rolls_a_cantilever_into_a_circle(tmp_path):
    EI = 2.1e11 * np.pi * 0.002 ** 4 / 64
    res = run_text(tmp_path, roll_scenario(f"[0, {-2 * np.pi * EI!r}, 0]"))
    assert res.ok, res.message
    r = res.stages[1]
    x = r.final_positions
    assert np.linalg.norm(x[-1] - x[0]) < 1e-3  # L = 1 m: the tip is back at the root (6.8e-4 measured)
    # a circle of radius L / (2 pi) through the root, centre above it
    centre = np.array([0, 0, 1 / (2 * np.pi)])
    assert np.abs(np.linalg.norm(x - centre, axis=1) - 1 / (2 * np.pi)).max() < 1e-3
    assert r.stability == "stable"


def test_a_small_end_moment_bends_a_cantilever_like_beam_theory(tmp_path):
    EI = 2.1e11 * np.pi * 0.002 ** 4 / 64
    M = 1e-3 * EI  # tip rotation 1e-3 rad
    res = run_text(tmp_path, roll_scenario(f"[0, {-M!r}, 0]", increments=1))
    tip = res.stages[1].final_positions[-1]
    assert tip[2] == pytest.approx(M / EI / 2, rel=1e-4)  # M L^2 / (2 EI)


BIRCH = ("birch: {E: 10.97e9, G: 0.62e9, density: 0, strength: 50.9e6, gamma_M: 1.2, f_m_k: 50.9e6, f_t_k: 40.0e6,\n"
         "         f_c_k: 30.0e6, f_v_k: 9.5e6, k_mod: {permanent: 0.6, long: 0.7, medium: 0.8, short: 0.9,\n"
         "                                           instantaneous: 1.1}}")


def moment_cantilever(rod: str, loaded: str, M: float) -> str:
    """A weightless cantilever of L = 1 m, 20 segments, clamped at the end that is not ``loaded`` and bent
    there by the end moment M about y: a round steel rod (bending vector) or a birch plywood strip (80 x 6
    mm, a material frame, face up) with EN 1995-1-1 design data."""
    clamped = "rod.end" if loaded == "rod.start" else "rod.start"
    text = roll_scenario(f"[0, {M!r}, 0]", node=loaded, increments=1).replace("segments: 100", "segments: 20")
    text = text.replace("action: clamp, nodes: rod.start", f"action: clamp, nodes: {clamped}")
    if rod == "strip":
        text = text.replace("  steel:", f"  {BIRCH}\n  steel:").replace("round: {type: circle, d: 0.002}",
                                                                      "round: {type: rectangle, b: 0.08, t: 0.006}")
        text = text.replace("material: steel", "material: birch").replace("rest: straight",
                                                                          "rest: straight\n      normal: [0, 0, 1]")
    return text


@pytest.mark.parametrize("rod", ["round", "strip"])
@pytest.mark.parametrize("loaded", ["rod.end", "rod.start"])
def test_an_end_moment_bends_a_cantilever_by_the_same_moment_everywhere(tmp_path, rod, loaded):
    """Beam theory: a cantilever with an end moment M carries M at every section, from the clamp to the
    loaded end (the part beyond any cut is loaded by M alone). So every hinge, the one next to the loaded
    end too, has the moment M, and the stress, the characteristic and the design utilisation are uniform."""
    EI = {"round": 2.1e11 * np.pi * 0.002 ** 4 / 64, "strip": 10.97e9 * 0.08 * 0.006 ** 3 / 12}[rod]
    M = 1e-3 * EI  # an end rotation of 1e-3 rad: second-order effects of 1e-7
    res = run_text(tmp_path, moment_cantilever(rod, loaded, M), f"{rod}_{loaded[4:]}")
    assert res.ok, res.message
    r = res.stages[1]
    model = r.model
    assert (rod == "strip") == bool(model.framed)
    assert r.bending_moment == pytest.approx(np.full(model.hinge_count, M), rel=1e-6)
    assert np.abs(r.clamp_moment) == pytest.approx([M], rel=1e-6)
    if rod == "strip":
        assert np.abs(r.hinge_moment[:, 0]) == pytest.approx(np.full(model.hinge_count, M), rel=1e-6)  # weak axis
        assert np.abs(r.hinge_moment[:, 1:]).max() < 1e-9 * M
        W = 0.08 * 0.006 ** 2 / 6
        assert r.hinge_utilisation == pytest.approx(np.full(model.hinge_count, M / W / 50.9e6), rel=1e-6)
        design = r.checks.design.hinge_utilisation
        assert design.max() == pytest.approx(design.min(), rel=1e-6) and design.min() > r.hinge_utilisation.min()
    # the loaded end segment: the chord of the parabola w = M x^2 / (2 EI) over its last l = L / 20, whose
    # slope is the tangent's at its middle, M (L - l / 2) / EI
    x = r.final_positions
    seg = x[-1] - x[-2] if loaded == "rod.end" else x[0] - x[1]
    assert abs(np.arctan2(seg[2], abs(seg[0]))) == pytest.approx(M * (1 - 0.025) / EI, rel=1e-5)


def test_an_end_moments_forces_and_hessian_are_the_derivatives_of_its_energy():
    # on a bent, twisted chain of 5 segments, its far segment far from its direction as built
    from physics.terms.moments import EndMoments

    n = 6
    t = np.linspace(0.0, 2.5, n)
    x = np.column_stack([np.cos(t), 0.1 * np.sin(3 * t), np.sin(t)])
    chain = np.column_stack([np.arange(n - 1), np.arange(1, n)])
    term = EndMoments([chain], np.array([[0.3, -2.0, 0.1]]), reference=np.array([[1.0, 0, 0]]))

    def gradient(X):
        f = term.element_forces(X.reshape(-1, 3))  # (segments, 2, 3) forces on (a, b): minus the gradient
        g = np.zeros((n, 3))
        np.add.at(g, chain[:, 0], -f[:, 0])
        np.add.at(g, chain[:, 1], -f[:, 1])
        return g.reshape(-1)

    H = np.zeros((3 * n, 3 * n))
    for block, (a, b) in zip(term.element_hessian(x), chain):
        i = np.r_[3 * a:3 * a + 3, 3 * b:3 * b + 3]
        H[np.ix_(i, i)] += block
    h, X = 1e-6, x.reshape(-1)
    E = np.array([(term.energy((X + h * e).reshape(-1, 3)) - term.energy((X - h * e).reshape(-1, 3))) / (2 * h)
                  for e in np.eye(3 * n)])
    K = np.column_stack([(gradient(X + h * e) - gradient(X - h * e)) / (2 * h) for e in np.eye(3 * n)])
    g = gradient(X)
    assert np.abs(g).max() > 1.0 and np.abs(g - E).max() < 1e-7 * np.abs(g).max()
    assert np.abs(H - K).max() < 1e-7 * np.abs(H).max()
    assert np.count_nonzero(np.abs(g).reshape(n, 3).sum(axis=1)) == 2  # the loaded end segment's nodes alone


@pytest.mark.parametrize("node, moment, words", [
    ("rod.mid", "[0, 1, 0]", "is not the end of an open rod"),
    ("rod.end", "[1, 1, 0]", "along the rod end (a torque)"),
])
def test_moments_only_at_rod_ends_and_only_bending(tmp_path, capsys, node, moment, words):
    path = tmp_path / "m.yaml"
    path.write_text(roll_scenario(moment, node=node))
    assert run_scenario_main([str(path), "-o", str(tmp_path / "m.h5"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert words in err and "moment" in err


def fork_beam(segments: int, moment: float, solver: str = "{method: newton, tol: 1.0e-10}") -> str:
    """The steel strip on edge (50 x 4 mm, L = 1 m) on fork supports (pinned, the twist held; one end
    slides along the beam), bent about its strong axis by equal and opposite end moments (uniform bending)."""
    return STEEL + f"""
sections:
  strip: {{type: rectangle, b: 0.05, t: 0.004}}
geometry:
  rods:
    - name: beam
      material: steel
      section: strip
      line: {{start: [0, 0, 0], end: [1, 0, 0]}}
      normal: [0, 1, 0]
      segments: {segments}
      rest: straight
solver: {solver}
recording: {{record_every: 0}}
stages:
  - name: forks
    actions:
      - {{action: pin, nodes: beam.start, twist: fixed}}
      - {{action: pin, nodes: beam.end, axes: yz, twist: fixed}}
  - name: bend
    buckling: true
    actions:
      - {{action: load, nodes: beam.start, moment: [0, {moment!r}, 0]}}
      - {{action: load, nodes: beam.end, moment: [0, {-moment!r}, 0]}}
"""


def fork_beam_critical_moment(model) -> float:
    """M_cr = (pi / L) sqrt(E I_weak G J) of the fork beam (L = 1 m): uniform moment, strong axis rigid."""
    return float(np.pi * np.sqrt(np.median(model.hinge_EI) * np.median(model.hinge_GJ)))


def test_lateral_torsional_buckling_of_a_fork_beam_under_uniform_end_moments(tmp_path):
    """Linear buckling about the bent state at half the critical moment: factor 2 to 1e-3 at 100 segments.

    The factor at M is (1 - 1.5e-3 M / M_cr) M_cr / M measured (the strong-axis curvature before buckling
    enters the stiffness about the bent state, which is what an exact bifurcation has: the strip loaded in
    one increment is stable at 0.998 M_cr and not found at 0.999 M_cr); at small M the factor converges to
    the closed form at second order (at M_cr / 100: 1.3e-3 at 25 segments, 3.2e-4 at 50, 6.8e-5 at 100)."""
    (tmp_path / "unit.yaml").write_text(fork_beam(100, 1.0))
    M_cr = fork_beam_critical_moment(load_scenario(tmp_path / "unit.yaml").compiled.model)
    res = run_text(tmp_path, fork_beam(100, 0.5 * M_cr), "ltb")
    assert res.ok, res.message
    bend = res.stages[1]
    assert bend.stability == "stable"
    lam = bend.buckling_factors
    assert lam[0] * 0.5 * M_cr == pytest.approx(M_cr, rel=1e-3)
    assert lam[1] == pytest.approx(2 * lam[0], rel=1e-3)  # the second mode: two half waves, 2 M_cr
    n = bend.model.node_count
    mode = bend.buckling_modes[0]
    u = mode[:n]
    # sideways (y) and twisting, with no motion in the plane of bending (x-z) to first order; the twist
    # phi (director turn l phi over the segment length l = L / 100) to the sideways motion u as
    # E I_weak u'' = -M phi has it: phi / u = E I_weak (pi / L)^2 / M_cr
    assert np.abs(u[:, [0, 2]]).max() < 1e-6 * np.abs(u[:, 1]).max()
    phi = mode[n:, 0] / 0.01
    EI = float(np.median(bend.model.hinge_EI))
    assert np.abs(phi).max() / np.abs(u[:, 1]).max() == pytest.approx(EI * np.pi ** 2 / M_cr, rel=1e-2)
    assert np.argmax(np.abs(u[:, 1])) in (n // 2 - 1, n // 2, n // 2 + 1)  # one half wave, largest mid-span


def test_a_small_moment_at_a_rods_start_solves_and_gives_the_closed_form(tmp_path):
    """At M_cr / 100 the bent state is nearly straight: the factor is the closed form within 1e-4. The
    start's moment turns a chain whose far segment points along -x: its angle is measured from that
    direction as built (on the cut of arctan2 it jumped by 2 pi |M| at the slightest turn, and Newton
    found no descent)."""
    (tmp_path / "unit.yaml").write_text(fork_beam(100, 1.0))
    M_cr = fork_beam_critical_moment(load_scenario(tmp_path / "unit.yaml").compiled.model)
    res = run_text(tmp_path, fork_beam(100, 0.01 * M_cr), "small")
    assert res.ok, res.message
    bend = res.stages[1]
    assert bend.iterations <= 5
    assert bend.buckling_factors[0] * 0.01 * M_cr == pytest.approx(M_cr, rel=1e-4)


def test_the_buckling_pencil_carries_the_load_stiffness_of_the_end_moments(tmp_path):
    """The moments' load stiffness (a couple that turns with its end) is part of the change's geometric
    stiffness: at the factor 0 the pencil is the start's own stiffness, which has no moments."""
    from physics import State
    from physics.solvers.common import NewtonSettings, initial_position, prepare

    res = run_text(tmp_path, fork_beam(20, 100.0), "pencil")
    forks, bend = res.stages
    model = bend.model
    x0 = initial_position(model, State(position=forks.final_positions, director=forks.final_director))
    x1 = initial_position(model, State(position=bend.final_positions, director=bend.final_director))
    prob = prepare(model, bend.supports, bend.loads, x1, NewtonSettings())
    system, di = prob.system, prob.dof_index
    K = stability.load_stiffness(system, x1, di)
    assert abs(K).max() > 1e3  # M / l^2 order: present, and not in the Gauss-Newton form's difference
    dG = (stability.geometric_stiffness(system, x1, di)
          - stability.geometric_stiffness(system, x0, di, forks.loads))
    without = system.hessian(x1, di).copy() - system.hessian(x1, di, "none").copy()
    assert abs(dG - without - K).max() <= 1e-9 * abs(K).max()


# ------------------------------------------------------------------ limit points on the path
ARCH = """name: shallow
materials:
  steel: {E: 2.1e11, density: 0}
sections:
  s: {type: rectangle, b: 0.05, t: 0.01}
geometry:
  rods:
    - {name: arch, material: steel, section: s, arc: {through: [[0, 0, 0], [1, 0, 0.1], [2, 0, 0]]}, segments: 40}
solver: {method: newton, tol: 1.0e-10}
recording: {record_every: 0}
stages:
  - name: pin
    actions:
      - {action: pin, nodes: [arch.start, arch.end]}
  - name: load
    actions:
      - {action: load, nodes: arch.mid, force: [0, 0, -2000]}
"""


def test_a_shallow_arch_loaded_past_its_limit_in_one_increment_is_flagged_with_the_limit_load(tmp_path):
    """Span 2 m, rise 0.1 m, pinned; 2 kN at mid-span in one increment: it ends inverted. Its critical
    load is an asymmetric bifurcation (the critical mode does no work on the central load), the first
    maximum of the load on the path traced by arc-length continuation (1246.6 N), which turns onto the
    falling asymmetric branch there."""
    res = run_text(tmp_path, ARCH + "    expect:\n      - {check: no_snap}\n", "arch")
    assert not res.ok and "bifurcation" in res.message  # the stage's no_snap expectation fails on it
    load = res.stages[1]
    assert load.final_positions[20, 2] < 0  # inverted
    assert load.snapped == 1 and load.limit_kind == "bifurcation"
    assert f"bifurcation at {100 * load.limit_factor:.5g} %" in load.snap_reason
    assert f"stage load factor {load.limit_factor:.6g}" in load.snap_reason
    with h5py.File(tmp_path / "arch.h5") as f:
        assert f["stages/01_load"].attrs["limit_load_factor"] == pytest.approx(load.limit_factor)
    traced = run_text(tmp_path, ARCH.replace("  - name: load\n", "  - name: load\n    solver: {method: arclength, "
                                                                  "options: {arc_length: 0.02}}\n"), "traced")
    with h5py.File(tmp_path / "traced.h5") as f:
        lam = f["stages/01_load/history/load_factor"][()]
    first_max = lam[int(np.argmax(np.diff(lam) < 0))]
    assert load.limit_factor == pytest.approx(first_max, rel=0.05)


def test_von_mises_truss_limit_point_at_the_closed_form_load():
    from physics import Loads, State, solve

    model, supports = von_mises_truss()
    p_max = von_mises_load(np.linspace(1e-6, TRUSS_H, 200001)).max()
    loads = Loads.none(model).with_force([1], [0, 0, -1.5 * p_max])
    start = State.initial(model)
    end, rep = solve(model, supports, loads, start)
    assert rep.converged and end.position[1, 2] < -TRUSS_H  # jumped to the inverted truss
    lp = stability.limit_point(model, supports, Loads.none(model), loads, start, end)
    assert lp.kind == "limit point"
    assert lp.factor * 1.5 == pytest.approx(1.0, abs=1e-4)
    # a load below the limit: the path stays on its branch
    below = Loads.none(model).with_force([1], [0, 0, -0.9 * p_max])
    end, rep = solve(model, supports, below, start)
    assert stability.limit_point(model, supports, Loads.none(model), below, start, end) is None


def test_a_load_well_below_any_limit_is_not_flagged(tmp_path):
    res = run_text(tmp_path, ARCH.replace("-2000", "-500"), "below")
    assert res.ok and res.stages[1].limit_kind == "" and res.stages[1].snapped == 0
