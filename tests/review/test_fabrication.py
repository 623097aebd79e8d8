"""Cut files (``scenario-history RUN --cut-files FOLDER``): every strip part's flat outline, its holes and
label as DXF, .3dm and a parts list (CSV). The flat model is rebuilt from the parts list and checked
against the run: rest lengths, bolt positions, masses, and a curved part's development in closed form."""

from __future__ import annotations

import csv
import math
import pathlib

import h5py
import numpy as np
import pytest

from review import fabrication as fab
from review.cli import main as scenario_history_main
from sequencer import store
from sequencer.cli import run_scenario_main

ezdxf = pytest.importorskip("ezdxf", reason="DXF cut files need ezdxf (pip install 'bendform[fabrication]')")
r3 = pytest.importorskip("rhino3dm", reason="3dm cut files need rhino3dm (pip install 'bendform[rhino]')")

# two strips crossing in the plane, each of two parts spliced end to end, bolted where they cross:
# strip A along x (a1 0.6 m + a2 0.9 m, straight), strip B along y (b1 0.9 m straight, then b2 an arc of
# radius 0.5 m over 60 degrees, 8 segments, its rest shape as given: a part curved in its plane)
WIDTH, THICK, DENSITY, R, SWEEP, ARC_SEG = 0.05, 0.004, 680.0, 0.5, math.radians(60.0), 8
TWO_STRIPS = f"""\
name: two-strips
materials:
  birch: {{E: 1.0e10, G: 4.0e9, density: {DENSITY}}}
sections:
  strip: {{type: rectangle, b: {WIDTH}, t: {THICK}}}
geometry:
  rods:
    - {{name: a1, material: birch, section: strip, line: {{start: [0, 0, 0], end: [0.6, 0, 0]}}, segments: 6,
       normal: [0, 0, 1], rest: straight}}
    - {{name: a2, material: birch, section: strip, line: {{start: [0.6, 0, 0], end: [1.5, 0, 0]}}, segments: 9,
       normal: [0, 0, 1], rest: straight}}
    - {{name: b1, material: birch, section: strip, line: {{start: [0.3, -0.6, 0], end: [0.3, 0.3, 0]}}, segments: 9,
       normal: [0, 0, 1], rest: straight}}
    - {{name: b2, material: birch, section: strip, arc: {{centre: [0.8, 0.3, 0], radius: {R}, start_angle: 180,
       end_angle: 120, plane: xy}}, segments: {ARC_SEG}, normal: [0, 0, 1]}}
contact: {{enabled: false}}   # the strips cross on one plane; the bolt joins their centrelines
solver: {{method: newton, tol: 1.0e-10}}
stages:
  - name: lay-flat
    actions:
      - {{action: join, name: splices, a: [a1.end, b1.end], b: [a2.start, b2.start], type: rigid}}
      - {{action: pin, nodes: [a1.start, a2.end, b1.start, b2.end], twist: fixed}}
  - name: bolt
    actions:
      - {{action: join, name: bolt, a: a1.3, b: b1.6, type: pinned}}
      - {{action: self_weight, g: [0, 0, -9.81]}}
"""
ARC_LENGTH = 2 * ARC_SEG * R * math.sin(SWEEP / (2 * ARC_SEG))  # the rest polyline's length


@pytest.fixture(scope="module")
def two_strips(tmp_path_factory) -> pathlib.Path:
    d = tmp_path_factory.mktemp("two_strips")
    (d / "s.yaml").write_text(TWO_STRIPS)
    assert run_scenario_main([str(d / "s.yaml"), "-o", str(d / "s.h5"), "--quiet"]) == 0
    return d / "s.h5"


def read_csv(path: pathlib.Path) -> tuple[list[str], list[dict]]:
    """The parts list read with the csv module alone: (comment lines, rows with the numbers parsed)."""
    lines = path.read_text().splitlines()
    rows = []
    for r in csv.DictReader([ln for ln in lines if not ln.startswith("#")]):
        table = lambda text, k: np.array([[float(v) for v in item.split()] for item in text.split(";") if item],
                                         float).reshape(-1, k)
        rows.append(dict(r, strip=int(r["strip"]), position=int(r["position"]), length=float(r["length_m"]),
                         width=float(r["width_m"]), area=float(r["area_m2"]), mass=float(r["mass_kg"]),
                         holes=table(r["holes"], 3), outline=table(r["outline"], 2),
                         sheet=np.array([float(r["sheet_x_m"]), float(r["sheet_y_m"])])))
    return [ln for ln in lines if ln.startswith("#")], rows


