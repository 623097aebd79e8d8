"""Fixtures shared between test files: the pavilion's fast version, run once per test session."""

from __future__ import annotations

import pathlib

import pytest

from sequencer.cli import run_scenario_main

# the pavilion as built at the test run's resolution: 4 instead of the bundled 12 segments per strip
# segment (20 instead of 60 per strip); each of scenarios/pavilion.yaml's 10 rod entries is one segment
PAVILION_FAST = [f"geometry.rods.{k}.segments=4" for k in range(10)]


def run_pavilion_fast(out: pathlib.Path, scenario: str | pathlib.Path = "pavilion.yaml",
                      overrides: list[str] = PAVILION_FAST) -> pathlib.Path:
    """Run the pavilion (or a variant of its file) at the test resolution into ``out``."""
    args = [str(scenario), "-o", str(out), "--quiet"]
    for s in overrides:
        args += ["--set", s]
    assert run_scenario_main(args) == 0, f"{scenario} did not pass"
    return out


@pytest.fixture(scope="session")
def pavilion_fast(tmp_path_factory) -> pathlib.Path:
    """The bundled pavilion.yaml at the test resolution (about 20 s), shared by the golden comparison and
    tests/scenarios/test_pavilion.py; the HDF5 file is read-only to its users."""
    return run_pavilion_fast(tmp_path_factory.mktemp("pavilion_fast") / "pavilion.h5")
