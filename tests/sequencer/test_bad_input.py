"""Bad input, table-driven: each case is a scenario text and/or CLI arguments, the exit code
run-scenario must give, and a phrase its message must contain.

Every case runs ``run_scenario_main`` in-process, so a traceback fails the test. ``{s}`` in the
arguments is the scenario file (the case's text written to a file, else a copy of the bundled
euler.yaml), ``{out}`` an output file that holds an older result; cases refused as invalid input
must leave that file untouched.
"""

from __future__ import annotations

import os
import pathlib
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import pytest

import scenarios
from sequencer.cli import run_scenario_main
from sequencer.yamlio import MAX_INPUT_BYTES

BASE = (pathlib.Path(scenarios.__file__).parent / "euler.yaml").read_text()
OLD = b"an older result that must survive invalid input"


def _hdf5_bytes(data: bytes) -> bytes:
    import io

    import h5py
    import numpy as np

    buf = io.BytesIO()
    with h5py.File(buf, "w") as f:
        f["old"] = np.frombuffer(data, np.uint8)
    return buf.getvalue()


OLD_H5 = _hdf5_bytes(OLD)
"""An older result as an HDF5 file (an existing output that is not HDF5 is refused before anything runs)."""
STEEL_RULER = """\
materials:
  steel: {{E: 210.0e9, density: 7850}}
sections:
  ruler: {{type: rectangle, b: 0.02, t: 0.001}}
"""
"""The material and section of the scenarios below (braces doubled for ``str.format``)."""
BIG = """name: big
""" + STEEL_RULER + """\
geometry:
  rods:
    - {{name: strip, material: steel, section: ruler, line: {{start: [0, 0, 0], end: [4, 0, 0]}}, {size},
       rest: straight, array: {{count: 80, step: [0, 0.1, 0]}}}}
solver: {{method: newton}}
stages:
  - name: pin
    actions:
      - {{action: pin, nodes: all}}
"""
"""80 strips of 4 m; ``size`` sets their resolution."""
RELEASE = """
  - name: free
    actions:
      - {{action: release, nodes: {what}}}
"""
"""A third stage for euler.yaml releasing ``what``."""
MOMENT = """name: m
""" + STEEL_RULER + """\
geometry:
  rods:
    - {{name: r, material: steel, section: ruler, line: {{start: [0, 0, 0], end: [1, 0, 0]}}, segments: 8,
       rest: straight}}
solver: {{method: newton}}
stages:
  - name: hold
    actions:
      - {{action: pin, nodes: r.start, axes: xy}}
      - {{action: pin, nodes: r.end, axes: y}}
  - name: turn
    actions:
      - {{action: load, nodes: r.end, moment: {moment}}}
"""
"""A rod in the plane z = 0 held in that plane's axes only, then an end moment ``moment``."""


@dataclass
class Case:
    id: str
    args: list[str]
    code: int
    phrase: str
    text: str | None = None
    """The scenario file's text (default: euler.yaml)."""
    make: Callable[[pathlib.Path], None] | None = None
    """Prepares further files in the case's folder."""
    untouched: bool = True
    """{out} keeps its older content."""
    also: list[str] = field(default_factory=list)
    """Further phrases the message must contain."""


