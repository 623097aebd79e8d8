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
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from . import store

_TYPES = {"float64": ("Float", "8"), "float32": ("Float", "4"), "int64": ("Int", "8"), "int32": ("Int", "4")}


def sidecar_path(run: str | Path) -> Path:
    return Path(run).with_suffix(".xdmf")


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


def _frame_grid(refs: _Refs, stage: str, f: int | None, n: int, time: float, parent) -> None:
    """One time step; ``f`` is the frame index, or None for the final state."""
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


def write_xdmf(run: str | Path, out: str | Path | None = None) -> Path:
    """Write the XDMF sidecar of ``run`` (default: next to it, ``RUN.xdmf``); returns its path."""
    run = Path(run)
    out = sidecar_path(run) if out is None else Path(out)
    shapes = store.dataset_shapes(run)
    _, stages = store.read_run(run)
    refs = _Refs(run.name if out.resolve().parent == run.resolve().parent else str(run.resolve()), shapes)
    n = refs.dims("/model/node_positions0")[0]
    root = ET.Element("Xdmf", Version="3.0")
    dom = ET.SubElement(root, "Domain")
    series = ET.SubElement(dom, "Grid", Name=run.stem, GridType="Collection", CollectionType="Temporal")
    for s in stages:
        i = int(s.attrs["index"])
        F = refs.dims(f"/stages/{s.key}/frames/positions")[0]
        for f in range(F):
            _frame_grid(refs, s.key, f, n, i + (f + 1) / (F + 1), series)
        _frame_grid(refs, s.key, None, n, i + 1.0, series)
    ET.indent(root)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text('<?xml version="1.0" ?>\n<!DOCTYPE Xdmf SYSTEM "Xdmf.dtd" []>\n'
                   + ET.tostring(root, encoding="unicode") + "\n", encoding="utf-8")
    return out
