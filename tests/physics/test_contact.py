"""Contact: bodies are solids (physics.contact), against closed forms and by finite differences."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import scipy.sparse as sp

from physics import (ContactSettings, Loads, Material, ModelBuilder, Obstacle, Section, Supports, clearance,
                     evaluate, settings_for, solve)
from physics.contact import barrier, segment_distance
from physics.system import System

STEEL = Material(E=210e9, density=7850.0, G=81e9)


def _crossing(d=0.01, P=100.0, observer=None):
    """Rod B laid across two fixed rods A1, A2 (pinned at every node), its ends held in x and y only, a
    force P down at its middle: B rests on the two crossings and nothing else carries it vertically."""
    sec = Section.circle(d)
    b = ModelBuilder()
    A1 = b.add_rod([[-0.5, -0.3, 0], [0.5, -0.3, 0]], STEEL, sec, segments=20, name="A1")
    A2 = b.add_rod([[-0.5, 0.3, 0], [0.5, 0.3, 0]], STEEL, sec, segments=20, name="A2")
    B = b.add_rod([[0.013, -0.5, d * 1.0005], [0.013, 0.5, d * 1.0005]], STEEL, sec, segments=40, name="B")
    model = replace(b.finalize(), contact=ContactSettings(activation=1e-3))  # gaps within 1e-3 of d
    a1, a2, nb = (model.rod_node_list[i] for i in (A1, A2, B))
    sup = Supports.free(model).pin(np.concatenate([a1, a2])).pin(nb[0], axes="xy").pin(nb[-1], axes="xy")
    loads = Loads.none(model).with_force(nb[len(nb) // 2], [0, 0, -P])
    state, report = solve(model, sup, loads, None, settings_for("newton", tol=1e-12, observer=observer,
                                                                record_every=1 if observer else 0))
    return model, sup, loads, state, report, (np.concatenate([a1, a2]), nb)


def test_crossing_rods_carry_the_force_through_contact_at_their_diameter():
    seen = []
    model, sup, loads, state, report, (a, nb) = _crossing(observer=lambda it, x, res: seen.append(np.array(x)))
    assert report.converged, report.reason
    res = evaluate(model, sup, loads, state)
    P = 100.0
    # the contact forces on B carry the whole load, and A receives it back (frictionless: normal to both)
    assert res.contact_force[nb, 2].sum() == pytest.approx(P, rel=1e-6)
    assert res.contact_force[a, 2].sum() == pytest.approx(-P, rel=1e-6)
    assert np.allclose(res.contact_force[nb].sum(axis=0), -res.contact_force[a].sum(axis=0), atol=1e-9 * P)
    # by symmetry each crossing carries half
    left = nb[:len(nb) // 2]
    assert res.contact_force[left, 2].sum() == pytest.approx(P / 2, rel=1e-6)
    c = clearance(model, sup, state)
    d = 0.01
    assert 0 < c["gap"] <= 1e-3 * d  # the axes sit d apart, to the activation distance (1e-3 d)
    assert set(c["rods"]) in ({"A1", "B"}, {"A2", "B"})
    # no iterate ever interpenetrates
    assert len(seen) > 2
    assert min(clearance(model, sup, x)["gap"] for x in seen) > 0


def test_without_contact_the_rod_falls_through():
    """The same scene with contact off has no vertical support for B: it is a mechanism, no equilibrium."""
    model, sup, loads, state, report, _ = _crossing()
    off = replace(model, contact=None)
    state2, report2 = solve(off, sup, loads, None, settings_for("newton", tol=1e-12, max_cutbacks=2))
    dropped = float(state2.position[:, 2].min()) < -0.01
    assert not report2.converged or dropped
    assert report.converged


@pytest.mark.parametrize("segments", [100])
def test_heavy_strip_lifted_off_the_ground(segments):
    """A heavy strip on rigid ground lifted by h at one end (small deflection): it leaves the ground over
    l = (24 E I h / q)^(1/4), the lift is q l / 2 and the ground carries q l / 2 at the touchdown point."""
    t, b_, L, h, g = 0.002, 0.02, 1.5, 0.01, 9.81
    sec = Section.rectangle(b_, t)
    b = ModelBuilder()
    r = b.add_rod([[0, 0, t / 2 * (1 + 5e-4)], [L, 0, t / 2 * (1 + 5e-4)]], STEEL, sec, segments=segments,
                  rest="straight")
    model = replace(b.finalize(), contact=ContactSettings())
    nodes = model.rod_node_list[r]
    sup = Supports.free(model).with_obstacles(Obstacle("plane", [0, 0, 0], [0, 0, 1], name="ground"))
    sup = sup.pin(nodes, axes="y").pin(nodes[0])
    loads = Loads.none(model).with_gravity([0, 0, -g])
    s1, r1 = solve(model, sup, loads, None, settings_for("newton", tol=1e-10))
    assert r1.converged, r1.reason
    lifted = sup.pin(nodes[0], position=[0, 0, s1.position[nodes[0], 2] + h])
    s2, r2 = solve(model, lifted, loads, s1, settings_for("newton", tol=1e-10, previous_loads=loads))
    assert r2.converged, r2.reason
    res = evaluate(model, lifted, loads, s2)
    EI, q = STEEL.E * sec.I, STEEL.density * sec.A * g
    l = (24 * EI * h / q) ** 0.25
    assert 2 * res.reactions[nodes[0], 2] / q == pytest.approx(l, rel=1e-2)
    # the ground: the weight of the rest of the strip plus the point reaction q l / 2 at touchdown
    fz = res.contact_force[nodes, 2]
    x = s2.position[nodes, 0]
    assert fz.sum() == pytest.approx(q * L - res.reactions[nodes[0], 2], rel=1e-6)
    seg = L / segments
    td = int(np.argmax(fz))
    assert x[td] == pytest.approx(l, abs=seg)
    # the point reaction: the barrier shares it between the two nodes around the touchdown point
    pair = fz[td] + max(fz[td - 1], fz[td + 1])
    assert pair == pytest.approx(q * l / 2, rel=0.05)
    # far from it the ground carries the strip's weight node by node
    far = (x > l + 10 * seg) & (x < L - 10 * seg)
    assert np.allclose(fz[far], q * seg, rtol=1e-2)
    # nothing sinks into the ground, nothing lifted is touching it
    assert clearance(model, lifted, s2)["gap"] > 0
    assert np.all(fz[x < 0.9 * l] == 0)


def test_segment_distance_cases():
    """Closest points of segments: crossing, parallel overlapping, end to end, point to interior."""
    P = np.array
    cases = [  # p0, p1, q0, q1, distance
        (P([0, 0, 0.]), P([1, 0, 0.]), P([0.5, -1, 1.]), P([0.5, 1, 1.]), 1.0),
        (P([0, 0, 0.]), P([1, 0, 0.]), P([0.2, 0.3, 0.]), P([2.0, 0.3, 0.]), 0.3),
        (P([0, 0, 0.]), P([1, 0, 0.]), P([2.0, 0, 0.]), P([3.0, 0, 0.]), 1.0),
        (P([0, 0, 0.]), P([1, 0, 0.]), P([0.5, 0.5, 0.]), P([0.5, 2.0, 0.]), 0.5),
    ]
    for p0, p1, q0, q1, want in cases:
        dist, *_ = segment_distance(p0[None], p1[None], q0[None], q1[None])
        assert dist[0] == pytest.approx(want, rel=1e-12)


def test_barrier_is_zero_beyond_activation_and_infinite_at_contact():
    g_hat = np.array([1e-3])
    assert barrier(np.array([2e-3]), g_hat, 1.0)[0] == 0.0
    assert barrier(np.array([1e-3]), g_hat, 1.0)[0] == 0.0
    assert barrier(np.array([0.0]), g_hat, 1.0)[0] == np.inf
    g = np.array([4e-4])
    h = 1e-9
    d1 = (barrier(g + h, g_hat, 1.0) - barrier(g - h, g_hat, 1.0)) / (2 * h)
    assert d1[0] == pytest.approx(barrier(g, g_hat, 1.0, 1)[0], rel=1e-6)
    d2 = (barrier(g + h, g_hat, 1.0, 1) - barrier(g - h, g_hat, 1.0, 1)) / (2 * h)
    assert d2[0] == pytest.approx(barrier(g, g_hat, 1.0, 2)[0], rel=1e-6)


def _contact_scene():
    """Tubes and a framed strip near each other and near a plane, a cylinder and a box, all within reach."""
    m = Material(E=10e9, G=0.6e9, density=600.0)
    b = ModelBuilder()
    b.add_rod([[0, 0, 0], [1, 0, 0]], m, Section.circle(0.01), segments=8, name="a")
    b.add_rod([[0.43, -0.5, 0.0101], [0.52, 0.5, 0.01015]], m, Section.circle(0.01), segments=7, name="b")
    b.add_rod([[0.3, -0.2, -0.0101], [0.31, 0.2, -0.01012]], m, Section.circle(0.01), segments=5, name="c",
              normal=[0, 0, 1])
    b.add_rod([[0.6, -0.3, 0.0102], [0.62, 0.3, 0.0103]], m, Section.rectangle(0.05, 0.01), segments=4, name="s",
              normal=[0.01, 0, 1])
    model = replace(b.finalize(), contact=ContactSettings(activation=0.2))
    sup = Supports.free(model).with_obstacles(
        Obstacle("plane", [0, 0, -0.0152], [0, 0, 1]),
        Obstacle("cylinder", [0.875, 0.001, -0.01505], [0, 1, 0], radius=0.01),
        Obstacle("box", [0.1, 0.01, -0.0051 - 0.05], [0, 0, 1], half_size=[0.05, 0.05, 0.05]))
    return model, System(model, sup, Loads.none(model))


def _fd_columns(system, X0, free, exact_hessian: bool):
    c = system.contact
    c.project = not exact_hessian
    g, (r, cc, v), _ = c.derivatives(X0)
    H = sp.coo_matrix((v, (r, cc)), shape=(X0.size, X0.size)).tocsr()
    h = 1e-9
    g_err, h_err = 0.0, 0.0
    for k in np.flatnonzero(free):
        step = np.zeros(free.size)
        step[k] = h
        xp, xm = system.advance(X0, free, step[free]), system.advance(X0, free, -step[free])
        g_err = max(g_err, abs((c.energy(xp) - c.energy(xm)) / (2 * h) - g[k]))
        col = (c.derivatives(xp, hessian=False)[0] - c.derivatives(xm, hessian=False)[0]) / (2 * h)
        h_err = max(h_err, float(np.abs(col[free] - H[:, k].toarray().ravel()[free]).max()))
    return g_err / np.abs(g).max(), h_err / abs(H).max()


def test_contact_gradient_and_hessian_by_differences():
    model, system = _contact_scene()
    n = model.node_count
    X0 = np.vstack([model.node_position0, model.edge_director0])
    pr = system.contact.pairs(X0)
    assert pr.seg.shape[0] >= 3 and set(pr.obst.tolist()) == {0, 1, 2}  # every kind of pair is active
    mask = np.ones(X0.shape, bool)
    mask[n:, 1:] = False  # a director row has one degree of freedom, its turn
    free = mask.reshape(-1)
    g_err, _ = _fd_columns(system, X0, free, exact_hessian=True)
    assert g_err < 1e-6
    # the exact Hessian of tube pairs and obstacle contacts (the ribbon's is Gauss-Newton through its frame)
    tube = np.ones(X0.shape, bool)
    tube[n:] = False
    strip_nodes = model.rod_node_list[model.rod_names.index("s")]
    tube[strip_nodes] = False
    _, h_err = _fd_columns(system, X0, tube.reshape(-1), exact_hessian=True)
    assert h_err < 1e-6


def test_a_contact_scene_must_start_apart():
    model, system = _contact_scene()
    pushed = model.node_position0.copy()
    pushed[model.rod_node_list[1], 2] -= 0.005  # b into a
    start = replace(model, node_position0=pushed)
    _, report = solve(start, Supports.free(start).pin(np.arange(start.node_count)), Loads.none(start))
    assert not report.converged
    assert "overlap" in report.reason and "a" in report.reason and "b" in report.reason


def _writhe(P: np.ndarray) -> float:
    """Writhe of the closed polygon P (k, 3): the Gauss double integral, exact per pair of straight
    segments (Klenin & Langowski, Biopolymers 54, 2000, eq. 13), vectorised over the pairs."""
    A, B = P, np.roll(P, -1, axis=0)
    k = len(P)
    i, j = np.triu_indices(k, 2)
    keep = ~((i == 0) & (j == k - 1))
    i, j = i[keep], j[keep]
    p1, p2, p3, p4 = A[i], B[i], A[j], B[j]
    r13, r14, r23, r24 = p3 - p1, p4 - p1, p3 - p2, p4 - p2

    def unit(v):
        size = np.linalg.norm(v, axis=1, keepdims=True)
        return v / np.where(size > 0, size, 1.0)

    n = [unit(np.cross(r13, r14)), unit(np.cross(r14, r24)), unit(np.cross(r24, r23)), unit(np.cross(r23, r13))]
    omega = sum(np.arcsin(np.clip(np.einsum("ij,ij->i", n[q], n[(q + 1) % 4]), -1, 1)) for q in range(4))
    sign = np.sign(np.einsum("ij,ij->i", np.cross(p4 - p3, p2 - p1), r13))
    return float(2 * np.sum(omega * sign) / (4 * np.pi))


def _linking_number(model, sup, X, nodes) -> float:
    """Lk = Tw + Wr (Calugareanu) of the rod closed far away in the plane of its clamps' directors: the
    twist from the frame (the hinges' and the clamps' twist angles), the writhe of the closed centreline."""
    system = System(model, sup, Loads.none(model))
    tw = system.framed.strains(X)[:, 2].sum() / (2 * np.pi)
    c = X[nodes]
    R = 100.0
    a, b = c[0], c[-1]
    closing = np.array([[b[0] + R, 0, 0], [b[0] + R, R, 0], [a[0] - R, R, 0], [a[0] - R, 0, 0]])
    return tw + _writhe(np.vstack([c, closing]))


@pytest.mark.parametrize("contact", [True, False])
def test_twisted_rod_keeps_its_turns_only_as_a_solid(contact):
    """A rubber rod (d = 10 mm, 1 m) clamped at both ends, given 0.3 m of slack and turned four times at one
    end: as a solid it loops onto itself and keeps its linking number 4, never closer to itself than d;
    as a line it passes through itself and loses two turns."""
    rubber = Material(E=1e6, nu=0.5)
    b = ModelBuilder()
    r = b.add_rod([[0, 0, 0], [1, 0, 0]], rubber, Section.circle(0.01), segments=100, normal=[0, 0, 1],
                  rest="straight")
    model = b.finalize()
    model = replace(model, contact=ContactSettings() if contact else None)
    nodes = model.rod_node_list[r]
    sup = Supports.free(model).clamp(model, nodes[0]).clamp(model, nodes[-1]).pin(nodes[-1], position=[0.7, 0, 0])
    from physics import State, imperfection

    state = State(imperfection(model, model.node_position0, nodes, [0, 1, 0], 1e-3))
    state, report = solve(model, sup, Loads.none(model), state, settings_for("newton", tol=1e-8))
    assert report.converged
    steps, lk, gaps = 32, [], []
    for _ in range(steps):
        sup = sup.turned(nodes[-1], -2 * np.pi * 4 / steps)
        state, report = solve(model, sup, Loads.none(model), state, settings_for("newton", tol=1e-8))
        assert report.converged, report.reason
        lk.append(_linking_number(model, sup, np.vstack([state.position, state.director]), nodes))
        gaps.append(clearance(model, sup, state)["gap"])
    # the turns given, one eighth per step, are what the rod holds while it is straight enough
    assert lk[7] == pytest.approx(1.0, abs=1e-3)
    if contact:
        assert lk[-1] == pytest.approx(4.0, abs=0.1)
        assert min(gaps) > 0
    else:
        # it passed through itself during the snap (between two equilibria): two turns lost
        assert abs(lk[-1] - 4.0) > 1.5


def test_capstan_friction_holds_exp_mu_theta():
    """A rope over a fixed drum, wrap angle pi, a dead load T1 at one end and the other end pulled down so
    that the rope slides: the pulled end holds T2 = T1 exp(mu theta) (Euler-Eytelwein), and without
    friction T1. The rope's bending stiffness is small beside T R^2 (E I / (T1 R^2) = 0.008)."""
    d, R, leg, T1, mu = 0.002, 0.1, 0.3, 100.0, 0.3
    rho = R + d / 2 * (1 + 2e-2)  # laid on the drum, apart by the barrier's reach
    th = np.linspace(np.pi, 0, 4000)
    arc = np.column_stack([rho * np.cos(th), np.zeros_like(th), rho * np.sin(th)])
    left = np.column_stack([np.full(20, -rho), np.zeros(20), np.linspace(-leg, 0, 20, endpoint=False)])
    right = np.column_stack([np.full(20, rho), np.zeros(20), np.linspace(0, -leg, 21)[1:]])
    b = ModelBuilder()
    r = b.add_rod(np.vstack([left, arc, right]), Material(E=1e10), Section.circle(d), max_segment_length=0.005,
                  rest="straight")
    model = b.finalize()
    nodes = model.rod_node_list[r]
    loads = Loads.none(model).with_force(nodes[0], [0, 0, -T1])

    def scene(friction):
        m = replace(model, contact=ContactSettings())
        drum = Obstacle("cylinder", [0, 0, 0], [0, 1, 0], radius=R, name="drum", friction=friction)
        return m, Supports.free(m).with_obstacles(drum).pin(nodes, axes="y").pin(nodes[-1])

    m0, s0 = scene(0.0)
    hung, rep = solve(m0, s0, loads, None, settings_for("newton", tol=1e-8))
    assert rep.converged, rep.reason
    assert -evaluate(m0, s0, loads, hung).reactions[nodes[-1], 2] == pytest.approx(T1, rel=1e-3)
    m1, s1 = scene(mu)
    pulled = s1.pin(nodes[-1], position=hung.position[nodes[-1]] + [0, 0, -0.02])
    slid, rep = solve(m1, pulled, loads, hung, settings_for("newton", tol=1e-8, previous_loads=loads))
    assert rep.converged, rep.reason
    assert hung.position[nodes[0], 2] + 0.015 < slid.position[nodes[0], 2]  # the rope slid: the load rose
    T2 = -evaluate(m1, pulled, loads, slid).reactions[nodes[-1], 2]
    assert T2 / T1 == pytest.approx(np.exp(mu * np.pi), rel=1e-2)


