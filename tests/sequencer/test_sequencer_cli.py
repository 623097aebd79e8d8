"""run-scenario and scenario-history: exit codes, outputs, bundled scenarios (sequencer.cli, review.cli)."""

from __future__ import annotations

import json

import h5py
import numpy as np
import pytest

from review.cli import main as scenario_history_main
from sequencer.cli import run_scenario_main


@pytest.fixture()
def cwd(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_bundled_scenario_default_output_and_table(cwd, capsys):
    assert run_scenario_main(["elastica.yaml"]) == 0
    out = capsys.readouterr().out
    assert (cwd / "results" / "elastica.h5").is_file()
    for word in ("stage", "solver", "converged", "iterations", "residual", "max_disp_m", "max_reaction_N", "buckle"):
        assert word in out
    assert out.count("[") >= 3  # one progress line per stage (not a terminal)


def test_gridshell_scenario_runs(cwd):
    assert run_scenario_main(["gridshell.yaml", "-o", "g.h5", "--quiet"]) == 0
    with h5py.File(cwd / "g.h5", "r") as f:
        assert f.attrs["complete"] and len(f["stages"]) == 3


def test_invalid_input_exit_2_and_nothing_written(cwd, capsys):
    bad = cwd / "bad.yaml"
    import pathlib

    import scenarios

    src = (pathlib.Path(scenarios.__file__).parent / "elastica.yaml").read_text()
    bad.write_text(src.replace("segments: 16", "segmnts: 16"))
    assert run_scenario_main([str(bad), "-o", "new.h5"]) == 2
    err = capsys.readouterr().err
    assert "bad.yaml:" in err and "geometry.rods.0.segmnts" in err and "did you mean 'segments'" in err
    assert not (cwd / "new.h5").exists()
    existing = cwd / "old.h5"
    existing.write_bytes(b"keep me")
    assert run_scenario_main([str(bad), "-o", str(existing)]) == 2
    assert existing.read_bytes() == b"keep me"
    assert run_scenario_main(["elastica.yaml", "-o", str(existing), "--set", "materials.plywood.E=-1"]) == 2
    assert "--set materials.plywood.E=-1" in capsys.readouterr().err
    assert existing.read_bytes() == b"keep me"
    assert run_scenario_main(["no-such-scenario.yaml"]) == 2


def test_failed_expectation_exit_1_keeps_earlier_stages(cwd, capsys):
    rc = run_scenario_main(["elastica.yaml", "-o", "e.h5", "--set", "stages.1.expect.1.value=0.4"])
    assert rc == 1
    err = capsys.readouterr().err
    assert "expect.1 (position" in err and "expected 0.4" in err and "off by" in err
    with h5py.File(cwd / "e.h5", "r") as f:
        assert not f.attrs["complete"]
        assert list(f["stages"]) == ["00_pin-ends", "01_buckle"]
        assert not f["stages/01_buckle"].attrs["passed"]


def test_non_convergence_exit_1(cwd, capsys):
    rc = run_scenario_main(["elastica.yaml", "-o", "e.h5", "--set", "stages.1.solver={max_iter: 1}",
                            "--set", "stages.1.solver.options={max_cutbacks: 0}"])
    assert rc == 1
    assert "did not converge" in capsys.readouterr().err


def test_resume_cli(cwd, capsys):
    assert run_scenario_main(["elastica.yaml", "-o", "e.h5", "--set", "stages.2.expect.0.value=1"]) == 1
    assert run_scenario_main(["elastica.yaml", "-o", "e.h5", "--set", "stages.2.expect.0.value=1", "--resume"]) == 1
    assert "resuming" in capsys.readouterr().out


def test_scenario_history(cwd, capsys):
    assert run_scenario_main(["elastica.yaml", "-o", "e.h5", "--quiet"]) == 0
    capsys.readouterr()
    assert scenario_history_main(["e.h5", "--stage", "buckle", "--plot", "e.png", "--export", "json"]) == 0
    out = capsys.readouterr().out
    assert "complete" in out and "convergence" in out and "bending moment" in out and "reactions" in out
    assert (cwd / "e.png").stat().st_size > 1000
    data = json.loads((cwd / "e.01_buckle.json").read_text())
    assert len(data["positions"]) == 17 and abs(data["rods"]["strip"][8][2] - 0.586) < 0.002
    assert scenario_history_main(["e.h5", "--export", "csv"]) == 0
    rows = (cwd / "e.02_self-weight.csv").read_text().splitlines()
    assert rows[0] == "rod,index,node,x,y,z" and len(rows) == 18
    assert scenario_history_main(["e.h5", "--stage", "bukle"]) == 2
    assert "did you mean 'buckle'" in capsys.readouterr().err
    assert scenario_history_main(["missing.h5"]) == 2


def test_bundled_scenario_by_name_without_extension(cwd, capsys):
    assert run_scenario_main(["elastica", "--validate"]) == 0
    assert "valid" in capsys.readouterr().out
    (cwd / "elastica").write_text("not: a scenario\n")  # a file of that name in the folder wins
    assert run_scenario_main(["elastica", "--validate"]) == 2


def test_missing_scenario_suggests_only_close_names(cwd, capsys):
    assert run_scenario_main(["no-such-scenario.yaml"]) == 2
    err = capsys.readouterr().err
    assert "no such file" in err and "elastica" not in err and "pavilion" not in err
    assert run_scenario_main(["pavillion.yaml"]) == 2
    err = capsys.readouterr().err
    assert "did you mean 'pavilion.yaml'?" in err and "elastica" not in err
    assert run_scenario_main(["elastca"]) == 2
    err = capsys.readouterr().err
    assert "did you mean 'elastica.yaml'" in err and "pavilion" not in err


def test_default_output_is_named_from_the_file_not_from_name(cwd, capsys):
    import pathlib

    import scenarios

    (cwd / "my.yaml").write_text((pathlib.Path(scenarios.__file__).parent / "elastica.yaml").read_text())
    (cwd / "results").mkdir()
    (cwd / "results" / "elastica.h5").write_bytes(b"another run")
    assert run_scenario_main(["my.yaml", "--quiet"]) == 0
    assert "wrote results/my.h5" in capsys.readouterr().out
    assert (cwd / "results" / "my.h5").is_file()
    assert (cwd / "results" / "elastica.h5").read_bytes() == b"another run"  # name: elastica, untouched


@pytest.mark.parametrize("extra", [[], ["--validate"], ["--refine"]])
def test_ctrl_c_during_start_up_exit_130_one_line_nothing_written(cwd, capsys, monkeypatch, extra):
    import sequencer.load

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(sequencer.load, "load_scenario", interrupted)
    monkeypatch.setattr("sequencer.refine.load_scenario", interrupted)
    (cwd / "old.h5").write_bytes(b"keep me")
    assert run_scenario_main(["elastica.yaml", *extra]) == 130
    assert run_scenario_main(["elastica.yaml", "-o", "old.h5", *extra]) == 130
    captured = capsys.readouterr()
    assert captured.err == "interrupted\ninterrupted\n" and captured.out == ""
    assert sorted(p.name for p in cwd.iterdir()) == ["old.h5"]  # no results/ folder, lock or working file
    assert (cwd / "old.h5").read_bytes() == b"keep me"


def test_ctrl_c_before_the_first_stage_finished_leaves_the_output_unchanged(cwd, capsys, monkeypatch):
    import sequencer.runner

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(sequencer.runner, "run", interrupted)
    with h5py.File(cwd / "old.h5", "w") as f:  # an earlier result (an existing file that is not HDF5 is refused)
        f["keep"] = np.arange(3)
    before = (cwd / "old.h5").read_bytes()
    assert run_scenario_main(["elastica.yaml", "-o", "old.h5", "--quiet"]) == 130
    assert "interrupted before a stage finished: old.h5 is unchanged" in capsys.readouterr().err
    assert (cwd / "old.h5").read_bytes() == before


def test_scenario_history_stage_filters_plot_and_export(cwd, capsys):
    import matplotlib.image

    assert run_scenario_main(["elastica.yaml", "-o", "e.h5", "--quiet"]) == 0
    assert scenario_history_main(["e.h5", "--stage", "buckle", "--export", "csv", "--plot"]) == 0
    out = capsys.readouterr().out
    assert "wrote e.01_buckle.csv" in out and "wrote e.01_buckle.png" in out
    assert sorted(p.name for p in cwd.glob("e.*")) == ["e.01_buckle.csv", "e.01_buckle.png", "e.h5"]
    assert scenario_history_main(["e.h5", "--plot", "all.png"]) == 0
    one, every = (matplotlib.image.imread(cwd / f).shape[0] for f in ("e.01_buckle.png", "all.png"))
    assert one < every / 2  # one stage's row of panels against three
    assert scenario_history_main(["e.h5", "--stage", "self-weight", "--export", "json"]) == 0
    assert json.loads((cwd / "e.02_self-weight.json").read_text())["stage"] == "self-weight"
    assert not (cwd / "e.01_buckle.json").exists() and not (cwd / "e.00_pin-ends.json").exists()
