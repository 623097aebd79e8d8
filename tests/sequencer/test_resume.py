"""Ctrl-C after a stage, then ``--resume`` without ``-o``: the run continues the default output
(results/<file stem>.h5) and ends bit-identical to an uninterrupted run."""

from __future__ import annotations

import pathlib
import shlex

import h5py
import numpy as np

import scenarios
from sequencer import runner
from sequencer.cli import run_scenario_main

SET = ["--set", "recording.record_every=3"]


def _datasets(path) -> dict[str, np.ndarray]:
    out = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: out.__setitem__(name, obj[()]) if isinstance(obj, h5py.Dataset) else None)
    return out


def test_resume_without_o_continues_the_default_output_bit_identically(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    src = (pathlib.Path(scenarios.__file__).parent / "elastica_drop.yaml").read_text()
    (tmp_path / "X.yaml").write_text(src)
    assert run_scenario_main(["X.yaml", "-o", "full.h5", "--quiet", *SET]) == 0

    solved = []
    real_stage = runner.run_stage

    def interrupted_after_stage_1(loaded, index, ctx, progress=None):
        if index == 2:
            raise KeyboardInterrupt
        solved.append(index)
        return real_stage(loaded, index, ctx, progress)

    monkeypatch.setattr(runner, "run_stage", interrupted_after_stage_1)
    capsys.readouterr()
    assert run_scenario_main(["X.yaml", "--quiet", *SET]) == 130
    err = capsys.readouterr().err
    command = "run-scenario X.yaml --resume -o results/X.h5 " + " ".join(shlex.quote(a) for a in SET)
    assert command in err, err  # the whole command, the --set included
    with h5py.File("results/X.h5", "r") as f:
        assert list(f["stages"]) == ["00_pin-ends", "01_chord-70"] and not f.attrs["complete"]

    solved.clear()
    monkeypatch.setattr(runner, "run_stage", lambda loaded, index, ctx, progress=None: (
        solved.append(index), real_stage(loaded, index, ctx, progress))[1])
    assert run_scenario_main(shlex.split(command)[1:]) == 0
    assert solved == [2, 3, 4]  # the finished stages were not solved again
    assert run_scenario_main(["X.yaml", "--resume", *SET]) == 0  # and without -o: nothing left to do
    assert "resuming results/X.h5: 5 stage(s) already done" in capsys.readouterr().out
    assert solved == [2, 3, 4]

    full, resumed = _datasets("full.h5"), _datasets("results/X.h5")
    assert sorted(full) == sorted(resumed)
    for name, a in full.items():
        b = resumed[name]
        assert a.dtype == b.dtype and a.shape == b.shape, name
        if a.dtype.kind == "O":  # strings
            assert a.tolist() == b.tolist(), name
        else:
            assert a.tobytes() == b.tobytes(), name  # bit for bit


def test_resume_without_o_after_an_interrupted_resume_continues_again(tmp_path, monkeypatch, capsys):
    """Interrupted again while resuming: the stages kept are still in the file and the message says how
    to go on (not 'unchanged')."""
    monkeypatch.chdir(tmp_path)
    src = (pathlib.Path(scenarios.__file__).parent / "elastica_drop.yaml").read_text()
    (tmp_path / "X.yaml").write_text(src)
    real_stage = runner.run_stage

    def stop_at(k):
        def f(loaded, index, ctx, progress=None):
            if index == k:
                raise KeyboardInterrupt
            return real_stage(loaded, index, ctx, progress)
        return f

    monkeypatch.setattr(runner, "run_stage", stop_at(2))
    assert run_scenario_main(["X.yaml", "--quiet"]) == 130
    monkeypatch.setattr(runner, "run_stage", stop_at(2))  # interrupted before any new stage finished
    capsys.readouterr()
    assert run_scenario_main(["X.yaml", "--resume", "--quiet"]) == 130
    err = capsys.readouterr().err
    assert "run-scenario X.yaml --resume -o results/X.h5" in err and "unchanged" not in err, err
    monkeypatch.setattr(runner, "run_stage", real_stage)
    assert run_scenario_main(["X.yaml", "--resume", "--quiet"]) == 0
    with h5py.File("results/X.h5", "r") as f:
        assert len(f["stages"]) == 5 and f.attrs["complete"]
