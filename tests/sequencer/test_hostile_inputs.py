"""Malformed and hostile scenarios, table-driven: each row is a scenario text (and files beside it), the
run-scenario arguments (``--validate`` where that is enough), the exit code and phrases the message must
contain (and, for files outside the scenario's folder, text it must never show).

Every row runs ``run_scenario_main`` in-process, so a traceback fails the test. The scenario is written to
``{tmp}/case/s.yaml``: files in ``{tmp}/case`` are the scenario's own, files in ``{tmp}`` lie outside it.
"""

from __future__ import annotations

import json
import math
import os
import pathlib
import warnings
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import pytest

from sequencer.cli import run_scenario_main

SMALL = """name: small
materials:
  steel: {{E: 210.0e9, density: 7850, nu: 0.3}}
sections:
  ruler: {{type: rectangle, b: 0.02, t: 0.001}}
geometry:
  rods:
    - {{name: a, material: steel, section: ruler, {shape}, rest: straight{rod}}}{more}
solver: {{method: newton{solver}}}
stages:
  - name: load
    actions:
      - {{action: clamp, nodes: a.start}}
      - {{action: load, nodes: {tip}, force: [0, 0, -0.01]}}{actions}
"""
"""A 1 m steel ruler clamped at one end with 0.01 N at the other; the fields fill in a row's variation."""

LINE = "line: {start: [0, 0, 0], end: [1, 0, 0]}, segments: 8"


def rod_b(rod: str = "", segments: int = 8) -> str:
    """A second ruler from the first one's free end, 1 m on along x."""
    return ("\n    - {name: b, material: steel, section: ruler, line: {start: [1, 0, 0], end: [2, 0, 0]}, "
            f"segments: {segments}, rest: straight{rod}}}")


def small(shape: str = LINE, rod: str = "", more: str = "", solver: str = "", tip: str = "a.end",
          actions: str = "") -> str:
    return SMALL.format(shape=shape, rod=rod, more=more, solver=solver, tip=tip, actions=actions)


FRAMED = ", normal: [0, 0, 1]"
HUGE = "1" + "0" * 400
"""A 401-digit integer: larger than any float."""
SECRET = "root:x:0:0:secret-line:/root:/bin/bash\ndaemon:x:1:1:another-secret:/usr/sbin\n"
"""A file outside the scenario's folder, shaped like a system password file."""


@dataclass
class Row:
    id: str
    text: str
    code: int
    phrases: list[str]
    args: list[str] = field(default_factory=lambda: ["--validate"])
    make: Callable[[pathlib.Path], None] | None = None
    """Writes files: its argument is {tmp}; the scenario's folder is {tmp}/case."""
    env: dict[str, str] = field(default_factory=dict)
    never: list[str] = field(default_factory=list)
    """Text the message must not contain (content of files outside the scenario's folder)."""


def _files(files: dict[str, bytes | str]) -> Callable[[pathlib.Path], None]:
    """Writes {relative path: content} under {tmp}."""
    def make(tmp: pathlib.Path) -> None:
        for name, data in files.items():
            p = tmp / name
            p.parent.mkdir(parents=True, exist_ok=True)
            (p.write_bytes if isinstance(data, bytes) else p.write_text)(data)
    return make


def _link_out(tmp: pathlib.Path) -> None:
    (tmp / "secret.csv").write_text(SECRET)
    (tmp / "case" / "inside.csv").symlink_to(tmp / "secret.csv")


def _file_rod(path: str) -> str:
    return small(shape=f"file: {{path: {path!r}}}")


MANY_NODES = small(shape="line: {start: [0, 0, 0], end: [1, 0, 0]}, segments: 1500",
                   more=rod_b(segments=1500),
                   actions="\n      - {action: join, nodes: all, within: 1.0e+5}")
"""Two rods of 1,501 nodes: 3,002 nodes, every pair within 100 km of each other."""