def _alias_bomb(levels: int = 9) -> str:
    lines = ['a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(1, levels + 1):
        p, c = chr(96 + i), chr(97 + i)
        lines.append(f"{c}: &{c} [" + ", ".join([f"*{p}"] * 9) + "]")
    return "\n".join(lines) + "\n" + BASE


def _fifo(tmp: pathlib.Path) -> None:
    os.mkfifo(tmp / "fifo.yaml")


def _folder(tmp: pathlib.Path) -> None:
    (tmp / "folder.yaml").mkdir()


CASES = [
    # ---------------------------------------------------------------- memory and time bombs
    Case("alias-bomb", ["{s}", "-o", "{out}"], 2, "alias bomb", text=_alias_bomb(), also=["s.yaml"]),
    Case("too-many-aliases", ["{s}", "-o", "{out}"], 2, "more than 1000 aliases",
         text="x: &x 1\ny: [" + ", ".join(["*x"] * 1001) + "]\n" + BASE),
    Case("file-too-large", ["{s}", "-o", "{out}"], 2, f"larger than the limit of {MAX_INPUT_BYTES} bytes",
         text=BASE + "#" + "x" * MAX_INPUT_BYTES + "\n", also=["s.yaml"]),
    Case("nested-100000-deep", ["{s}", "-o", "{out}"], 2, "nested more than 64 levels deep",
         text=BASE + "extra: " + "[" * 100_000 + "]" * 100_000 + "\n", also=["s.yaml"]),
    Case("nested-deep-in-set", ["{s}", "-o", "{out}", "--set", "description=" + "[" * 100_000 + "]" * 100_000], 2,
         "nested more than 64 levels deep"),
    Case("fifo", ["{tmp}/fifo.yaml", "-o", "{out}"], 2, "a FIFO, not a regular scenario file", make=_fifo,
         also=["fifo.yaml"]),
    Case("dev-zero", ["/dev/zero", "-o", "{out}"], 2, "a device, not a regular scenario file", also=["/dev/zero"]),
    Case("directory-as-scenario", ["{tmp}/folder.yaml", "-o", "{out}"], 2, "a directory, not a regular scenario",
         make=_folder),
    Case("segments-100000-on-80-rods", ["{s}", "-o", "{out}"], 2,
         "geometry.rods.0.segments: the model would have about 8,000,080 nodes",
         text=BIG.format(size="segments: 100000"), also=["above the limit of 800,000 nodes", "s.yaml:",
                                                         "--max-nodes N", "GiB"]),
    Case("max_segment_length-1e-4-on-80-rods", ["{s}", "-o", "{out}"], 2,
         "geometry.rods.0.max_segment_length: the model would have about 3,200,080 nodes",
         text=BIG.format(size="max_segment_length: 1.0e-4")),
    Case("max-nodes-flag", ["{s}", "-o", "{out}", "--max-nodes", "100"], 2,
         "the model would have about 260 nodes", also=["above the limit of 100 nodes"]),
    # ---------------------------------------------------------------- nonsense never converged
    Case("stretched-to-ten-lengths", ["{s}", "-o", "{out}", "--set", "stages.1.actions.4.by=[9.0, 0, 0]"], 1,
         "implausible equilibrium: axial strain reached", untouched=False, also=["stage 1 'buckle' failed"]),
    # ---------------------------------------------------------------- output files
    Case("output-is-a-directory", ["{s}", "-o", "{tmp}"], 2, "is a directory; give a file name"),
    Case("output-in-a-missing-folder", ["{s}", "-o", "{tmp}/missing/run.h5"], 2, "does not exist (create it"),
    Case("output-is-a-device", ["{s}", "-o", "/dev/null"], 2, "exists and is not a regular file"),
    Case("resume-a-foreign-file", ["{s}", "-o", "{out}", "--resume"], 2, "cannot resume", also=["not a run written by run-scenario"]),
    # ---------------------------------------------------------------- absurd magnitudes (field and range named)
    Case("E-1e308", ["{s}", "-o", "{out}", "--set", "materials.steel.E=1e308"], 2,
         "materials.steel.E: 1e+308 Pa is outside the plausible range 1000 .. 1e+13 Pa"),
    Case("section-t-1e308", ["{s}", "-o", "{out}", "--set", "sections.ruler.t=1e308"], 2,
         "sections.ruler.t: 1e+308 m is outside the plausible range 1e-06 .. 100 m"),
    Case("section-t-1e-300", ["{s}", "-o", "{out}", "--set", "sections.ruler.t=1e-300"], 2,
         "sections.ruler.t: 1e-300 m is outside the plausible range"),
    Case("imperfection-1e308", ["{s}", "-o", "{out}", "--set", "stages.1.actions.0.amplitude=1e308"], 2,
         "stages.1.actions.0.amplitude: 1e+308 m is outside the plausible range |value| <= 100000 m"),
    Case("move-1e308", ["{s}", "-o", "{out}", "--set", "stages.1.actions.4.by=[1.0e308, 0, 0]"], 2,
         "stages.1.actions.4.by: 1e+308 m is outside the plausible range"),
    Case("coordinate-1e6", ["{s}", "-o", "{out}", "--set", "geometry.rods.0.line.end=[1.0e6, 0, 0]"], 2,
         "geometry.rods.0.line.end: 1e+06 m is outside"),
    Case("segment-length-1e-9", ["{s}", "-o", "{out}"], 2,
         "max_segment_length: 1e-09 m is outside the plausible range 0.0001 .. 100000 m",
         text=BASE.replace("segments: 64, rest: straight}", "max_segment_length: 1.0e-9, rest: straight}", 1)),
    Case("tol-1e308", ["{s}", "-o", "{out}", "--set", "solver.tol=1e308"], 2,
         "solver.tol: Input should be less than or equal to 0.01"),
    Case("stage-tol-0", ["{s}", "-o", "{out}", "--set", "stages.1.solver={tol: 0}"], 2,
         "stages.1.solver.tol: Input should be greater than or equal to 0.000000000000001"),
    # ---------------------------------------------------------------- strict booleans and numbers
    Case("keep_planar-no", ["{s}", "-o", "{out}", "--set", "solver.options={keep_planar: no}"], 2,
         "keep_planar: must be true or false"),
    Case("E-true", ["{s}", "-o", "{out}", "--set", "materials.steel.E=true"], 2,
         "materials.steel.E: a boolean (true) where a number is expected"),
    Case("segments-true", ["{s}", "-o", "{out}", "--set", "geometry.rods.0.segments=true"], 2,
         "geometry.rods.0.segments: a boolean (true) where a number is expected"),
    Case("move-by-true", ["{s}", "-o", "{out}", "--set", "stages.1.actions.4.by=[true, 0, 0]"], 2,
         "stages.1.actions.4.by.0: a boolean (true) where a number is expected"),
    # ---------------------------------------------------------------- every solver option in the schema
    Case("max_cutbacks--1", ["{s}", "-o", "{out}", "--set", "solver.options={max_cutbacks: -1}"], 2,
         "max_cutbacks: Input should be greater than or equal to 0"),
    Case("max_cutbacks-many", ["{s}", "-o", "{out}", "--set", "solver.options={max_cutbacks: many}"], 2,
         "max_cutbacks: Input should be a valid integer"),
    Case("linear_solver-bogus", ["{s}", "-o", "{out}", "--set", "solver.options={linear_solver: bogus}"], 2,
         "linear_solver: Input should be 'auto', 'pardiso', 'cholmod' or 'superlu'"),
    Case("geometric_stiffness-bogus", ["{s}", "-o", "{out}", "--set", "stages.1.solver={options: "
                                       "{geometric_stiffness: bogus}}"], 2,
         "stages.1.solver.options: geometric_stiffness: Input should be 'auto', 'exact', 'tension' or 'none'"),
    Case("verlet-dt-nan", ["{s}", "-o", "{out}", "--set", "solver={method: verlet, options: {dt: .nan}}"], 2,
         "dt: must be a finite number (no NaN or inf)"),
    # ---------------------------------------------------------------- a release that frees nothing
    Case("release-an-unsupported-node", ["{s}", "-o", "{out}"], 2,
         "stages.2.actions.0.nodes: nothing to release: node ", text=BASE + RELEASE.format(what="case2.3"),
         also=["has no support in any axis (pin or clamp it first"]),
    Case("release-an-axis-not-held", ["{s}", "-o", "{out}"], 2,
         "no support in 'z'", text=BASE + RELEASE.format(what="[case1.end, case1.3], axes: z"),
         also=["nothing to release: nodes "]),
    Case("unknown-option", ["{s}", "-o", "{out}", "--set", "solver.options={max_cutback: 3}"], 2,
         "did you mean 'max_cutbacks'"),
    # ---------------------------------------------------------------- a mechanism
    # a moment about an axis in the plane turns the planar rod out of it: it needs a support along the normal
    # (without one, Newton ran 2522 iterations into a failure)
    Case("moment-out-of-the-plane-without-support", ["{s}", "-o", "{out}"], 2,
         "stage 'turn': the structure is a mechanism in this stage: rod r (9 nodes) has no support along z",
         text=MOMENT.format(moment="[0, 0.01, 0.01]")),
]


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input_is_refused_cleanly(case: Case, tmp_path, capsys):
    scenario = tmp_path / "s.yaml"
    scenario.write_text(BASE if case.text is None else case.text)
    out = tmp_path / "out.h5"
    out.write_bytes(OLD_H5)
    if case.make:
        case.make(tmp_path)
    args = [a.replace("{s}", str(scenario)).replace("{out}", str(out)).replace("{tmp}", str(tmp_path))
            for a in case.args]
    code = run_scenario_main(args + ["--quiet"])
    err = capsys.readouterr().err
    assert code == case.code, err
    for phrase in [case.phrase] + case.also:
        assert phrase in err, f"{phrase!r} not in the message:\n{err}"
    if case.untouched:
        assert out.read_bytes() == OLD_H5
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []  # no lock or working file


@pytest.mark.parametrize("setting", ["solver.options={keep_planar: false}", "solver.options={max_cutbacks: 0}",
                                     "solver.options={linear_solver: superlu, geometric_stiffness: exact}",
                                     "solver={method: verlet, options: {dt: null}}", "solver.tol=1.0e-2",
                                     "materials.steel.E=1.0e13", "sections.ruler.t=1.0e-6"])
def test_the_edges_of_the_ranges_are_accepted(setting, capsys):
    """The refusals above are not refusing everything: valid values at the limits pass validation."""
    assert run_scenario_main(["euler.yaml", "--validate", "--set", setting]) == 0, capsys.readouterr().err


@pytest.mark.parametrize("what, selected, axes", [
    ("[case3.end, case3.3], axes: x", [("case3", -1), ("case3", 3)], "x"),  # a pin freed along x, an interior node
    ("[case4.3, case3.end]", [("case4", 3), ("case3", -1)], "xyz"),  # a pin freed, an interior node
    ("case1.end", [("case1", -1)], "xyz"),  # a roller along x: x freed, y and z were free already
])
def test_a_release_of_a_larger_selection_frees_the_supported_nodes(what, selected, axes, tmp_path):
    """Some of the selected nodes are supported: those are released in ``axes``, the others passed over
    (Release), and no other support changes."""
    from sequencer import load_scenario
    from sequencer.build import stage_context

    p = tmp_path / "s.yaml"
    p.write_text(BASE + RELEASE.format(what=what))
    loaded = load_scenario(p)
    stages = loaded.spec.stages
    before = loaded.compiled.initial
    for i in range(len(stages) - 1):
        before = stage_context(stages[i], before, 1.0, None, i)
    after = stage_context(stages[-1], before, 1.0, None, len(stages) - 1)
    m = before.model
    nodes = [int(m.rod_node_list[m.rod_names.index(rod)][k]) for rod, k in selected]
    cols = ["xyz".index(c) for c in axes]
    held = before.supports.fixed[np.ix_(nodes, cols)]
    assert held.any() and not held.all(axis=1).all()  # the selection is larger than what it holds
    expected = before.supports.fixed.copy()
    expected[np.ix_(nodes, cols)] = False
    assert np.array_equal(after.supports.fixed, expected)
    assert np.array_equal(after.supports.clamp_nodes, before.supports.clamp_nodes)  # no clamp at these nodes


def test_a_moment_in_the_plane_needs_no_support_along_its_normal(tmp_path, capsys):
    """The scene of the mechanism case above with the moment about the plane's normal: it stays planar."""
    p = tmp_path / "s.yaml"
    p.write_text(MOMENT.format(moment="[0, 0, 0.01]"))
    assert run_scenario_main([str(p), "--validate"]) == 0, capsys.readouterr().err


def test_a_utilisation_above_1_is_a_warning_and_a_table_column(tmp_path, capsys):
    """The stage passes (no expectation forbids it), but the CLI says so, even with --quiet."""
    out = tmp_path / "out.h5"
    assert run_scenario_main(["euler.yaml", "-o", str(out), "--quiet", "--set", "materials.steel.strength=1.0e6"]) == 0
    err = capsys.readouterr().err
    # 19.2 = (|N| / A + |M| / W) / strength: the columns' compression adds 0.7 to the bending's 18.5
    assert "warning: stage 1 'buckle': max utilisation 19.2 > 1 at hinge" in err, err
    assert "supports" not in err  # stage 0 carries no load
    assert run_scenario_main(["euler.yaml", "-o", str(out), "--set", "materials.steel.strength=1.0e6"]) == 0
    table = capsys.readouterr().out
    header = next(line for line in table.splitlines() if line.startswith("stage ")).split()
    assert "max_util" in header
    row = next(line for line in table.splitlines() if line.startswith("buckle"))
    # the max_util cell ("19.2 !"), the clearance (the columns are tubes far apart: nothing near), then the
    # buckling factor ('-': not computed for this stage)
    assert row.split()[header.index("max_util"):] == ["19.2", "!", "free", "-"]


def test_no_warning_without_a_strength(tmp_path, capsys):
    assert run_scenario_main(["euler.yaml", "-o", str(tmp_path / "out.h5"), "--quiet"]) == 0
    assert "warning" not in capsys.readouterr().err


def test_library_resume_checks_the_file(tmp_path):
    """run(resume=True) refuses a foreign file as the CLI does, and leaves it as it was."""
    from sequencer import load_scenario, run
    from sequencer.errors import OutputError

    out = tmp_path / "out.h5"
    out.write_bytes(OLD)
    with pytest.raises(OutputError, match="cannot resume: not an HDF5 file"):
        run(load_scenario("euler.yaml"), out, resume=True)
    assert out.read_bytes() == OLD


def test_the_node_limit_from_the_environment(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("BENDFORM_MAX_NODES", "100")
    assert run_scenario_main(["euler.yaml", "--validate"]) == 2
    assert "above the limit of 100 nodes" in capsys.readouterr().err
    assert run_scenario_main(["euler.yaml", "--validate", "--max-nodes", "260"]) == 0  # the flag wins


# -------------------------------------------------------------------- scenario-history on damaged run files
@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "e.h5"
    assert run_scenario_main(["elastica.yaml", "-o", str(out), "--quiet"]) == 0
    return out.read_bytes()


def _strip_stage_attrs(f, keep=("complete",)):
    for key in f["stages"]:
        for a in list(f["stages"][key].attrs):
            if a not in keep:
                del f["stages"][key].attrs[a]


def _drop_wall_s(f):
    del f["stages/01_buckle"].attrs["wall_s"]


def _drop_stages(f):
    del f["stages"]


def _drop_residual(f):
    del f["stages/01_buckle/history/residual"]


HISTORY_CASES = [
    # id, change of the h5py file (or bytes), arguments after the file, phrase
    ("stages-without-attributes", _strip_stage_attrs, [], "lacks the attributes name, index"),
    ("a-stage-without-wall_s", _drop_wall_s, [], "stage 01_buckle lacks the attribute wall_s"),
    ("no-stages-group", _drop_stages, [], "no /stages group"),
    ("a-stage-without-its-residual", _drop_residual, ["--stage", "buckle"], "history/residual"),
    ("not-hdf5", b"plain text, not a run", [], "is not an HDF5 file written by run-scenario"),
]


@pytest.mark.parametrize("case", HISTORY_CASES, ids=[c[0] for c in HISTORY_CASES])
def test_scenario_history_refuses_a_damaged_file_cleanly(case, run_file, tmp_path, capsys):
    import h5py

    from review.cli import main as scenario_history_main

    _, change, args, phrase = case
    path = tmp_path / "damaged.h5"
    if isinstance(change, bytes):
        path.write_bytes(change)
    else:
        path.write_bytes(run_file)
        with h5py.File(path, "a") as f:
            change(f)
    assert scenario_history_main([str(path), *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {path}") and phrase in err, err


def test_scenario_history_on_bit_flipped_files_never_raises(run_file, tmp_path, capsys):
    """64 inverted bytes at 24 places across the file: each either still reads (the flip hit data) or is
    refused with exit 2 and a message naming the file, with --stage and --export csv reading every stage."""
    from review.cli import main as scenario_history_main

    refused = 0
    for k, offset in enumerate(range(0, len(run_file) - 64, len(run_file) // 24)):
        data = bytearray(run_file)
        data[offset:offset + 64] = bytes(b ^ 0xFF for b in data[offset:offset + 64])
        path = tmp_path / f"flip{k}.h5"
        path.write_bytes(bytes(data))
        code = scenario_history_main([str(path), "--stage", "buckle", "--export", "csv"])
        err = capsys.readouterr().err
        assert code in (0, 2), (offset, err)
        if code == 2:
            refused += 1
            assert err.startswith(f"error: {path}"), (offset, err)
    assert refused >= 3
