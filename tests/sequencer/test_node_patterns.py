"""Selector patterns: rod globs, slices of rods' nodes and templates over a polar array (sequencer.node_selectors).

The model: a polar array of 6 radial strips ``strip_0 .. strip_5`` of 5 nodes each (strip_k holds nodes
5k .. 5k+4, from the inner end outwards) and one rod ``hub`` (nodes 30, 31, 32).
"""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

from sequencer import ScenarioError, load_scenario, run
from sequencer.errors import FieldError
from sequencer.fields import Named, Pattern, parse_selector

HEAD = """\
name: t
materials:
  ply: {E: 5.0e9, density: 600}
  steel: {E: 210.0e9, density: 0}
sections:
  strip: {type: rectangle, b: 0.05, t: 0.004}
  rope: {type: area, A: 1.0e-5}
geometry:
  rods:
    - {name: strip, material: ply, section: strip, line: {start: [1, 0, 0], end: [2, 0, 0]}, segments: 4,
       polar: {count: 6}}
    - {name: hub, material: ply, section: strip, line: {start: [0, 0, 1], end: [0, 0, 2]}, segments: 2}
"""
PIN_ALL = """\
stages:
  - name: pin
    actions:
      - {action: pin, nodes: all}
"""


def load(tmp_path, text: str):
    p = tmp_path / "s.yaml"
    p.write_text(textwrap.dedent(text))
    return load_scenario(p)


@pytest.fixture(scope="module")
def resolver(tmp_path_factory):
    loaded = load(tmp_path_factory.mktemp("patterns"), HEAD + PIN_ALL)
    r = loaded.compiled.initial.resolver
    assert list(r.model.rod_names) == [f"strip_{k}" for k in range(6)] + ["hub"]
    assert [list(n) for n in r.model.rod_node_list[:2]] == [[0, 1, 2, 3, 4], [5, 6, 7, 8, 9]]
    return r


def nodes(resolver, sel):
    return resolver.nodes(parse_selector(sel), "nodes").tolist()


STARTS = [0, 5, 10, 15, 20, 25]
ENDS = [4, 9, 14, 19, 24, 29]


@pytest.mark.parametrize("sel,expected", [
    # globs in the string form
    ("strip_*.start", STARTS),
    ("strip_*.end", ENDS),
    ("strip_*.mid", [2, 7, 12, 17, 22, 27]),
    ("strip_*@0.25", [1, 6, 11, 16, 21, 26]),
    ("strip_*.-2", [3, 8, 13, 18, 23, 28]),
    ("strip_*", list(range(30))),
    ("strip_?.1", [1, 6, 11, 16, 21, 26]),
    ("*.end", ENDS + [32]),
    ("h*", [30, 31, 32]),
    ("strip_[!0-3].start", [20, 25]),
    # slices and indices in the mapping form, concatenated in rod order
    ({"rods": "strip_*", "nodes": "1:-1:2"}, [1, 3, 6, 8, 11, 13, 16, 18, 21, 23, 26, 28]),
    ({"rods": "strip_*", "nodes": "-1"}, ENDS),
    ({"rods": "strip_*", "nodes": -1}, ENDS),
    ({"rods": "strip_*", "nodes": "::4"}, sorted(STARTS + ENDS)),
    ({"rods": "strip_*"}, list(range(30))),
    ({"rods": "strip_*", "nodes": "start"}, STARTS),
    ({"rods": "strip_*", "nodes": "@0.5"}, [2, 7, 12, 17, 22, 27]),
    ({"rods": "hub", "nodes": "1:"}, [31, 32]),
    ({"rods": "strip_[24]", "nodes": 0}, [10, 20]),
    # templates over the array: i runs over 0..5 in order
    ({"rods": "strip_{i}", "nodes": -1}, ENDS),
    ({"rods": "strip_{i+1}", "nodes": 0, "wrap": True}, [5, 10, 15, 20, 25, 0]),
    ({"rods": "strip_{i-1}", "nodes": 0, "wrap": True}, [25, 0, 5, 10, 15, 20]),
    ({"rods": "strip_{i+2}", "nodes": 0, "wrap": True}, [10, 15, 20, 25, 0, 5]),
    ({"rods": "strip_{ i + 7 }", "nodes": 0, "wrap": True}, [5, 10, 15, 20, 25, 0]),
    ({"rods": "strip_{i+1}", "nodes": "1:4:2", "wrap": True},
     [6, 8, 11, 13, 16, 18, 21, 23, 26, 28, 1, 3]),
    ({"rods": "strip_{i+1}", "nodes": -1, "i": ":-1"}, [9, 14, 19, 24, 29]),
    ({"rods": "strip_{i-1}", "nodes": -1, "i": "1:"}, [4, 9, 14, 19, 24]),
    ({"rods": "strip_{i}", "nodes": "mid", "i": "::2"}, [2, 12, 22]),
    ({"rods": "strip_{i+1}", "nodes": 0, "i": "1::2", "wrap": True}, [10, 20, 0]),
    ({"rods": "strip_{i}", "nodes": 0, "i": -1}, [25]),
    # in a list, as any selector
    (["hub.start", {"rods": "strip_{i}", "nodes": 0, "i": ":2"}, "strip_5.end"], [30, 0, 5, 29]),
])
def test_pattern_resolves_to_exact_nodes(resolver, sel, expected):
    assert nodes(resolver, sel) == expected


