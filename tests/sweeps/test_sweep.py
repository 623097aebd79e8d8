"""run-sweep: variants of a scenario on Dask (sweeps: spec, runs, summary, cli)."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

distributed = pytest.importorskip("distributed")

from sequencer import ScenarioError, load_scenario, run  # noqa: E402
from sequencer.yamlio import parse_value  # noqa: E402
import sweeps as sw  # noqa: E402
from sweeps import spec  # noqa: E402
from sweeps.summary import STATE_METRICS  # noqa: E402
from sweeps.cli import main as run_sweep_main  # noqa: E402

SEG = "geometry.rods.0.segments"
MAX_ITER = "solver.max_iter"


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as c:
        yield c


@pytest.fixture(scope="module")
def client(cluster):
    with distributed.Client(cluster) as c:
        yield c


def small_sweep() -> sw.Sweep:
    # segments 8 misses the closed-form rise check by design; max_iter 1 cannot converge (by design)
    return sw.make_sweep("elastica.yaml", name="t", axes={SEG: [8, 12, 16]}, variants=[{SEG: 12, MAX_ITER: 1}])


def in_process(overrides: list[str]) -> dict:
    """The summary metrics from a plain in-process run (no file, no Dask)."""
    loaded = load_scenario("elastica.yaml", overrides)
    res = run(loaded, None)
    last = res.stages[-1]
    util = [s.max_utilisation for s in res.stages if np.isfinite(s.max_utilisation)]
    rs = last.reactions.sum(axis=0)
    out = {"passed": res.ok, "reason": res.message,
            "converged": all(s.converged for s in res.stages), "stages": len(res.stages),
            "max_displacement_m": float(np.linalg.norm(last.final_positions - loaded.compiled.model.node_position0,
                                                       axis=1).max()),
            "max_utilisation": max(util) if util else math.nan, "total_mass_kg": float(last.model.node_mass.sum()),
            "reaction_x_N": float(rs[0]), "reaction_y_N": float(rs[1]), "reaction_z_N": float(rs[2]),
            "max_reaction_N": max(s.max_reaction for s in res.stages),
            "iterations": sum(s.iterations for s in res.stages)}
    if not last.converged:  # no equilibrium: the summary gives none of the numbers of its final state
        out.update(dict.fromkeys(STATE_METRICS, math.nan))
    return out


def test_sweep_matches_single_runs_records_failures_and_resumes(client, tmp_path):
    sweep = small_sweep()
    events = []
    res = sw.run_sweep(sweep, output=tmp_path, client=client, progress=events.append)
    assert (res.ran, res.skipped) == (4, 0) and not res.ok
    assert [e.kind for e in events] == ["start"] + ["variant"] * 4
    rows = res.rows
    assert [r["variant"] for r in rows] == [0, 1, 2, 3] and [r[SEG] for r in rows] == [8, 12, 16, 12]
    assert [r["status"] for r in rows] == ["failed", "ok", "ok", "failed"]
    assert "expect.1 (position" in rows[0]["reason"] and "expected 0.5848" in rows[0]["reason"]
    assert rows[3]["converged"] is False and "stage 1 'buckle' failed" in rows[3]["reason"]
    # which stage failed, and which stage's final state the metrics describe (none for an unconverged one)
    assert [r["failed_stage"] for r in rows] == ["01_buckle", None, None, "01_buckle"]
    assert [r["metrics_stage"] for r in rows] == ["01_buckle", "02_self-weight", "02_self-weight", None]
    assert math.isnan(rows[3]["max_displacement_m"]) and math.isnan(rows[3]["max_reaction_N"])
    for v, r in zip(sweep.variants, rows):
        ref = in_process(v.overrides)
        for k, val in ref.items():
            got = r["reason"] if k == "reason" else r[k]
            assert got == val or (isinstance(val, float) and math.isnan(val) and math.isnan(got)), (v.name, k)
        g = 9.81 if r["stages"] == 3 else sw.STANDARD_GRAVITY  # the scenario's g once self-weight is on
        assert r["total_weight_N"] == r["total_mass_kg"] * g
        assert (tmp_path / r["file"]).is_file() and r["file"] == f"{v.name}.h5"

    # the CSV holds the same numbers at full precision
    with (tmp_path / "summary.csv").open() as fh:
        table = list(csv.DictReader(fh))
    assert [float(t["max_displacement_m"] or "nan") for t in table][:3] == [r["max_displacement_m"] for r in rows][:3]
    assert table[3]["max_displacement_m"] == "" and table[3]["failed_stage"] == "01_buckle"
    assert table[1][SEG] == "12" and table[3][MAX_ITER] == "1" and table[0][MAX_ITER] == ""

    # re-run: every file is finished (passed, or a stage failed and was stored): nothing runs
    again = sw.run_sweep(small_sweep(), output=tmp_path, client=client)
    assert (again.ran, again.skipped) == (0, 4)
    for a, b in zip(rows, again.rows):
        assert a["elapsed_s"] == b["elapsed_s"]  # carried over from the earlier summary
        assert {k: v for k, v in a.items() if k != "skipped"} == {k: v for k, v in b.items() if k != "skipped"}

    # a lost file and a truncated one (a crash mid-write) run again; the others are skipped
    (tmp_path / rows[1]["file"]).unlink()
    data = (tmp_path / rows[2]["file"]).read_bytes()
    (tmp_path / rows[2]["file"]).write_bytes(data[: len(data) // 3])
    third = sw.run_sweep(small_sweep(), output=tmp_path, client=client)
    assert (third.ran, third.skipped) == (2, 2)
    assert [r["skipped"] for r in third.rows] == [True, False, False, True]
    assert third.rows[2]["max_displacement_m"] == rows[2]["max_displacement_m"]

    # a changed scenario (another fixed override) is not mistaken for the stored one
    changed = sw.make_sweep("elastica.yaml", name="t", axes={SEG: [16]}, fixed=["materials.plywood.E=6.0e+9"])
    assert changed.variants[0].name == sweep.variants[2].name
    assert sw.run_sweep(changed, output=tmp_path, client=client).ran == 1


@pytest.mark.slow
def test_default_local_cluster_uses_processes(tmp_path):
    """The real default: a LocalCluster of single-threaded worker processes started by run_sweep (~13 s: the
    worker processes start and import scipy, h5py and the package)."""
    sweep = sw.make_sweep("elastica.yaml", name="p", axes={SEG: [12, 16]}, fixed=["stages.1.expect=[]"])
    res = sw.run_sweep(sweep, output=tmp_path, workers=2)
    assert res.ok and res.ran == 2
    assert res.rows[1]["max_displacement_m"] == in_process(sweep.variants[1].overrides)["max_displacement_m"]


SWEEP_FILE = """\
name: cli-sweep
scenario: elastica.yaml
set:
  stages.1.expect: [{check: converged}]
  stages.2.expect: []