def run_facts(h5: pathlib.Path) -> dict:
    """What the run says, read from the store without the fabrication module: each rod's rest length and
    nodes as built, and the bolts (pinned links that are no splice) of every stage."""
    m = store.read_model(h5)
    names = [n.decode() if isinstance(n, bytes) else str(n) for n in m["rod_names"]]
    rods = {nm: r[r >= 0] for nm, r in zip(names, m["rod_nodes"])}
    rest = {nm: float(m["bar_rest_length"][m["bar_rod"] == k].sum()) for k, nm in enumerate(names)}
    bolts, splices = set(), set()
    for info in store.read_run(h5)[1]:
        d = store.read_stage(h5, info.key)
        splices |= {frozenset(map(int, j[1:3])) for j in d.get("model/joint_nodes", np.zeros((0, 4), int))}
        on = d["model/link_active"].astype(bool)
        bolts |= {frozenset(map(int, ln)) for ln in d["model/link_nodes"][on]}
    return dict(names=names, rods=rods, rest=rest, x0=m["node_positions0"], bolts=bolts - splices,
                splices=splices)


def rebuilt_positions(row: dict, facts: dict) -> np.ndarray:
    """(q, 3) the holes of a parts-list row put back on the flat model as built: arc length s along the rod's
    laid-out nodes."""
    x = facts["x0"][facts["rods"][row["id"]]]
    s_nodes = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(x, axis=0), axis=1))])
    return np.column_stack([np.interp(row["holes"][:, 0], s_nodes, x[:, k]) for k in range(3)])


def _check_dxf(path, rows: list[dict], by_id: dict) -> None:
    """The DXF of the cut files against the parts' rows (parts.csv)."""
    # the DXF: metres, one layer per strip, outlines closed at their sheet places, holes, labels
    doc = ezdxf.readfile(path)
    assert doc.header["$INSUNITS"] == 6
    msp = doc.modelspace()
    boxes = []
    for r in rows:
        layer = f"S{r['strip']:03d}"
        assert layer in doc.layers
        polys = [e for e in msp.query(f'LWPOLYLINE[layer=="{layer}"]')
                 if len(e) == len(r["outline"])
                 and np.allclose(np.array(e.get_points("xy")), r["outline"] + r["sheet"], atol=1e-12, rtol=0)]
        assert len(polys) == 1 and polys[0].closed
        on_sheet = r["outline"] + r["sheet"]
        boxes.append(on_sheet.min(axis=0).tolist() + on_sheet.max(axis=0).tolist())
    assert len(msp.query("LWPOLYLINE")) == 4
    circles = msp.query("CIRCLE")
    assert len(circles) == 2 and all(c.dxf.radius == pytest.approx(0.005) for c in circles)
    centres = sorted(tuple(c.dxf.center)[:2] for c in circles)
    want_centres = sorted(tuple(by_id[k]["sheet"] + [by_id[k]["holes"][0, 0], 0.0]) for k in ("a1", "b1"))
    assert np.allclose(centres, want_centres, atol=1e-12, rtol=0)
    assert sorted(t.dxf.text for t in msp.query("TEXT")) == sorted(r["label"] for r in rows)
    for i, a in enumerate(boxes):  # no two parts overlap on the sheet
        for b in boxes[i + 1:]:
            assert a[2] < b[0] or b[2] < a[0] or a[3] < b[1] or b[3] < a[1], (a, b)