ROWS = [
    # ------------------------------------------------------------------ tracebacks before
    Row("recursive-alias-list", "x: &r [1, *r]\n" + small(), 2, ["s.yaml:1:", "a recursive alias"]),
    Row("recursive-alias-mapping", "x: &r {a: [*r]}\n" + small(), 2, ["s.yaml:1:", "a recursive alias"]),
    Row("integer-of-5000-digits", small(shape="line: {start: [0, 0, 0], end: [1" + "0" * 5000 + ", 0, 0]}"), 2,
        ["s.yaml:8:", "an integer of 5001 digits"]),
    Row("file-csv-not-utf8", _file_rod("bad.csv"), 2,
        ["s.yaml:8: geometry.rods.0.file.path: cannot read: not UTF-8 text"],
        make=_files({"case/bad.csv": b"x,y,z\n0,0,0\n\xff\xfe,1,0\n"})),
    Row("file-json-5000-deep", _file_rod("deep.json"), 2, ["geometry.rods.0.file.path:", "nested too deeply"],
        make=_files({"case/deep.json": "[" * 5000 + "]" * 5000})),
    Row("near-400-digits", small(tip=f"{{near: [{HUGE}, 0, 0]}}"), 2,
        ["s.yaml:14: stages.0.actions.1.nodes: near must be finite numbers, got an integer too large"]),
    Row("near-tol-400-digits", small(tip=f"{{near: [1, 0, 0], tol: {HUGE}}}"), 2,
        ["stages.0.actions.1.nodes: near: tol must be a number of metres, 0 < tol <= 100000"], never=["0" * 80]),
    Row("box-corner-400-digits", small(tip=f"{{box: [[0, 0, 0], [{HUGE}, 1, 1]]}}"), 2,
        ["stages.0.actions.1.nodes: box max corner must be finite numbers, got an integer too large"]),
    Row("solver-tol-400-digits", small(solver=f", tol: {HUGE}"), 2,
        ["s.yaml:9: solver.tol: an integer of 401 digits, too large for a number"]),
    Row("coordinate-400-digits", small(shape=f"line: {{start: [0, 0, 0], end: [{HUGE}, 0, 0]}}"), 2,
        ["geometry.rods.0.line.end.0: an integer of 401 digits"]),
    Row("file-json-400-digits", _file_rod("big.json"), 2, ["point 1 of big.json: a number of 401 digits"],
        make=_files({"case/big.json": f"[[0, 0, 0], [{HUGE}, 0, 0]]"})),
    Row("dynamic-relaxation-on-a-framed-rod", small(rod=FRAMED, solver=", tol: 1.0e-6"), 2,
        ["solver.method: stage 'load': dynamic_relaxation integrates node positions only",
         "rod a carries a material frame", "use method newton"], args=["--validate", "--set",
                                                                          "solver.method=dynamic_relaxation"]),
    Row("verlet-stage-on-a-framed-rod", small(rod=FRAMED) + "    solver: {method: verlet}\n", 2,
        ["s.yaml:", "stages.0.solver.method: stage 'load': verlet integrates node positions only"]),
    Row("max-nodes-env-1e999", small(), 2, ["BENDFORM_MAX_NODES: must be a whole number of nodes, at least 1"],
        env={"BENDFORM_MAX_NODES": "1e999"}),
    Row("max-nodes-env-nan", small(), 2, ["BENDFORM_MAX_NODES: must be a whole number"],
        env={"BENDFORM_MAX_NODES": "nan"}),
    Row("max-nodes-env-0", small(), 2, ["BENDFORM_MAX_NODES: must be a whole number of nodes, at least 1"],
        env={"BENDFORM_MAX_NODES": "0"}),
    # ------------------------------------------------------------------ memory
    Row("join-all-within-1e5-on-3002-nodes", MANY_NODES, 2,
        ["stages.0.actions.2.within: 4,504,501 pairs of the 3,002 selected nodes lie within 100000 m",
         "above the limit of 800,000 nodes and elements", "--max-nodes N"]),
    # ------------------------------------------------------------------ nonsense that was accepted
    Row("arc-through-nearly-collinear-points", small(shape="arc: {through: [[0, 0, 0], [1, 1.0e-9, 0], [2, 0, 0]]}"),
        2, ["s.yaml:8: geometry.rods.0.arc.through: the three points are nearly collinear",
            "a radius of 5e+08 m, beyond the plausible 100000 m"]),
    Row("closed-yes", small(rod=", closed: yes"), 2,
        ["geometry.rods.0.closed: must be true or false (yes, no, on and off are not booleans)"]),
    Row("self-weight-on-off", small(actions='\n      - {action: self_weight, "on": "off"}'), 2,
        ["stages.0.actions.2.on: must be true or false"]),
    Row("each-rod-no", small(actions="\n      - {action: imperfection, nodes: a, direction: [0, 0, 1], "
                                     "amplitude: 0.001, each_rod: no}"), 2,
        ["stages.0.actions.2.each_rod: must be true or false"]),
    Row("contraction-1e300", small(actions="\n      - {action: cable, name: tie, a: a.start, b: a.end, "
                                           "material: steel, section: ruler, contraction: 1.0e+300}"), 2,
        ["stages.0.actions.2.contraction: 1e+300 is outside the plausible range 1e-06 .. 1e+06"]),
    Row("file-json-booleans", _file_rod("bools.json"), 2,
        ["point 1 of bools.json: a boolean (true) where a number is expected"],
        make=_files({"case/bools.json": "[[0, 0, 0], [true, 0, 0], [2, false, 0]]"})),
    Row("file-json-strings", _file_rod("strings.json"), 2,
        ["point 1 of strings.json: a str where a number is expected"],
        make=_files({"case/strings.json": '[[0, 0, 0], ["1.5", 0, 0]]'})),
    Row("clamp-normal-opposite-to-the-face", small(rod=FRAMED).replace(
        "{action: clamp, nodes: a.start}", "{action: clamp, nodes: a.start, normal: [0, 0, -1]}"), 2,
        ["stages.0.actions.0.normal: node 0: the clamp normal [0.0, 0.0, -1.0] is opposite to the end's face "
         "normal now", "a turn of 180 degrees", "'turn: 180'"]),
    Row("rigid-join-given-twice", small(more=rod_b(), actions=(
        "\n      - {action: join, a: a.end, b: b.start, type: rigid}" * 2)), 2,
        ["stages.0.actions.3.a: nodes 8 and 9 are already joined (by an earlier join)",
         "double the joint's stiffness"]),
    Row("pinned-join-of-a-pair-listed-twice", small(more=rod_b(), actions=(
        "\n      - {action: join, a: [a.end, b.start], b: [b.start, a.end]}")), 2,
        ["stages.0.actions.2.a: nodes 8 and 9 are already joined (by this join twice)"]),
    Row("refine-tol-0", small(), 2, ["argument --refine-tol: '0' is not a relative error between 1e-09 and 0.5"],
        args=["--refine", "--refine-tol", "0"]),
    Row("refine-tol--1", small(), 2, ["argument --refine-tol: '-1' is not a relative error"],
        args=["--refine", "--refine-tol", "-1"]),
    Row("refine-tol-nan", small(), 2, ["argument --refine-tol: 'nan' is not a relative error"],
        args=["--refine", "--refine-tol", "nan"]),
    Row("refine-tol-1e308", small(), 2, ["argument --refine-tol: '1e308' is not a relative error"],
        args=["--refine", "--refine-tol", "1e308"]),
    Row("refine-tol-without-refine", small(), 2, ["argument --refine-tol: 'inf' is not a relative error"],
        args=["--validate", "--refine-tol", "inf"]),  # refused by the option's type, before anything is read
    # ------------------------------------------------------------------ confinement
    Row("file-absolute-system-file", _file_rod("/etc/passwd"), 2,
        ["geometry.rods.0.file.path: '/etc/passwd' lies outside the scenario's folder (case/)",
         "BENDFORM_ALLOW_FILES"], never=["root:", "daemon"]),
    Row("rhino-absolute-system-file", small(shape="rhino: {path: /etc/passwd, layer: strips}"), 2,
        ["geometry.rods.0.rhino.path: '/etc/passwd' lies outside the scenario's folder"], never=["root:"]),
    Row("file-climbing-out", _file_rod("../secret.csv"), 2, ["'../secret.csv' lies outside the scenario's folder"],
        make=_files({"secret.csv": SECRET}), never=["secret-line", "another-secret", "root:"]),
    Row("file-climbing-out-to-nothing", _file_rod("../../no/such/file.csv"), 2,
        ["lies outside the scenario's folder"], never=["no such file"]),  # not even whether it exists
    Row("file-symlink-out", _file_rod("inside.csv"), 2, ["'inside.csv' lies outside the scenario's folder"],
        make=_link_out, never=["secret-line", "another-secret"]),
    Row("file-outside-allowed-quotes-nothing", _file_rod("../secret.csv"), 2,
        ["cannot read a polyline from '../secret.csv': line 2 of ../secret.csv is not numbers"],
        make=_files({"secret.csv": SECRET}), env={"BENDFORM_ALLOW_FILES": "{tmp}/secret.csv"},
        never=["secret-line", "another-secret", "root:"]),
    Row("file-in-a-subfolder-is-read", _file_rod("curves/rib.csv"), 0, ["s.yaml: valid (1 stages, 3 nodes)"],
        make=_files({"case/curves/rib.csv": "x,y,z\n0,0,0\n0.5,0,0\n1,0,0\n"})),
    Row("file-outside-allowed-folder-is-read", _file_rod("../shared/rib.json"), 0, ["valid (1 stages, 3 nodes)"],
        make=_files({"shared/rib.json": "[[0, 0, 0], [0.5, 0, 0], [1, 0, 0]]"}),
        env={"BENDFORM_ALLOW_FILES": "{tmp}/shared"}),
    Row("file-outside-allowed-by-option-is-read", _file_rod("../shared/rib.json"), 0, ["valid (1 stages, 3 nodes)"],
        make=_files({"shared/rib.json": "[[0, 0, 0], [0.5, 0, 0], [1, 0, 0]]"}),
        args=["--validate", "--allow-files", "{tmp}/shared"]),
    Row("file-outside-allowed-by-option-file-only", _file_rod("../shared/other.json"), 2,
        ["'../shared/other.json' lies outside the scenario's folder"],
        make=_files({"shared/rib.json": "[[0, 0, 0], [1, 0, 0]]", "shared/other.json": "[[0, 0, 0], [1, 0, 0]]"}),
        args=["--validate", "--allow-files", "{tmp}/shared/rib.json"]),
    Row("file-outside-allowed-by-option-run", _file_rod("../shared/rib.json"), 0, ["wrote"],
        make=_files({"shared/rib.json": "[[0, 0, 0], [0.5, 0, 0], [1, 0, 0]]"}),
        args=["--allow-files", "{tmp}/elsewhere", "--allow-files", "{tmp}/shared", "-o", "{tmp}/out.h5"]),
    # ------------------------------------------------------------------ misleading messages
    Row("normal-1e300-is-a-direction", small(rod=", normal: [0, 0, 1.0e+300]"), 0, ["valid (1 stages, 9 nodes)"]),
    Row("normal-1e-300-is-a-direction", small(rod=", normal: [0, 1.0e-300, 1.0e-300]"), 0, ["valid"]),
    Row("near-1e308-no-overflow-warning", small(tip="{near: [1.0e+308, 0, 0]}"), 2,
        ["stages.0.actions.1.nodes: near: 1e+308 m is outside the plausible range |value| <= 100000 m"]),
]


