"""Wind on strip faces (physics.wind, the ``wind`` action): a flat cantilever strip under uniform pressure
against beam theory, the cosine of an oblique wind, EN 1991-1-4's peak velocity pressure, bad input."""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest

from physics.wind import peak_velocity_pressure
from sequencer import load_scenario, run
from sequencer.errors import ScenarioError

E, B, T, L = 1.0e10, 0.05, 0.004, 1.0
EI = E * B * T**3 / 12

HEAD = f"""
name: wind-strip
materials:
  ply: {{E: {E}, G: 6.0e8, density: 0}}
sections:
  strip: {{type: rectangle, b: {B}, t: {T}}}
geometry:
  rods:
    - {{name: strip, material: ply, section: strip, line: {{start: [0, 0, 0], end: [{L}, 0, 0]}}, segments: 100,
       normal: [0, 0, 1], rest: straight}}
solver: {{method: newton, tol: 1.0e-11}}
recording: {{record_every: 0}}
"""


def go(tmp_path, body: str, head: str = HEAD):
    p = tmp_path / "s.yaml"
    p.write_text(head + textwrap.dedent(body))
    result = run(load_scenario(p), out=tmp_path / "s.h5")
    assert result.ok, result.message
    return result


def _stages(wind: str) -> str:
    return f"""
    stages:
      - name: clamp
        actions:
          - {{action: clamp, nodes: strip.start}}
      - name: wind
        duration: short
        actions:
          - {wind}
    """


def test_flat_cantilever_under_pressure_deflects_as_beam_theory(tmp_path):
    p = 0.4  # [Pa]: q = p b, tip deflection q L^4 / (8 EI) = 1e-3 L (small: linear theory holds)
    r = go(tmp_path, _stages(f"{{action: wind, direction: [0, 0, -1], pressure: {p}, name: gust}}"))
    tip = r.stages[1].final_positions[-1, 2]
    want = -p * B * L**4 / (8 * EI)
    assert tip == pytest.approx(want, rel=1e-2)
    # the load is p b per metre along the wind: the root carries p b L
    assert r.stages[1].reactions[:, 2].sum() == pytest.approx(p * B * L, rel=1e-9)


def test_oblique_wind_is_scaled_by_the_cosine_and_pushes_along_the_wind(tmp_path):
    p = 0.4
    c = math.cos(math.radians(60))
    w = [math.sin(math.radians(60)), 0.0, -c]  # 60 degrees off the face normal
    r = go(tmp_path, _stages(f"{{action: wind, direction: {w}, pressure: {p}, coefficient: 1.5}}"))
    tip = r.stages[1].final_positions[-1, 2]
    assert tip == pytest.approx(-1.5 * c * p * B * L**4 / (8 * EI), rel=1e-2)
    # from the other side of the face the force still points along the wind
    r2 = go(tmp_path, _stages(f"{{action: wind, direction: [0, 0, 1], pressure: {p}}}"))
    assert r2.stages[1].final_positions[-1, 2] == pytest.approx(p * B * L**4 / (8 * EI), rel=1e-2)


def test_wind_is_removed_by_name_and_held_while_the_strip_deforms(tmp_path):
    body = _stages("{action: wind, direction: [0, 0, -1], pressure: 40, name: gust}") + """
      - name: calm
        actions:
          - {action: remove, name: gust}
    """
    r = go(tmp_path, body)
    loads = r.stages[1].loads.force
    # dead: the force is the one of the flat strip (vertical, p b L in all), although the tip turned
    assert np.abs(loads[:, :2]).max() == 0.0 and loads[:, 2].sum() == pytest.approx(-40 * B * L, rel=1e-12)
    assert abs(r.stages[1].final_positions[-1, 2]) > 0.05
    assert np.abs(r.stages[2].final_positions[:, 2]).max() < 1e-9


def test_peak_velocity_pressure_en_1991_1_4():
    # EN 1991-1-4 figure 4.2: the exposure factor c_e(z) = q_p / (rho v_b^2 / 2) of terrain II at 10 m is 2.35
    v_b = 25.0
    q = peak_velocity_pressure(v_b, "II", 10.0)
    assert q / (0.5 * 1.25 * v_b**2) == pytest.approx(2.35, abs=0.01)
    # rougher terrain, less pressure; below z_min the pressure of z_min
    assert peak_velocity_pressure(v_b, "IV", 10.0) < peak_velocity_pressure(v_b, "0", 10.0)
    assert peak_velocity_pressure(v_b, "III", 1.0) == peak_velocity_pressure(v_b, "III", 5.0)


def test_wind_from_wind_speed_terrain_and_height(tmp_path):
    q = peak_velocity_pressure(0.9, "II", 3.0)  # a light air: small deflection
    r = go(tmp_path, _stages("{action: wind, direction: [0, 0, -1], wind_speed: 0.9, terrain: II, height: 3.0}"))
    assert r.stages[1].reactions[:, 2].sum() == pytest.approx(q * B * L, rel=1e-9)


@pytest.mark.parametrize("wind, words", [
    ("{action: wind, direction: [0, 0, -1]}", "give 'pressure'"),
    ("{action: wind, direction: [0, 0, -1], pressure: 10, wind_speed: 20}", "not both"),
    ("{action: wind, direction: [0, 0, -1], wind_speed: 20, terrain: V, height: 3}", "terrain"),
    ("{action: wind, direction: [0, 0, -1], pressure: 1.0e9}", "plausible range"),
])
def test_bad_wind_is_refused_naming_the_field(tmp_path, wind, words):
    p = tmp_path / "s.yaml"
    p.write_text(HEAD + textwrap.dedent(_stages(wind)))
    with pytest.raises(ScenarioError) as e:
        load_scenario(p)
    text = str(e.value)
    assert words in text and "s.yaml" in text and "stages.1.actions.0" in text


def test_wind_needs_strip_faces(tmp_path):
    head = HEAD.replace("normal: [0, 0, 1], ", "").replace("type: rectangle, b: 0.05, t: 0.004", "type: circle, d: 0.01")
    p = tmp_path / "s.yaml"
    p.write_text(head + textwrap.dedent(_stages("{action: wind, direction: [0, 0, -1], pressure: 10}")))
    with pytest.raises(ScenarioError) as e:
        load_scenario(p)
    assert "material frame" in str(e.value) and "stages.1.actions.0.nodes" in str(e.value)
