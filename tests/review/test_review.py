"""Review and interoperability: stress pictures, GIF, XDMF sidecar, HTML viewer, Rhino in and out."""

from __future__ import annotations

import pathlib
import shutil
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from review.cli import main as scenario_history_main
from sequencer import ScenarioError, load_scenario, run, store
from sequencer.cli import run_scenario_main

COARSE: list[str] = []  # elastica.yaml is coarse already (16 segments, a few Newton increments)


@pytest.fixture(scope="module")
def elastica_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("review") / "e.h5"
    assert run(load_scenario("elastica.yaml", COARSE), out).ok
    return out


def _distinct_colours(png: pathlib.Path) -> int:
    from PIL import Image

    with Image.open(png) as im:
        return len(np.unique(np.asarray(im.convert("RGB")).reshape(-1, 3), axis=0))


# ------------------------------------------------------------- pictures
def test_plot_and_animation(elastica_run, capsys):
    png = elastica_run.with_name("stress.png")
    gif = elastica_run.with_name("buckle.gif")
    assert scenario_history_main([str(elastica_run), "--plot", str(png), "--animate", "buckle", str(gif)]) == 0
    assert "wrote" in capsys.readouterr().out
    assert png.stat().st_size > 10_000 and _distinct_colours(png) > 50  # a colour map, not a few line colours
    from PIL import Image

    with Image.open(gif) as im:
        assert im.n_frames > 3
    assert scenario_history_main([str(elastica_run), "--animate", "bukle", str(gif)]) == 2
    assert "did you mean 'buckle'" in capsys.readouterr().err


def test_member_utilisation_matches_the_stored_maximum(elastica_run):
    from review.stored import colour_field, hinge_utilisation, load_run

    r = load_run(elastica_run)
    s = r.stage("buckle")
    u = hinge_utilisation(r, s.data["final/bending_moment"])  # the bending part alone (frames have no more)
    stored = s.data["final/hinge_utilisation"]  # axial and bending stress over strength
    assert np.nanmax(stored) == pytest.approx(s.attrs["max_utilisation"], rel=1e-12)
    assert np.all(u <= stored + 1e-15) and np.nanmax(u) == pytest.approx(np.nanmax(stored), rel=1e-2)
    values, label = colour_field(r, s, s.data["final/bending_moment"])
    assert values.shape == (16,) and "utilisation" in label and 0 < values.max() <= np.nanmax(u)


# ----------------------------------------------------------------- XDMF
def _value_count(item: ET.Element) -> int:
    return int(np.prod([int(v) for v in item.get("Dimensions").split()]))


def _check_item(item: ET.Element, shapes: dict, h5name: str, others: dict | None = None) -> None:
    """Every HDF reference exists with its declared shape; slabs and functions are consistent.

    ``others``: {file name: shapes} of further files the XDMF may reference (the ribbon sidecar)."""
    dims = tuple(int(v) for v in item.get("Dimensions").split())
    kind = item.get("ItemType", "Uniform")
    if kind == "HyperSlab":
        sel, src = list(item)
        _check_item(src, shapes, h5name, others)
        start, stride, count = (np.array(row.split(), int) for row in sel.text.strip().splitlines())
        full = np.array(src.get("Dimensions").split(), int)
        assert tuple(count) == dims and len(count) == len(full)
        assert np.all(start >= 0) and np.all(start + stride * (count - 1) < full)
    elif kind == "Function":
        args = list(item)
        assert item.get("Function") == "$0 - $1" and len(args) == 2
        for a in args:
            _check_item(a, shapes, h5name, others)
            assert _value_count(a) == _value_count(item)
    else:
        assert item.get("Format") == "HDF"
        fname, ds = item.text.strip().split(":", 1)
        if fname != h5name:
            assert others and fname in others, fname
            shapes = others[fname]
        assert ds in shapes, ds
        assert shapes[ds][0] == dims, (ds, shapes[ds][0], dims)
        assert {"Float": "float", "Int": "int"}[item.get("NumberType")] in shapes[ds][1]