@pytest.mark.parametrize("row", ROWS, ids=[r.id for r in ROWS])
def test_hostile_input_is_refused_cleanly_or_handled(row: Row, tmp_path, capsys, monkeypatch):
    case = tmp_path / "case"
    case.mkdir()
    (case / "s.yaml").write_text(row.text)
    if row.make:
        row.make(tmp_path)
    for k, v in row.env.items():
        monkeypatch.setenv(k, v.replace("{tmp}", str(tmp_path)))
    args = [a.replace("{tmp}", str(tmp_path)) for a in row.args]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a RuntimeWarning would print a path of the installation
        try:
            code = run_scenario_main([str(case / "s.yaml"), *args, "--quiet"])
        except SystemExit as e:  # argparse's refusal of an option's value (its usage line and exit 2)
            code = e.code
    out = capsys.readouterr()
    text = out.err + out.out
    assert code == row.code, text
    for phrase in row.phrases:
        assert phrase in text, f"{phrase!r} not in the message:\n{text}"
    for secret in row.never:
        assert secret not in text, f"{secret!r} shown:\n{text}"
    assert "Traceback" not in text and "site-packages" not in text


# ---------------------------------------------------------------------- correct results, checked
def test_a_framed_arc_keeps_its_face_along_the_rod(tmp_path):
    """Normal z on an arc in the xz plane whose tangent passes through z at its top: the projection of the
    normal changes sign there, and the face must not flip by 180 degrees (a rest twist of half a turn)."""
    from sequencer.load import load_scenario

    p = tmp_path / "arc.yaml"
    p.write_text(small(shape="arc: {centre: [0, 0, 0], radius: 1, start_angle: -60, end_angle: 60}, segments: 8",
                       rod=FRAMED).replace("rest: straight", "rest: given"))
    m = load_scenario(p).compiled.model
    d = m.edge_director0
    assert np.all(np.einsum("ij,ij->i", d[:-1], d[1:]) > 0.9), d  # neighbours agree (8 segments of 15 degrees)
    centre_ward = -m.node_position0[m.edge_nodes].mean(axis=1)
    assert np.all(np.einsum("ij,ij->i", d, centre_ward) > 0)  # all face the centre: a ruler bent about its weak axis
    assert np.abs(m.hinge_rest_strain[:, 2]).max() < 1e-9  # a planar arc has no rest twist
    assert np.abs(m.hinge_rest_strain[:, 1]).max() < 1e-9  # and no strong-axis curvature


