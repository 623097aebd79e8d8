"""Joints between rods (physics.joints): what a pinned and a rigid join add to a model, and their record."""

from __future__ import annotations

import numpy as np
import pytest

from physics import Material, ModelBuilder, Section
from physics.joints import RIGID_BARS_PER_JOIN, Joint, JointError, join

STEEL = Material(E=2.1e11, G=8.1e10, density=7850.0)
STRIP = Section.rectangle(0.05, 0.004)


def _two_rods(second_end, framed: bool):
    """Rod A from the origin to (1, 0, 0), rod B from (1, 0, 0) to ``second_end``, 4 segments each: (model,
    A's end node, B's start node)."""
    b = ModelBuilder()
    normal = [0.0, 0.0, 1.0] if framed else None
    b.add_rod([[0, 0, 0], [1, 0, 0]], STEEL, STRIP, segments=4, rest="straight", name="A", normal=normal)
    b.add_rod([[1, 0, 0], second_end], STEEL, STRIP, segments=4, rest="straight", name="B", normal=normal)
    m = b.finalize()
    return m, int(m.rod_node_list[0][-1]), int(m.rod_node_list[1][0])


@pytest.mark.parametrize("framed", [False, True])
def test_a_pinned_join_is_one_link_and_nothing_else(framed):
    m, a, b = _two_rods([2, 0, 0], framed)
    m2, joint = join(m, m.node_position0, m.edge_director0, [a], [b], "pinned")
    assert isinstance(joint, Joint) and joint.kind == "pinned"
    assert joint.links.size == 1 and joint.bars.size == 0 and joint.frame_joints.size == 0
    assert m2.link_count == m.link_count + 1 and m2.bar_count == m.bar_count
    assert sorted(m2.link_nodes[joint.links[0]].tolist()) == sorted([a, b])


def test_a_rigid_join_of_framed_strips_is_a_frame_joint_without_bracing():
    m, a, b = _two_rods([2, 0, 0], True)
    m2, joint = join(m, m.node_position0, m.edge_director0, [a], [b], "rigid")
    assert joint.links.size == 1 and joint.frame_joints.size == 1 and joint.bars.size == 0
    assert m2.joint_count == m.joint_count + 1
    # the joint's four nodes: the segment into it, the two joined nodes, the segment out of it
    far_a, ja, jb, far_b = m2.joint_nodes[joint.frame_joints[0]]
    assert (ja, jb) == (a, b) and far_a in m.rod_node_list[0] and far_b in m.rod_node_list[1]


def test_a_rigid_join_of_plain_rods_is_braced_between_the_neighbours():
    m, a, b = _two_rods([1, 1, 0], False)  # B turns 90 degrees at the joint
    m2, joint = join(m, m.node_position0, None, [a], [b], "rigid")
    assert joint.frame_joints.size == 0 and 0 < joint.bars.size <= RIGID_BARS_PER_JOIN
    ends = m2.bar_nodes[joint.bars]
    # every bar runs from A's side of the joint to B's, none between the two coincident joined nodes
    assert np.all(np.isin(ends[:, 0], m.rod_node_list[0])) and np.all(np.isin(ends[:, 1], m.rod_node_list[1]))
    assert np.all(np.linalg.norm(np.diff(m2.node_position0[ends], axis=1)[:, 0], axis=1) > 1e-9)


def test_a_frame_joint_folded_back_is_refused_naming_the_type():
    m, a, b = _two_rods([0.05, 0.01, 0], True)  # B runs almost straight back along A
    with pytest.raises(JointError) as e:
        join(m, m.node_position0, m.edge_director0, [a], [b], "rigid")
    assert e.value.field == "type" and "155 degrees" in str(e.value)
