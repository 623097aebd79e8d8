"""Branch switching: a step past a critical point starts on the branch, along the critical mode.

A steel strip on edge (50 x 4 mm, E I2 / E I1 = 156) on fork supports, pushed
to chord 0.7 L in four increments with a hint along its stiff axis (z), must
buckle about its weak axis (sideways, y). Before branch switching Newton
first bent it about the stiff axis (the predictor's steps follow the hint: a
state of about 150 times the energy of the weak-axis elastica) and then
undid that over 698 iterations. Now an increment whose first try fails is
tried again from the spread start stepped along the first buckling mode of
its stress state (sign: the way the structure already leans from its shape as
built, else the mode's largest component positive), and the whole stage takes
42: the first try fails after 5 iterations, once its exact Hessian needs a shift of a
tenth of its diagonal twice without halving the residual (it was creeping towards the
stiff-axis state, an unstable equilibrium: 15 iterations before, 52 in all). Switching before the first try takes 31
but costs the planar elastica (30 -> 52) and the pavilion's bend stage
(56 -> 120 iterations, 45 s of eigen-solves) where the first try succeeds.
"""

from __future__ import annotations

import numpy as np
import pytest

from reference.closed_form import pinned_elastica
from cases import run_text, strip_scenario


def test_the_strip_on_edge_with_forks_finds_its_weak_axis_elastica_in_at_most_45_iterations(tmp_path):
    res = run_text(tmp_path, strip_scenario(", twist: fixed"))
    (r,) = res.stages
    assert res.ok and r.stability == "stable"
    assert r.iterations <= 45  # 42 measured (52 before the saddle test); 698 without branch switching
    mid = r.final_positions[20]
    # the weak-axis elastica: sideways (y), none of the hint's stiff-axis bow (z) left
    assert mid[1] == pytest.approx(pinned_elastica(0.7).rise, abs=2e-4)  # 5.8e-5 L at 40 segments
    assert abs(mid[2]) < 1e-9


@pytest.mark.parametrize("side", [1, -1])
def test_the_branch_follows_a_hint_along_the_critical_mode(tmp_path, side):
    text = strip_scenario(", twist: fixed").replace("direction: [0, 0, 1]", f"direction: [0, {side}, 0]")
    res = run_text(tmp_path, text, f"side{side}")
    (r,) = res.stages
    assert res.ok and r.iterations <= 55
    assert np.sign(r.final_positions[20, 1]) == side
    assert abs(r.final_positions[20, 1]) == pytest.approx(pinned_elastica(0.7).rise, abs=2e-4)

