"""The stability verdict at convergence, and what the console says of it.

A force-free state is never unstable: with no load and no stress the Hessian is the material stiffness
alone (positive semi-definite), so at worst a part is free to move (neutral). A straight column pushed
beyond Euler's load and held straight is a saddle of the energy: unstable. Whatever a stage's file
records as a warning (instability, snap-through, round-off floor, ...) the console prints too.
"""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from physics import Loads, Material, ModelBuilder, Section, State, Supports, settings_for, solve
from sequencer.cli import run_scenario_main


def _rod(end, S=1e4, segments=8):
    """A straight rod from the origin to ``end``: EI = 1, EA = S."""
    E = 1e6
    b = ModelBuilder()
    rod = b.add_rod([[0, 0, 0], end], Material(E=E, density=1.0), Section(A=S / E, I=1 / E, c=0.01),
                    segments=segments, rest="straight")
    return b.finalize(), b.rod_nodes(rod)


@pytest.mark.parametrize("end", [[1, 0, 0], [1, 1, 1]])
@pytest.mark.parametrize("pins", ["one end", "both ends"])
@pytest.mark.parametrize("keep_planar", [True, False])
def test_an_unloaded_rod_is_not_called_unstable(end, pins, keep_planar):
    # pinned at one end it may swing freely (neutral); nothing is loaded or stressed
    m, nodes = _rod(end)
    s = Supports.free(m).pin(nodes[0])
    if pins == "both ends":
        s = s.pin(nodes[-1])
    state, rep = solve(m, s, Loads.none(m), State(m.node_position0.copy()), settings_for("newton",
                                                                                          keep_planar=keep_planar))
    assert rep.converged and rep.stable is not False, rep.reason
    assert "UNSTABLE" not in rep.reason
    assert np.array_equal(state.position, m.node_position0)  # and nothing moved


@pytest.mark.parametrize("shortening", [1e-5, 1e-3])  # end force 10 and 1000 against Euler's pi^2 = 9.87
def test_a_straight_column_beyond_euler_held_straight_is_unstable(shortening):
    m, nodes = _rod([1, 0, 0], S=1e6)
    s = Supports.free(m).pin(nodes[0]).pin(nodes[-1], position=[1 - shortening, 0, 0])
    state, rep = solve(m, s, Loads.none(m), State(m.node_position0.copy()), settings_for("newton", max_escapes=0))
    assert rep.converged and np.abs(state.position[:, 1:]).max() == 0.0  # it stayed straight
    assert rep.stable is False and rep.stability.verdict == "unstable" and "UNSTABLE" in rep.reason, rep.reason
    assert rep.stability.eigenvalues.min() < -rep.stability.threshold
    # left to escape, it buckles and ends stable
    state, rep = solve(m, s, Loads.none(m), State(m.node_position0.copy()), settings_for("newton"))
    assert rep.stable is True and np.abs(state.position[:, 1:]).max() > 1e-4, rep.reason


COLUMN = """\
name: column
materials:
  steel: {E: 210.0e9, density: 7850}
sections:
  ruler: {type: rectangle, b: 0.02, t: 0.001}
geometry:
  rods:
    - {name: col, material: steel, section: ruler, line: {start: [0, 0, 0], end: [1, 0, 0]}, segments: 16,
       rest: straight}
solver:
  method: newton
  tol: 1.0e-10
  options: {max_escapes: 0}
stages:
  - name: pins
    actions:
      - {action: pin, nodes: [col.start, col.end]}
  - name: push
    accept: [unstable]          # held straight beyond Euler's load on purpose: the saddle is the point
    actions:
      - {action: move, nodes: col.end, by: [-0.001, 0, 0]}
"""

ARCH = """\
name: arch
materials:
  birch: {E: 1.0e10, G: 4.0e9, density: 680}
sections:
  strip: {type: rectangle, b: 0.02, t: 0.004}
geometry:
  rods:
    - {name: strip, material: birch, section: strip, arc: {through: [[0, 0, 0], [0.5, 0, 0.3], [1, 0, 0]]},
       segments: 20, normal: [0, 1, 0]}
stages:
  - name: pin
    accept: [mechanism]
    actions:
      - {action: pin, nodes: [strip.start, strip.end]}
  - name: weight
    accept: [mechanism]         # pinned without forks: free to turn about its chord, on purpose
    actions:
      - {action: self_weight}
"""


def _stored_warnings(out) -> dict[str, list[str]]:
    with h5py.File(out, "r") as f:
        return {k: [w for w in str(f["stages"][k].attrs["warnings"]).split("\n") if w] for k in f["stages"]}


