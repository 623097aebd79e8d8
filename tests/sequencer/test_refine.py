"""run-scenario --refine: the convergence study finds second-order convergence and an honest error estimate."""

from __future__ import annotations

from sequencer.cli import run_scenario_main
from sequencer.refine import refine, resolution_overrides
from sequencer.load import load_scenario


def test_refine_doubles_segments_and_sees_second_order():
    result = refine("elastica.yaml", tol=5e-3, max_levels=3)
    changes = [lv.change for lv in result.levels if lv.change is not None]
    assert len(changes) >= 2
    ratios = [a / b for a, b in zip(changes, changes[1:])]
    assert all(3.0 < r < 5.0 for r in ratios), ratios  # error falls ~4x when the segments double
    assert result.coarsest is not None and result.estimated_error < 5e-3
    assert [lv.nodes for lv in result.levels] == [17, 33, 65, 129][: len(result.levels)]


def test_resolution_overrides_cover_rods_and_grids():
    spec = load_scenario("gridshell.yaml", compile=False).spec
    assert resolution_overrides(spec, 4) == ["geometry.grids.0.segments_between=8"]
    spec = load_scenario("elastica.yaml", compile=False).spec
    assert resolution_overrides(spec, 2) == ["geometry.rods.0.segments=32"]


def test_refine_command(capsys):
    assert run_scenario_main(["elastica.yaml", "--refine", "--refine-tol", "2e-2", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "meets tol 0.02" in out and "--set geometry.rods.0.segments=" in out


def test_refine_names_the_metric_and_stage_that_drive_it(capsys):
    """elastica.yaml's default recommendation comes from the self-weight stage's tiny displacement: say so."""
    assert run_scenario_main(["elastica.yaml", "--refine", "--refine-tol", "2e-2", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "driven by max_displacement of stage 'self-weight'" in out, out
    assert "largest change in" in out and "the largest estimated error of all compared results" in out


def test_refine_metric_option_chooses_what_is_compared(capsys):
    result = refine("elastica.yaml", tol=1e-3, max_levels=3, metric="moment")
    assert {lv.metric for lv in result.levels if lv.change is not None} == {"max_bending_moment"}
    assert result.metric_name == "max_bending_moment" and result.coarsest is not None
    default = refine("elastica.yaml", tol=1e-3, max_levels=3)
    assert default.coarsest is None or default.coarsest.nodes > result.coarsest.nodes  # the moment settles sooner
    assert run_scenario_main(["elastica.yaml", "--refine", "--refine-metric", "moment", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "driven by max_bending_moment of stage" in out and "--refine-metric moment" in out
    assert "--set geometry.rods.0.segments=32" in out
