"""Solver settings have one source: physics' settings classes. The scenario schema is generated from
them, and every stage stores the settings its solve used (defaults included)."""

from __future__ import annotations

import typing

import pytest

from physics import SOLVERS, settings_for
from physics.solvers.common import option_fields, resolved_options
from sequencer import load_scenario, run, store
from sequencer.errors import ScenarioError
from sequencer.schema import SolverOptions


def test_every_physics_option_is_a_schema_field_with_its_choices():
    for method, (_, cls) in SOLVERS.items():
        for name, (tp, default, bounds) in option_fields(cls).items():
            assert name in SolverOptions.model_fields, (method, name)
            if typing.get_origin(tp) is typing.Literal:
                for choice in typing.get_args(tp):  # every value physics takes is accepted
                    assert getattr(SolverOptions.model_validate({name: choice}), name) == choice
                with pytest.raises(ValueError):
                    SolverOptions.model_validate({name: "no-such-choice"})
            for key, limit in bounds.items():  # just beyond a bound physics declares: refused
                step = 1 if tp is int else 1e-6 * max(abs(limit), 1.0)
                beyond = limit - step if key in ("ge", "gt") else limit + step
                with pytest.raises(ValueError):
                    SolverOptions.model_validate({name: beyond})
                inside = limit if key in ("ge", "le") else limit + step if key == "gt" else limit - step
                assert getattr(SolverOptions.model_validate({name: inside}), name) == inside  # at the edge: accepted
    physics_names = {n for _, cls in SOLVERS.values() for n in option_fields(cls)}
    assert set(SolverOptions.model_fields) == physics_names


def test_pardiso_is_accepted_and_an_unknown_option_names_the_closest(capsys):
    loaded = load_scenario("elastica.yaml", ["solver.options={linear_solver: pardiso}"])
    assert loaded.compiled.stages[0].settings["linear_solver"] == "pardiso"
    with pytest.raises(ScenarioError) as e:
        load_scenario("elastica.yaml", ["solver.options={linear_solvr: pardiso}"])
    msg = str(e.value)
    assert "unknown option 'linear_solvr'" in msg and "did you mean 'linear_solver'" in msg, msg


def test_every_stage_stores_its_resolved_settings(tmp_path):
    loaded = load_scenario("elastica.yaml", ["stages.1.solver={options: {max_cutbacks: 5}}"])
    out = tmp_path / "e.h5"
    assert run(loaded, out).ok
    _, infos = store.read_run(out)
    assert len(infos) == len(loaded.spec.stages)
    for info in infos:
        plan = loaded.compiled.stages[info.attrs["index"]]
        stored = store.read_stage_settings(out, info.key)
        assert stored == {**resolved_options(settings_for(plan.method, **plan.settings)),
                          "record_every": plan.record_every}
        assert stored["tol"] == loaded.spec.solver.tol  # what golden.stage_scales needs
        assert stored["max_escapes"] == 3  # a default the scenario never names is stored too
    assert store.read_stage_settings(out, infos[1].key)["max_cutbacks"] == 5
    assert store.read_stage_settings(out, infos[0].key)["max_cutbacks"] == 12


def test_a_file_without_stored_settings_reads_none(tmp_path):
    import h5py

    out = tmp_path / "e.h5"
    assert run(load_scenario("elastica.yaml"), out).ok
    with h5py.File(out, "r+") as f:
        del f["stages/00_pin-ends"].attrs["settings"]
    assert store.read_stage_settings(out, "00_pin-ends") is None
