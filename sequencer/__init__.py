"""Staged form-finding: YAML scenarios, stage actions, a stage runner and HDF5 stage histories.

Public API::

    from sequencer import load_scenario, run, ScenarioError, ACTIONS

``load_scenario(path, overrides=["a.b=1"])`` validates a scenario file (file,
line and field in every error) and dry-runs its stages; ``run(loaded, out)``
solves it stage by stage and writes ``out`` (HDF5, see ``sequencer.store``).
Commands: ``run-scenario`` and ``scenario-history`` (``sequencer.cli``).
"""

from .actions import ACTIONS
from .errors import ScenarioError
from .runner import Event, RunResult, StageResult, run
from .schema import LoadedScenario, Scenario, load_scenario

__all__ = ["ACTIONS", "ScenarioError", "Event", "RunResult", "StageResult", "run", "LoadedScenario", "Scenario",
           "load_scenario"]