def test_a_huge_normal_gives_the_same_frame_as_a_unit_one(tmp_path):
    from sequencer.load import load_scenario

    frames = []
    for normal in ("[0, 0, 1]", "[0, 0, 1.0e+300]", "[0, 0, 1.0e-300]"):
        p = tmp_path / "n.yaml"
        p.write_text(small(rod=f", normal: {normal}"))
        frames.append(load_scenario(p).compiled.model.edge_director0)
    assert np.array_equal(frames[0], frames[1]) and np.array_equal(frames[0], frames[2])


def test_a_json_list_for_points_and_an_object_still_read(tmp_path):
    from sequencer.load import load_scenario

    for name, text in (("l.json", "[[0, 0, 0], [1, 0, 0], [2, 0.5, 0]]"),
                       ("o.json", json.dumps({"points": [[0, 0], [1, 0], [2, 0.5]]}))):
        (tmp_path / name).write_text(text)
        p = tmp_path / "s.yaml"
        p.write_text(_file_rod(name))
        assert load_scenario(p).compiled.model.node_count == 3


def test_allow_files_in_python(tmp_path):
    """The library form of --allow-files: build.allow_files(paths) around load_scenario."""
    from sequencer.build import allow_files
    from sequencer.errors import ScenarioError
    from sequencer.load import load_scenario

    (tmp_path / "case").mkdir()
    (tmp_path / "rib.csv").write_text("0,0,0\n1,0,0\n")
    p = tmp_path / "case" / "s.yaml"
    p.write_text(_file_rod("../rib.csv"))
    with pytest.raises(ScenarioError, match="lies outside the scenario's folder"):
        load_scenario(p)
    with allow_files([tmp_path / "rib.csv"]):
        assert load_scenario(p).compiled.model.node_count == 2
    with pytest.raises(ScenarioError, match="lies outside"):  # only within the block
        load_scenario(p)


