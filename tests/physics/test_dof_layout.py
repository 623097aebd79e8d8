"""The coordinate layout (physics.DofLayout): positions, then one director row per frame edge."""

from __future__ import annotations

import numpy as np
import pytest

from physics import DofLayout, Material, ModelBuilder, NewtonSettings, Section, State, Supports, Loads
from physics.solvers.common import final_state, initial_position, prepare


def _strip_and_cable():
    b = ModelBuilder()
    mat = Material(E=1e9, density=500.0, nu=0.3)
    strip = b.add_rod([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], mat, Section.rectangle(0.05, 0.01), segments=4,
                      normal=[0, 0, 1])
    cable = b.add_rod([[0.0, 1.0, 0.0], [1.0, 1.0, 0.0]], mat, Section.circle(0.01), segments=3)
    return b.finalize(), b.rod_nodes(strip), b.rod_nodes(cable)


def test_the_layout_of_a_framed_model_is_positions_then_one_director_per_edge():
    model, _, _ = _strip_and_cable()
    layout = model.layout
    assert layout == DofLayout(model.node_count, model.edge_count) and layout.framed
    assert layout.rows == model.coordinate_count == model.node_count + 4
    X = initial_position(model, State.initial(model))
    p, d = layout.split(X)
    np.testing.assert_array_equal(p, model.node_position0)
    np.testing.assert_array_equal(d, model.edge_director0)
    np.testing.assert_array_equal(layout.join(p, d), X)
    p[0] += 1.0  # split copies
    assert X[0, 0] == model.node_position0[0, 0]
    state = final_state(model, X)
    np.testing.assert_array_equal(state.director, model.edge_director0)


def test_only_the_first_column_of_a_director_row_is_free():
    model, strip, _ = _strip_and_cable()
    supports = Supports.free(model).pin(strip[0])
    prob = prepare(model, supports, Loads.none(model), initial_position(model, None), NewtonSettings())
    layout = model.layout
    free = prob.free_flat.reshape(-1, 3)[layout.node_count:]
    np.testing.assert_array_equal(free, ~layout.director_fixed())
    np.testing.assert_array_equal(np.flatnonzero(prob.free_flat[3 * layout.node_count:]) + 3 * layout.node_count,
                                  layout.turn_dofs())


def test_a_layout_without_frames_has_no_directors_and_join_refuses_wrong_counts():
    layout = DofLayout(3)
    X = np.arange(9.0).reshape(3, 3)
    p, d = layout.split(X)
    assert d is None and not layout.framed
    np.testing.assert_array_equal(layout.join(p), X)
    with pytest.raises(ValueError, match="4 positions"):
        layout.join(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="needs the directors"):
        DofLayout(3, 2).join(X)
    with pytest.raises(ValueError, match="1 directors"):
        DofLayout(3, 2).join(X, np.zeros((1, 3)))