def test_existing_selectors_unchanged(resolver):
    assert nodes(resolver, "strip_1") == [5, 6, 7, 8, 9]
    assert nodes(resolver, "strip_1.start") == [5]
    assert nodes(resolver, "strip_1.-1") == [9]
    assert nodes(resolver, "strip_2@0.5") == [12]
    assert nodes(resolver, ["strip_0.end", "strip_0", "hub.mid"]) == [4, 0, 1, 2, 3, 31]
    assert nodes(resolver, "all") == list(range(33))
    assert parse_selector("strip_*.start") == Named("strip_*.start")


def test_pairs_of_neighbours_align(resolver):
    """Both sides of a join expand over the same i in the same order: a[k] and b[k] are neighbours."""
    a = nodes(resolver, {"rods": "strip_{i}", "nodes": "1:-1:2"})
    b = nodes(resolver, {"rods": "strip_{i+1}", "nodes": "1:-1:2", "wrap": True})
    assert len(a) == len(b) == 12
    rod = {n: k for k, ns in enumerate(resolver.model.rod_node_list) for n in ns}
    assert all(rod[q] == (rod[p] + 1) % 6 for p, q in zip(a, b))
    assert all(q - 5 * rod[q] == p - 5 * rod[p] for p, q in zip(a, b))  # the same node index along each strip


def test_pattern_round_trips_through_its_serialisation():
    from sequencer.fields import _serialize_selector

    for v in ({"rods": "strip_{i+1}", "nodes": "-1", "wrap": True, "i": "::2"}, {"rods": "strip_*"},
              {"rods": "strip_*", "nodes": "2:-2:2"}):
        p = parse_selector(v)
        assert isinstance(p, Pattern) and _serialize_selector(p) == v and parse_selector(_serialize_selector(p)) == p


# ------------------------------------------------------------------ errors
@pytest.mark.parametrize("sel,path,words", [
    ("strp_*.start", ("nodes",), ["no rod matches 'strp_*'", "did you mean 'strip_*'", "strip_0..strip_5 (6), hub"]),
    ({"rods": "uper_*"}, ("nodes", "rods"), ["no rod matches 'uper_*'", "strip_0..strip_5"]),
    ({"rods": "strp_{i}", "nodes": 0}, ("nodes", "rods"),
     ["no rod matches the template 'strp_{i}'", "did you mean 'strip_{i}'"]),
    ("strip_*.7", ("nodes",), ["rod 'strip_0' has 5 nodes (0..4)", "index 7 is out of range"]),
    ({"rods": "strip_*", "nodes": 5}, ("nodes", "nodes"), ["rod 'strip_0' has 5 nodes (0..4)", "index 5"]),
    ({"rods": "strip_*", "nodes": "-6"}, ("nodes", "nodes"), ["index -6 is out of range"]),
    ({"rods": "strip_*", "nodes": "7:"}, ("nodes", "nodes"), ["slice '7:' picks no node of rod 'strip_0'"]),
    ({"rods": "strip_{i+1}", "nodes": 0}, ("nodes", "rods"),
     ["at i = 5 names rod 'strip_6', which does not exist", "i in 0..5", "wrap: true", "i: ':-1'"]),
    ({"rods": "strip_{i-1}", "nodes": 0}, ("nodes", "rods"), ["at i = 0 names rod 'strip_-1'", "i: '1:'"]),
    ({"rods": "strip_{i}", "i": 6}, ("nodes", "i"), ["index 6 is out of range", "6 rods"]),
    ({"rods": "strip_{i}", "i": "6:"}, ("nodes", "i"), ["picks none of the 6 indices"]),
    ("strip_{i}.start", ("nodes",), ["is written as a mapping"]),
    (["hub", {"rods": "x*"}], ("nodes", 1, "rods"), ["no rod matches 'x*'"]),
])
def test_resolution_errors_name_the_field(resolver, sel, path, words):
    with pytest.raises(FieldError) as e:
        resolver.nodes(parse_selector(sel), "nodes")
    assert e.value.path == path
    for w in words:
        assert w in e.value.message, e.value.message