def test_friction_gradient_and_hessian_by_differences():
    """The lagged friction potential (sliding measured from a shifted reference, so that some contacts
    slide beyond the smoothing distance and some stick within it) against finite differences."""
    model, _ = _contact_scene()
    model = replace(model, contact=ContactSettings(activation=0.2, friction=0.4, slip=0.05))
    system = System(model, Supports.free(model).with_obstacles(
        Obstacle("plane", [0, 0, -0.0152], [0, 0, 1]),
        Obstacle("cylinder", [0.875, 0.001, -0.01505], [0, 1, 0], radius=0.01, friction=0.7)), Loads.none(model))
    n = model.node_count
    X0 = np.vstack([model.node_position0, model.edge_director0])
    rng = np.random.default_rng(1)
    shifted = X0.copy()
    shifted[:n] += rng.normal(scale=4e-4, size=(n, 3))
    assert system.contact.lag(shifted, X0) > 0
    tube = np.ones(X0.shape, bool)
    tube[n:] = False
    tube[model.rod_node_list[model.rod_names.index("s")]] = False
    g_err, h_err = _fd_columns(system, X0, tube.reshape(-1), exact_hessian=True)
    assert g_err < 1e-6 and h_err < 1e-6


def test_obstacles_and_contact_forces_are_stored_and_drawn(tmp_path):
    """A contact scenario's run stores its obstacles and contact forces, and the stress picture draws both."""
    from review.pictures import stress_figure
    from review.stored import load_run
    from sequencer.cli import run_scenario_main

    out = tmp_path / "ground.h5"
    assert run_scenario_main(["strip_on_ground.yaml", "-o", str(out), "--quiet"]) == 0
    run = load_run(out)
    lift = run.stage("lift")
    assert lift.data["supports/obstacle_kind"].tolist() == [0]
    fz = lift.data["final/contact_force"][:, 2]
    assert fz.sum() == pytest.approx(7850 * 0.02 * 0.002 * 9.81 * 1.5 - 1.0526, rel=2e-3)  # weight less the lift
    fig = stress_figure(run)
    labels = {t.get_text() for t in fig.legends[0].get_texts()}
    assert {"obstacle", "contact force"} <= labels
    import matplotlib.pyplot as plt

    plt.close(fig)


