"""Review and interoperability: stress pictures, GIF, XDMF sidecar, HTML viewer, Rhino in and out."""

from __future__ import annotations

import pathlib
import shutil
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from sequencer import ScenarioError, load_scenario, run, store
from sequencer.cli import run_scenario_main, scenario_history_main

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
    from sequencer.review import colour_field, hinge_utilisation, load_run

    r = load_run(elastica_run)
    s = r.stage("buckle")
    u = hinge_utilisation(r, s.data["final/bending_moment"])
    assert np.nanmax(u) == pytest.approx(s.attrs["max_utilisation"], rel=1e-12)
    values, label = colour_field(r, s, s.data["final/bending_moment"])
    assert values.shape == (16,) and "utilisation" in label and 0 < values.max() <= np.nanmax(u)


# ----------------------------------------------------------------- XDMF
def _value_count(item: ET.Element) -> int:
    return int(np.prod([int(v) for v in item.get("Dimensions").split()]))


def _check_item(item: ET.Element, shapes: dict, h5name: str) -> None:
    """Every HDF reference exists with its declared shape; slabs and functions are consistent."""
    dims = tuple(int(v) for v in item.get("Dimensions").split())
    kind = item.get("ItemType", "Uniform")
    if kind == "HyperSlab":
        sel, src = list(item)
        _check_item(src, shapes, h5name)
        start, stride, count = (np.array(row.split(), int) for row in sel.text.strip().splitlines())
        full = np.array(src.get("Dimensions").split(), int)
        assert tuple(count) == dims and len(count) == len(full)
        assert np.all(start >= 0) and np.all(start + stride * (count - 1) < full)
    elif kind == "Function":
        args = list(item)
        assert item.get("Function") == "$0 - $1" and len(args) == 2
        for a in args:
            _check_item(a, shapes, h5name)
            assert _value_count(a) == _value_count(item)
    else:
        assert item.get("Format") == "HDF"
        fname, ds = item.text.strip().split(":", 1)
        assert fname == h5name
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


def test_html_viewer_in_headless_chromium(elastica_run, tmp_path):
    pytest.importorskip("plotly", reason="the HTML viewer needs plotly (pip install 'bendform[viewer]')")
    html = tmp_path / "view.html"
    assert scenario_history_main([str(elastica_run), "--html", str(html)]) == 0
    text = html.read_text()
    assert "<script src=" not in text.replace('<script src="data:', "")  # plotly.js embedded, no network
    for key in ("00_pin-ends", "01_buckle", "02_self-weight", "colour: axial force"):
        assert key in text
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
    assert not errors, errors
    from PIL import Image

    with Image.open(shot) as im:
        rgb = np.asarray(im.convert("RGB"), dtype=int)
    assert len(np.unique(rgb.reshape(-1, 3), axis=0)) > 50  # not blank
    # the 3D view (WebGL) drew the strip: bright plasma-yellow pixels of the most utilised members
    yellow = (rgb[..., 0] > 200) & (rgb[..., 1] > 190) & (rgb[..., 2] < 90)
    assert yellow[: int(0.6 * rgb.shape[0]), : int(0.85 * rgb.shape[1])].sum() > 20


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