@pytest.mark.parametrize("sel,words", [
    ({"rods": "strip_*", "nodes": "1:2:0"}, ["step must not be zero"]),
    ({"rods": "strip_*", "nodes": "a:b"}, ["neither an index", "slice START:STOP:STEP"]),
    ({"rods": "strip_*", "nodes": "1:2:3:4"}, ["neither an index"]),
    ({"rods": "strip_*", "nodes": "@2"}, ["between 0 and 1"]),
    ({"rods": "strip_*", "nodes": True}, ["expected a slice"]),
    ({"rods": "strip_*", "nodse": 1}, ["unknown key 'nodse'", "did you mean 'nodes'"]),
    ({"rods": "strip_*", "wrap": True}, ["only a template"]),
    ({"rods": "strip_*", "i": ":2"}, ["only a template"]),
    ({"rods": "strip_{i}", "wrap": "yes"}, ["wrap: expected true or false"]),
    ({"rods": "strip_{i}", "i": "x"}, ["i: 'x' is neither an index"]),
    ({"rods": "s_{i}_{i+1}"}, ["2 index placeholders"]),
    ({"rods": "s*_{i}"}, ["no '*', '?' or '[...]' in a template"]),
    ({"rods": "s_{j}"}, ["a placeholder is written {i}"]),
    ({"rods": "{i}"}, ["needs the array's name"]),
    ({"rods": 3}, ["rods: expected a rod name or pattern"]),
    ({"rods": "a b"}, ["is not a rod name or pattern"]),
    ({"rod": "strip_*"}, ["unknown selector key 'rod'", "did you mean 'rods'"]),
])
def test_parse_errors(sel, words):
    with pytest.raises(Exception) as e:
        parse_selector(sel)
    for w in words:
        assert w in str(e.value), str(e.value)


def test_errors_name_file_line_and_field(tmp_path):
    text = HEAD + """\
stages:
  - name: pin
    actions:
      - action: pin
        nodes:
          rods: strip_{i+1}
          nodes: 0
"""
    with pytest.raises(ScenarioError) as e:
        load(tmp_path, text)
    issue = e.value.issues[0]
    assert issue.field == "stages.0.actions.0.nodes.rods" and issue.line == 18
    assert "s.yaml:18: stages.0.actions.0.nodes.rods: " in str(issue)
    assert "strip_6" in issue.message

    bad_slice = text.replace("nodes: 0", "nodes: '2::0'")
    with pytest.raises(ScenarioError) as e:
        load(tmp_path, bad_slice)
    issue = e.value.issues[0]
    assert issue.field.startswith("stages.0.actions.0.nodes") and issue.line in (17, 18, 19)
    assert "step must not be zero" in issue.message

    in_set = HEAD + "node_sets:\n  feet: {rods: 'strip_*', nodes: 9}\n" + PIN_ALL
    with pytest.raises(ScenarioError) as e:
        load(tmp_path, in_set)
    issue = e.value.issues[0]
    assert issue.field == "node_sets.feet.nodes" and issue.line == 14 and "index 9 is out of range" in issue.message


# ------------------------------------------------------- a scenario that runs
RING = """\
name: ring
materials:
  ply: {E: 5.0e9, density: 600}
  steel: {E: 210.0e9, density: 0}
sections:
  strip: {type: rectangle, b: 0.05, t: 0.004}
  rope: {type: area, A: 1.0e-5}
geometry:
  rods:
    # four quarter arcs closing a ring: arc_i ends where arc_{i+1} starts
    - {name: arc, material: ply, section: strip, segments: 8,
       arc: {centre: [0, 0, 0], radius: 1, start_angle: 0, end_angle: 90, plane: xy},
       polar: {count: 4, axis: [0, 0, 1], centre: [0, 0, 0], angle: 360}}
  cables:
    - {name: chords, a: {rods: "arc_{i}", nodes: 2}, b: {rods: "arc_{i+1}", nodes: -3, wrap: true},
       material: steel, section: rope}
node_sets:
  mids: arc_*.mid
stages:
  - name: close
    description: each arc pinned at its middle; neighbours joined end to start around the ring
    actions:
      - {action: pin, nodes: mids}
      - {action: join, name: ring, a: {rods: "arc_{i}", nodes: -1}, b: {rods: "arc_{i+1}", nodes: 0, wrap: true}}
      - {action: load, nodes: {rods: "arc_{i}", nodes: -1, i: 0}, force: [0, -1, 0]}
    expect:
      - {check: converged}
      - {check: reaction_sum, nodes: mids, axis: y, value: 1.0, tol: 1.0e-6}
"""


def test_join_between_neighbours_loads_and_runs(tmp_path):
    loaded = load(tmp_path, RING)
    model = loaded.compiled.model
    chords = model.bar_nodes[[k for k, n in enumerate(model.bar_names) if n == "chords"]]
    rods = model.rod_node_list
    assert chords.tolist() == [[int(rods[k][2]), int(rods[(k + 1) % 4][-3])] for k in range(4)]
    result = run(loaded)
    assert result.ok, result.message
    st = result.stages[0]
    links = st.model.link_nodes
    ends = [int(n[-1]) for n in model.rod_node_list]
    starts = [int(n[0]) for n in model.rod_node_list]
    assert links.tolist() == [[ends[k], starts[(k + 1) % 4]] for k in range(4)]
    x = st.final_positions
    assert np.abs(x[links[:, 0]] - x[links[:, 1]]).max() < 1e-6  # every joint holds
    assert np.abs(x - model.node_position0).max() > 1e-6  # and the load did move the ring