def _crossed_strips(gap=0.0):
    """Two flat birch strips (50 x 4 mm) crossing at right angles, their middle nodes `gap` apart in z."""
    m = Material(E=10e9, G=0.6e9, density=0.0)
    b = ModelBuilder()
    A = b.add_rod([[-0.5, 0, 0], [0.5, 0, 0]], m, Section.rectangle(0.05, 0.004), segments=20, normal=[0, 0, 1],
                  name="A")
    B = b.add_rod([[0, -0.5, gap], [0, 0.5, gap]], m, Section.rectangle(0.05, 0.004), segments=20,
                  normal=[0, 0, 1], name="B")
    model = b.finalize()
    a, c = model.rod_node_list[A], model.rod_node_list[B]
    return model, a, c


def test_a_bolt_at_the_faces_holds_two_strips_face_to_face():
    """A join at the faces of two strips whose centrelines cross at one point pushes them a thickness apart
    (the bolt passes through both, the strips lie on each other), where a centreline join keeps them in one
    place; with contact on, the strips are then clear of each other away from the bolt."""
    model, a, c = _crossed_strips()
    mid_a, mid_c = a[10], c[10]
    edges, offsets = model.face_joins(np.array([[mid_a, mid_c]]))
    assert np.allclose(np.abs(offsets), 0.002)
    joined, _ = model.with_links(np.array([[mid_a, mid_c]]), edges=edges, offsets=offsets)
    joined = replace(joined, contact=ContactSettings())
    ends = np.concatenate([a[[0, -1]], c[[0, -1]]])
    sup = Supports.free(joined).pin(ends).hold_twist(joined, ends, joined.rod_ends(ends)["tangent"],
                                                     np.tile([0, 0, 1.0], (4, 1)))
    # the start: the strips overlap at the crossing, where the bolt's reach excludes contact
    state, report = solve(joined, sup, Loads.none(joined), None, settings_for("newton", tol=1e-10))
    assert report.converged, report.reason
    gap = state.position[mid_c] - state.position[mid_a]
    # along the normal of the segment starting at each joined node: tilted by the strips' slope there, which
    # moves the bolt's axis sideways by t times that slope (here 1.3e-6 m)
    assert gap[2] == pytest.approx(0.004, rel=1e-3) and np.abs(gap[:2]).max() < 1e-3 * 0.004
    assert clearance(joined, sup, state)["gap"] > -1e-9  # nothing interpenetrates beyond the bolt's reach


