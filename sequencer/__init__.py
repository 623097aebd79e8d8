"""Staged form-finding: scenario file -> validated scenario -> model + stage plans -> solver -> HDF5 store.
Imports physics, numpy, scipy, pydantic, yaml and h5py (store.py only); never review or sweeps.

Public API::

    from sequencer import load_scenario, run, ScenarioError, ACTIONS
    from sequencer import allow_files, may_read  # files a scenario (or a sweep) may read besides its folder

``load_scenario(path, overrides=["a.b=1"])`` (:mod:`sequencer.load`) validates a scenario file (file,
line and field in every error) and dry-runs its stages; ``run(loaded, out)``
solves it stage by stage and writes ``out`` (HDF5, see ``sequencer.store``).
Command: ``run-scenario`` (``sequencer.cli``); stored runs are reviewed by :mod:`review`.

The exports are imported on first use (PEP 562), so a command's ``--help``
does not load numpy, scipy and the solvers.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

_EXPORTS = {
    "ACTIONS": ".actions",
    "ScenarioError": ".errors",
    "Event": ".runner",
    "RunResult": ".runner",
    "StageResult": ".runner",
    "run": ".runner",
    "LoadedScenario": ".schema",
    "Scenario": ".schema",
    "resolve_path": ".schema",
    "load_scenario": ".load",
    "allow_files": ".build",
    "may_read": ".build",
    "ALLOW_FILES_ENV": ".build",
}

__all__ = ["ACTIONS", "ScenarioError", "Event", "RunResult", "StageResult", "run", "LoadedScenario", "Scenario",
           "load_scenario", "resolve_path", "allow_files", "may_read", "ALLOW_FILES_ENV"]

if TYPE_CHECKING:  # pragma: no cover
    from .actions import ACTIONS
    from .build import ALLOW_FILES_ENV, allow_files, may_read
    from .errors import ScenarioError
    from .load import load_scenario
    from .runner import Event, RunResult, StageResult, run
    from .schema import LoadedScenario, Scenario, resolve_path


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
