"""benchmarks/pavilion_resolution.py: its Richardson estimate, its errors and its reading of a run's key figures."""

from __future__ import annotations

import importlib.util
import math
import pathlib

import numpy as np
import pytest


def _bench():
    here = pathlib.Path(__file__).resolve()
    root = next(p for p in here.parents if (p / "pyproject.toml").is_file())  # wherever in tests/ this file sits
    path = root / "benchmarks" / "pavilion_resolution.py"
    spec = importlib.util.spec_from_file_location("bench_pavilion_resolution", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_richardson_recovers_the_limit_and_the_order():
    bench = _bench()
    f = [2.0 + 3.0 * h ** 2 - 0.5 * h ** 3 for h in (0.1, 0.05, 0.025)]  # second order, a third-order term
    p, limit = bench.richardson(*f)
    assert p == pytest.approx(2.0, abs=0.1)
    assert abs(limit - 2.0) < 0.05 * abs(f[2] - 2.0)  # far closer than the finest value
    first = [2.0 + 3.0 * h for h in (0.1, 0.05, 0.025)]
    assert bench.richardson(*first) == pytest.approx((1.0, 2.0))
    p, limit = bench.richardson(1.0, 1.1, 1.05)  # the differences change sign: no asymptotic range
    assert math.isnan(p) and math.isnan(limit)
    p, limit = bench.richardson(1.0, 1.01, 1.03)  # they grow: an order below zero, no estimate
    assert p == pytest.approx(-1.0) and math.isnan(limit)
    p, limit = bench.richardson(1.0, 1.01, 1.019)  # they barely shrink (p = 0.15): no estimate
    assert p < bench.MIN_ORDER and math.isnan(limit)


def test_errors_against_the_finest_run_and_the_estimate():
    bench = _bench()
    levels = [{"segments": n, "nodes": 400 * (n + 1), "walls": [1.0, 2.0, 4.0], "cpus": [1.0], "iterations": 1,
               "meta": {}, "figures": {k: 1.0 + 0.1 * k_i + 1.0 / n ** 2 for k_i, k in enumerate(bench.FIGURES)}}
              for n in (4, 8, 16)]
    rows = bench.add_errors(bench.level_rows(levels))
    assert len(rows) == 3 * len(bench.FIGURES)
    h = {(r["segments_per_part"], r["figure"]): r for r in rows}
    r = h[(4, "height")]
    assert r["wall_s"] == 2.0 and r["segments_per_strip"] == 20
    assert r["rel_err_finest"] == pytest.approx((1 / 16 - 1 / 256) / (1 + 1 / 256))
    assert r["order"] == pytest.approx(2.0) and r["richardson"] == pytest.approx(1.0)
    assert r["rel_err_richardson"] == pytest.approx(1 / 16)
    assert h[(16, "height")]["rel_err_finest"] == 0.0
    assert h[(16, "height")]["rel_err_richardson"] == pytest.approx(1 / 256)
    del levels[0]  # no level of a quarter of the finest's segments: no order, no estimate
    r = {(r["segments_per_part"], r["figure"]): r for r in bench.add_errors(bench.level_rows(levels))}[(8, "height")]
    assert math.isnan(r["order"]) and math.isnan(r["rel_err_richardson"])
    assert r["rel_err_finest"] == pytest.approx((1 / 64 - 1 / 256) / (1 + 1 / 256))


def test_key_figures_of_the_test_run(pavilion_fast):
    """The figures read from the pavilion at 20 segments per strip (4 per part) are the ones
    tests/scenarios/test_pavilion.py and the golden file check; read as if it had 12 per part, the run is refused
    (the check that a segments override reached every rod entry)."""
    bench = _bench()
    got = bench.key_figures(pavilion_fast, 4)
    assert got["nodes"] == 400 * 5
    assert bench.unknowns(400 * 13) == 19_920  # the bundled 60 per strip
    f = got["figures"]
    assert f["lamp_deflection"] == pytest.approx(0.12, abs=0.005)  # [m]
    assert f["height"] == pytest.approx(2.4938, abs=5e-4)  # [m] the self-weight stage's extent
    assert f["util_self_weight"] == pytest.approx(0.8212, abs=5e-4)
    assert f["buckling_service"] < f["buckling_self_weight"]  # the lamp on one crown lowers it
    assert 0.005 < f["damp_sag_mean"] < f["damp_sag_max"]
    assert np.isfinite(list(f.values())).all()
    with pytest.raises(SystemExit, match="did not reach every rod entry"):
        bench.key_figures(pavilion_fast, 12)