def test_xdmf_references_every_dataset_with_its_shape(elastica_run):
    assert scenario_history_main([str(elastica_run), "--xdmf"]) == 0
    x = elastica_run.with_suffix(".xdmf")
    root = ET.parse(x).getroot()
    shapes = store.dataset_shapes(elastica_run)
    series = root.find("Domain/Grid")
    assert series.get("CollectionType") == "Temporal"
    steps = series.findall("Grid")
    _, stages = store.read_run(elastica_run)
    assert len(steps) == sum(shapes[f"/stages/{s.key}/frames/positions"][0][0] + 1 for s in stages)
    times = [float(g.find("Time").get("Value")) for g in steps]
    assert all(b > a for a, b in zip(times, times[1:])) and times[-1] == len(stages)
    n = shapes["/model/node_positions0"][0][0]
    names = set()
    for step in steps:
        for grid in step.findall("Grid"):
            top = grid.find("Topology")
            data = top.find("DataItem")
            _check_item(data, shapes, elastica_run.name)
            assert int(top.get("NumberOfElements")) * int(top.get("NodesPerElement")) == _value_count(data)
            geo = grid.find("Geometry/DataItem")
            _check_item(geo, shapes, elastica_run.name)
            assert _value_count(geo) == 3 * n
            cells = int(top.get("NumberOfElements"))
            for att in grid.findall("Attribute"):
                item = att.find("DataItem")
                _check_item(item, shapes, elastica_run.name)
                want = 3 * n if att.get("Center") == "Node" else cells
                assert _value_count(item) == want, att.get("Name")
                names.add((grid.get("Name"), att.get("Name")))
    assert names == {("members", "displacement"), ("members", "reactions"), ("members", "axial_force"),
                     ("hinges", "bending_moment")}
    # every frame carries its own member forces (not only the final ones)
    frame = steps[1].find("Grid[@Name='members']/Attribute[@Name='axial_force']/DataItem")
    assert frame.get("ItemType") == "HyperSlab" and "frames/axial_force" in frame[1].text


# -------------------------------------------------------- HTML viewer
def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        path = shutil.which(name)
        if path:
            return path
    return None


def _screenshot(html: pathlib.Path, tmp_path: pathlib.Path) -> tuple[np.ndarray, list[str]]:
    """(RGB pixels, console errors) of the page in headless chromium (skips without a chromium binary)."""
    browser = _chromium()
    if browser is None:
        pytest.skip("no chromium binary found (.ci/run installs Debian's chromium)")
    shot = tmp_path / "shot.png"
    cmd = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
           "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
           f"--user-data-dir={tmp_path / 'profile'}", "--enable-logging=stderr", "--v=0",
           "--window-size=1000,800", "--virtual-time-budget=10000", f"--screenshot={shot}", html.as_uri()]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert shot.is_file(), p.stderr[-2000:]
    errors = [line for line in p.stderr.splitlines() if "CONSOLE" in line and ("Uncaught" in line or "Error" in line)]
    from PIL import Image

    with Image.open(shot) as im:
        return np.asarray(im.convert("RGB"), dtype=int), errors


def test_html_viewer_in_headless_chromium(elastica_run, tmp_path):
    pytest.importorskip("plotly", reason="the HTML viewer needs plotly (pip install 'bendform[viewer]')")
    html = tmp_path / "view.html"
    assert scenario_history_main([str(elastica_run), "--html", str(html)]) == 0
    text = html.read_text()
    assert "<script src=" not in text.replace('<script src="data:', "")  # plotly.js embedded, no network
    for key in ("00_pin-ends", "01_buckle", "02_self-weight", "colour: axial force"):
        assert key in text
    rgb, errors = _screenshot(html, tmp_path)
    assert not errors, errors
    assert len(np.unique(rgb.reshape(-1, 3), axis=0)) > 50  # not blank
    yellow = lambda rgb: (rgb[..., 0] > 200) & (rgb[..., 1] > 190) & (rgb[..., 2] < 90)  # noqa: E731
    view = (slice(0, int(0.6 * rgb.shape[0])), slice(0, int(0.85 * rgb.shape[1])))
    # it opens on the first stage (pin-ends: unloaded, no member yellow); with --stage on the buckle, where
    # the 3D view (WebGL) draws the strip's most utilised members bright plasma-yellow
    assert yellow(rgb)[view].sum() == 0
    assert scenario_history_main([str(elastica_run), "--stage", "buckle", "--html", str(html)]) == 0
    rgb, errors = _screenshot(html, tmp_path)
    assert not errors, errors
    assert yellow(rgb)[view].sum() > 20


# --------------------------------------------------------------- Rhino
def _write_3dm(path: pathlib.Path, r3) -> None:
    """A strip drawn in millimetres on layer 'strips' as a NURBS curve, and a decoy on another layer."""
    m = r3.File3dm()
    m.Settings.ModelUnitSystem = r3.UnitSystem.Millimeters
    layers = {}
    for name in ("strips", "other"):
        lay = r3.Layer()
        lay.Name = name
        layers[name] = m.Layers.Add(lay)
    a = r3.ObjectAttributes()
    a.LayerIndex, a.Name = layers["strips"], "rib"
    pts = [r3.Point3d(x, 0.0, 0.0) for x in (0.0, 500.0, 1000.0, 1500.0, 2000.0)]
    m.Objects.AddCurve(r3.NurbsCurve.Create(False, 3, pts), a)
    b = r3.ObjectAttributes()
    b.LayerIndex, b.Name = layers["other"], "decoy"
    m.Objects.AddPolyline(r3.Polyline([r3.Point3d(0, 5000, 0), r3.Point3d(100, 5000, 0)]), b)
    assert m.Write(str(path), 7)