def test_face_links_gradient_and_hessian_by_differences():
    from physics.terms.face_links import FaceLinks

    model, a, c = _crossed_strips(gap=0.004)
    pairs = np.array([[a[10], c[10]], [a[4], c[13]]])
    edges, offsets = model.face_joins(pairs)
    joined, idx = model.with_links(pairs, edges=edges, offsets=offsets)
    term = FaceLinks(joined, idx)
    n = joined.node_count
    X = np.vstack([joined.node_position0, joined.edge_director0])
    system = System(joined, Supports.free(joined), Loads.none(joined))
    rng = np.random.default_rng(3)
    mask = np.ones(X.shape, bool)
    mask[n:, 1:] = False
    free = mask.reshape(-1)
    X = system.advance(X, free, rng.normal(scale=1e-3, size=int(free.sum())))
    g, (r, cc, v), _ = term.derivatives(X)
    h = 1e-7
    worst = 0.0
    for k in np.flatnonzero(free):
        step = np.zeros(free.size)
        step[k] = h
        xp, xm = system.advance(X, free, step[free]), system.advance(X, free, -step[free])
        worst = max(worst, abs((term.energy(xp) - term.energy(xm)) / (2 * h) - g[k]))
    assert worst < 1e-6 * np.abs(g).max()
    # where the face points meet, the Gauss-Newton Hessian J^T k J is the exact one
    H = sp.coo_matrix((v, (r, cc)), shape=(X.size, X.size)).tocsr()
    assert (abs(H - H.T) > 1e-9 * abs(H).max()).nnz == 0
    w = np.linalg.eigvalsh(H.toarray()[np.ix_(free, free)])
    assert w.min() > -1e-9 * w.max()