def test_numpy_warnings_while_building_become_a_clean_refusal():
    """The boundary around building and dry-running (build._numerics): a RuntimeWarning is a ScenarioError at
    the part being built, not a warning printed with a file of the installation."""
    from sequencer.build import _numerics
    from sequencer.errors import ScenarioError
    from sequencer.schema import Source

    src = Source("s.yaml", pathlib.Path("."), {("stages", 1): 7})
    with pytest.raises(ScenarioError, match=r"^s.yaml:7: stages.1: a numerical overflow or invalid value while "
                                            r"building \(overflow encountered in multiply\)"):
        with _numerics(src, [("stages", 1)]):
            np.array([1e300]) * np.array([1e300])


def test_the_rigid_join_of_a_framed_and_an_unframed_rod_is_refused(tmp_path, capsys):
    """It acted as a hinge: the unframed rod swung down 1.42 m under 0.01 N. Between two framed rods, or two
    unframed ones at an angle, the rigid join stays."""
    base = small(rod=FRAMED, more=rod_b(rod="{rod}"), tip="b.end",
                 actions="\n      - {action: join, a: a.end, b: b.start, type: rigid}")
    p = tmp_path / "s.yaml"
    p.write_text(base.replace("{rod}", ""))
    assert run_scenario_main([str(p), "--validate"]) == 2
    err = capsys.readouterr().err
    assert ("stages.0.actions.2.type: a rigid join of node 8 (on a rod with a material frame) and node 9 (on a rod "
            "without one) cannot lock their rotation: it would act as a hinge") in err, err
    p.write_text(base.replace("{rod}", FRAMED))
    out = tmp_path / "out.h5"
    assert run_scenario_main([str(p), "-o", str(out), "--quiet"]) == 0, capsys.readouterr().err
    import h5py

    with h5py.File(out) as f:
        x = f["stages/00_load/final/positions"][()]
    # two framed rods spliced rigidly are one 2 m cantilever: tip deflection P L^3 / 3 EI = 0.01 * 8 / (3 * 0.35)
    assert abs(-x[-1, 2] - 0.01 * 8 / (3 * 0.35)) < 0.02 * 0.0762, x[-1]