def _rhino_scenario(tmp_path: pathlib.Path, rod_source: str) -> pathlib.Path:
    import scenarios

    text = (pathlib.Path(scenarios.__file__).parent / "elastica.yaml").read_text()
    old = "      line: {start: [0, 0, 0], end: [2, 0, 0]}\n      segments: 16\n"
    assert old in text
    y = tmp_path / "from_rhino.yaml"
    y.write_text(text.replace(old, f"      rhino: {rod_source}\n      segments: 16\n"))
    return y


def test_rhino_round_trip(tmp_path, capsys):
    r3 = pytest.importorskip("rhino3dm", reason="Rhino I/O needs rhino3dm (pip install 'bendform[rhino]')")
    _write_3dm(tmp_path / "model.3dm", r3)
    y = _rhino_scenario(tmp_path, "{path: model.3dm, layer: strips}")
    loaded = load_scenario(y)
    x0 = loaded.compiled.model.node_position0
    assert x0.shape == (17, 3)  # sampled to the requested 16 segments, mm -> m
    assert np.allclose(x0[[0, -1]], [[0, 0, 0], [2, 0, 0]]) and np.allclose(np.diff(x0[:, 0]), 0.125)
    out = tmp_path / "r.h5"
    assert run_scenario_main([str(y), "-o", str(out), "--quiet"]) == 0
    assert scenario_history_main([str(out), "--export", "3dm", str(tmp_path / "out.3dm")]) == 0
    back = r3.File3dm.Read(str(tmp_path / "out.3dm"))
    assert str(back.Settings.ModelUnitSystem).endswith("Meters")
    layer_names = [back.Layers[i].Name for i in range(len(back.Layers))]
    assert layer_names == ["00_pin-ends", "01_buckle", "02_self-weight"]
    _, stages = store.read_run(out)
    for s in stages:
        idx = layer_names.index(s.key)
        objs = [o for o in back.Objects if o.Attributes.LayerIndex == idx]
        curves = [o for o in objs if isinstance(o.Geometry, r3.PolylineCurve)]
        points = [o for o in objs if isinstance(o.Geometry, r3.Point)]
        assert len(curves) == 1 and curves[0].Attributes.Name == "strip" and len(points) == 2
        g = curves[0].Geometry
        got = np.array([[g.Point(i).X, g.Point(i).Y, g.Point(i).Z] for i in range(g.PointCount)])
        want = store.read_stage(out, s.key)["final/positions"]
        assert np.allclose(got, want, atol=1e-12)
    mid = store.read_stage(out, "01_buckle")["final/positions"][8, 2]
    assert mid == pytest.approx(0.5848, abs=0.01)  # the imported strip buckles into the elastica


def test_rhino_source_errors_name_the_line(tmp_path):
    r3 = pytest.importorskip("rhino3dm", reason="Rhino I/O needs rhino3dm (pip install 'bendform[rhino]')")
    _write_3dm(tmp_path / "model.3dm", r3)
    y = _rhino_scenario(tmp_path, "{path: model.3dm, layer: strip}")
    with pytest.raises(ScenarioError) as e:
        load_scenario(y)
    msg = str(e.value)
    line = y.read_text().splitlines().index("      rhino: {path: model.3dm, layer: strip}") + 1
    assert f"from_rhino.yaml:{line}: geometry.rods.0.rhino.layer" in msg and "did you mean 'strips'" in msg
    y = _rhino_scenario(tmp_path, "{path: model.3dm, object: ribb}")
    with pytest.raises(ScenarioError, match=r"rhino.object: unknown object name 'ribb'; did you mean 'rib'"):
        load_scenario(y)
    y = _rhino_scenario(tmp_path, "{path: missing.3dm, layer: strips}")
    with pytest.raises(ScenarioError, match=r"rhino.path: no such file 'missing.3dm'"):
        load_scenario(y)
    y = _rhino_scenario(tmp_path, "{path: model.3dm}")
    with pytest.raises(ScenarioError, match="give layer and/or object"):
        load_scenario(y)


# ------------------------------------------- framed strips as ribbons
STRIP = """\
name: ribbon
materials:
  birch: {E: 1.0e10, G: 4.0e9, density: 680, strength: 4.0e7}
sections:
  strip: {type: rectangle, b: 0.05, t: 0.004}
geometry:
  rods:
    - {name: strip, material: birch, section: strip, line: {start: [0, 0, 0], end: [1, 0, 0]}, segments: 8,
       normal: [0, 0, 1], rest: straight}
solver: {method: newton, tol: 1.0e-12}
stages:
  - name: clamp
    actions:
      - {action: clamp, nodes: [strip.start, strip.end]}
  - name: twist
    actions:
      - {action: move, nodes: strip.end, turn: 90, increments: 2}
  - name: sag
    actions:
      - {action: self_weight}
"""
WIDTH, EDGES = 0.05, 8