combine: zip
axes:
  geometry.rods.0.segments: [8, 10, 12]
  stages.1.actions.1.by.0: {start: -0.3, stop: -0.5, num: 3}
chart: {metric: max_utilisation, x: stages.1.actions.1.by.0}
"""


def test_cli_against_a_scheduler_address(cluster, tmp_path, capsys):
    f = tmp_path / "s.yaml"
    f.write_text(SWEEP_FILE)
    out = tmp_path / "out"
    rc = run_sweep_main([str(f), "-o", str(out), "--scheduler", cluster.scheduler_address])
    text = capsys.readouterr().out
    assert rc == 0, text
    assert "3 variants, 0 already done" in text and text.count("[") >= 3 and "ran 3, skipped 0" in text
    rows = sw.read_summary(out / "summary.csv")
    assert [r["stages.1.actions.1.by.0"] for r in rows] == ["-0.3", "-0.4", "-0.5"]
    assert [r["geometry.rods.0.segments"] for r in rows] == ["8", "10", "12"]
    assert all(r["status"] == "ok" for r in rows)
    png = out / "max_utilisation.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rc = run_sweep_main([str(f), "-o", str(out), "--scheduler", cluster.scheduler_address, "--quiet"])
    assert rc == 0 and "ran 0, skipped 3" in capsys.readouterr().out


def test_cli_sweep_option_on_a_scenario_and_failures_exit_1(cluster, tmp_path, capsys):
    out = tmp_path / "o"
    rc = run_sweep_main(["elastica.yaml", "--sweep", f"{SEG}=8,16", "--set", "recording.record_every=0",
                         "-o", str(out), "--scheduler", cluster.scheduler_address, "--no-chart"])
    cap = capsys.readouterr()
    assert rc == 1  # segments 8 fails the closed-form check by design; the other variant still ran
    assert "variant 0 (segments=8__" in cap.err and "expect.1 (position" in cap.err
    rows = sw.read_summary(out / "summary.csv")
    assert [r["status"] for r in rows] == ["failed", "ok"]
    assert not list(out.glob("*.png"))


def test_invalid_variants_refused_before_running(tmp_path, capsys):
    sweep = sw.make_sweep("elastica.yaml", name="bad", axes={SEG: [8, -3], "materials.plywood.E": [5e9, -1.0]})
    with pytest.raises(ScenarioError) as e:
        sw.run_sweep(sweep, output=tmp_path / "never", client=object())  # no cluster is touched
    msg = str(e.value)
    assert "--set geometry.rods.0.segments=-3" in msg and "--set materials.plywood.E=-1.0" in msg
    assert not (tmp_path / "never").exists()

    f = tmp_path / "s.yaml"
    f.write_text(SWEEP_FILE.replace("combine: zip", "combin: zip"))
    assert run_sweep_main([str(f), "-o", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "s.yaml:6: combin: unknown key 'combin'; did you mean 'combine'?" in err
    f.write_text(SWEEP_FILE.replace("num: 3", "num: 4"))
    assert run_sweep_main([str(f)]) == 2
    assert "s.yaml:9: axes.stages.1.actions.1.by.0: zip needs axes of equal length" in capsys.readouterr().err
    f.write_text(SWEEP_FILE.replace("segments: [8, 10, 12]", "segments: [8, 10, segs]"))
    assert run_sweep_main([str(f)]) == 2
    assert "--set geometry.rods.0.segments=\"segs\"" in capsys.readouterr().err
    f.write_text(SWEEP_FILE.replace("metric: max_utilisation", "metric: max_util"))
    assert run_sweep_main([str(f)]) == 2
    assert "did you mean 'max_utilisation'" in capsys.readouterr().err
    assert run_sweep_main(["elastica.yaml", "--sweep", f"{SEG}=8,8"]) == 2
    assert "variant 1 repeats variant 0" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_bundled_example_sweep_is_valid(capsys):
    import pathlib

    import scenarios

    f = pathlib.Path(scenarios.__file__).parent / "sweeps" / "elastica_sweep.yaml"
    assert run_sweep_main([str(f), "--check"]) == 0
    assert "12 variants valid" in capsys.readouterr().out


def test_check_lists_variants(tmp_path, capsys):
    f = tmp_path / "s.yaml"
    f.write_text(SWEEP_FILE)
    assert run_sweep_main([str(f), "--check", "-o", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert "3 variants valid" in out and "geometry.rods.0.segments=10 stages.1.actions.1.by.0=-0.4" in out
    assert not (tmp_path / "o").exists()


def test_expansion_names_and_values():
    g = sw.make_sweep("elastica.yaml", name="g", axes={"a.b": [1, 2], "c.0": ["x", "y", "z"]})
    assert [v.params for v in g.variants][:3] == [{"a.b": 1, "c.0": "x"}, {"a.b": 1, "c.0": "y"},
                                                  {"a.b": 1, "c.0": "z"}]
    assert len(g.variants) == 6 and len({v.name for v in g.variants}) == 6
    again = sw.make_sweep("elastica.yaml", name="g", axes={"c.0": ["x", "y", "z"], "a.b": [1, 2]})
    assert {v.name for v in again.variants} == {v.name for v in g.variants}  # names depend on parameters only
    assert g.variants[0].name.startswith("b=1__c.0=x__")
    w = spec._Where("f", {})
    assert spec._axis_values({"start": 0.1, "stop": 0.3, "num": 3}, w, ()) == [0.1, 0.2, 0.3]
    assert spec._axis_values({"start": 4, "stop": 16, "step": 4}, w, ()) == [4, 8, 12, 16]
    assert spec._axis_values({"start": 1.0, "stop": 0.0, "step": -0.25}, w, ()) == [1.0, 0.75, 0.5, 0.25, 0.0]
    for v in (1e-05, 5e9, -0.5, 3, True, "strip.end", [0.1, -2e-07, 3], {"max_iter": 50}, 1e300):
        assert parse_value(sw.yaml_value(v)) == v
    assert sw.split_values("1,[1, 2],{a: 1, b: 2},'x,y'") == ["1", "[1, 2]", "{a: 1, b: 2}", "'x,y'"]
    assert sw.short_names(["sections.strip.t", "sections.lath.t", "stages.1.actions.1.by.0"]) == {
        "sections.strip.t": "strip.t", "sections.lath.t": "lath.t", "stages.1.actions.1.by.0": "by.0"}


def test_parquet_summary_when_pyarrow_present(tmp_path):
    pytest.importorskip("pyarrow")
    import pyarrow.parquet as pq

    rows = [{"variant": 0, "name": "a", "k": 1, "status": "ok", "max_displacement_m": 0.5},
            {"variant": 1, "name": "b", "k": 2, "status": "error", "max_displacement_m": float("nan")}]
    _, p = sw.write_summary(rows, tmp_path / "summary.csv", ["k"])
    t = pq.read_table(p).to_pylist()
    assert t[0]["k"] == 1 and t[1]["status"] == "error"


def _sweep_benchmark():
    import importlib.util
    import pathlib

    path = pathlib.Path(__file__).resolve().parents[2] / "benchmarks" / "sweep.py"
    spec_ = importlib.util.spec_from_file_location("bench_sweep", path)
    mod = importlib.util.module_from_spec(spec_)
    spec_.loader.exec_module(mod)
    return mod


def test_sweep_benchmark_out_is_a_folder_or_a_csv_file(tmp_path):
    bench = _sweep_benchmark()
    assert bench.csv_path(str(tmp_path)) == tmp_path / "sweep.csv"  # an existing folder (was IsADirectoryError)
    assert bench.csv_path(str(tmp_path / "new")) == tmp_path / "new" / "sweep.csv"
    assert bench.csv_path(str(tmp_path / "t.csv")) == tmp_path / "t.csv"
    (tmp_path / "file").write_text("x")
    with pytest.raises(SystemExit) as e:  # refused at once, before any measuring
        bench.main(["--out", str(tmp_path / "file" / "t.csv")])
    assert e.value.code == 2


def test_bundled_sweep_found_by_name_from_any_folder(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert run_sweep_main(["elastica_sweep.yaml", "--check"]) == 0
    assert "12 variants valid" in capsys.readouterr().out
    assert run_sweep_main(["elastica_sweep", "--check"]) == 0
    assert "12 variants valid" in capsys.readouterr().out
    assert run_sweep_main(["elastica_swep.yaml", "--check"]) == 2
    err = capsys.readouterr().err
    assert "no bundled sweep of that name; did you mean 'elastica_sweep.yaml'?" in err


def test_a_diverged_variant_reports_no_blown_up_numbers(client, tmp_path):
    # verlet at dt = 0.1 s (the stability estimate is about 4e-5 s) blows up in stage 1
    sweep = sw.make_sweep("elastica.yaml", name="div", axes={"stages.1.solver.options.dt": [0.1]},
                          fixed=["stages.1.solver={method: verlet}"])
    res = sw.run_sweep(sweep, output=tmp_path, client=client)
    (row,) = res.rows
    assert row["status"] == "failed" and row["converged"] is False and "diverged" in row["reason"]
    assert row["failed_stage"] == "01_buckle" and not row["metrics_stage"]
    for k in ("max_displacement_m", "max_utilisation", "reaction_x_N", "reaction_y_N", "reaction_z_N",
              "max_reaction_N"):
        assert math.isnan(row[k]), (k, row[k])  # the stored state is blown up (about 1e2 m, 2e8 N)
    assert row["iterations"] == 0 and row["total_mass_kg"] > 0  # counts and the model's mass stay
    (cells,) = sw.read_summary(tmp_path / "summary.csv")
    assert cells["failed_stage"] == "01_buckle" and cells["metrics_stage"] == ""
    assert cells["max_displacement_m"] in ("", "nan") and cells["max_reaction_N"] in ("", "nan")
