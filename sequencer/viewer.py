"""A self-contained interactive HTML viewer of a stored run (plotly, its library embedded).

The page needs no network: plotly.js is written into the file
(``include_plotlyjs=True``). It shows the structure in 3D with members
coloured by bending utilisation (|M| where no strength is known) or by axial
force, the supports, a stage selector, one frame slider per stage (the
selected stage's is shown) and the stage table. Needs the optional
``plotly`` package (``pip install 'bendform[viewer]'``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .review import Run, StageData, colour_field, frames_or_final, pick_frames

MAX_FRAMES_PER_STAGE = 30
"""Frames of a stage shown on its slider (spread over the recorded ones; the final state always)."""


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


def _stage_frames(run: Run, s: StageData):
    """[(label, positions, member bending values, member axial forces)] of a stage's shown frames."""
    X, N, M = frames_or_final(s)
    pick = pick_frames(X.shape[0], MAX_FRAMES_PER_STAGE)
    it = s.data["frames/iteration"]
    out = []
    for k in pick:
        label = "final" if k == X.shape[0] - 1 else f"it {int(it[k])}"
        out.append((label, X[k], colour_field(run, s, M[k])[0], N[k]))
    return out


def build_figure(run: Run):
    go, make_subplots = _plotly()
    stages = run.stages
    if not stages:
        raise ValueError(f"{run.path}: no finished stages to show")
    label = colour_field(run, stages[0], stages[0].data["final/bending_moment"])[1]
    frames = {s.key: _stage_frames(run, s) for s in stages}
    rod_mask = {s.key: (run.bar_rod(s) >= 0) & s.active for s in stages}
    # colour ranges from the final (equilibrium) states, as in the stage table; transient iterates saturate
    bmax = max(float(np.max(fr[-1][2][rod_mask[k]], initial=0.0)) for k, fr in frames.items())
    nmax = max(float(np.max(np.abs(fr[-1][3][s.active]), initial=0.0)) for s, fr in zip(stages, frames.values()))
    bmax, nmax = max(bmax, 1e-12), max(nmax, 1e-12)

    def traces(s: StageData, fr):
        _, x, b, n = fr
        rb = rod_mask[s.key]
        xb, yb, zb, cb = _segments(x, s.bars[rb], b[rb])
        xa, ya, za, ca = _segments(x, s.bars[s.active], n[s.active])
        sup = s.supported
        return [
            dict(x=xb, y=yb, z=zb, line=dict(color=cb, cmin=0.0, cmax=bmax, colorscale="Plasma", width=6,
                                              colorbar=dict(title=dict(text=label, side="right"), x=1.0, len=0.7,
                                                            y=0.62))),
            dict(x=xa, y=ya, z=za, line=dict(color=ca, cmin=-nmax, cmax=nmax, colorscale="RdBu_r", width=6,
                                              colorbar=dict(title=dict(text="axial force [N] (tension +)",
                                                                       side="right"), x=1.0, len=0.7, y=0.62))),
            dict(x=x[sup, 0].tolist(), y=x[sup, 1].tolist(), z=x[sup, 2].tolist()),
        ]

    fig = make_subplots(rows=2, cols=1, specs=[[{"type": "scene"}], [{"type": "table"}]],
                        row_heights=[0.76, 0.24], vertical_spacing=0.02)
    shown = len(stages) - 1  # open on the last stage
    t0 = traces(stages[shown], frames[stages[shown].key][-1])
    fig.add_trace(go.Scatter3d(mode="lines", name="bending", hoverinfo="skip", showlegend=False,
                               **{**t0[0], "line": {**t0[0]["line"], "showscale": True}}), row=1, col=1)
    fig.add_trace(go.Scatter3d(mode="lines", name="axial force", hoverinfo="skip", showlegend=False, visible=False,
                               **{**t0[1], "line": {**t0[1]["line"], "showscale": True}}), row=1, col=1)
    fig.add_trace(go.Scatter3d(mode="markers", name="supports", marker=dict(size=4, color="black", symbol="diamond"),
                               **t0[2]), row=1, col=1)
    head = ["#", "stage", "solver", "converged", "iterations", "residual", "wall [s]", "max disp. [m]",
            "max reaction [N]", "max util."]
    a = [s.attrs for s in stages]
    cells = [[int(x["index"]) for x in a], [s.name for s in stages], [x["solver"] for x in a], ["yes" if x["converged"] else "NO" for x in a],
             [int(x["iterations"]) for x in a], [f"{x['residual']:.2e}" for x in a],
             [f"{x['wall_s']:.2f}" for x in a], [f"{x['max_displacement']:.4g}" for x in a],
             [f"{x['max_reaction']:.4g}" for x in a], [f"{x.get('max_utilisation', float('nan')):.3g}" for x in a]]
    fig.add_trace(go.Table(header=dict(values=head, fill_color="#dde4ee"), cells=dict(values=cells)), row=2, col=1)

    plot_frames, sliders, buttons = [], [], []
    for i, s in enumerate(stages):
        steps = []
        for j, fr in enumerate(frames[s.key]):
            name = f"{s.key}/{j}"
            plot_frames.append(go.Frame(name=name, data=[go.Scatter3d(**t) for t in traces(s, fr)], traces=[0, 1, 2]))
            steps.append(dict(method="animate", label=fr[0],
                              args=[[name], dict(mode="immediate", frame=dict(duration=0, redraw=True),
                                                 transition=dict(duration=0))]))
        sliders.append(dict(active=len(steps) - 1, steps=steps, visible=i == shown, x=0.0, len=0.9, y=0.285,
                            yanchor="bottom",
                            currentvalue=dict(prefix=f"{s.key}: ", font=dict(size=12)), pad=dict(t=0, b=0)))
        last = traces(s, frames[s.key][-1])
        upd = {k: [t[k] for t in last] for k in ("x", "y", "z")}
        upd["line.color"] = [last[0]["line"]["color"], last[1]["line"]["color"], None]
        buttons.append(dict(method="update", label=s.key,
                            args=[upd, {f"sliders[{k}].visible": k == i for k in range(len(stages))}
                                  | {f"sliders[{i}].active": len(frames[s.key]) - 1}],
                            args2=None))
    fig.frames = plot_frames
    colour_buttons = [
        dict(method="restyle", label="colour: bending", args=[{"visible": [True, False, True, True]}]),
        dict(method="restyle", label="colour: axial force", args=[{"visible": [False, True, True, True]}]),
    ]
    fig.update_layout(
        title=dict(text=f"{run.path.stem}: {len(stages)} stages", x=0.01, y=0.99),
        sliders=sliders,
        updatemenus=[dict(type="dropdown", buttons=buttons, x=0.0, y=1.0, xanchor="left", yanchor="top",
                          active=shown, showactive=True),
                     dict(type="dropdown", buttons=colour_buttons, x=0.25, y=1.0, xanchor="left", yanchor="top",
                          showactive=True)],
        scene=dict(aspectmode="data", xaxis_title="x [m]", yaxis_title="y [m]", zaxis_title="z [m]",
                   domain=dict(y=[0.40, 0.95])),
        margin=dict(l=10, r=10, t=40, b=10), height=860, template="plotly_white",
    )
    return fig


def write_html(run: Run, out: str | Path) -> Path:
    """Write the viewer (one file, plotly.js embedded, no network needed to view it)."""
    fig = build_figure(run)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.write_html(str(out), include_plotlyjs=True, full_html=True, auto_play=False,
                   config={"displaylogo": False, "responsive": True})
    return out