@pytest.fixture(scope="module")
def strip_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("ribbon")
    (folder / "strip.yaml").write_text(STRIP)
    out = folder / "strip.h5"
    assert run(load_scenario(folder / "strip.yaml"), out).ok
    return out


def test_ribbon_corners_lie_at_half_width_normal_to_each_edge(strip_run):
    from review.stored import directors_or_final, frames_or_final, load_run, ribbons

    r = load_run(strip_run)
    for s in r.stages:
        rb = ribbons(r, s)
        assert rb is not None and rb.shown.all() and np.allclose(rb.width, WIDTH)
        X, _, _ = frames_or_final(s)
        D = directors_or_final(r, s)
        assert D.shape == (X.shape[0], EDGES, 3)
        for x, d in zip(X, D):
            q = rb.corners(x, d)
            assert q.shape == (EDGES, 4, 3)
            p0, p1 = x[rb.edge_nodes[:, 0]], x[rb.edge_nodes[:, 1]]
            t = (p1 - p0) / np.linalg.norm(p1 - p0, axis=1, keepdims=True)
            for c, p in ((0, p0), (1, p1), (2, p1), (3, p0)):
                off = q[:, c] - p
                assert np.allclose(np.linalg.norm(off, axis=1), WIDTH / 2, rtol=1e-12)
                assert np.abs(np.einsum("ij,ij->i", off, t)).max() < 1e-12 * WIDTH
            assert np.allclose(q[:, 0] + q[:, 3], 2 * p0) and np.allclose(q[:, 1] + q[:, 2], 2 * p1)
        # the converged quads lie in the face (normal to d1), and the twist shows: the width direction of
        # edge k has turned by (k + 1/2) / 8 of the 90 degrees about the strip's axis
        q = rb.corners(X[-1], D[-1])
        assert np.abs(np.einsum("ij,ij->i", q[:, 3] - q[:, 0], D[-1])).max() < 1e-9
    s = r.stage("twist")
    rb = ribbons(r, s)
    q = rb.corners(s.data["final/positions"], s.data["final/director"])
    d2 = (q[:, 3] - q[:, 0]) / WIDTH
    angle = np.degrees(np.arctan2(d2[:, 2], -d2[:, 1]))
    assert np.allclose(angle, (np.arange(EDGES) + 0.5) * 90 / EDGES, atol=1e-6)


def test_ribbon_xdmf_references_only_existing_datasets(strip_run, elastica_run):
    import hashlib

    before = hashlib.sha256(strip_run.read_bytes()).hexdigest()
    assert scenario_history_main([str(strip_run), "--xdmf"]) == 0
    assert hashlib.sha256(strip_run.read_bytes()).hexdigest() == before  # the run file is only read
    x = strip_run.with_suffix(".xdmf")
    side = strip_run.with_name("strip.ribbons.h5")
    assert side.is_file()
    shapes, side_shapes = store.dataset_shapes(strip_run), store.dataset_shapes(side)
    others = {side.name: side_shapes}
    n = shapes["/model/node_positions0"][0][0]
    steps = ET.parse(x).getroot().find("Domain/Grid").findall("Grid")
    _, stages = store.read_run(strip_run)
    assert len(steps) == sum(shapes[f"/stages/{s.key}/frames/positions"][0][0] + 1 for s in stages)
    names = set()
    for step in steps:
        grids = {g.get("Name"): g for g in step.findall("Grid")}
        assert set(grids) == {"members", "hinges", "ribbons"}
        for name, grid in grids.items():
            top = grid.find("Topology")
            data = top.find("DataItem")
            _check_item(data, shapes, strip_run.name, others)
            cells = int(top.get("NumberOfElements"))
            assert cells * int(top.get("NodesPerElement")) == _value_count(data)
            geo = grid.find("Geometry/DataItem")
            _check_item(geo, shapes, strip_run.name, others)
            points = 4 * EDGES if name == "ribbons" else n
            assert _value_count(geo) == 3 * points
            for att in grid.findall("Attribute"):
                item = att.find("DataItem")
                _check_item(item, shapes, strip_run.name, others)
                per = 3 if att.get("AttributeType") == "Vector" else 1
                assert _value_count(item) == (3 * n if att.get("Center") == "Node" else per * cells), att.get("Name")
                names.add((name, att.get("Name")))
        rib = grids["ribbons"]
        assert rib.find("Topology").get("TopologyType") == "Quadrilateral"
        assert int(rib.find("Topology").get("NumberOfElements")) == EDGES
    assert {n for g, n in names if g == "ribbons"} == {"director", "axial_force", "utilisation"}
    # the sidecar's corners are the ribbons of the stored positions and directors
    from review.stored import load_run, ribbons

    r = load_run(strip_run)
    for s in r.stages:
        got = store.read_datasets(side, [f"/stages/{s.key}/final/corners", f"/stages/{s.key}/frames/corners"])
        want = ribbons(r, s).corners(s.data["final/positions"], s.data["final/director"]).reshape(-1, 3)
        assert np.array_equal(got[f"/stages/{s.key}/final/corners"], want.astype(np.float32))  # float32 drawing data
        F = s.frame_count
        assert got[f"/stages/{s.key}/frames/corners"].shape == (F, 4 * EDGES, 3)
    # an unframed run gets no sidecar and no ribbons
    assert scenario_history_main([str(elastica_run), "--xdmf"]) == 0
    assert not elastica_run.with_name(elastica_run.stem + ".ribbons.h5").exists()
    assert "ribbons" not in elastica_run.with_suffix(".xdmf").read_text()


