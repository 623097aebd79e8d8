"""A self-contained interactive HTML viewer of a stored run (plotly, its library embedded).

The page needs no network: plotly.js is written into the file
(``include_plotlyjs=True``). It shows the structure in 3D with members
coloured by utilisation (combined normal stress / strength; |M| where no
strength is known) or by axial force, the supports, a stage selector, one
frame slider naming the frame and the stage table. Needs the optional
``plotly`` package (``pip install 'bendform[viewer]'``).

Strips with a material frame are drawn as ribbons of their real width: one
``Mesh3d`` trace ("ribbons") of two triangles per frame edge, its corners
the edge's nodes offset by +-width/2 along d2 = t x d1 with the directors of
each frame (see :mod:`review.stored`), coloured per edge like the line
members (a second, hidden mesh carries the axial-force colouring). The final
states of framed models are coloured by the stored combined utilisation;
recorded iterates by the bending estimate. Models without framed rods are
drawn exactly as before (lines only).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sequencer import tables

from . import outfile
from .stored import (Run, StageData, directors_or_final, final_field, frame_fields, frames_or_final, ribbons,
                     shown_frames, stage_peak)

MAX_FRAMES_PER_STAGE = 12
"""Frames of a stage shown on the slider (spread over the distinct recorded ones; the final state always)."""


class ViewerUnavailable(RuntimeError):
    pass


def _plotly():
    try:
        import plotly.graph_objects as go
        from plotly.subplots import make_subplots
    except ImportError:
        raise ViewerUnavailable("the HTML viewer needs plotly: pip install 'bendform[viewer]'") from None
    return go, make_subplots


def _segments(x: np.ndarray, bars: np.ndarray, values: np.ndarray):
    """x, y, z and colour arrays of line segments separated by gaps (None)."""
    k = bars.shape[0]
    p = np.full((k, 3, 3), np.nan)
    p[:, 0], p[:, 1] = x[bars[:, 0]], x[bars[:, 1]]
    c = np.repeat(np.asarray(values, float)[:, None], 3, axis=1)
    out = [[None if np.isnan(v) else round(float(v), 6) for v in p[:, :, a].ravel()] for a in range(3)]
    return out[0], out[1], out[2], [round(float(v), 6) for v in c.ravel()]


class RibbonMesh:
    """The vertices and faces of every ribbon quad of a run, the same for all its frames and stages, so the
    faces are written once and frames carry only vertices and colours (float32: plotly writes them as compact
    binary arrays).

    Where one edge continues the previous one (its first node is the previous edge's last, with the width
    direction turning less than 90 degrees in every state shown) the two quads share that node's pair of
    vertices, placed at +-width/2 along the mean of the two edges' width directions: about half the vertices
    of separate quads, and no seam. Where a stage hides some of the ribbons, every quad keeps its own four
    corners and a hidden one collapses to its midpoint (no area)."""

    def __init__(self, rb, states: list[tuple[np.ndarray, np.ndarray]], shared: bool = True):
        e = rb.edge_nodes
        t = e.shape[0]
        cont = np.zeros(t, bool)
        if shared and t:
            cont[1:] = e[1:, 0] == e[:-1, 1]
            for x, d in states:
                h = self._half(rb, x, d)
                cont[1:] &= np.einsum("ij,ij->i", h[1:], h[:-1]) > 0
        self.cont = cont
        count = 1 + (~cont).astype(np.int64)  # a new start pair where an edge does not continue the previous
        offsets = np.cumsum(count)
        self.start = np.where(cont, offsets - count - 1, offsets - count) if t else np.zeros(0, np.int64)
        self.end = offsets - 1 if t else np.zeros(0, np.int64)
        self.pairs = int(offsets[-1]) if t else 0
        self.node = np.zeros(self.pairs, np.int64)
        self.node[self.start], self.node[self.end] = e[:, 0], e[:, 1]
        c = [2 * self.start, 2 * self.end, 2 * self.end + 1, 2 * self.start + 1]  # p0 -h, p1 -h, p1 +h, p0 +h
        tri = lambda a, b: np.stack([c[a], c[b]], axis=1).ravel().astype(np.int32)  # noqa: E731
        self.faces = dict(i=tri(0, 0), j=tri(1, 2), k=tri(2, 3))

    @staticmethod
    def _half(rb, x: np.ndarray, director: np.ndarray) -> np.ndarray:
        q = rb.corners(x, director)
        return 0.5 * (q[:, 3] - q[:, 0])

    def vertices(self, rb, x: np.ndarray, director: np.ndarray) -> np.ndarray:
        """(2 pairs, 3) float32 vertices of one state."""
        h = self._half(rb, x, director)
        acc = np.zeros((self.pairs, 3))
        np.add.at(acc, self.start, h)
        np.add.at(acc, self.end, h)
        half = np.zeros(self.pairs)
        np.maximum.at(half, self.start, 0.5 * rb.width)
        np.maximum.at(half, self.end, 0.5 * rb.width)
        acc *= (half / np.maximum(np.linalg.norm(acc, axis=1), 1e-300))[:, None]
        p = x[self.node]
        return np.stack([p - acc, p + acc], axis=1).reshape(-1, 3).astype(np.float32)

    def mesh(self, rb, x: np.ndarray, director: np.ndarray, values: np.ndarray) -> dict:
        """x, y, z, intensity of one state (a colour per triangle: each edge's value twice)."""
        if self.cont.any() or rb.shown.all():
            q = self.vertices(rb, x, director)
        else:
            q = rb.corners(x, director)[:, [0, 3, 1, 2]]  # in pair order: p0 -h, p0 +h, p1 -h, p1 +h
            q[~rb.shown] = q[~rb.shown].mean(axis=1, keepdims=True)
            q = q.reshape(-1, 3).astype(np.float32)
        v = np.repeat(np.where(rb.shown, np.nan_to_num(np.asarray(values, float))[rb.bars], 0.0), 2)
        return dict(x=q[:, 0], y=q[:, 1], z=q[:, 2], intensity=v.astype(np.float32))


def _stage_frames(run: Run, s: StageData):
    """[(label, positions, member bending values, member axial forces, directors or None)] of a stage's shown
    frames (distinct ones, one label each: :func:`review.stored.shown_frames`)."""
    X, N, M = frames_or_final(s)
    B, _ = frame_fields(run, s, M)
    D = directors_or_final(run, s) if ribbons(run, s) is not None else None
    pick, labels = shown_frames(s, MAX_FRAMES_PER_STAGE)
    return [(label, X[k], B[k], N[k], None if D is None else D[k]) for k, label in zip(pick, labels)]


SLIDER_TICK_LABELS = 6
"""A stage slider labels its ticks up to this many frames (more would overlap: the current frame is named)."""

CABLE_COLOUR = "#1a9850"
"""Cables (tension-only bars): one colour, wider than the members, dashed."""


def scene_box(points: np.ndarray, margin: float = 0.08, floor: float = 0.1) -> tuple[list[list[float]], dict]:
    """(x, y, z axis ranges, aspect ratio) that frame ``points`` with a margin: each range the points' extent
    plus ``margin`` of the largest extent either side (a flat direction at least ``floor`` of it), the aspect
    ratio proportional to the ranges (the largest 1)."""
    p = np.asarray(points, float).reshape(-1, 3)
    lo, hi = p.min(axis=0), p.max(axis=0)
    span = max(float((hi - lo).max()), 1e-9)
    half = np.maximum(0.5 * (hi - lo), 0.5 * floor * span) + margin * span
    mid = 0.5 * (lo + hi)
    ranges = [[round(float(m - h), 9), round(float(m + h), 9)] for m, h in zip(mid, half)]
    size = 2 * half / (2 * half).max()
    return ranges, dict(x=round(float(size[0]), 6), y=round(float(size[1]), 6), z=round(float(size[2]), 6))


CAMERA_EYE = dict(x=0.9, y=-1.1, z=0.6)
"""The first camera (scene units: the box of :func:`scene_box`, its largest side 1): the whole box in view."""


@dataclass
class _View:
    """What the viewer draws of every stage's frame: the member masks, the ribbons and their mesh layout,
    and the colour ranges and bars (see ``build_figure``)."""

    rod_mask: dict
    line_mask: dict
    cable_mask: dict
    rib: dict
    layout: "RibbonMesh | None"
    framed: bool
    cables: bool
    bmax: float
    nmax: float
    bar_b: dict
    bar_n: dict

    def traces(self, s: StageData, fr) -> list[dict]:
        """The trace data of one frame: members by bending, by axial force, supports, the ribbons in both
        colourings (framed runs), the cables (where there are any)."""
        _, x, b, n, director = fr
        rb = self.rod_mask[s.key] & self.line_mask[s.key]
        lines = self.line_mask[s.key]
        xb, yb, zb, cb = _segments(x, s.bars[rb], b[rb])
        xa, ya, za, ca = _segments(x, s.bars[lines], n[lines])
        sup = s.supported
        out = [
            dict(x=xb, y=yb, z=zb, line=dict(color=cb, cmin=0.0, cmax=self.bmax, colorscale="Plasma", width=6,
                                              colorbar=self.bar_b)),
            dict(x=xa, y=ya, z=za, line=dict(color=ca, cmin=-self.nmax, cmax=self.nmax, colorscale="RdBu_r",
                                              width=6, colorbar=self.bar_n)),
            dict(x=x[sup, 0].tolist(), y=x[sup, 1].tolist(), z=x[sup, 2].tolist()),
        ]
        if self.framed:
            r = self.rib[s.key]
            if r is None or director is None:
                empty = dict(x=[], y=[], z=[], i=[], j=[], k=[], intensity=[])
                mb, mn = empty, empty
            else:
                mb, mn = self.layout.mesh(r, x, director, b), self.layout.mesh(r, x, director, n)
            out += [dict(mb, cmin=0.0, cmax=self.bmax, colorscale="Plasma", colorbar=self.bar_b),
                    dict(mn, cmin=-self.nmax, cmax=self.nmax, colorscale="RdBu_r", colorbar=self.bar_n)]
        if self.cables:
            cm = self.cable_mask[s.key]
            xc, yc, zc, _ = _segments(x, s.bars[cm], np.zeros(int(cm.sum())))
            out.append(dict(x=xc, y=yc, z=zc))
        return out


def _member_masks(run: Run, stages: list[StageData], rib: dict) -> tuple[dict, dict, dict]:
    """Per stage key: the members drawn as lines (all active ones but the ribbons' edges), the rods'
    members, and the cables."""
    line_mask = {}
    for s in stages:
        line_mask[s.key] = s.active.copy()
        if rib[s.key] is not None:
            line_mask[s.key][rib[s.key].bars] = False
    rod_mask = {s.key: (run.bar_rod(s) >= 0) & s.active for s in stages}
    cable_mask = {s.key: s.active & s.data["model/bar_tension_only"].astype(bool) for s in stages}
    return line_mask, rod_mask, cable_mask


def _stage_table(go, stages: list[StageData]):
    """The stage table under the 3D view (a plotly Table)."""
    head = ["#", "stage", "solver", "converged", "iterations", "residual", "wall [s]", "max disp. [m]",
            "max reaction [N]", "max util."]
    a = [s.attrs for s in stages]
    cells = [[int(x["index"]) for x in a], [s.name for s in stages], [x["solver"] for x in a],
             ["yes" if x["converged"] else "NO" for x in a],
             [int(x["iterations"]) for x in a], [f"{x['residual']:.2e}" for x in a],
             [f"{x['wall_s']:.2f}" for x in a], [f"{x['max_displacement']:.4g}" for x in a],
             [f"{x['max_reaction']:.4g}" for x in a],
             [tables.util_cell(x.get("max_utilisation", float("nan"))) for x in a]]
    return go.Table(header=dict(values=head, fill_color="#dde4ee"), cells=dict(values=cells))


def _model_box(stages: list[StageData], frames: dict, rib: dict):
    """(ranges, aspect ratio) of one box around every stage's shown frames and their ribbons."""
    pts = []
    for s in stages:
        for fr in frames[s.key]:
            pts.append(fr[1][np.unique(s.bars[s.active])] if s.active.any() else fr[1])
            if rib[s.key] is not None and fr[4] is not None and rib[s.key].shown.any():
                pts.append(rib[s.key].corners(fr[1], fr[4])[rib[s.key].shown].reshape(-1, 3))
    return scene_box(np.concatenate(pts))


def _ribbon_layout(frames: dict, rib: dict) -> "RibbonMesh":
    """The ribbons' mesh over every stage's shown frames (shared vertices where no stage hides a ribbon)."""
    rb0 = next(r for r in rib.values() if r is not None)
    every = all(r is None or r.shown.all() for r in rib.values())
    states = [(fr[1], fr[4]) for k in frames for fr in frames[k] if fr[4] is not None]
    return RibbonMesh(rb0, states, shared=every)


def build_figure(run: Run, opening: int = 0):
    """The viewer's figure, showing stage ``opening`` (its index in ``run.stages``) at its final state."""
    go, make_subplots = _plotly()
    stages = run.stages
    if not stages:
        raise ValueError(f"{run.path}: no finished stages to show")
    if not -len(stages) <= opening < len(stages):
        raise ValueError(f"{run.path}: no stage {opening} to open on ({len(stages)} stages)")
    opening %= len(stages)
    labels = [final_field(run, s)[2] for s in stages]
    label = max(labels, key=lambda t: "combined" in t)
    frames = {s.key: _stage_frames(run, s) for s in stages}
    rib = {s.key: ribbons(run, s) for s in stages}
    framed = any(r is not None for r in rib.values())
    line_mask, rod_mask, cable_mask = _member_masks(run, stages, rib)
    cables = any(m.any() for m in cable_mask.values())  # a cable trace only where the run has cables
    mesh_traces = {3, 4} if framed else set()
    layout = _ribbon_layout(frames, rib) if framed else None
    # colour ranges from the final (equilibrium) states, as in the stage table; transient iterates saturate
    bmax = max(stage_peak(run, s) for s in stages)  # the true peak: hinges, splices, the stored maximum
    nmax = max(float(np.max(np.abs(fr[-1][3][s.active]), initial=0.0)) for s, fr in zip(stages, frames.values()))
    bmax, nmax = max(bmax, 1e-12), max(nmax, 1e-12)

    bar_b = dict(title=dict(text=label, side="right"), x=1.0, len=0.7, y=0.62)
    bar_n = dict(title=dict(text="axial force [N] (tension +)", side="right"), x=1.0, len=0.7, y=0.62)
    mesh_style = dict(intensitymode="cell", flatshading=True, hoverinfo="skip", showlegend=False,
                      lighting=dict(ambient=0.85, diffuse=0.25, specular=0.0, roughness=1.0))

    traces = _View(rod_mask, line_mask, cable_mask, rib, layout, framed, cables, bmax, nmax, bar_b, bar_n).traces
    def trace(t: dict, k: int):
        """The trace object of a traces() entry (k: its index)."""
        return go.Mesh3d(**t, **mesh_style) if k in mesh_traces else go.Scatter3d(**t)

    fig = make_subplots(rows=2, cols=1, specs=[[{"type": "scene"}], [{"type": "table"}]],
                        row_heights=[0.8, 0.2], vertical_spacing=0.02)
    first = stages[opening]  # open on this stage, final state
    t0 = traces(first, frames[first.key][-1])
    fig.add_trace(go.Scatter3d(mode="lines", name="bending", hoverinfo="skip", showlegend=False,
                               **{**t0[0], "line": {**t0[0]["line"], "showscale": not framed}}), row=1, col=1)
    fig.add_trace(go.Scatter3d(mode="lines", name="axial force", hoverinfo="skip", showlegend=False, visible=False,
                               **{**t0[1], "line": {**t0[1]["line"], "showscale": not framed}}), row=1, col=1)
    # supports: smaller and translucent where there are many, so a ring of clamps stays a ring of marks
    many = max(int(s.supported.size) for s in stages) > 60
    fig.add_trace(go.Scatter3d(mode="markers", name="supports", marker=dict(
        size=2.5 if many else 4, color="rgba(0,0,0,0.55)" if many else "black", symbol="diamond"), **t0[2]),
        row=1, col=1)
    if framed:  # the strips as ribbons, coloured like the members; their colour bars stand for the lines too
        faces = layout.faces  # once: frames carry vertices and colours
        fig.add_trace(go.Mesh3d(name="ribbons", showscale=True, **t0[3], **faces, **mesh_style), row=1, col=1)
        fig.add_trace(go.Mesh3d(name="ribbons (axial force)", showscale=True, visible=False, **t0[4], **faces,
                                **mesh_style), row=1, col=1)
    if cables:  # cables: a distinct colour and width, shown in both colourings
        fig.add_trace(go.Scatter3d(mode="lines", name="cables", hoverinfo="skip",
                                   line=dict(color=CABLE_COLOUR, width=9, dash="dash"), **t0[-1]), row=1, col=1)
    shown_traces = list(range(len(t0)))
    fig.add_trace(_stage_table(go, stages), row=2, col=1)

    # one slider over every stage's frames; the stage menu jumps to a stage's final state. Both animate to a
    # named frame, so plotly keeps the slider on the frame shown, and no menu entry repeats a frame's data.
    plot_frames, steps, buttons = [], [], []
    jump = dict(mode="immediate", frame=dict(duration=0, redraw=True), transition=dict(duration=0))
    for s in stages:
        for j, fr in enumerate(frames[s.key]):
            name = f"{s.key}/{j}"
            data = [trace(t, k) for k, t in enumerate(traces(s, fr))]
            plot_frames.append(go.Frame(name=name, data=data, traces=shown_traces))
            steps.append(dict(method="animate", label=f"{s.key}: {fr[0]}", args=[[name], jump]))
        buttons.append(dict(method="animate", label=s.key, args=[[f"{s.key}/{len(frames[s.key]) - 1}"], jump]))
    fig.frames = plot_frames
    ticks = dict(size=10) if len(steps) <= SLIDER_TICK_LABELS else dict(size=10, color="rgba(0,0,0,0)")
    start = sum(len(frames[s.key]) for s in stages[:opening + 1]) - 1
    sliders = [dict(active=start, steps=steps, x=0.07, len=0.86, y=0.235, yanchor="bottom",
                    font=ticks, currentvalue=dict(prefix="", font=dict(size=12, color="#333")), pad=dict(t=0, b=0))]
    box, aspect = _model_box(stages, frames, rib)  # the first camera frames every stage's shown frames
    colour_buttons = [
        dict(method="restyle", label="colour: bending",
             args=[{"visible": [True, False, True] + ([True, False] if framed else []) + [True] * cables + [True]}]),
        dict(method="restyle", label="colour: axial force",
             args=[{"visible": [False, True, True] + ([False, True] if framed else []) + [True] * cables + [True]}]),
    ]
    fig.update_layout(
        title=dict(text=f"{run.scenario_name}: {len(stages)} stages", x=0.01, y=0.99),
        sliders=sliders,
        updatemenus=[dict(type="dropdown", buttons=buttons, x=0.0, y=1.0, xanchor="left", yanchor="top",
                          active=opening, showactive=True),
                     dict(type="dropdown", buttons=colour_buttons, x=0.25, y=1.0, xanchor="left", yanchor="top",
                          showactive=True)],
        scene=dict(aspectmode="manual", aspectratio=aspect, camera=dict(eye=CAMERA_EYE, up=dict(x=0, y=0, z=1)),
                   xaxis=dict(title="x [m]", range=box[0], autorange=False),
                   yaxis=dict(title="y [m]", range=box[1], autorange=False),
                   zaxis=dict(title="z [m]", range=box[2], autorange=False),
                   domain=dict(y=[0.3, 0.96])),
        legend=dict(orientation="h", x=0.42, y=1.0, xanchor="left", yanchor="top"),
        margin=dict(l=10, r=10, t=40, b=10), height=1000, template="plotly_white",
    )
    return fig


def write_html(run: Run, out: str | Path, opening: int = 0) -> Path:
    """Write the viewer (one file, plotly.js embedded, no network needed to view it), open on stage
    ``opening`` (the first by default)."""
    fig = build_figure(run, opening)
    out = Path(out)
    # on load, show the opening frame through the slider's own command, so the slider and the stage menu
    # name it (plotly binds both to the animation's current frame)
    name = fig.layout.sliders[0].steps[fig.layout.sliders[0].active].args[0][0]
    post = ("var gd = document.getElementById('{plot_id}');\n"
            f"Plotly.animate(gd, [{json.dumps(name)}], {{mode: 'immediate', frame: {{duration: 0, redraw: true}}, "
            "transition: {duration: 0}});")
    with outfile.replacing(out) as work:  # whole or not at all (OutputError on a full disk)
        fig.write_html(str(work), include_plotlyjs=True, full_html=True, auto_play=False, post_script=post,
                       config={"displaylogo": False, "responsive": True})
    return out