def test_a_clamp_normal_short_of_opposite_is_accepted(capsys, tmp_path):
    """The refusal is for an implied half turn only: a quarter turn (or one 178 degrees round) is a clamp."""
    for normal in ("[0, 1, 0]", f"[0, {math.sin(math.radians(178)):.6f}, {math.cos(math.radians(178)):.6f}]"):
        p = tmp_path / "s.yaml"
        p.write_text(small(rod=FRAMED).replace("{action: clamp, nodes: a.start}",
                                               f"{{action: clamp, nodes: a.start, normal: {normal}}}"))
        assert run_scenario_main([str(p), "--validate"]) == 0, capsys.readouterr().err


def test_a_join_by_distance_under_the_limit_is_built(tmp_path, capsys):
    """The pair count refuses only what is over the limit: the same 3,002 nodes joined at a coincident-node
    distance pass it (about 3,000 pairs within 1 mm, one of them between the rods)."""
    p = tmp_path / "s.yaml"
    p.write_text(MANY_NODES.replace("within: 1.0e+5", "within: 0.001"))
    assert run_scenario_main([str(p), "--validate"]) == 0, capsys.readouterr().err


def test_refine_tol_type_for_the_command_line():
    import argparse

    from sequencer.refine import refine_tol_arg

    assert refine_tol_arg("1e-3") == 1e-3 and refine_tol_arg("0.5") == 0.5
    for bad in ("0", "-1", "nan", "inf", "1e308", "x"):
        with pytest.raises(argparse.ArgumentTypeError, match="is not a relative error between 1e-09 and 0.5"):
            refine_tol_arg(bad)