def _check_3dm(path, rows: list[dict]) -> None:
    """The 3dm of the cut files against the parts' rows (parts.csv)."""
    # the 3dm: metres, a layer per strip, closed outlines, circles and text dots named after their parts
    m3 = r3.File3dm.Read(str(path))
    assert str(m3.Settings.ModelUnitSystem).endswith("Meters")
    layers = [m3.Layers[i].Name for i in range(len(m3.Layers))]
    assert layers == ["S000", "S001"]
    for r in rows:
        objs = [ob for ob in m3.Objects if ob.Attributes.Name == r["id"]]
        assert all(layers[ob.Attributes.LayerIndex] == f"S{r['strip']:03d}" for ob in objs)
        (curve,) = [ob.Geometry for ob in objs if isinstance(ob.Geometry, r3.PolylineCurve)]
        pts = np.array([[curve.Point(i).X, curve.Point(i).Y] for i in range(curve.PointCount)])
        assert curve.IsClosed and np.allclose(pts[:-1], r["outline"] + r["sheet"], atol=1e-12, rtol=0)
        rings = [ob.Geometry.TryGetCircle() for ob in objs
                 if isinstance(ob.Geometry, r3.NurbsCurve) and ob.Geometry.IsCircle()]  # rhino3dm's circles
        assert len(rings) == r["holes"].shape[0] and all(c.Radius == pytest.approx(0.005) for c in rings)
        got = np.array([[c.Center.X, c.Center.Y] for c in rings]).reshape(-1, 2)
        assert np.allclose(got, r["sheet"] + np.column_stack([r["holes"][:, 0], np.zeros(len(rings))]),
                           atol=1e-12, rtol=0)
        (dot,) = [ob.Geometry for ob in objs if isinstance(ob.Geometry, r3.TextDot)]
        assert dot.Text == r["label"]


def test_two_spliced_strips_give_cut_files_that_rebuild_the_flat_model(two_strips, capsys):
    out = two_strips.parent / "cut"
    assert scenario_history_main([str(two_strips), "--cut-files", str(out)]) == 0
    printed = capsys.readouterr().out
    for name in ("parts.dxf", "parts.3dm", "parts.csv"):
        assert f"wrote {out / name}" in printed
    # a2 and b1 share an outline (0.9 m straight) but not their holes
    assert "4 parts in 2 strips, 2 holes; 3 distinct outlines, 4 distinct parts" in printed

    facts = run_facts(two_strips)
    head, rows = read_csv(out / "parts.csv")
    assert head and "4 parts in 2 strips; 3 distinct outlines, 4 distinct parts" in head[0]
    assert sorted(r["id"] for r in rows) == sorted(facts["names"])  # one part per segment-rod
    want = {"a1": 0.6, "a2": 0.9, "b1": 0.9, "b2": ARC_LENGTH}
    for r in rows:
        assert r["length"] == pytest.approx(facts["rest"][r["id"]], abs=1e-9)
        assert r["length"] == pytest.approx(want[r["id"]], abs=1e-9)
        assert r["width"] == WIDTH
        assert r["mass"] == pytest.approx(DENSITY * WIDTH * THICK * want[r["id"]], rel=1e-12)
    strips: dict[int, list[dict]] = {}
    for r in rows:
        strips.setdefault(r["strip"], []).append(r)
    chains = sorted([r["id"] for r in sorted(v, key=lambda r: r["position"])] for v in strips.values())
    assert chains == [["a1", "a2"], ["b1", "b2"]]
    for v in strips.values():  # the strips' rest lengths: A 1.5 m, B 0.9 m + the arc
        total = sum(r["length"] for r in v)
        assert total == pytest.approx(sum(facts["rest"][r["id"]] for r in v), abs=1e-9)
        assert total == pytest.approx(1.5 if v[0]["id"].startswith("a") else 0.9 + ARC_LENGTH, abs=1e-9)

    # holes: one bolt, where the strips cross, drilled through a1 at 0.3 m and b1 at 0.6 m, on the centreline
    by_id = {r["id"]: r for r in rows}
    assert np.allclose(by_id["a1"]["holes"], [[0.3, 0.0, 0.01]], atol=1e-9, rtol=0)
    assert np.allclose(by_id["b1"]["holes"], [[0.6, 0.0, 0.01]], atol=1e-9, rtol=0)
    assert by_id["a2"]["holes"].size == by_id["b2"]["holes"].size == 0
    assert by_id["a1"]["hole_to"] == "b1" and by_id["b1"]["hole_to"] == "a1"
    (bolt,) = facts["bolts"]
    for r in (by_id["a1"], by_id["b1"]):  # put back on the flat model: at the bolt's nodes
        node = next(k for k in bolt if k in facts["rods"][r["id"]])
        assert np.abs(rebuilt_positions(r, facts) - facts["x0"][node]).max() < 1e-9
    assert by_id["a1"]["splices"].endswith(" a2") and by_id["a2"]["splices"].startswith("0 a1")

    # straight parts are rectangles of rest length by width; the arc develops into its chords offset by w/2:
    # the interior nodes' vertices at R -+ w/2 from the centre (the bisector is the radius), each end cut
    # square to its chord c, so the area is w c cos(a) per interior segment and w c (1 + cos a) / 2 per end
    # one (a half the turn per node): w c ((N - 1) cos a + 1)
    for r in rows:
        if r["id"] != "b2":
            assert np.allclose(np.sort(r["outline"], axis=0),
                               [[0, -WIDTH / 2], [0, -WIDTH / 2], [r["length"], WIDTH / 2], [r["length"], WIDTH / 2]],
                               atol=1e-12, rtol=0)
            assert r["area"] == pytest.approx(WIDTH * r["length"], rel=1e-12)
    step = SWEEP / ARC_SEG
    arc = by_id["b2"]
    chord = ARC_LENGTH / ARC_SEG
    assert arc["area"] == pytest.approx(WIDTH * chord * ((ARC_SEG - 1) * math.cos(step / 2) + 1), rel=1e-12)
    o = arc["outline"]
    assert o.shape == (2 * (ARC_SEG + 1), 2)
    # the outline runs along one edge (nodes 0..8) and back along the other; b2 turns clockwise seen from
    # its normal (+z), so the first edge is the inner one
    theta = np.pi - step * np.arange(1, ARC_SEG)  # the interior nodes' angles about the arc's centre
    inner = (R - WIDTH / 2) * np.column_stack([np.cos(theta), np.sin(theta)])
    outer = (R + WIDTH / 2) * np.column_stack([np.cos(theta), np.sin(theta)])
    want_pts = np.vstack([inner, outer[::-1]])
    got_pts = np.vstack([o[1:ARC_SEG], o[ARC_SEG + 2:-1]])
    dist = lambda p: np.linalg.norm(p[:, None] - p[None], axis=2)
    assert np.abs(dist(got_pts) - dist(want_pts)).max() < 1e-12  # congruent: the same shape in its own frame
    # not its mirror image: seen from its normal it turns to the right (-v), as laid out; u runs along the
    # first chord, half a step off the arc's tangent
    end = o[ARC_SEG:ARC_SEG + 2].mean(axis=0)
    turn = np.array([[math.cos(step / 2), -math.sin(step / 2)], [math.sin(step / 2), math.cos(step / 2)]])
    assert np.allclose(end, turn @ [R * math.sin(SWEEP), -R * (1 - math.cos(SWEEP))], atol=1e-12, rtol=0)

    _check_dxf(out / "parts.dxf", rows, by_id)
    _check_3dm(out / "parts.3dm", rows)


