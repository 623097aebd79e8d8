"""run-scenario --check: run a scenario and compare it with its committed golden numbers."""

from __future__ import annotations

import json
import pathlib

from sequencer import golden
from sequencer.cli import run_scenario_main

SCENARIO = "euler.yaml"  # bundled, about a second


def test_golden_path_is_the_repository_golden_folder():
    path = golden.golden_path(SCENARIO)
    assert path == pathlib.Path(__file__).parent.parent.resolve() / "golden" / "euler.json"
    assert path.is_file()


def test_check_passes_against_the_committed_golden(tmp_path, capsys):
    out = tmp_path / "e.h5"
    assert run_scenario_main([SCENARIO, "-o", str(out), "--quiet", "--check"]) == 0
    assert "check passed" in capsys.readouterr().out
    assert out.is_file()


def test_check_fails_with_a_readable_diff(tmp_path, capsys):
    numbers = golden.read(golden.golden_path(SCENARIO))
    numbers["stages"]["01_buckle"]["iterations"] += 4  # 7 in the golden: beyond its band of 3
    numbers["stages"]["01_buckle"]["max_reaction"] *= 1.01
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(numbers))
    code = run_scenario_main([SCENARIO, "-o", str(tmp_path / "e.h5"), "--quiet", "--check", "--golden", str(bad)])
    err = capsys.readouterr().err
    assert code == 1
    assert "check FAILED: 2 difference(s)" in err
    assert "01_buckle.iterations: got 7, golden 11 (band +-3)" in err and "01_buckle.max_reaction: got" in err


def test_check_passes_within_the_iteration_band(tmp_path, capsys):
    """Another machine's round-off may take a Newton step more or fewer: that is no difference."""
    numbers = golden.read(golden.golden_path(SCENARIO))
    numbers["stages"]["01_buckle"]["iterations"] += 3
    near = tmp_path / "near.json"
    near.write_text(json.dumps(numbers))
    assert run_scenario_main([SCENARIO, "-o", str(tmp_path / "e.h5"), "--quiet", "--check", "--golden", str(near)]) == 0
    assert "check passed" in capsys.readouterr().out


def test_check_without_a_golden_is_refused_before_solving(tmp_path, capsys):
    mine = tmp_path / "mine.yaml"
    mine.write_text(golden.golden_path(SCENARIO).parent.parent.parent.joinpath("scenarios", SCENARIO).read_text())
    out = tmp_path / "m.h5"
    assert run_scenario_main([str(mine), "-o", str(out), "--check"]) == 2
    assert "no golden file" in capsys.readouterr().err and not out.exists()


def test_validate_only_solves_nothing(tmp_path, capsys):
    out = tmp_path / "v.h5"
    assert run_scenario_main([SCENARIO, "-o", str(out), "--validate"]) == 0
    assert "valid (2 stages" in capsys.readouterr().out and not out.exists()


def test_a_golden_made_with_overrides_is_checked_with_them(tmp_path, capsys):
    """A golden file made at a test resolution names its --set overrides; --check without --set runs
    the scenario with them (so `run-scenario pavilion.yaml --check` checks the test run's version)."""
    coarse = ["geometry.rods.0.segments=8", "geometry.rods.1.segments=8"]  # the planar pavilion's strips; 10 bundled
    made = tmp_path / "made.h5"
    assert run_scenario_main(["pavilion_planar.yaml", "-o", str(made), "--quiet", "--set", coarse[0],
                              "--set", coarse[1]]) == 0
    numbers = golden.key_numbers(made)
    numbers["overrides"] = coarse
    g = tmp_path / "coarse.json"
    g.write_text(json.dumps(numbers))
    assert run_scenario_main(["pavilion_planar.yaml", "-o", str(tmp_path / "c.h5"), "--check", "--golden", str(g)]) == 0
    out = capsys.readouterr().out
    assert "running it with --set geometry.rods.0.segments=8 --set geometry.rods.1.segments=8" in out and "check passed" in out
    # an explicit --set wins: the bundled resolution does not match the coarse golden
    assert run_scenario_main(["pavilion_planar.yaml", "-o", str(tmp_path / "d.h5"), "--quiet", "--check", "--golden", str(g),
                              "--set", "geometry.rods.0.segments=10"]) == 1


def test_a_golden_that_is_not_a_golden_file_is_refused_before_solving(tmp_path, capsys):
    """A JSON list, an object without "stages", a deep nest or bad overrides: exit 2 and a sentence, nothing run
    (with and without --set: the overrides block reads the golden before the run too)."""
    cases = {"list.json": "[1, 2, 3]", "object.json": '{"name": "euler"}', "stages.json": '{"stages": [1]}',
             "deep.json": "[" * 5000 + "]" * 5000, "overrides.json": '{"stages": {}, "overrides": "a=1"}',
             "text.json": "not json at all"}
    for name, text in cases.items():
        g = tmp_path / name
        g.write_text(text)
        out = tmp_path / "e.h5"
        for extra in ([], ["--set", "solver.tol=1e-8"]):
            code = run_scenario_main([SCENARIO, "-o", str(out), "--quiet", "--check", "--golden", str(g), *extra])
            err = capsys.readouterr().err
            assert code == 2, (name, err)
            assert f"error: --check: cannot read {g}:" in err and "Traceback" not in err, err
            assert not out.exists(), name  # refused, never run anyway
    assert "not a golden file: expected {\"stages\": {...}}" in _refusal(tmp_path / "list.json", capsys)
    assert "nested too deeply" in _refusal(tmp_path / "deep.json", capsys)
    assert '"overrides" must be a list' in _refusal(tmp_path / "overrides.json", capsys)


def _refusal(g, capsys) -> str:
    run_scenario_main([SCENARIO, "-o", str(g.with_suffix(".h5")), "--quiet", "--check", "--golden", str(g)])
    return capsys.readouterr().err


def test_stage_scales_read_the_stored_settings_and_fall_back_to_the_text(tmp_path):
    """The tol of a stage is its stored resolved settings' (what the solve used); a file written before
    settings were stored falls back to the scenario text stored in it."""
    import h5py

    out = tmp_path / "e.h5"
    assert run_scenario_main([SCENARIO, "-o", str(out), "--quiet"]) == 0
    text_tol = {k: s["tol"] for k, s in golden.stage_scales(out).items()}
    with h5py.File(out, "r+") as f:
        a = f["stages/01_buckle"].attrs
        settings = json.loads(a["settings"])
        settings["tol"] = 3e-7  # not the scenario text's: only the stored settings say so
        a["settings"] = json.dumps(settings)
    assert golden.stage_scales(out)["01_buckle"]["tol"] == 3e-7
    assert golden.stage_scales(out)["00_supports"]["tol"] == text_tol["00_supports"]
    with h5py.File(out, "r+") as f:
        for key in f["stages"]:
            del f["stages"][key].attrs["settings"]  # as an old file
    assert {k: s["tol"] for k, s in golden.stage_scales(out).items()} == text_tol