def test_joints_that_share_a_node_exclude_contact_together():
    """A rod pinned to a splice (a bolt through two spliced rods): the three rods meet at one place, so none of
    them touches another there; each join alone would leave the pair that shares no join overlapping."""
    m = Material(E=210e9, density=0.0)
    b = ModelBuilder()
    A1 = b.add_rod([[-0.5, 0, 0], [0, 0, 0]], m, Section.circle(0.01), segments=10, name="A1")
    A2 = b.add_rod([[0, 0, 0], [0.5, 0, 0]], m, Section.circle(0.01), segments=10, name="A2")
    B = b.add_rod([[0, -0.5, 0], [0, 0.5, 0]], m, Section.circle(0.01), segments=20, name="B")
    model = b.finalize()
    a1, a2, nb = (model.rod_node_list[i] for i in (A1, A2, B))
    model, _ = model.with_links(np.array([[a1[-1], a2[0]], [nb[10], a1[-1]]]))
    model = replace(model, contact=ContactSettings())
    sup = Supports.free(model).pin(np.concatenate([a1[[0]], a2[[-1]], nb[[0, -1]]]))
    loads = Loads.none(model).with_force(a1[-1], [0, 0, -10.0])
    state, report = solve(model, sup, loads, None, settings_for("newton", tol=1e-9))
    assert report.converged, report.reason
    assert state.position[a1[-1], 2] < -1e-5  # the joint went down under the load, the three rods together