def test_a_hole_diameter_is_a_length(two_strips, capsys):
    out = two_strips.parent / "cut12"
    assert scenario_history_main([str(two_strips), "--cut-files", str(out), "--hole-diameter", "0.012"]) == 0
    _, rows = read_csv(out / "parts.csv")
    assert {float(d) for r in rows for d in r["holes"][:, 2]} == {0.012}
    with pytest.raises(SystemExit) as e:
        scenario_history_main([str(two_strips), "--cut-files", str(out), "--hole-diameter", "0"])
    assert e.value.code == 2 and "--hole-diameter takes a diameter > 0" in capsys.readouterr().err


def test_a_cut_folder_that_is_a_file_is_one_sentence(two_strips, tmp_path, capsys):
    (tmp_path / "cut").write_text("not a folder")
    assert scenario_history_main([str(two_strips), "--cut-files", str(tmp_path / "cut")]) == 2
    err = capsys.readouterr().err
    assert f"{tmp_path / 'cut'}: cannot write" in err and "Traceback" not in err
    assert (tmp_path / "cut").read_text() == "not a folder"


def test_distinct_parts_count_a_part_turned_end_for_end_or_over_once():
    def part(length: float, holes: list[tuple[float, float]], name: str = "p") -> fab.Part:
        k = 4
        lengths = np.full(k, length / k)
        centre, outline = fab.develop(lengths, np.zeros(k - 1), 0.1)
        return fab.Part(id=name, strip=0, strip_name="S000", position=1, rod=0, length=length, width=0.1,
                        outline=outline, centreline=centre, node_s=np.linspace(0, length, k + 1),
                        holes=np.array([(s, v, 0.01) for s, v in holes]).reshape(-1, 3), hole_to=(),
                        splices=(), area=0.1 * length, mass=0.0, nodes=np.arange(k + 1))

    same = [part(0.9, [(0.3, 0.02)]), part(0.9, [(0.6, -0.02)]),  # end for end
            part(0.9, [(0.3, -0.02)]), part(0.9, [(0.6, 0.02)])]  # turned over
    assert fab.distinct(same)[0] == 1
    assert fab.distinct(same + [part(0.9, [(0.3 + 5e-6, 0.02)])])[0] == 2  # 5 um off: another part
    assert fab.distinct(same + [part(0.9, [])])[0] == 2
    assert fab.distinct(same + [part(0.9, [])], holes=False)[0] == 1
    assert fab.distinct([part(0.9, []), part(0.9 + 5e-6, [])])[0] == 2


