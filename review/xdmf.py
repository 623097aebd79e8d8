"""XDMF sidecar of a stored run: ParaView opens every stage's frames as one time series.

The XML only references datasets in the HDF5 file (no data is copied). One
temporal collection holds, for each stage, every recorded frame at time
``index + (f + 1) / (F + 1)`` and the stage's final state at ``index + 1``
(so whole times are stage ends). Each time step is a spatial collection of

- ``members``: one two-node Polyline cell per bar (``model/bar_nodes`` of the
  stage), node attribute ``displacement`` (positions minus
  ``/model/node_positions0``, an XDMF Function) and cell attribute
  ``axial_force`` [N]; the final state adds node attribute ``reactions`` [N];
- ``hinges``: one Polyvertex cell per bending hinge (its centre node, a
  HyperSlab of ``/model/hinge_nodes``) with cell attribute
  ``bending_moment`` [N m].

Per-frame forces are referenced where the file has them
(``frames/axial_force``, ``frames/bending_moment``); reactions exist for the
final (equilibrium) state only.

Models with framed rods (strips) add a grid ``ribbons``: one Quadrilateral
cell per frame edge, its corners the edge's nodes offset by +-width/2 along
d2 = t x d1 (see :mod:`review.stored`), with cell attributes ``director``
(d1, the face normal: referenced in the run file), ``axial_force`` [N] and
the colour value of the review tools (``utilisation``, or
``abs_bending_moment`` [N m] without strengths). Corner positions are
derived, so they go to a sidecar ``OUT.ribbons.h5`` next to the XDMF file
(the run file is only read): ``/ribbons/quads`` (t,4), and per stage
``frames/corners`` (F,4t,3), ``final/corners`` (4t,3) (float32: drawing
data, half the size; the run file keeps the positions in float64) and the
per-edge values.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from sequencer import store

from . import outfile

_TYPES = {"float64": ("Float", "8"), "float32": ("Float", "4"), "int64": ("Int", "8"), "int32": ("Int", "4")}


def sidecar_path(run: str | Path) -> Path:
    return Path(run).with_suffix(".xdmf")


def ribbons_path(xdmf: str | Path) -> Path:
    """The derived ribbon arrays of a framed run, next to its XDMF file: ``OUT.ribbons.h5``."""
    xdmf = Path(xdmf)
    return xdmf.with_name(xdmf.stem + ".ribbons.h5")


class _Refs:
    def __init__(self, h5name: str, shapes: dict[str, tuple[tuple[int, ...], str]]):
        self.h5name, self.shapes = h5name, shapes

    def has(self, name: str) -> bool:
        return name in self.shapes

    def dims(self, name: str) -> tuple[int, ...]:
        return self.shapes[name][0]

    def hdf(self, parent, name: str) -> ET.Element:
        shape, dtype = self.shapes[name]
        if dtype not in _TYPES:
            raise ValueError(f"{name}: dtype {dtype} cannot be referenced from XDMF")
        nt, prec = _TYPES[dtype]
        e = ET.SubElement(parent, "DataItem", Dimensions=_d(shape), NumberType=nt, Precision=prec, Format="HDF")
        e.text = f"{self.h5name}:{name}"
        return e

    def slab(self, parent, name: str, start, count) -> ET.Element:
        """The block ``start .. start+count`` (stride 1) of a dataset."""
        nt, prec = _TYPES[self.shapes[name][1]]
        e = ET.SubElement(parent, "DataItem", ItemType="HyperSlab", Dimensions=_d(count), Type="HyperSlab",
                          NumberType=nt, Precision=prec)
        sel = ET.SubElement(e, "DataItem", Dimensions=f"3 {len(count)}", Format="XML", NumberType="Int")
        sel.text = " ".join(map(str, start)) + "\n" + " ".join("1" for _ in count) + "\n" + " ".join(map(str, count))
        self.hdf(e, name)
        return e


def _d(shape) -> str:
    return " ".join(str(int(s)) for s in shape)


def _frame_grid(refs: _Refs, stage: str, f: int | None, n: int, time: float, parent,
                rib: "_Refs | None" = None) -> None:
    """One time step; ``f`` is the frame index, or None for the final state; ``rib``: the ribbon sidecar."""
    g = f"/stages/{stage}"
    step = ET.SubElement(parent, "Grid", Name=f"{stage} " + ("final" if f is None else f"frame {f}"),
                         GridType="Collection", CollectionType="Spatial")
    ET.SubElement(step, "Time", Value=repr(float(time)))

    def positions(el):
        if f is None:
            return refs.hdf(el, f"{g}/final/positions")
        return refs.slab(el, f"{g}/frames/positions", (f, 0, 0), (1, n, 3))

    def geometry(grid):
        positions(ET.SubElement(grid, "Geometry", GeometryType="XYZ"))

    def cell_values(grid, name: str, frames_ds: str, final_ds: str, k: int):
        src = f"{g}/final/{final_ds}" if f is None else f"{g}/frames/{frames_ds}"
        if not refs.has(src) or (f is not None and refs.dims(src) != refs.dims(f"{g}/frames/positions")[:1] + (k,)):
            return
        a = ET.SubElement(grid, "Attribute", Name=name, Center="Cell", AttributeType="Scalar")
        if f is None:
            refs.hdf(a, src)
        else:
            refs.slab(a, src, (f, 0), (1, k))

    bars = f"{g}/model/bar_nodes"
    m = refs.dims(bars)[0]
    if m:
        mem = ET.SubElement(step, "Grid", Name="members", GridType="Uniform")
        top = ET.SubElement(mem, "Topology", TopologyType="Polyline", NodesPerElement="2",
                            NumberOfElements=str(m))
        refs.hdf(top, bars)
        geometry(mem)
        a = ET.SubElement(mem, "Attribute", Name="displacement", Center="Node", AttributeType="Vector")
        fn = ET.SubElement(a, "DataItem", ItemType="Function", Function="$0 - $1", Dimensions=_d((n, 3)),
                           NumberType="Float", Precision="8")
        positions(fn)
        refs.hdf(fn, "/model/node_positions0")
        if f is None:
            r = ET.SubElement(mem, "Attribute", Name="reactions", Center="Node", AttributeType="Vector")
            refs.hdf(r, f"{g}/final/reactions")
        cell_values(mem, "axial_force", "axial_force", "axial_force", m)
    h = refs.dims("/model/hinge_nodes")[0]
    if h:
        hin = ET.SubElement(step, "Grid", Name="hinges", GridType="Uniform")
        top = ET.SubElement(hin, "Topology", TopologyType="Polyvertex", NodesPerElement="1",
                            NumberOfElements=str(h))
        refs.slab(top, "/model/hinge_nodes", (0, 1), (h, 1))
        geometry(hin)
        cell_values(hin, "bending_moment", "bending_moment", "bending_moment", h)
    if rib is not None and rib.has("/ribbons/quads"):
        _ribbon_grid(refs, rib, stage, f, step)


def _ribbon_grid(refs: _Refs, rib: _Refs, stage: str, f: int | None, step) -> None:
    """The strips of one time step as quads (corners and per-edge values in the sidecar ``rib``)."""
    g = f"/stages/{stage}"
    t = rib.dims("/ribbons/quads")[0]
    grid = ET.SubElement(step, "Grid", Name="ribbons", GridType="Uniform")
    top = ET.SubElement(grid, "Topology", TopologyType="Quadrilateral", NodesPerElement="4",
                        NumberOfElements=str(t))
    rib.hdf(top, "/ribbons/quads")
    geo = ET.SubElement(grid, "Geometry", GeometryType="XYZ")
    if f is None:
        rib.hdf(geo, f"{g}/final/corners")
    else:
        rib.slab(geo, f"{g}/frames/corners", (f, 0, 0), (1, 4 * t, 3))

    def cells(src: _Refs, name: str, ds: str, vector: bool = False):
        full = f"{g}/{'final' if f is None else 'frames'}/{ds}"
        if not src.has(full):
            return
        per = (t, 3) if vector else (t,)
        if src.dims(full) != (per if f is None else refs.dims(f"{g}/frames/positions")[:1] + per):
            return
        a = ET.SubElement(grid, "Attribute", Name=name, Center="Cell", AttributeType="Vector" if vector else "Scalar")
        if f is None:
            src.hdf(a, full)
        else:
            src.slab(a, full, (f, 0, 0) if vector else (f, 0), (1, t, 3) if vector else (1, t))

    cells(refs, "director", "director", vector=True)
    cells(rib, "axial_force", "axial_force")
    for name in ("utilisation", "abs_bending_moment"):
        cells(rib, name, name)


def _write_ribbons(run: Path, path: Path) -> None:
    """The sidecar of derived ribbon arrays (see the module docstring); the run file is only read."""
    from .stored import directors_or_final, frame_fields, frames_or_final, has_strength, load_run, ribbons

    r = load_run(run)
    value = "utilisation" if has_strength(r) else "abs_bending_moment"
    t = int(r.model["edge_nodes"].shape[0])
    data: dict[str, np.ndarray] = {"/ribbons/quads": np.arange(4 * t, dtype=np.int64).reshape(t, 4)}
    for s in r.stages:
        rb = ribbons(r, s)
        X, N, M = frames_or_final(s)
        D = directors_or_final(r, s)
        B, _ = frame_fields(r, s, M)
        # float32: drawing data (rounding under a micrometre at 10 m), smaller; the run keeps float64
        corners = np.stack([rb.corners(X[k], D[k]).reshape(-1, 3) for k in range(X.shape[0])]).astype(np.float32)
        g = f"/stages/{s.key}"
        data[f"{g}/frames/corners"], data[f"{g}/final/corners"] = corners[:-1], corners[-1]
        data[f"{g}/frames/axial_force"], data[f"{g}/final/axial_force"] = N[:-1, rb.bars], N[-1, rb.bars]
        data[f"{g}/frames/{value}"], data[f"{g}/final/{value}"] = B[:-1, rb.bars], B[-1, rb.bars]
    store.write_arrays(path, data, {"run": run.name, "scenario_sha256": str(r.attrs.get("scenario_sha256", "")),
                                    "content": "ribbon quads of the framed rods (scenario-history --xdmf)"})


def write_xdmf(run: str | Path, out: str | Path | None = None) -> Path:
    """Write the XDMF sidecar of ``run`` (default: next to it, ``RUN.xdmf``); returns its path."""
    run = Path(run)
    out = sidecar_path(run) if out is None else Path(out)
    shapes = store.dataset_shapes(run)
    _, stages = store.read_run(run)
    refs = _Refs(run.name if out.resolve().parent == run.resolve().parent else str(run.resolve()), shapes)
    n = refs.dims("/model/node_positions0")[0]
    rib = None
    if refs.has("/model/edge_nodes") and refs.dims("/model/edge_nodes")[0] > 0:
        out.parent.mkdir(parents=True, exist_ok=True)
        side = ribbons_path(out)
        _write_ribbons(run, side)
        rib = _Refs(side.name, store.dataset_shapes(side))
    root = ET.Element("Xdmf", Version="3.0")
    dom = ET.SubElement(root, "Domain")
    series = ET.SubElement(dom, "Grid", Name=run.stem, GridType="Collection", CollectionType="Temporal")
    for s in stages:
        i = int(s.attrs["index"])
        F = refs.dims(f"/stages/{s.key}/frames/positions")[0]
        for f in range(F):
            _frame_grid(refs, s.key, f, n, i + (f + 1) / (F + 1), series, rib)
        _frame_grid(refs, s.key, None, n, i + 1.0, series, rib)
    ET.indent(root)
    with outfile.replacing(out) as work:  # whole or not at all (OutputError on a full disk)
        work.write_text('<?xml version="1.0" ?>\n<!DOCTYPE Xdmf SYSTEM "Xdmf.dtd" []>\n'
                        + ET.tostring(root, encoding="unicode") + "\n", encoding="utf-8")
    return out