def _stack(offsets=(0.0, 0.03, 0.0), b=0.1, t=0.005, segments=20, lift=1.02):
    """Strips of b x t laid on each other (each offset sideways by ``offsets``, so their edges and centre
    lines never meet: only the faces can hold them), the lowest on the ground, under self-weight."""
    m = Material(E=10e9, density=700.0, G=0.6e9)
    bld = ModelBuilder()
    for k, y in enumerate(offsets):
        z = t / 2 + k * t * lift + t * 0.001
        bld.add_rod([[0, y, z], [1.0, y, z]], m, Section.rectangle(b, t), segments=segments, name=f"s{k}",
                    normal=[0, 0, 1])
    model = replace(bld.finalize(), contact=ContactSettings())
    ends = np.concatenate([model.rod_node_list[k][[0, -1]] for k in range(len(offsets))])
    sup = (Supports.free(model).pin(ends[0::2], axes="xy").pin(ends[1::2], axes="y")
           .with_obstacles(Obstacle("plane", [0, 0, 0], [0, 0, 1], name="ground")))
    loads = Loads.none(model).with_gravity([0, 0, -9.81])
    return model, sup, loads


def test_strips_stack_on_their_faces_a_thickness_apart():
    """Three strips stacked with their fibres apart sideways (the middle one 30 mm off, each resting with
    its centre over the one below): the faces carry them, each lies a thickness above the one below (to
    the activation distance), and the ground carries the weight of all three."""
    t = 0.005
    model, sup, loads = _stack(t=t)
    state, report = solve(model, sup, loads, None, settings_for("newton", tol=1e-9))
    assert report.converged, report.reason
    z = np.array([state.position[nodes, 2].mean() for nodes in model.rod_node_list])
    # each gap within the activation distance, 1 % of t
    below = z - (t / 2 + np.arange(3) * t)
    assert np.all(below > 0) and np.all(below < 0.01 * t * np.arange(1, 4))
    assert np.all(np.diff(z) > t)  # never closer than t
    assert clearance(model, sup, state)["gap"] > 0
    res = evaluate(model, sup, loads, state)
    weight = -float(loads.external(model)[:, 2].sum())
    assert res.contact_force[:, 2].sum() == pytest.approx(weight, rel=1e-6)