def test_refine_uses_the_observed_order():
    """The cantilever's clamp moment converges at first order (read half a segment off the clamp): the error
    estimate must use the observed order (1), not an assumed 2, which reported half the error. The estimate is
    checked against the moment extrapolated from two finer levels."""
    from sequencer.refine import refine

    result = refine("cantilever.yaml", tol=1e-2, max_levels=4, metric="moment")
    assert result.coarsest is not None and result.metric_name == "max_bending_moment"
    assert "observed order 1" in result.message, result.message
    finer = refine("cantilever.yaml", tol=1e-6, max_levels=4, metric="moment")  # runs every level, to 1,025 nodes
    q = [lv.metrics[result.stage]["max_bending_moment"] for lv in finer.levels]
    p = math.log2(abs(q[2] - q[3]) / abs(q[3] - q[4]))
    assert 0.9 < p < 1.1, p  # first order, seen on the finest levels too
    exact = q[4] + (q[4] - q[3]) / (2 ** p - 1)
    true_error = abs(q[result.coarsest.level] - exact) / abs(exact)
    assert 0.8 < result.estimated_error / true_error < 1.25, (result.estimated_error, true_error)


# ---------------------------------------------------------------------- stored runs altered by hand
ALTERED = [
    ("index-a-string", "index", "1", "index (a str where an int is expected)"),
    ("residual-a-string", "residual", "small", "residual (a str where a float is expected)"),
    ("index-an-array", "index", np.array([0, 1]), "index (an array of shape (2,) where an int is expected)"),
    ("iterations-a-float", "iterations", 7.5, "iterations (a float where an int is expected)"),
    ("converged-a-number", "converged", np.int64(1), "converged (an int where a bool is expected)"),
    ("name-a-number", "name", 3, "name (an int where a str is expected)"),
    ("wall-s-an-array", "wall_s", np.zeros(3), "wall_s (an array of shape (3,) where a float is expected)"),
]


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("run")
    (folder / "s.yaml").write_text(small())
    out = folder / "s.h5"
    assert run_scenario_main([str(folder / "s.yaml"), "-o", str(out), "--quiet"]) == 0
    return out


@pytest.mark.parametrize("case", ALTERED, ids=[c[0] for c in ALTERED])
def test_scenario_history_refuses_altered_stage_attributes(case, small_run, tmp_path, capsys):
    """A stage attribute of the wrong kind (edited with h5py or another tool) is a damaged run: exit 2 and
    the store's words, never a traceback or a wrong number in the table."""
    import shutil

    import h5py

    from review.cli import main as scenario_history_main

    _, attr, value, words = case
    out = tmp_path / "altered.h5"
    shutil.copyfile(small_run, out)
    assert scenario_history_main([str(out)]) == 0
    capsys.readouterr()
    with h5py.File(out, "r+") as f:
        f["stages/00_load"].attrs[attr] = value
    code = scenario_history_main([str(out)])
    text = capsys.readouterr()
    assert code == 2, text.out + text.err
    assert f"error: {out}: damaged or altered: stage 00_load has the attribute {words}" in text.err, text.err
    assert "Traceback" not in text.err + text.out


def test_the_resume_command_keeps_the_allowed_files(tmp_path):
    import argparse

    from sequencer.cli import resume_command

    args = argparse.Namespace(scenario="s.yaml", overrides=["solver.tol=1e-8"], allow_files=["../shared dir"],
                              max_nodes=None)
    assert resume_command(args, pathlib.Path("out.h5")) == ("run-scenario s.yaml --resume -o out.h5 --set "
                                                            "solver.tol=1e-8 --allow-files '../shared dir'")


