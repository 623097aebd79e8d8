"""Bad scenario input is refused before solving, naming file, line and field (sequencer.schema/build)."""

from __future__ import annotations

import textwrap

import pytest

from sequencer import ScenarioError, load_scenario

BASE = """\
name: t
materials:
  ply: {E: 5.0e9, density: 600}
sections:
  strip: {type: rectangle, b: 0.05, t: 0.004}
geometry:
  rods:
    - name: strip
      material: ply
      section: strip
      line: {start: [0, 0, 0], end: [2, 0, 0]}
      segments: 4
      rest: straight
stages:
  - name: pin
    actions:
      - action: pin
        nodes: [strip.start, strip.end]
"""


def load(text: str, tmp_path, overrides=None, name="s.yaml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return load_scenario(p, overrides)


def refused(text, tmp_path, overrides=None):
    with pytest.raises(ScenarioError) as e:
        load(text, tmp_path, overrides)
    issue = e.value.issues[0]
    return issue, str(e.value)


def test_base_is_valid(tmp_path):
    loaded = load(BASE, tmp_path)
    assert loaded.compiled.model.node_count == 5
    assert len(loaded.sha256) == 64


def test_malformed_yaml_names_line(tmp_path):
    issue, msg = refused(BASE.replace("  ply: {E: 5.0e9, density: 600}", "  ply: {E: 5.0e9, density: 600"), tmp_path)
    assert "malformed YAML" in msg and issue.line is not None and issue.line >= 3
    assert "s.yaml:" in msg


def test_unknown_key_suggests_closest(tmp_path):
    issue, msg = refused(BASE.replace("      segments: 4", "      segmnts: 4"), tmp_path)
    assert issue.line == 12
    assert issue.field == "geometry.rods.0.segmnts"
    assert "did you mean 'segments'" in msg


def test_wrong_type(tmp_path):
    issue, msg = refused(BASE.replace("segments: 4", "segments: many"), tmp_path)
    assert issue.field == "geometry.rods.0.segments" and issue.line == 12


@pytest.mark.parametrize("old,new,field", [
    ("E: 5.0e9", "E: -1", "materials.ply.E"),
    ("E: 5.0e9", "E: 0", "materials.ply.E"),
    ("b: 0.05", "b: 0", "sections.strip.b"),
    ("segments: 4", "segments: 0", "geometry.rods.0.segments"),
])
def test_non_positive_numbers(tmp_path, old, new, field):
    issue, msg = refused(BASE.replace(old, new), tmp_path)
    assert issue.field == field and "greater than" in msg


def test_nan_and_inf_coordinates(tmp_path):
    for bad in (".nan", ".inf"):
        issue, msg = refused(BASE.replace("end: [2, 0, 0]", f"end: [2, {bad}, 0]"), tmp_path)
        assert issue.field == "geometry.rods.0.line.end.1" and issue.line == 11
        assert "finite" in msg


def test_zero_length_segment(tmp_path):
    text = BASE.replace("      line: {start: [0, 0, 0], end: [2, 0, 0]}\n      segments: 4\n",
                        "      points: [[0, 0, 0], [1, 0, 0], [1, 0, 0], [2, 0, 0]]\n")
    issue, msg = refused(text, tmp_path)
    assert issue.field == "geometry.rods.0.points.2" and "zero-length segment" in msg and issue.line == 11


def test_zero_length_line(tmp_path):
    issue, msg = refused(BASE.replace("end: [2, 0, 0]", "end: [0, 0, 0]"), tmp_path)
    assert issue.field.startswith("geometry.rods.0") and "zero length" in msg


def test_selector_matching_nothing(tmp_path):
    issue, msg = refused(BASE.replace("nodes: [strip.start, strip.end]",
                                      "nodes: {box: [[5, 5, 5], [6, 6, 6]]}"), tmp_path)
    assert issue.field == "stages.0.actions.0.nodes" and issue.line == 18 and "matches no node" in msg


def test_unknown_rod_name_suggested(tmp_path):
    issue, msg = refused(BASE.replace("nodes: [strip.start, strip.end]", "nodes: [strp.start, strip.end]"), tmp_path)
    assert issue.field == "stages.0.actions.0.nodes" and "did you mean 'strip'" in msg


def test_near_selector_tolerance(tmp_path):
    issue, msg = refused(BASE.replace("nodes: [strip.start, strip.end]",
                                      "nodes: {near: [0.1, 0, 0], tol: 0.01}"), tmp_path)
    assert "no node within tol=0.01" in msg


def test_duplicate_names(tmp_path):
    two_rods = BASE.replace("stages:", """\
    - name: strip
      material: ply
      section: strip
      line: {start: [0, 1, 0], end: [2, 1, 0]}
stages:""")
    issue, msg = refused(two_rods, tmp_path)
    assert "duplicate rod name 'strip'" in msg and issue.field == "geometry.rods.1.name"
    issue, msg = refused(BASE + "  - name: pin\n", tmp_path)
    assert "duplicate stage name" in msg and issue.field == "stages.1.name" and issue.line == 19
    issue, msg = refused(BASE.replace("  strip: {type: rectangle", "  ply2: {type: circle, d: 1}\n  ply2: {type: rectangle"),
                         tmp_path)
    assert "duplicate key 'ply2'" in msg and issue.line == 6


def test_move_of_unpinned_node(tmp_path):
    text = BASE + "      - {action: move, nodes: strip.2, by: [0, 0, 0.1]}\n"
    issue, msg = refused(text, tmp_path)
    assert issue.field == "stages.0.actions.1.nodes" and issue.line == 19 and "not pinned" in msg
    roller = BASE.replace("nodes: [strip.start, strip.end]", "nodes: [strip.start]\n      - {action: pin, nodes: strip.end, axes: z}")
    issue, msg = refused(roller + "      - {action: move, nodes: strip.end, by: [-0.1, 0, 0]}\n", tmp_path)
    assert "not pinned along x" in msg


def test_mechanism_refused(tmp_path):
    issue, msg = refused(BASE.replace("nodes: [strip.start, strip.end]", "nodes: strip.start\n        axes: x"),
                         tmp_path)
    assert issue.field == "stages.0" and "mechanism" in msg and "along y" in msg
    free = BASE.replace("    actions:\n      - action: pin\n        nodes: [strip.start, strip.end]\n", "")
    issue, msg = refused(free, tmp_path)
    assert "would fly away" in msg


def test_release_all_supports_is_a_mechanism(tmp_path):
    text = BASE + "  - name: drop\n    actions:\n      - {action: release, nodes: all}\n"
    issue, msg = refused(text, tmp_path)
    assert issue.field == "stages.1" and "mechanism" in msg


def test_unknown_action_lists_valid_and_closest(tmp_path):
    issue, msg = refused(BASE.replace("- action: pin", "- action: pinn"), tmp_path)
    assert issue.field == "stages.0.actions.0.action" and issue.line == 17
    assert "did you mean 'pin'" in msg and "self_weight" in msg and "imperfection" in msg


def test_unknown_section_type_and_material_reference(tmp_path):
    issue, msg = refused(BASE.replace("type: rectangle", "type: rectangel"), tmp_path)
    assert "did you mean 'rectangle'" in msg and issue.field == "sections.strip.type"
    issue, msg = refused(BASE.replace("material: ply", "material: plyy"), tmp_path)
    assert issue.field == "geometry.rods.0.material" and "did you mean 'ply'" in msg


def test_unknown_solver_option(tmp_path):
    issue, msg = refused(BASE.replace("stages:", "solver:\n  method: newton\n  options: {max_cutback: 3}\nstages:"),
                         tmp_path)
    assert issue.field == "solver.options.max_cutback" and "did you mean 'max_cutbacks'" in msg


def test_set_override_validated_and_named(tmp_path):
    loaded = load(BASE, tmp_path, ["geometry.rods.0.segments=8"])
    assert loaded.compiled.model.node_count == 9
    assert "segments: 8" in loaded.text
    assert loaded.sha256 != load(BASE, tmp_path).sha256
    with pytest.raises(ScenarioError) as e:
        load(BASE, tmp_path, ["geometry.rods.0.segments=-3"])
    assert e.value.issues[0].source == "--set geometry.rods.0.segments=-3"
    assert e.value.issues[0].field == "geometry.rods.0.segments"
    with pytest.raises(ScenarioError) as e:
        load(BASE, tmp_path, ["geometry.rods.5.segments=3"])
    assert "no item 5" in str(e.value)


def test_imported_polyline_csv_and_json(tmp_path):
    (tmp_path / "pts.csv").write_text("x,y,z\n0,0,0\n1,0,0.2\n2,0,0\n")
    (tmp_path / "pts.json").write_text("[[0, 1, 0], [1, 1, 0.2], [2, 1, 0]]")
    text = BASE.replace("      line: {start: [0, 0, 0], end: [2, 0, 0]}\n      segments: 4\n",
                        "      file: {path: pts.csv}\n")
    text = text.replace("stages:", "    - {name: b, material: ply, section: strip, file: {path: pts.json}, segments: 4}\n"
                                   "stages:")
    text = text.replace("nodes: [strip.start, strip.end]", "nodes: [strip.start, strip.end, b.start, b.end]")
    loaded = load(text, tmp_path)
    m = loaded.compiled.model
    assert len(m.rod_node_list[0]) == 3 and len(m.rod_node_list[1]) == 5
    assert m.node_position0[m.rod_node_list[0][1]].tolist() == [1.0, 0.0, 0.2]
    issue, msg = refused(text.replace("pts.json", "missing.json"), tmp_path)
    assert issue.field == "geometry.rods.1.file.path" and "no such file" in msg


def test_patterns_arc_array_polar_grid(tmp_path):
    text = BASE.replace("stages:", """\
    - {name: arc, material: ply, section: strip, arc: {centre: [0, 0, 0], radius: 1, start_angle: 0, end_angle: 180}, segments: 6, array: {count: 2, step: [0, 3, 0]}}
    - {name: arc3, material: ply, section: strip, arc: {through: [[0, 5, 0], [1, 5, 1], [2, 5, 0]]}, segments: 4}
    - {name: spoke, material: ply, section: strip, line: {start: [4, 0, 0], end: [5, 0, 0]}, segments: 2, polar: {count: 4, centre: [4, 0, 0]}}
  grids:
    - {name: g, material: ply, section: strip, origin: [10, 0, 0], u: [2, 0, 0], v: [0, 2, 0], rods_u: 3, rods_v: 2, segments_between: 2}
stages:""")
    text = text.replace("nodes: [strip.start, strip.end]", "nodes: all")
    m = load(text, tmp_path).compiled.model
    names = m.rod_names
    assert {"arc_0", "arc_1", "arc3", "spoke_0", "spoke_3", "g_u0", "g_u2", "g_v1"} <= set(names)
    import numpy as np
    arc = m.node_position0[m.rod_node_list[names.index("arc_1")]]
    assert np.allclose(np.linalg.norm(arc - [0, 3, 0], axis=1), 1.0)
    arc3 = m.node_position0[m.rod_node_list[names.index("arc3")]]
    assert np.allclose(arc3[[0, 2, 4]], [[0, 5, 0], [1, 5, 1], [2, 5, 0]])
    s3 = m.node_position0[m.rod_node_list[names.index("spoke_1")]]
    assert np.allclose(s3[-1], [4, 1, 0])
    # crossings are shared nodes: 3 x 2 crossings; u-rods have 3 nodes (1 crossing gap x 2), v-rods 5
    u0, v0 = m.rod_node_list[names.index("g_u0")], m.rod_node_list[names.index("g_v0")]
    assert u0[0] == v0[0] and len(u0) == 3 and len(v0) == 5
    assert len(np.intersect1d(m.rod_node_list[names.index("g_u1")], v0)) == 1


def test_polar_start_turns_the_first_copy_and_merge_keys_are_overridden(tmp_path):
    """A second family of strips between the first (polar ``start``), written with a YAML merge key whose
    own keys override the merged ones; a key given twice by the mapping itself is still refused."""
    import numpy as np

    text = BASE.replace("stages:", """\
    - &spoke {name: a, material: ply, section: strip, line: {start: [1, 0, 0], end: [2, 0, 0]}, segments: 2,
              polar: {count: 4}}
    - {<<: *spoke, name: b, polar: {count: 4, start: 45}}
stages:""").replace("nodes: [strip.start, strip.end]", "nodes: all")
    m = load(text, tmp_path).compiled.model
    ends = {n: m.node_position0[m.rod_node_list[m.rod_names.index(n)][-1]] for n in ("a_0", "a_1", "b_0", "b_3")}
    assert np.allclose(ends["a_0"], [2, 0, 0]) and np.allclose(ends["a_1"], [0, 2, 0])
    assert np.allclose(ends["b_0"], [2 ** 0.5, 2 ** 0.5, 0]) and np.allclose(ends["b_3"], [2 ** 0.5, -(2 ** 0.5), 0])
    assert len(m.rod_node_list[m.rod_names.index("b_2")]) == 3  # segments: 2, merged from the anchor
    issue, msg = refused(text.replace("{<<: *spoke, name: b,", "{<<: *spoke, name: b, name: c,"), tmp_path)
    assert "duplicate key 'name'" in msg, msg


def test_merge_keys_follow_yaml_the_first_merged_mapping_and_the_own_keys_win():
    import yaml

    from sequencer.yamlio import load_yaml

    text = "a: &a {x: 1, y: 1}\nb: &b {x: 2, z: 2}\nc: {<<: [*a, *b], w: 0}\nd: {<<: [*b, *a], x: 9}\n"
    got = load_yaml(text, "t.yaml")[0]
    assert got == yaml.safe_load(text)
    assert got["c"] == {"x": 1, "y": 1, "z": 2, "w": 0} and got["d"] == {"x": 9, "y": 1, "z": 2}


def test_set_addresses_a_stage_or_a_rod_by_its_name():
    """``--set stages.buckle...`` is the stage named buckle (as its index is); an unknown name lists the names."""
    by_name = load_scenario("elastica.yaml", ["stages.buckle.actions.1.by.0=-0.4", "geometry.rods.strip.segments=12"])
    by_index = load_scenario("elastica.yaml", ["stages.1.actions.1.by.0=-0.4", "geometry.rods.0.segments=12"])
    assert by_name.sha256 == by_index.sha256 and by_name.compiled.model.node_count == 13
    with pytest.raises(ScenarioError) as e:
        load_scenario("elastica.yaml", ["stages.bukle.actions.1.by.0=-0.4"])
    issue = e.value.issues[0]
    assert issue.source == "--set stages.bukle.actions.1.by.0=-0.4" and issue.field == "stages.bukle"
    assert issue.message == ("no item 'bukle'; did you mean 'buckle'? (the list has 3 items; give an index 0..2 or "
                             "a name: 'pin-ends', 'buckle', 'self-weight')"), issue.message
    with pytest.raises(ScenarioError) as e:  # a value refused later names the --set argument that gave it
        load_scenario("elastica.yaml", ["stages.buckle.actions.1.by.0=[1, 2]"])
    assert e.value.issues[0].source == "--set stages.buckle.actions.1.by.0=[1, 2]", e.value.issues