def test_face_contact_gradient_and_hessian_by_differences():
    """A tube lying on a strip's face between its fibres (vertex-face pairs only): the gradient by
    differences over every coordinate, the Hessian over the tube's (exact there; Gauss-Newton through the
    strip's frame)."""
    m = Material(E=10e9, density=700.0, G=0.6e9)
    bld = ModelBuilder()
    bld.add_rod([[0, 0, 0], [1.0, 0, 0]], m, Section.rectangle(0.1, 0.005), segments=8, name="s",
                normal=[0, 0, 1])
    bld.add_rod([[0.2, 0.021, 0.0050049], [0.8, 0.024, 0.005005]], m, Section.circle(0.005), segments=7, name="c")
    model = replace(bld.finalize(), contact=ContactSettings(activation=0.2))
    system = System(model, Supports.free(model), Loads.none(model))
    n = model.node_count
    X0 = np.vstack([model.node_position0, model.edge_director0])
    pr = system.contact.pairs(X0)
    assert pr.pt.shape[0] >= 4 and pr.seg.shape[0] == 0  # only the faces are near
    mask = np.ones(X0.shape, bool)
    mask[n:, 1:] = False
    g_err, _ = _fd_columns(system, X0, mask.reshape(-1), exact_hessian=True)
    assert g_err < 1e-6
    tube = np.zeros(X0.shape, bool)
    tube[model.rod_node_list[1]] = True
    _, h_err = _fd_columns(system, X0, tube.reshape(-1), exact_hessian=True)
    assert h_err < 1e-6