def test_runtime_warnings_while_solving_become_stage_warnings(tmp_path, capsys, monkeypatch):
    """numpy's RuntimeWarnings inside a solve are caught per stage: each distinct one a stage warning (printed
    and stored), in words, without the file of the installation Python would name."""
    import h5py

    import sequencer.runner as runner

    real = runner.solve

    def noisy(*args, **kw):
        with np.errstate(over="warn", invalid="warn"):
            for _ in range(3):  # the same warning three times: said once
                np.array([1e300]) * np.array([1e300])
            np.array([np.inf]) - np.array([np.inf])
        return real(*args, **kw)

    monkeypatch.setattr(runner, "solve", noisy)
    p = tmp_path / "s.yaml"
    p.write_text(small())
    out = tmp_path / "s.h5"
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # one escaping the runner would fail the run here
        assert run_scenario_main([str(p), "-o", str(out), "--quiet"]) == 0
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if "numerical warning" in ln]
    assert lines == ["warning: stage 0 'load': a numerical warning while solving: overflow encountered in multiply",
                     "warning: stage 0 'load': a numerical warning while solving: invalid value encountered in "
                     "subtract"], err
    assert "site-packages" not in err and ".py" not in err
    with h5py.File(out) as f:
        stored = f["stages/00_load"].attrs["warnings"]
    assert "a numerical warning while solving: overflow encountered in multiply" in stored


# ---------------------------------------------------------------------- a sweep's base scenario
SWEEP = "name: s\nscenario: {scenario}\naxes:\n  solver.tol: [1.0e-8, 1.0e-9]\n"


@pytest.mark.parametrize("given, refused", [
    ("../outside.yaml", True), ("{tmp}/outside.yaml", True), ("link.yaml", True), ("/etc/passwd", True),
    ("inside.yaml", False), ("sub/inside.yaml", False), ("elastica.yaml", False)],
    ids=["climbing-out", "absolute", "symlink-out", "system-file", "beside", "subfolder", "bundled"])
def test_a_sweep_reads_its_scenario_only_from_its_folder_or_the_bundled_ones(given, refused, tmp_path,
                                                                            monkeypatch):
    """A sweep file from elsewhere must not read (or tell of) a scenario outside its folder, unless allowed."""
    from sequencer.errors import ScenarioError
    from sweeps.spec import load_sweep

    case = tmp_path / "case"
    (case / "sub").mkdir(parents=True)
    for p in (tmp_path / "outside.yaml", case / "inside.yaml", case / "sub" / "inside.yaml"):
        p.write_text(small())
    (case / "link.yaml").symlink_to(tmp_path / "outside.yaml")
    given = given.replace("{tmp}", str(tmp_path))
    (case / "sw.yaml").write_text(SWEEP.format(scenario=given))
    if not refused:
        sweep = load_sweep(case / "sw.yaml")
        expected = "elastica.yaml" if given == "elastica.yaml" else str(case / given)
        assert sweep.scenario.endswith(expected) and pathlib.Path(sweep.scenario).is_file()
        return
    with pytest.raises(ScenarioError) as e:
        load_sweep(case / "sw.yaml")
    msg = str(e.value)
    assert f"sw.yaml:2: scenario: {given!r} lies outside the sweep's folder (case/)" in msg, msg
    assert "BENDFORM_ALLOW_FILES" in msg and "root:" not in msg
    monkeypatch.setenv("BENDFORM_ALLOW_FILES", str(tmp_path / "outside.yaml"))
    if given != "/etc/passwd":  # allowed: read
        assert pathlib.Path(load_sweep(case / "sw.yaml").scenario).resolve() == tmp_path / "outside.yaml"