def test_ribbon_html_viewer(strip_run, tmp_path):
    pytest.importorskip("plotly", reason="the HTML viewer needs plotly (pip install 'bendform[viewer]')")
    from review.stored import load_run
    from review.viewer import build_figure

    r = load_run(strip_run)
    fig = build_figure(r)
    meshes = [t for t in fig.data if t.type == "mesh3d"]
    assert [t.name for t in meshes] == ["ribbons", "ribbons (axial force)"]
    m = meshes[0]
    # one strip: consecutive quads share their node's pair of vertices (2 per node), two triangles per edge
    assert len(m.x) == 2 * (EDGES + 1) and len(m.i) == 2 * EDGES and len(m.intensity) == 2 * EDGES
    for t, frame_x, frame_d in [(m, r.stages[0].data["final/positions"], r.stages[0].data["final/director"])] + [
            (f.data[3], st.data["final/positions"], st.data["final/director"])
            for f, st in ((next(f for f in fig.frames if f.name == fig.layout.updatemenus[0].buttons[k].args[0][0]),
                           r.stages[k]) for k in range(len(r.stages)))]:
        p = np.column_stack([t.x, t.y, t.z])
        i, j, k = np.asarray(m.i), np.asarray(m.j), np.asarray(m.k)
        assert np.array_equal(i[0::2], i[1::2]) and np.array_equal(j[1::2], k[0::2])
        v = p[np.stack([i[0::2], j[0::2], k[0::2], k[1::2]], axis=1)]  # (edge, corner, xyz): the quads
        mid = 0.5 * (frame_x[:-1] + frame_x[1:])
        assert np.allclose(0.25 * v.sum(axis=1), mid, atol=1e-6)
        assert np.allclose(np.linalg.norm(v[:, 3] - v[:, 0], axis=1), WIDTH, atol=1e-5)
        assert np.allclose(np.linalg.norm(v[:, 2] - v[:, 1], axis=1), WIDTH, atol=1e-5)
        # each quad lies in its strip's face (normal to d1) to within the turn between neighbouring edges
        across = (v[:, 3] - v[:, 0]) / WIDTH
        assert np.abs(np.einsum("ij,ij->i", across, frame_d)).max() < np.sin(np.radians(90 / EDGES))
    # the final state is coloured by the stored combined utilisation; the line trace holds no ribbon edge
    assert max(fig.frames[-1].data[3].intensity) > 0 and "combined" in fig.data[0].line.colorbar.title.text
    assert all(f.data[3].i is None for f in fig.frames)  # the faces are written once, not per frame
    assert all(v is None for v in fig.data[0].x)
    assert all(len(f.data) == 5 and f.data[3].type == "mesh3d" for f in fig.frames)
    html = tmp_path / "ribbon.html"
    assert scenario_history_main([str(strip_run), "--html", str(html)]) == 0
    text = html.read_text()
    assert '"type":"mesh3d"' in text.replace(" ", "") and '"name":"ribbons"' in text.replace(" ", "")
    rgb, errors = _screenshot(html, tmp_path)
    assert not errors, errors
    assert len(np.unique(rgb.reshape(-1, 3), axis=0)) > 50  # the ribbons were drawn (shaded, coloured quads)