def test_an_older_file_with_a_part_curved_in_its_plane_is_refused(two_strips, tmp_path, capsys):
    old = tmp_path / "old.h5"
    old.write_bytes(two_strips.read_bytes())
    with h5py.File(old, "r+") as f:  # as written before the rest curvatures were stored
        del f["model/hinge_rest_strain"]
    assert scenario_history_main([str(old), "--cut-files", str(tmp_path / "cut")]) == 2
    err = capsys.readouterr().err
    assert f"{old}: strip part b2 is curved in its plane as laid out" in err and "run it again" in err
    assert not (tmp_path / "cut").exists()


def test_a_run_without_strips_has_nothing_to_cut(tmp_path, capsys):
    # the cantilever's ruler has no normal: a rod without a section width, no strip part
    assert run_scenario_main(["cantilever.yaml", "-o", str(tmp_path / "r.h5"), "--quiet"]) == 0
    assert scenario_history_main([str(tmp_path / "r.h5"), "--cut-files", str(tmp_path / "cut")]) == 2
    assert "no strips with a section width (rods with a 'normal'): nothing to cut" in capsys.readouterr().err


def test_the_pavilion_cut_files(pavilion_fast, tmp_path):
    """The bundled ring at the test resolution: 80 strips of 5 parts, each strip 7.05 m; 4 distinct
    outlines and, with the holes, still 4 parts (the ring is rotationally symmetric); every bolt drilled
    through the two spliced parts of both strips it joins, at its place on the flat layout."""
    parts = fab.parts(pavilion_fast)
    facts = run_facts(pavilion_fast)
    assert len(parts) == len(facts["names"]) == 400
    s = fab.summary(parts)
    assert (s.strips, s.distinct_outlines, s.distinct_parts) == (80, 4, 4)
    assert s.mass == pytest.approx(80 * 7.05 * 0.16 * 0.0065 * 680, rel=1e-12)
    folder = tmp_path / "cut"
    fab.write_parts_csv(parts, folder / "parts.csv")
    _, rows = read_csv(folder / "parts.csv")
    strips: dict[int, float] = {}
    at_bolts: dict[int, int] = {}
    bolt_nodes = {k for b in facts["bolts"] for k in b}
    spliced = {k: (set(p) - {k}).pop() for p in facts["splices"] for k in p}
    for r in rows:
        assert r["length"] == pytest.approx(facts["rest"][r["id"]], abs=1e-9)
        strips[r["strip"]] = strips.get(r["strip"], 0.0) + r["length"]
        pos = rebuilt_positions(r, facts)
        for p in pos:  # each hole lies on a bolted node of this part or of the part spliced to it
            near = np.flatnonzero(np.linalg.norm(facts["x0"] - p, axis=1) < 1e-9)
            hit = [k for k in near if k in bolt_nodes and (k in facts["rods"][r["id"]] or
                                                          spliced.get(k, -1) in facts["rods"][r["id"]])]
            assert len(hit) == 1, (r["id"], p)
            at_bolts[hit[0]] = at_bolts.get(hit[0], 0) + 1
    assert len(strips) == 80 and max(abs(v - 7.05) for v in strips.values()) < 1e-9
    # 160 bolts of two nodes each; each node's hole is in its part and in the part spliced to it
    assert len(facts["bolts"]) == 160 and sorted(set(at_bolts.values())) == [2] and len(at_bolts) == 320
