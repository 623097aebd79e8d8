"""Pictures that tell the truth: colour scales end at the stored peak (splices included), no frame twice,
rings readable, loads and supports visible, compact viewer, nothing written into the working folder."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

from review.cli import main as scenario_history_main
from sequencer import load_scenario, run

SPLICE = """\
name: splice
materials:
  birch: {E: 1.0e10, G: 4.0e9, density: 680, strength: 4.0e7}
sections:
  strip: {type: rectangle, b: 0.05, t: 0.004}
geometry:
  rods:
    - {name: a, material: birch, section: strip, line: {start: [0, 0, 0], end: [0.5, 0, 0]}, segments: 6,
       normal: [0, 0, 1], rest: straight}
    - {name: b, material: birch, section: strip, line: {start: [0.5, 0, 0], end: [1, 0, 0]}, segments: 6,
       normal: [0, 0, 1], rest: straight}
solver: {method: newton, tol: 1.0e-10}
stages:
  - name: splice
    actions:
      - {action: clamp, nodes: [a.start, b.end]}
      - {action: join, a: a.end, b: b.start, type: rigid}
  - name: load
    actions:
      - {action: load, nodes: a.end, force: [0, 0, -20], name: weight}
"""
"""A clamped-clamped strip of two rods spliced at mid-span, loaded there: the splice carries the peak."""


def _ring_yaml(count: int = 24) -> str:
    rods = []
    for k in range(count):
        t = 2 * np.pi * k / count
        a = [round(float(np.cos(t)), 9), round(float(np.sin(t)), 9), 0.0]
        b = [round(2 * float(np.cos(t)), 9), round(2 * float(np.sin(t)), 9), 0.0]
        rods.append(f"    - {{name: r{k}, material: steel, section: tube, line: {{start: {a}, end: {b}}}, "
                    f"segments: 6}}")
    return ("name: ring\nmaterials:\n  steel: {E: 2.1e11, density: 7850, strength: 2.35e8}\n"
            "sections:\n  tube: {type: tube, d: 0.03, t: 0.003}\ngeometry:\n  rods:\n" + "\n".join(rods) + "\n"
            "node_sets:\n  inner: [r*.start]\n  outer: [r*.end]\n"
            "solver: {method: newton, tol: 1.0e-10}\n"
            "stages:\n  - name: hold\n    actions:\n      - {action: clamp, nodes: [inner, outer]}\n"
            "  - name: lamp\n    actions:\n      - {action: self_weight}\n"
            "      - {action: load, nodes: r0@0.5, force: [0, 0, -100], name: lamp}\n")


@pytest.fixture(scope="module")
def splice_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("splice")
    (folder / "splice.yaml").write_text(SPLICE)
    out = folder / "splice.h5"
    assert run(load_scenario(folder / "splice.yaml"), out).ok
    return out


@pytest.fixture(scope="module")
def ring_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("ring")
    (folder / "ring.yaml").write_text(_ring_yaml())
    out = folder / "ring.h5"
    assert run(load_scenario(folder / "ring.yaml"), out).ok
    return out


def _close(fig):
    import matplotlib.pyplot as plt

    plt.close(fig)


# ------------------------------------------------------------------ colour scales
def test_splice_carries_the_peak_and_the_colour_bar_ends_there(splice_run):
    from review.pictures import stress_figure
    from review.stored import final_field, load_run, stage_peak

    r = load_run(splice_run)
    s = r.stage("load")
    joint = float(s.data["final/joint_utilisation"].max())
    hinge = float(np.nanmax(s.data["final/hinge_utilisation"]))
    assert joint > 1.5 * hinge  # the case: the splice, not a hinge, is the peak
    assert joint == pytest.approx(s.attrs["max_utilisation"], rel=1e-12)
    members, _, _ = final_field(r, s)
    assert members.max() == pytest.approx(joint, rel=1e-12)  # the two segments the splice joins show it
    jn = s.data["model/joint_nodes"][0]
    on = np.flatnonzero(np.isin(s.bars, jn[1:3]).any(axis=1) & (r.bar_rod(s) >= 0))
    assert np.allclose(members[on], joint)
    assert stage_peak(r, s) == pytest.approx(joint, rel=1e-12)
    fig = stress_figure(r, [s])
    try:
        assert fig.colour_scale["vmax"] == pytest.approx(joint, rel=1e-12)
        bar = next(ax for ax in fig.axes if ax.get_ylabel().startswith("utilisation"))
        assert bar.get_ylim()[1] == pytest.approx(joint, rel=1e-12)
        peak_label = [t.get_text() for t in bar.get_yticklabels()][-1]
        title = next(ax.get_title() for ax in fig.axes if "residual" in ax.get_title())
        # the title's "max util." and the colour bar's peak are the same number
        assert peak_label == f"peak {joint:.3g}" and title.endswith(f"(max util. {joint:.3g})")
        for ax in fig.axes:  # every member and ribbon in the figure on that one scale
            for c in ax.collections:
                if c.get_array() is not None and c.norm is not None and c.get_gid() in ("members", "ribbons"):
                    assert c.norm.vmax == pytest.approx(joint, rel=1e-12)
    finally:
        _close(fig)


def test_plot_returns_its_scale_and_the_command_says_it(splice_run, capsys):
    from review.pictures import plot_run
    from review.stored import load_run

    r = load_run(splice_run)
    scale = plot_run(r, splice_run.with_name("all.png"))
    assert scale["vmax"] == pytest.approx(max(s.attrs["max_utilisation"] for s in r.stages), rel=1e-12)
    assert scenario_history_main([str(splice_run), "--stage", "load", "--plot"]) == 0
    out = capsys.readouterr().out
    assert f"colour scale 0 to {scale['vmax']:.3g}" in out


def test_animation_draws_each_state_once_on_one_scale_ending_at_the_stored_maximum(splice_run):
    from PIL import Image

    from review.pictures import animate_stage, animation_figure
    from review.stored import load_run, shown_frames

    r = load_run(splice_run)
    s = r.stage("load")
    X = np.concatenate([s.data["frames/positions"], s.data["final/positions"][None]])
    distinct = 1 + int(np.sum(np.any(X[1:] != X[:-1], axis=(1, 2))))
    assert distinct < X.shape[0]  # the case: the last iterate is the final state, recorded twice
    pick, labels = shown_frames(s, 40)
    assert len(pick) == distinct and labels[-1] == "final"
    shown = X[pick]
    assert all(np.any(a != b) for a, b in zip(shown, shown[1:]))
    gif = splice_run.with_name("load.gif")
    count = animate_stage(r, s, gif)
    with Image.open(gif) as im:
        assert count == im.n_frames == distinct
    fig, update, n = animation_figure(r, s)
    try:
        assert fig.colour_scale["vmax"] == pytest.approx(s.attrs["max_utilisation"], rel=1e-12)
        norms = set()
        for k in range(n):
            update(k)
            norms |= {(c.norm.vmin, c.norm.vmax) for ax in fig.axes[:1] for c in ax.collections
                      if c.get_gid() in ("members", "ribbons")}
        assert norms == {(0.0, fig.colour_scale["vmax"])}
    finally:
        _close(fig)


# ----------------------------------------------------------------------- rings
def test_ring_of_tells_a_ring_from_a_disc_and_a_strip():
    from review.stored import ring_of

    t = np.linspace(0, 2 * np.pi, 80, endpoint=False)
    r = np.repeat([1.0, 1.5, 2.0], t.size)
    ring = np.column_stack([r * np.cos(np.tile(t, 3)) + 3, r * np.sin(np.tile(t, 3)) - 1, np.zeros(r.size)])
    got = ring_of(ring)
    assert got is not None and np.allclose(got.centre, [3, -1], atol=1e-9)
    assert got.inner == pytest.approx(1.0) and got.outer == pytest.approx(2.0)
    disc = np.vstack([ring, [[3.0, -1.0, 0.0]]])  # a node at the centre: no hole
    assert ring_of(disc) is None
    half = ring[np.sin(np.tile(t, 3)) > 0.01]  # an arc: sectors left empty
    assert ring_of(half) is None
    strip = np.column_stack([np.linspace(0, 1, 100), np.zeros(100), np.zeros(100)])
    assert ring_of(strip) is None


def test_ring_views_plan_radial_section_and_half_cut(ring_run):
    from review.pictures import SECTOR_HALF_ANGLE, stress_figure
    from review.stored import load_run

    r = load_run(ring_run)
    s = r.stage("lamp")
    fig = stress_figure(r, [s])
    try:
        titles = [ax.get_title() for ax in fig.axes]
        assert any(t.endswith("plan (x-y)") for t in titles)
        section = next(ax for ax in fig.axes if "radial section" in ax.get_title())
        cut = next(ax for ax in fig.axes if "half cut" in ax.get_title())
        assert not any("front (x-z)" in t for t in titles)
        # the sector passes through the lamp (on rod r0, at 0 degrees): the rods within it and no others
        x = s.data["final/positions"]
        mids = np.array([x[n].mean(axis=0) for n in r.rod_nodes])
        angle = np.degrees(np.arctan2(mids[:, 1], mids[:, 0]))
        inside = np.flatnonzero(np.abs(angle) <= SECTOR_HALF_ANGLE)
        assert 0 in inside and 0 < inside.size < len(r.rod_nodes) // 4
        lines = next(c for c in section.collections if c.get_gid() == "members")
        assert len(lines.get_segments()) == 6 * inside.size
        assert section.get_xlabel() == "distance from the centre [m]"
        seg = np.concatenate(lines.get_segments())
        assert seg[:, 0].min() >= 1.0 - 1e-9 and seg[:, 0].max() <= 2.0 + 1e-6  # radii of the strips
        half = next(c for c in cut.collections if c.get_gid() == "members")
        assert 0 < len(half.get_segments()) < 6 * len(r.rod_nodes)
    finally:
        _close(fig)


def test_supports_are_marks_smaller_than_their_spacing_and_the_lamp_shows(ring_run):
    from matplotlib.quiver import Quiver

    from review.pictures import stress_figure
    from review.stored import load_run

    r = load_run(ring_run)
    s = r.stage("lamp")
    fig = stress_figure(r, [s])
    try:
        plan = next(ax for ax in fig.axes if ax.get_title().endswith("plan (x-y)"))
        clamps = next(line for line in plan.lines if line.get_gid() == "clamps")
        fig.canvas.draw()
        p = plan.transData.transform(np.column_stack(clamps.get_data()))
        d = np.linalg.norm(p[:, None] - p[None], axis=2)
        gap_px = np.sort(d, axis=1)[:, 1].min()
        size_px = clamps.get_markersize() * fig.dpi / 72
        assert size_px <= 0.75 * gap_px and clamps.get_alpha() < 1 and clamps.get_markerfacecolor() == "none"
        # the vertical lamp load: a mark in the plan, an arrow in the section, 15 % of the model's size
        assert any(line.get_label() == "point load" for line in plan.lines)
        section = next(ax for ax in fig.axes if "radial section" in ax.get_title())
        q = [c for c in section.collections if isinstance(c, Quiver) and c.get_label() == "point load"]
        assert len(q) == 1
        span = float(np.ptp(s.data["final/positions"], axis=0).max())
        assert np.hypot(q[0].U, q[0].V).max() == pytest.approx(0.15 * span, rel=1e-9)
    finally:
        _close(fig)


# ----------------------------------------------------------------- the viewer
def test_viewer_is_compact_and_opens_on_the_first_stage(splice_run, tmp_path):
    pytest.importorskip("plotly", reason="the HTML viewer needs plotly (pip install 'bendform[viewer]')")
    import plotly

    from review.stored import load_run, ribbons
    from review.viewer import build_figure, write_html

    r = load_run(splice_run)
    fig = build_figure(r)
    assert fig.layout.sliders[0].steps[fig.layout.sliders[0].active].label == f"{r.stages[0].key}: final"
    html = write_html(r, tmp_path / "v.html")
    js = (pathlib.Path(plotly.__file__).parent / "package_data" / "plotly.min.js").stat().st_size
    # the ribbons' corners and colours as float32 binary: 4 corners x 3 coordinates + 2 colours per edge, in
    # two meshes, for every frame shown (base64: 4/3), plus a fixed allowance for layout, table and lines
    t = int(r.model["edge_nodes"].shape[0])
    frames = len(fig.frames) + 1
    data = frames * 2 * (4 * 3 + 2) * t * 4 * 4 / 3
    assert html.stat().st_size - js <= 1.5 * data + 150_000
    assert ribbons(r, r.stages[0]) is not None


# ------------------------------------------------------------- where files go
def test_review_writes_nothing_into_the_working_folder(splice_run, tmp_path, monkeypatch, capsys):
    pytest.importorskip("plotly", reason="the HTML viewer needs plotly (pip install 'bendform[viewer]')")
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    assert scenario_history_main([str(splice_run), "--plot", "p.png", "--animate", "load", "a.gif",
                                  "--html", "v.html", "--xdmf", "x.xdmf"]) == 0
    out = capsys.readouterr().out
    assert list(work.iterdir()) == []
    for name in ("p.png", "a.gif", "v.html", "x.xdmf", "x.ribbons.h5"):
        assert (splice_run.parent / name).is_file()
        assert f"wrote {splice_run.parent / name}" in out or f"and {splice_run.parent / name}" in out


def test_help_says_what_is_drawn_and_written(capsys):
    with pytest.raises(SystemExit):
        scenario_history_main(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "bending utilisation" not in text and "combined normal stress" in text
    assert "copies nothing" not in text and "ribbons.h5" in text


# ----------------------------------------------------------------------- Rhino
def test_rhino_joins_spliced_rods_and_exports_the_joins(splice_run, tmp_path):
    r3 = pytest.importorskip("rhino3dm", reason="Rhino I/O needs rhino3dm (pip install 'bendform[rhino]')")
    from review.stored import load_run

    out = tmp_path / "s.3dm"
    assert scenario_history_main([str(splice_run), "--export", "3dm", str(out)]) == 0
    back = r3.File3dm.Read(str(out))
    layers = [back.Layers[i].Name for i in range(len(back.Layers))]
    assert layers == ["00_splice", "00_splice joins", "01_load", "01_load joins"]
    r = load_run(splice_run)
    s = r.stage("load")
    objs = [o for o in back.Objects if o.Attributes.LayerIndex == layers.index("01_load")]
    curves = [o for o in objs if isinstance(o.Geometry, r3.PolylineCurve)]
    assert len(curves) == 1 and curves[0].Attributes.Name == "a+b"
    g = curves[0].Geometry
    got = np.array([[g.Point(i).X, g.Point(i).Y, g.Point(i).Z] for i in range(g.PointCount)])
    a, b = r.rod_nodes
    want = s.data["final/positions"][np.concatenate([a, b[1:]])]
    assert np.allclose(got, want, atol=1e-12)
    joins = [o for o in back.Objects if o.Attributes.LayerIndex == layers.index("01_load joins")]
    assert [o.Attributes.Name for o in joins] == [f"splice {a[-1]}-{b[0]}"]


# ------------------------------------------------------------- numbers and labels
def test_utilisation_near_one_prints_enough_digits():
    from sequencer.tables import util_cell, util_text

    assert util_text(1.003) == "1.003" and util_cell(1.003) == "1.003 !"
    assert util_text(0.9996) == "0.9996" and util_cell(0.9996) == "0.9996"
    assert util_text(1.0) == "1" and util_text(0.935) == "0.935" and util_text(1.0000004) == "1.0000004"
    assert util_cell(float("nan")) == "-"


def test_sweep_axis_labels_are_readable_with_units():
    from sweeps.summary import axis_label

    assert axis_label("stages.1.actions.1.by.0") == "by x (stage 1, action 1) [m]"
    assert axis_label("sections.strip.t") == "strip t [m]"
    assert axis_label("materials.birch.E") == "birch E [Pa]"
    assert axis_label("max_displacement_m") == "max displacement [m]"
    assert axis_label("max_utilisation") == "max utilisation"


def test_ring_animation_shows_the_radial_section(ring_run):
    from review.pictures import animation_figure
    from review.stored import load_run

    r = load_run(ring_run)
    fig, update, n = animation_figure(r, r.stage("lamp"))
    try:
        view = fig.axes[0]
        assert view.get_xlabel() == "distance from the centre [m]" and view.get_ylabel() == "z [m]"
        assert any(t.get_text().startswith("radial section") for t in view.texts)
        lines = next(c for c in view.collections if c.get_gid() == "members")
        for k in range(n):  # every frame shows the sector's strips only, at their radii
            update(k)
            seg = np.concatenate(lines.get_segments())
            assert 0 < len(lines.get_segments()) < 6 * len(r.rod_nodes) // 4
            assert seg[:, 0].min() >= 1.0 - 1e-6 and seg[:, 0].max() <= 2.0 + 1e-3
    finally:
        _close(fig)