def test_ribbon_pictures(strip_run):
    from review.stored import COMBINED_LABEL, final_field, load_run

    r = load_run(strip_run)
    s = r.stage("sag")
    members, hinges, label = final_field(r, s)
    assert label == COMBINED_LABEL
    assert np.array_equal(hinges, s.data["final/hinge_utilisation"])
    assert hinges.max() == pytest.approx(s.attrs["max_utilisation"], rel=1e-12) and 0 < members.max() <= hinges.max()
    png = strip_run.with_name("strip.png")
    gif = strip_run.with_name("twist.gif")
    assert scenario_history_main([str(strip_run), "--plot", str(png), "--animate", "twist", str(gif)]) == 0
    assert png.stat().st_size > 10_000 and _distinct_colours(png) > 50
    from PIL import Image

    from review.stored import directors_or_final, frames_or_final

    X, D = frames_or_final(r.stage("twist"))[0], directors_or_final(r, r.stage("twist"))
    moved = np.any(X[1:] != X[:-1], axis=(1, 2)) | np.any(D[1:] != D[:-1], axis=(1, 2))  # a twist moves d1 only
    distinct = 1 + int(np.sum(moved))
    with Image.open(gif) as im:
        assert im.n_frames == distinct >= 3  # each distinct state once


def test_ribbon_stress_figure_fills_a_quad_per_edge_and_marks_the_peak(strip_run):
    from matplotlib.collections import PolyCollection

    from review.pictures import stress_figure
    from review.stored import load_run

    r = load_run(strip_run)
    fig = stress_figure(r)
    try:
        views = [ax for ax in fig.axes if "(x-" in ax.get_title() or "(y-z)" in ax.get_title()]
        assert len(views) == 3 * len(r.stages)
        for ax in views:
            polys = [c for c in ax.collections if c.get_gid() == "ribbons"]
            assert all(isinstance(c, PolyCollection) for c in polys)
            assert len(polys) == 1 and len(polys[0].get_paths()) == EDGES
        top = next(ax for ax in views if ax.get_title() == "01_twist: top (x-y)")
        ribbon = next(c for c in top.collections if c.get_gid() == "ribbons")
        quads = [p.vertices[:4] for p in ribbon.get_paths()]
        widths = [abs(q[3, 1] - q[0, 1]) for q in quads]  # seen from above, the strip narrows as it turns
        assert widths[0] == pytest.approx(WIDTH * np.cos(np.radians(90 / 16)), rel=1e-9) and widths[-1] < 0.1 * WIDTH
        peak = max(float(np.nanmax(s.data["final/hinge_utilisation"])) for s in r.stages)
        bar = next(ax for ax in fig.axes if ax.get_ylabel().startswith("utilisation (combined"))
        labels = [t.get_text() for t in bar.get_yticklabels()]
        where = max(r.stages, key=lambda s: float(np.nanmax(s.data["final/hinge_utilisation"]))).key
        assert labels[-1] == f"peak {peak:.3g}\n({where})" and bar.get_ylim()[1] == pytest.approx(peak)
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)


def test_axial_force_labelled_by_sign():
    from review.cli import axial_force_summary

    assert axial_force_summary([-3.0, -5.0, -1.0]) == "largest tension none, largest compression -5 (bar 1)"
    assert axial_force_summary([2.0, 7.0, 0.0]) == "largest tension 7 (bar 1), largest compression none"
    assert axial_force_summary([2.0, -4.0]) == "largest tension 2 (bar 0), largest compression -4 (bar 1)"
    assert axial_force_summary([0.0, 0.0]) == "largest tension none, largest compression none"


def test_stage_report_names_no_tension_as_max_tension(elastica_run, capsys):
    assert scenario_history_main([str(elastica_run), "--stage", "buckle"]) == 0
    out = capsys.readouterr().out
    assert "max tension" not in out and "max compression" not in out
    line = next(ln for ln in out.splitlines() if "axial force" in ln)
    assert "largest tension" in line and "largest compression" in line


# ------------------------------------------- first-use friction (issue 12): pictures, GIF, viewer
CABLE = """\
name: bowstring
materials:
  plywood: {E: 5.0e9, density: 600, strength: 40.0e6}
  steel: {E: 160.0e9, density: 7850}
sections:
  strip: {type: rectangle, b: 0.05, t: 0.004}
  rope: {type: area, A: 2.0e-5}
geometry:
  rods:
    - {name: strip, material: plywood, section: strip, line: {start: [0, 0, 0], end: [2, 0, 0]}, segments: 12,
       rest: straight}
solver: {method: newton, tol: 1.0e-10}
stages:
  - name: supports
    actions:
      - {action: pin, nodes: strip.start}
      - {action: pin, nodes: strip.end, axes: yz, name: roller}
  - name: contract
    actions:
      - {action: imperfection, nodes: strip, direction: [0, 0, 1], amplitude: 0.01}
      - {action: cable, name: bowstring, a: strip.start, b: strip.end, material: steel, section: rope,
         contraction: 0.8, increments: 2}
  - name: remove-cable
    actions:
      - {action: pin, nodes: strip.end, name: end-pin}
      - {action: remove, name: bowstring}
"""