@pytest.mark.parametrize("text,stage,phrase", [
    (COLUMN, "01_push", "UNSTABLE"),
    # pinned without forks a framed arch is free to turn about its chord: under its weight it falls over
    (ARCH, "01_weight", "SNAPPED through"),
])
def test_the_console_says_what_the_file_records(text, stage, phrase, tmp_path, capsys):
    p = tmp_path / "s.yaml"
    p.write_text(text)
    out = tmp_path / "s.h5"
    assert run_scenario_main([str(p), "-o", str(out), "--quiet"]) == 0
    err = capsys.readouterr().err
    stored = _stored_warnings(out)
    assert any(phrase in w for w in stored[stage]), stored
    for key, lines in stored.items():
        index, name = int(key[:2]), key[3:]
        for w in lines:  # each once, in words
            assert err.count(f"warning: stage {index} {name!r}: {w}\n") == 1, (w, err)
    first = stored["00_" + ("pins" if text is COLUMN else "pin")]
    assert not any("UNSTABLE" in w for w in first)  # a force-free stage is never called unstable
    if text is COLUMN:
        assert not first  # pinned and straight: nothing to say
    else:  # pinned without forks, the framed arch is free to turn about its chord: a mechanism, said
        assert any("MECHANISM" in w and "turns freely about the line through its pins" in w for w in first)


FORKS = ("nodes: [strip.start, strip.end]}", "nodes: [strip.start, strip.end], twist: fixed}")


def _arch(segments: int, forks: bool):
    """The ARCH scenario at ``segments`` (with forks: ``twist: fixed`` at its pins), loaded, and its contexts
    after the pin stage and after the weight stage."""
    from sequencer import load_scenario
    from sequencer.build import stage_context

    text = ARCH.replace("segments: 20", f"segments: {segments}")
    loaded = load_scenario("arch.yaml", text=text.replace(*FORKS) if forks else text)
    pinned = stage_context(loaded.spec.stages[0], loaded.compiled.initial, 1.0, None, 0)
    return loaded, pinned, stage_context(loaded.spec.stages[1], pinned, 1.0, None, 1)


@pytest.mark.parametrize("segments", [12, 16, 20, 24])
def test_the_linear_response_of_a_mechanism_is_that_of_the_rest_of_the_structure(segments):
    # pinned without forks the arch turns freely about its chord: a zero eigenvalue whose round-off sign
    # varies with the resolution (and with the kernels' order of operations). Its weight, in its plane, does
    # no work on that turn, so the response is the arch's in-plane one: that of the same arch with forks
    from physics import linear_response

    u = {}
    for forks in (False, True):
        _, pinned, weighted = _arch(segments, forks)
        u[forks] = linear_response(pinned.model, weighted.supports, pinned.loads, weighted.loads,
                                   State(position=pinned.position, director=pinned.director))
        assert u[forks] is not None
    assert 1e-6 < np.abs(u[True]).max() < 1e-5  # the birch arch sags micrometres under its 0.6 N weight
    assert np.abs(u[False] - u[True]).max() <= 1e-6 * np.abs(u[True]).max()


@pytest.mark.parametrize("segments", [16, 24])
def test_the_arch_without_forks_falls_over_under_its_weight_and_says_so(segments):
    # upright under any weight it is a saddle (an inverted pendulum about its chord): it falls to hang below
    # its feet, hundreds of thousands of times its linear response; with forks it stands, without a word
    from sequencer.runner import run_stage

    for forks in (False, True):
        loaded, pinned, _ = _arch(segments, forks)
        r, _ = run_stage(loaded, 1, pinned)
        assert r.converged, r.reason
        if forks:
            assert not r.snapped and r.max_displacement < 1e-4 and not r.warnings, r.warnings
        else:
            assert r.snapped == 1 and r.max_displacement > 0.5, (r.max_displacement, r.snap_reason)
            assert any(w.startswith("SNAPPED through") for w in r.warnings), r.warnings


def test_the_pavilions_force_free_lay_flat_stage_is_never_called_unstable(monkeypatch):
    """Stage 0 of the pavilion (strips laid flat and pinned, nothing loaded) on a machine whose round-off
    tips the unshifted positive-definiteness test of its ill-conditioned Hessian: still not unstable."""
    import json

    from physics.solvers import newton
    from sequencer import load_scenario
    from sequencer.golden import golden_path
    from sequencer.runner import run_stage

    real = newton._factor
    monkeypatch.setattr(newton, "_factor", lambda H, mu, D, backend="auto": None if mu == 0 else
                        real(H, mu, D, backend))
    fast = json.loads(golden_path("pavilion.yaml").read_text())["overrides"]  # 4 segments per piece
    loaded = load_scenario("pavilion.yaml", fast)
    r, _ = run_stage(loaded, 0, loaded.compiled.initial)
    assert r.converged and r.max_displacement == 0.0, r.reason
    assert "UNSTABLE" not in r.reason and not any("UNSTABLE" in w for w in r.warnings), (r.reason, r.warnings)
