"""HDF5 contract, determinism, interruption and resume (sequencer.store + runner)."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from sequencer import load_scenario, run


@pytest.fixture(scope="module")
def elastica():
    return load_scenario("elastica.yaml")


def test_layout(tmp_path, elastica):
    out = tmp_path / "e.h5"
    assert run(elastica, out).ok
    with h5py.File(out, "r") as f:
        a = f.attrs
        assert a["complete"] and a["scenario"] == elastica.text and a["scenario_sha256"] == elastica.sha256
        assert "version" in a and "created" in a
        m = f["model"]
        n = m["node_positions0"].shape[0]
        assert m["node_positions0"].shape == (17, 3) and m["node_mass"].shape == (17,)
        assert m["rod_nodes"].shape == (1, 17) and list(m["rod_names"].asstr()[()]) == ["strip"]
        assert m["bar_nodes"].shape == (16, 2) and m["hinge_nodes"].shape == (15, 3)
        assert list(f["stages"]) == ["00_pin-ends", "01_buckle", "02_self-weight"]
        g = f["stages/01_buckle"]
        for k in ("name", "index", "solver", "converged", "reason", "iterations", "residual", "wall_s"):
            assert k in g.attrs
        assert g.attrs["solver"] == "newton" and g.attrs["converged"] and g.attrs["index"] == 1
        fp = g["frames/positions"]
        assert fp.ndim == 3 and fp.shape[1:] == (n, 3) and fp.compression == "gzip" and fp.chunks is not None
        assert g["frames/iteration"].shape == (fp.shape[0],)
        assert g["history/residual"].shape[0] >= g.attrs["iterations"]
        assert g["final/positions"].shape == (n, 3) and g["final/reactions"].shape == (n, 3)
        assert g["final/axial_force"].shape == (16,) and g["final/bending_moment"].shape == (15,)
        assert g["supports/fixed"].shape == (n, 3) and g["loads/force"].shape == (n, 3)
        assert f["stages/02_self-weight/loads/gravity"][()].tolist() == [0, 0, -9.81]


def _datasets(path):
    out = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda k, o: out.__setitem__(k, o[()]) if isinstance(o, h5py.Dataset) else None)
    return out


def test_same_scenario_same_datasets(tmp_path, elastica):
    run(elastica, tmp_path / "a.h5")
    run(elastica, tmp_path / "b.h5")
    a, b = _datasets(tmp_path / "a.h5"), _datasets(tmp_path / "b.h5")
    assert a.keys() == b.keys() and len(a) > 20
    for k in a:
        assert np.array_equal(a[k], b[k]), k


class Boom(Exception):
    pass


def test_interrupt_keeps_finished_stages_and_resume_equals_uninterrupted(tmp_path, elastica):
    full = tmp_path / "full.h5"
    run(elastica, full)
    part = tmp_path / "part.h5"

    def interrupt(ev):
        if ev.kind == "stage_start" and ev.index == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run(elastica, part, progress=interrupt)
    with h5py.File(part, "r") as f:
        assert not f.attrs["complete"]
        assert list(f["stages"]) == ["00_pin-ends", "01_buckle"]
        assert f["stages/01_buckle"].attrs["complete"]
    events = []
    r = run(elastica, part, resume=True, progress=events.append)
    assert r.ok and r.resumed_stages == 2 and [s.name for s in r.stages] == ["self-weight"]
    assert events[0].kind == "resumed"
    a, b = _datasets(full), _datasets(part)
    assert a.keys() == b.keys()
    for k in a:
        assert np.array_equal(a[k], b[k]), k  # bitwise, including the final positions
    with h5py.File(part, "r") as f:
        assert f.attrs["complete"]


def test_resume_refuses_a_different_scenario(tmp_path, elastica):
    from sequencer import ScenarioError

    out = tmp_path / "e.h5"
    run(elastica, out)
    other = load_scenario("elastica.yaml", ["geometry.rods.0.segments=8"])
    with pytest.raises(ScenarioError, match="different scenario"):
        run(other, out, resume=True)


def test_only_store_imports_h5py_and_physics_imports_neither():
    import pathlib

    root = pathlib.Path(__file__).resolve().parents[2]
    for p in [*(root / "sequencer").glob("*.py"), *(root / "review").glob("*.py"), *(root / "sweeps").glob("*.py")]:
        text = p.read_text()
        assert ("import h5py" in text) == (p.relative_to(root).as_posix() == "sequencer/store.py"), p.name
        assert "print(" not in text or p.name == "cli.py", p.name  # the commands print
    for p in (root / "physics").rglob("*.py"):
        assert "import yaml" not in p.read_text() and "import h5py" not in p.read_text(), p.name


# ------------------------------------------------------------ safe writing
def test_a_run_leaves_only_its_file(tmp_path, elastica):
    out = tmp_path / "e.h5"
    assert run(elastica, out).ok
    assert sorted(p.name for p in tmp_path.iterdir()) == ["e.h5"]  # no working file, snapshot or lock left


def test_an_existing_result_survives_a_run_stopped_before_its_first_stage(tmp_path, elastica):
    out = tmp_path / "e.h5"
    run(elastica, out)
    before = out.read_bytes()

    def interrupt(ev):
        if ev.kind == "stage_start" and ev.index == 0:
            raise KeyboardInterrupt

    other = load_scenario("elastica.yaml", ["geometry.rods.0.segments=8"])
    with pytest.raises(KeyboardInterrupt):
        run(other, out, progress=interrupt)
    assert out.read_bytes() == before  # untouched: the new run had nothing to replace it with
    assert sorted(p.name for p in tmp_path.iterdir()) == ["e.h5"]


def test_a_reader_of_the_old_file_keeps_reading_it(tmp_path, elastica):
    out = tmp_path / "e.h5"
    run(elastica, out)
    with open(out, "rb") as reader:  # held open, as a viewer or a second process would
        old = reader.read()
        other = load_scenario("elastica.yaml", ["geometry.rods.0.segments=32"])
        assert run(other, out).ok
        reader.seek(0)
        assert reader.read() == old  # the old result was replaced by rename, not truncated under the reader
    with h5py.File(out, "r") as f:
        assert f.attrs["complete"] and f["model/node_positions0"].shape == (33, 3)


def test_a_second_writer_is_refused_while_the_first_holds_the_file(tmp_path, elastica, capsys):
    import subprocess
    import sys

    from sequencer import ScenarioError
    from sequencer.cli import run_scenario_main

    out = tmp_path / "e.h5"
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys; from sequencer.store import OutputLock; "
                               f"OutputLock({str(out)!r}).acquire(); print('locked', flush=True); sys.stdin.read()"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        assert run_scenario_main(["elastica.yaml", "-o", str(out), "--quiet"]) == 2
        err = capsys.readouterr().err
        assert "another run is writing this file" in err and f"process {holder.pid}" in err and str(out) in err
        with pytest.raises(ScenarioError, match="another run is writing"):
            run(elastica, out)  # the library refuses too
        assert not out.exists()
    finally:
        holder.stdin.close()
        holder.wait(10)
    assert run_scenario_main(["elastica.yaml", "-o", str(out), "--quiet"]) == 0  # free again once it is gone


def _damaged_copies(tmp_path, full):
    import shutil

    lost = tmp_path / "lost.h5"
    shutil.copyfile(full, lost)
    with h5py.File(lost, "r+") as f:
        f.attrs["complete"] = False
        del f["stages/01_buckle/final/reactions"]
    cut = tmp_path / "cut.h5"
    cut.write_bytes(full.read_bytes()[: full.stat().st_size // 2])
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f["data"] = np.arange(3)
    return {"lost": (lost, "lacks its dataset final/reactions"), "cut": (cut, "damaged or unreadable"),
            "foreign": (foreign, "not a run written by run-scenario")}


def test_resume_refuses_a_damaged_or_foreign_file(tmp_path, elastica, capsys):
    from sequencer.cli import run_scenario_main

    full = tmp_path / "full.h5"
    run(elastica, full)
    for name, (path, phrase) in _damaged_copies(tmp_path, full).items():
        before = path.read_bytes()
        assert run_scenario_main(["elastica.yaml", "-o", str(path), "--resume", "--quiet"]) == 2, name
        err = capsys.readouterr().err
        assert "cannot resume" in err and phrase in err and str(path) in err, (name, err)
        assert path.read_bytes() == before, name  # never "completed"


def test_the_clamp_reaction_moment_is_stored(tmp_path):
    """A cantilever under a tip load: the clamp carries the root moment P x_tip (the lever of the load)."""
    import textwrap

    from sequencer import load_scenario, run

    p = tmp_path / "c.yaml"
    p.write_text(textwrap.dedent("""\
        name: c
        materials:
          steel: {E: 2.0e11, density: 0}
        sections:
          ruler: {type: rectangle, b: 0.03, t: 0.001}
        geometry:
          rods:
            - {name: r, material: steel, section: ruler, line: {start: [0, 0, 0], end: [0.5, 0, 0]}, segments: 40,
               rest: straight}
        stages:
          - name: clamp
            actions:
              - {action: clamp, nodes: r.start}
          - name: load
            actions:
              - {action: load, nodes: r.end, force: [0, 0, -0.5]}
        """))
    out = tmp_path / "c.h5"
    r = run(load_scenario(p), out)
    assert r.ok
    with h5py.File(out, "r") as f:
        M = f["stages/01_load/final/clamp_moment"][()]
        assert "clamp_moment" not in f["stages/00_clamp/final"] or np.all(f["stages/00_clamp/final/clamp_moment"][()] == 0)
    x_tip = r.stages[1].final_positions[-1, 0]
    assert M.shape == (1,) and M[0] == pytest.approx(0.5 * x_tip, rel=2e-2)  # the clamp's half cell: second order