@pytest.fixture(scope="module")
def cable_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cable")
    (folder / "bow.yaml").write_text(CABLE)
    out = folder / "bow.h5"
    assert run(load_scenario(folder / "bow.yaml"), out).ok
    return out


def test_members_are_coloured_by_the_maximum_of_their_end_hinges(elastica_run):
    """The colour bar reaches the peak the titles and the stage table state (the mean of the end hinges fell
    short of it)."""
    from matplotlib.collections import LineCollection

    from review.pictures import stress_figure
    from review.stored import final_field, load_run, member_values

    r = load_run(elastica_run)
    s = r.stage("buckle")
    members, hinges, _ = final_field(r, s)
    node = np.zeros(r.node_count)
    node[r.model["hinge_nodes"][:, 1]] = np.nan_to_num(hinges)
    assert np.allclose(members, np.maximum(node[s.bars[:, 0]], node[s.bars[:, 1]]))
    assert members.max() == pytest.approx(s.attrs["max_utilisation"], rel=1e-12)
    assert np.allclose(member_values(r, s, np.stack([hinges, 2 * hinges])), [members, 2 * members])
    fig = stress_figure(r)
    try:
        peak = max(float(np.nanmax(t.data["final/hinge_utilisation"])) for t in r.stages)
        bar = next(ax for ax in fig.axes if ax.get_ylabel().startswith("utilisation"))
        assert bar.get_ylim()[1] == pytest.approx(peak)
        assert [t.get_text() for t in bar.get_yticklabels()][-1] == f"peak {peak:.3g}\n(01_buckle)"
        top = max(float(np.max(c.get_array())) for ax in fig.axes for c in ax.collections
                  if isinstance(c, LineCollection) and c.get_array() is not None)
        assert top == pytest.approx(peak, rel=1e-12)
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)


def test_residual_panels_are_labelled_and_cables_are_in_the_legend(elastica_run, cable_run):
    from review.pictures import stress_figure
    from review.stored import load_run

    import matplotlib.pyplot as plt

    r = load_run(elastica_run)
    assert int(r.stage("pin-ends").attrs["iterations"]) == 0
    fig = stress_figure(r)
    try:
        panels = {ax.get_title().split(":")[0]: ax for ax in fig.axes if "residual" in ax.get_title()}
        assert sorted(panels) == [s.key for s in r.stages]
        busy = panels["01_buckle"]
        assert busy.get_xlabel() == "iteration" and busy.get_ylabel() == "relative residual"
        assert busy.get_yscale() == "log" and len(busy.lines) == 1
        idle = panels["00_pin-ends"]  # no iterations: a note, not an empty log axis
        assert not idle.lines and idle.get_yscale() == "linear"
        assert any(t.get_text().startswith("no iterations") for t in idle.texts)
        assert "cable" not in [t.get_text() for leg in fig.legends for t in leg.get_texts()]
    finally:
        plt.close(fig)
    r = load_run(cable_run)
    assert r.stage("contract").data["model/bar_tension_only"].astype(bool).any()
    fig = stress_figure(r)
    try:
        names = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
        assert "cable" in names and "support" in names
    finally:
        plt.close(fig)


def test_view_from_extent_shows_the_two_largest_extents():
    from review.pictures import view_from_extent

    box = lambda e: np.array([[0.0, 0.0, 0.0], e])
    assert view_from_extent(box([2.0, 0.0, 0.5])) == (0, 2)  # an arch in x-z: front
    assert view_from_extent(box([1.0, 1.0, 0.1])) == (0, 1)  # a shallow grid: top
    assert view_from_extent(box([0.1, 1.0, 2.0])) == (1, 2)  # a wall in y-z: side
    assert view_from_extent(box([2.0, 0.0, 0.0])) == (0, 2)  # a straight strip: front (ties)
    assert view_from_extent(box([1.0, 1.0, 1.0])) == (0, 2)
    # a grid lifted out of its plane: the view keeps the lift (front) rather than the plan
    assert view_from_extent(box([3.0, 3.0, 0.3]), motion=[0.01, 0.01, 0.3]) == (0, 2)
    assert view_from_extent(box([3.0, 3.0, 0.3]), motion=[0.2, 0.01, 0.1]) == (0, 1)