def test_contact_first_takes_a_clear_path_and_never_a_crossing():
    """Newton's contact_first: a strip bent far from anything else gets the state it gets without the option
    (its solve without contact is kept: nothing passes through anything); a rod pinned 0.5 mm above two
    others and bent down onto them, whose equilibrium without contact lies through them (60 mm down), still
    rests on them at d (that equilibrium is refused: the straight path to it crosses)."""
    m = Material(E=10e9, density=700.0, G=0.6e9)
    b = ModelBuilder()
    s0 = b.add_rod([[0, 0, 0], [1, 0, 0]], m, Section.rectangle(0.05, 0.005), segments=20, name="s",
                   normal=[0, 0, 1], rest="straight")
    b.add_rod([[0, 0.5, 0], [1, 0.5, 0]], m, Section.rectangle(0.05, 0.005), segments=20, name="far",
              normal=[0, 0, 1])
    model = replace(b.finalize(), contact=ContactSettings())
    nodes = model.rod_node_list[s0]
    far = model.rod_node_list[1]
    sup = Supports.free(model).clamp(model, nodes[0]).pin(far)
    loads = Loads.none(model).with_force(nodes[-1], [0, 0, -5.0])
    states = {}
    for first in (False, True):
        state, report = solve(model, sup, loads, None, settings_for("newton", tol=1e-10, contact_first=first,
                                                                    fast_fail_iter=100))
        assert report.converged, report.reason
        states[first] = state.position
    assert np.abs(states[True][nodes, 2].min()) > 0.1  # a large deflection
    assert np.allclose(states[True], states[False], rtol=0, atol=1e-9)

    d = 0.01
    sec = Section.circle(d)
    b = ModelBuilder()
    a1 = b.add_rod([[-0.5, -0.3, 0], [0.5, -0.3, 0]], STEEL, sec, segments=20, name="A1")
    a2 = b.add_rod([[-0.5, 0.3, 0], [0.5, 0.3, 0]], STEEL, sec, segments=20, name="A2")
    rb = b.add_rod([[0.013, -0.5, d + 5e-4], [0.013, 0.5, d + 5e-4]], STEEL, sec, segments=40, name="B")
    model = replace(b.finalize(), contact=ContactSettings(activation=1e-3))
    a = np.concatenate([model.rod_node_list[a1], model.rod_node_list[a2]])
    nb = model.rod_node_list[rb]
    sup = Supports.free(model).pin(a).pin(nb[[0, -1]])
    loads = Loads.none(model).with_force(nb[len(nb) // 2], [0, 0, -300.0])
    state, report = solve(model, sup, loads, None, settings_for("newton", tol=1e-10, contact_first=True))
    assert report.converged, report.reason
    assert 0 < clearance(model, sup, state)["gap"] <= 1e-3 * d
    over = np.abs(np.abs(state.position[nb, 1]) - 0.3) < 0.02
    assert over.sum() >= 2 and np.all(state.position[nb[over], 2] > 0.99 * d)  # on A1 and A2, not through


def _certificate_scene(rods):
    """Tubes a and b side by side and a framed strip s beside them ("bodies"), or one long tube of 30
    segments ("loop": few enough for the certificate to list every pair) or 40 ("long loop": too many, so
    the pairs close along it are held apart by its turn)."""
    m = Material(E=10e9, G=0.6e9, density=600.0)
    b = ModelBuilder()
    if rods == "bodies":
        b.add_rod([[0, 0, 0], [1, 0, 0]], m, Section.circle(0.01), segments=6, name="a")
        b.add_rod([[0, 0.1, 0], [1, 0.1, 0]], m, Section.circle(0.01), segments=6, name="b")
        b.add_rod([[0, 0.3, 0], [1, 0.3, 0]], m, Section.rectangle(0.05, 0.01), segments=4, name="s",
                  normal=[0, 0, 1])
    else:
        b.add_rod([[0, 0, 0], [2, 0, 0]], m, Section.circle(0.01), segments=30 if rods == "loop" else 40,
                  name="loop")
    model = replace(b.finalize(), contact=ContactSettings(activation=0.01))
    return model, System(model, Supports.free(model), Loads.none(model))


def _least_gap(contact, X) -> float:
    """The smallest gap at X less its pair's activation distance, over every pair that is not excluded, by
    brute force (a broad phase that keeps every pair; no certificate, no neighbour list)."""
    from physics.contact import _Frame

    b = contact.bodies
    ends = _Frame(b, X, contact.n, contact.edge_rest_length, jacobian=False).ends
    r = b.segment_radius
    seg, pt = contact._broad(ends, r + 1e3, straight=False)
    i, j = seg[:, 0], seg[:, 1]
    out = float((segment_distance(ends[i, 0], ends[i, 1], ends[j, 0], ends[j, 1])[0]
                 - (1 + contact.g_hat_rel) * (r[i] + r[j])).min())
    if pt.size:
        rr = r[b.vertex_segment[pt[:, 0]]] + r[b.triangle_corners[pt[:, 1], 0, 0]]
        out = min(out, float((contact._pt_gap(ends, pt) - contact.g_hat_rel * rr).min()))
    return out


@pytest.mark.parametrize("rods", ["bodies", "loop", "long loop"])
def test_the_nothing_near_certificate_is_conservative(rods):
    """Where nothing is within reach the contact term answers from a certificate (a comparison of coordinates
    with states known to be clear, the pairs it lists measured, the turn of each rod); it must never say
    nothing is near where a pair is within its activation distance: checked against brute force at states
    and along paths between them: bodies moved towards each other by more than the margin of the state just
    checked, to just outside and just inside reach; a rod bent into a ring whose ends close; random moves."""
    model, system = _certificate_scene(rods)
    c = system.contact
    n = model.node_count
    X0 = np.vstack([model.node_position0, model.edge_director0])
    c.derivatives(X0)  # Newton's iterate: certifies it
    cert = c._cs.cert
    assert cert is not None and cert.every and _least_gap(c, X0) > 0
    assert (cert.all is None) == (rods == "long loop")
    assert c._nothing_near(X0) and c.pairs(X0).empty
    rng = np.random.default_rng(7)
    states = []
    if rods == "bodies":
        a, b = model.rod_node_list[0], model.rod_node_list[1]
        # a and b each moved half the way towards the other (gap 0.09 m, reach 1e-4 m)
        for close in (0.02, 0.05, 0.08, 0.0895, 0.0898, 0.08985, 0.08995, 0.09, 0.0902):
            X = X0.copy()
            X[a, 1] += close / 2
            X[b, 1] -= close / 2
            states.append(X)
    else:
        arc = np.linspace(0.0, 2.0, n)
        for close in (0.5, 0.1, 0.03, 0.0105, 0.01015, 0.01005, 0.0100, 0.008):
            R = (2.0 + close) / (2 * np.pi)
            phi = arc / R
            X = X0.copy()
            X[:n] = np.column_stack([R * np.sin(phi), R * (1 - np.cos(phi)), np.zeros_like(phi)])
            states.append(X)
            if close == 0.03:
                # and its ends (0.02 m apart) moved towards each other just short of reach and into it, by
                # more than the margin of this state, just checked
                for shut in (0.0198, 0.0199, 0.02):
                    Y = X.copy()
                    Y[:2, 0] -= shut / 2
                    Y[n - 2:n, 0] += shut / 2
                    states += [X, Y]
    for amp in np.geomspace(1e-4, 0.5, 16):
        X = X0.copy()
        X[:n] += amp * np.sin(X0[:n] @ rng.normal(size=(3, 3)) + rng.uniform(0, 6, 3))
        states.append(X)
    turn = np.array([[np.cos(1.0), -np.sin(1.0), 0], [np.sin(1.0), np.cos(1.0), 0], [0, 0, 1]])
    X = X0.copy()
    X[:n] = X0[:n] @ turn.T
    states.append(X)
    said = near = 0
    for X in states:
        truth = _least_gap(c, X)
        near += truth <= 0
        assert c._nothing_near(X0)  # the state just checked first (the newest anchor)
        if c._nothing_near(X):
            said += 1
            assert truth > 0
        assert c.pairs(X).empty == (truth > 0)
    assert said >= 8 and near >= 3  # both answers were put to the test
    said = 0
    for A, B in [(X0, X) for X in states] + list(zip(states[:-1], states[1:])):
        if c._nothing_near(A, B):
            said += 1
            assert min(_least_gap(c, A + t * (B - A)) for t in np.linspace(0.0, 1.0, 21)) > 0
    assert said >= 8