def test_animation_is_large_unclipped_and_counts_the_frames_it_wrote(elastica_run, capsys):
    from PIL import Image

    import matplotlib.pyplot as plt

    from review.pictures import animate_stage, animation_figure
    from review.stored import load_run

    r = load_run(elastica_run)
    s = r.stage("buckle")
    gif = elastica_run.with_name("count.gif")
    count = animate_stage(r, s, gif)
    with Image.open(gif) as im:
        assert im.size[0] >= 900 and count == im.n_frames > 3
        frames = []
        for k in range(im.n_frames):
            im.seek(k)
            frames.append(np.asarray(im.convert("RGB")))
    assert all(not np.array_equal(a, b) for a, b in zip(frames, frames[1:]))  # no frame repeats the previous
    assert scenario_history_main([str(elastica_run), "--animate", "buckle", str(gif)]) == 0
    assert f"({count} frames)" in capsys.readouterr().out
    fig, update, n = animation_figure(r, s)
    try:
        assert n == count
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        box = fig.bbox
        for ax in fig.axes:  # the view and the colour bar with its ticks and label lie inside the figure
            b = ax.get_tightbbox(renderer)
            assert b.x0 >= box.x0 - 0.5 and b.x1 <= box.x1 + 0.5 and b.y0 >= box.y0 - 0.5 and b.y1 <= box.y1 + 0.5
        view = fig.axes[0]
        assert view.get_xlabel() == "x [m]" and view.get_ylabel() == "z [m]"  # the buckle rises in x-z
    finally:
        plt.close(fig)


def test_viewer_frames_the_model_names_the_scenario_and_labels_each_frame_once(elastica_run):
    pytest.importorskip("plotly", reason="the HTML viewer needs plotly (pip install 'bendform[viewer]')")
    import re

    from review.stored import load_run
    from review.viewer import build_figure

    r = load_run(elastica_run)
    assert elastica_run.stem != "elastica"
    fig = build_figure(r)
    assert fig.layout.title.text.startswith("elastica:")
    (slider,) = fig.layout.sliders  # one slider over every stage's frames, in order
    labels = [step.label for step in slider.steps]
    assert len(labels) == len(set(labels)) == len(fig.frames), labels
    assert all(re.fullmatch(r"\d\d_[\w-]+: ((increment \d+, )?iteration \d+|final)", t) for t in labels), labels
    keys = [s.key for s in r.stages]
    assert [t.split(":")[0] for t in labels] == sorted((t.split(":")[0] for t in labels), key=keys.index)
    finals = [t for t in labels if t.endswith(": final")]
    assert finals == [f"{k}: final" for k in keys]
    assert any(t.startswith("01_buckle: increment 2, iteration") for t in labels)
    # it opens on the first stage's final state; the stage menu jumps to each stage's final frame
    assert labels[slider.active] == f"{keys[0]}: final"
    menu = fig.layout.updatemenus[0]
    assert menu.active == 0 and [b.label for b in menu.buttons] == keys
    names = [f.name for f in fig.frames]
    for b, k in zip(menu.buttons, keys):
        assert b.method == "animate" and labels[names.index(b.args[0][0])] == f"{k}: final"
    scene = fig.layout.scene
    ranges = np.array([scene.xaxis.range, scene.yaxis.range, scene.zaxis.range], float)
    pts = np.concatenate([np.concatenate([s.data["frames/positions"].reshape(-1, 3), s.data["final/positions"]])
                          for s in r.stages])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = float((hi - lo).max())
    assert np.all(ranges[:, 0] <= lo - 0.05 * span) and np.all(ranges[:, 1] >= hi + 0.05 * span)
    size = ranges[:, 1] - ranges[:, 0]
    ratio = np.array([scene.aspectratio.x, scene.aspectratio.y, scene.aspectratio.z])
    assert scene.aspectmode == "manual" and np.allclose(ratio, size / size.max(), atol=1e-5)
    assert scene.camera.eye.x is not None


def test_viewer_draws_cables(cable_run, elastica_run):
    pytest.importorskip("plotly", reason="the HTML viewer needs plotly (pip install 'bendform[viewer]')")
    from review.stored import load_run
    from review.viewer import build_figure

    r = load_run(cable_run)
    fig = build_figure(r)
    cables = [t for t in fig.data if t.name == "cables"]
    assert len(cables) == 1
    c = cables[0]
    members = fig.data[0]
    assert c.line.width > members.line.width and isinstance(c.line.color, str)
    k = [t.name for t in fig.data].index("cables")
    last = [f for f in fig.frames if f.name.startswith(r.stages[-1].key + "/")]
    assert all(v is None for v in last[-1].data[k].x)  # the last stage removed its cable
    contract = [f for f in fig.frames if f.name.startswith("01_contract/")]
    s = r.stage("contract")
    x = s.data["final/positions"]
    xs = [v for v in contract[-1].data[k].x if v is not None]
    assert sorted(xs) == pytest.approx(sorted([x[0, 0], x[-1, 0]]))
    on = [b["args"][0]["visible"] for b in fig.layout.updatemenus[1].buttons]
    assert all(v[k] for v in on)  # shown in both colourings
    plain = build_figure(load_run(elastica_run))  # a run without cables gets no cable trace
    assert not any(t.name == "cables" for t in plain.data)
