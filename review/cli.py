"""Command ``scenario-history``: review a stored run (HDF5); with :mod:`sequencer.cli`, the only code that prints.

Reads through :mod:`sequencer.store` only. Exit codes: 0 success; 2 not a
run (not HDF5, damaged, or stages without their attributes: the message names the file and what is
wrong), an unknown stage, a missing optional package, or a picture or export that cannot be written (a full
disk, a device such as /dev/full: each file is written whole or not at all, and "wrote" names only files
that were).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import sys
from pathlib import Path

from sequencer import tables
from sequencer.tables import STAGE_HEADER, stage_row as _stage_row, table as _table

EXIT_OK, EXIT_INVALID = 0, 2


def axial_force_summary(N) -> str:
    """The largest tension and compression of the axial forces ``N`` (tension +), each labelled by its sign:
    "none" when no bar is in tension (or in compression)."""
    import numpy as np

    N = np.asarray(N, dtype=float)
    parts = []
    for label, idx in (("largest tension", int(N.argmax())), ("largest compression", int(N.argmin()))):
        v = N[idx]
        held = v > 0 if label == "largest tension" else v < 0
        parts.append(f"{label} {v:.4g} (bar {idx})" if held else f"{label} none")
    return ", ".join(parts)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="scenario-history", description="Review a stored scenario run (HDF5).")
    p.add_argument("run", help="an HDF5 file written by run-scenario")
    p.add_argument("--stage", help="show one stage in detail (its name or NN_name)")
    p.add_argument("--plot", metavar="OUT.png", nargs="?", const="",
                   help="draw each stage (top, front, side; a ring-like plan as plan, radial section and half "
                        "cut) with members coloured by utilisation (combined normal stress / strength; |M| "
                        "without a strength), one colour scale ending at the peak, supports and loads marked, "
                        "and its convergence (default: RUN.png; with --stage only that stage, default "
                        "RUN.NN_name.png; a bare file name goes next to RUN, not into the working folder)")
    p.add_argument("--plot-segments", metavar="OUT.png",
                   help="draw a stage's final state (with --stage that one, else the last) with every rod "
                        "coloured by its class: bending (a bow), tensile (a string) or compressive, by the "
                        "per-segment summary's criterion (a bare file name goes next to RUN)")
    p.add_argument("--plot-mode", metavar="OUT.png",
                   help="draw a stored mode: a stage's first buckling mode (buckling: true), else the first "
                        "mode of a final state that is not stable, over the final state (with --stage that "
                        "stage, else the last with one; a bare file name goes next to RUN)")
    p.add_argument("--export", nargs="+", metavar=("FMT", "OUT"),
                   help="export each stage's final geometry: csv or json (one file per stage next to RUN), "
                        "or 3dm OUT.3dm (Rhino: one layer per stage, one polyline per strip with its spliced "
                        "segments joined, supports as points, bolts and splices as points on a layer of "
                        "their own; needs rhino3dm); "
                        "with --stage only that stage")
    p.add_argument("--xdmf", metavar="OUT.xdmf", nargs="?", const="",
                   help="write an XDMF sidecar (default: RUN.xdmf next to RUN) so ParaView opens every "
                        "stage's frames as one time series; it references the run's datasets without copying "
                        "them, and for strips (framed rods) also writes OUT.ribbons.h5 beside it: the derived "
                        "ribbon corners of every frame (the run file is only read)")
    p.add_argument("--html", metavar="OUT.html",
                   help="write a self-contained interactive 3D viewer of every stage, open on the first (with "
                        "--stage on that one; needs plotly; a bare file name goes next to RUN)")
    p.add_argument("--animate", nargs=2, metavar=("STAGE", "OUT.gif"),
                   help="animate a stage's distinct frames as a GIF, one colour scale ending at the stage's "
                        "peak (a bare file name goes next to RUN)")
    p.add_argument("--cut-files", metavar="FOLDER",
                   help="write the fabrication output into FOLDER: parts.dxf, parts.3dm and parts.csv, every strip "
                        "part's flat outline developed from its rest shape (rest length by width), its bolt holes, "
                        "spliced ends and label, one layer (one sheet row) per strip; the parts list gives id, "
                        "strip, length, outline area, mass and hole positions, and the number of geometrically "
                        "distinct parts (needs ezdxf and rhino3dm: pip install 'bendform[fabrication]')")
    p.add_argument("--hole-diameter", type=float, default=None, metavar="D",
                   help="drill diameter of the bolt holes in the cut files [m] (default 0.01)")
    args = p.parse_args(argv)
    if args.hole_diameter is not None and (args.cut_files is None or not args.hole_diameter > 0):
        p.error("--hole-diameter takes a diameter > 0 [m] and goes with --cut-files")
    if args.export is not None:
        fmt = args.export[0]
        if fmt not in EXPORT_FORMATS or len(args.export) > 2 or (fmt == "3dm") != (len(args.export) == 2):
            p.error("--export takes csv, json, or 3dm OUT.3dm")

    from sequencer import store

    path = Path(args.run)
    if not path.is_file() or not store.is_hdf5(path):
        print(f"error: {path} is not an HDF5 file written by run-scenario", file=sys.stderr)
        return EXIT_INVALID
    try:
        return _review(args, path)
    except store.DamagedRunError as e:  # a damaged file, or stages without their attributes
        print(f"error: {e}", file=sys.stderr)
        return EXIT_INVALID
    except store.OutputError as e:  # a picture or export that could not be written (a full disk): none left
        print(f"error: {e}", file=sys.stderr)
        return EXIT_INVALID
    except KeyError as e:  # a stage group without one of the datasets this review reads
        print(f"error: {path}: damaged, or not a whole run written by run-scenario (missing {e})",
              file=sys.stderr)
        return EXIT_INVALID


def _print_stage(path: Path, s) -> None:
    """``--stage``: one stage in detail (its reason, failed expectations, convergence, forces, reactions)."""
    import numpy as np

    from sequencer import store

    d = store.read_stage(path, s.key)
    print(f"\nstage {s.key}: {s.attrs['reason']}")
    if s.attrs.get("failures"):
        print("  failed expectations:\n    " + str(s.attrs["failures"]).replace("\n", "\n    "))
    res = d["history/residual"]
    pick = np.unique(np.linspace(0, len(res) - 1, min(len(res), 12)).astype(int)) if len(res) else []
    print("  convergence (iteration: relative residual): "
          + ", ".join(f"{i}: {res[i]:.2e}" for i in pick))
    N, M, R = d["final/axial_force"], d["final/bending_moment"], d["final/reactions"]
    if N.size:
        print(f"  axial force [N]: {axial_force_summary(N)}")
    if M.size:
        print(f"  bending moment [N m]: max |M| {np.abs(M).max():.4g} (hinge {int(np.abs(M).argmax())})")
    rn = np.linalg.norm(R, axis=1)
    sup = np.flatnonzero(d["supports/fixed"].any(axis=1))
    print(f"  reactions [N]: sum {np.round(R.sum(axis=0), 6).tolist()}, max {rn.max():.4g} "
          f"(node {int(rn.argmax())}), {sup.size} supported nodes")
    print(f"  frames stored: {d['frames/positions'].shape[0]}; max displacement "
          f"{s.attrs['max_displacement']:.4g} m; max utilisation {tables.util_text(s.attrs['max_utilisation'])}")


def _class_and_mode_pictures(args, path: Path, key: str | None) -> int:
    """``--plot-segments`` and ``--plot-mode`` (of stage ``key``, else every stage): an exit code."""
    if args.plot_segments:
        from .pictures import segment_class_picture

        try:
            print(f"wrote {segment_class_picture(path, beside(path, args.plot_segments), key)}")
        except ValueError as e:
            print(f"error: --plot-segments: {e}", file=sys.stderr)
            return EXIT_INVALID
    if args.plot_mode:
        from .pictures import mode_picture

        try:
            print(f"wrote {mode_picture(path, beside(path, args.plot_mode), key)}")
        except ValueError as e:
            print(f"error: --plot-mode: {e}", file=sys.stderr)
            return EXIT_INVALID
    return EXIT_OK


def _review(args, path: Path) -> int:
    from sequencer import store

    attrs, stages = store.read_run(path)
    print(f"{path}: scenario sha256 {str(attrs.get('scenario_sha256', ''))[:12]}, version {attrs.get('version')}, "
          f"created {attrs.get('created')}, {'complete' if attrs.get('complete') else 'INCOMPLETE'}")
    rows = [_stage_row(s.attrs["name"], s.attrs["solver"], s.attrs["converged"], s.attrs["iterations"],
                       s.attrs["residual"], s.attrs["wall_s"], s.attrs["max_displacement"], s.attrs["max_reaction"],
                       s.attrs.get("max_utilisation", float("nan")), s.attrs.get("min_clearance"),
                       s.attrs.get("max_design_utilisation", float("nan")), s.attrs.get("segment_counts"),
                       s.attrs.get("buckling_factors"))
            for s in stages]
    print(_table(rows, STAGE_HEADER) if rows else "(no finished stages)")

    if args.stage:
        match = [s for s in stages if args.stage in (s.attrs["name"], s.key)]
        if not match:
            from sequencer.errors import unknown
            print(f"error: {unknown('stage', args.stage, [s.attrs['name'] for s in stages])}", file=sys.stderr)
            return EXIT_INVALID
        stages = [match[0]]  # --plot and --export show this stage only
        _print_stage(path, match[0])

    if args.cut_files is not None:
        code = _cut_files(path, Path(args.cut_files), args.hole_diameter)
        if code != EXIT_OK:
            return code
    code = _class_and_mode_pictures(args, path, stages[0].key if args.stage else None)
    if code != EXIT_OK:
        return code
    if args.plot is None and args.export is None and args.xdmf is None and args.html is None \
            and args.animate is None:
        return EXIT_OK
    from .stored import load_run

    run = load_run(path)
    chosen = [st for st in run.stages if st.key in {i.key for i in stages}]
    if args.animate:
        name, gif = args.animate
        s = run.stage(name)
        if s is None:
            from sequencer.errors import unknown
            print(f"error: --animate: {unknown('stage', name, [st.name for st in run.stages])}", file=sys.stderr)
            return EXIT_INVALID
    if args.plot is not None:
        from .pictures import plot_run

        out = beside(path, args.plot) if args.plot else path.with_suffix(f".{stages[0].key}.png" if args.stage
                                                                          else ".png")
        scale = plot_run(run, out, stages=chosen)
        print(f"wrote {out} " + (f"(colour scale 0 to {tables.util_text(scale['peak'])}: {scale['label']})"
                                 if scale["peak"] > 0 else f"({scale['label']} 0 everywhere)"))
    if args.export:
        fmt = args.export[0]
        if fmt == "3dm":
            from . import rhino

            if not rhino.available():
                print("error: --export 3dm needs the optional rhino3dm package: pip install 'bendform[rhino]'",
                      file=sys.stderr)
                return EXIT_INVALID
            print(f"wrote {rhino.write_run(dataclasses.replace(run, stages=chosen), beside(path, args.export[1]))}")
        else:
            for f in _export(path, stages, fmt):
                print(f"wrote {f}")
    if args.xdmf is not None:
        from .xdmf import write_xdmf

        from .stored import is_framed
        from .xdmf import ribbons_path

        x = write_xdmf(path, beside(path, args.xdmf) if args.xdmf else None)
        side = ribbons_path(x)
        print(f"wrote {x}" + (f" and {side} ({side.stat().st_size / 1e6:.1f} MB of ribbon corners)"
                              if is_framed(run) and side.is_file() else ""))
    if args.html:
        from .viewer import ViewerUnavailable, write_html

        try:
            opening = next((k for k, st in enumerate(run.stages) if st.key == stages[0].key), 0) if args.stage else 0
            out = write_html(run, beside(path, args.html), opening)
            print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB)")
        except ViewerUnavailable as e:
            print(f"error: {e}", file=sys.stderr)
            return EXIT_INVALID
    if args.animate:
        from .pictures import animate_stage

        gif = beside(path, gif)
        count = animate_stage(run, s, gif)
        print(f"wrote {gif} ({count} frames)")
    return EXIT_OK


EXPORT_FORMATS = ("csv", "json", "3dm")


def _cut_files(path: Path, folder: Path, hole_diameter: float | None) -> int:
    """--cut-files: the parts' DXF, .3dm and CSV in ``folder``, and what they hold."""
    from . import fabrication as fab

    missing = [m for m in ("ezdxf", "rhino3dm") if not _importable(m)]
    if missing:
        print(f"error: --cut-files needs {' and '.join(missing)}: pip install 'bendform[fabrication]'",
              file=sys.stderr)
        return EXIT_INVALID
    try:
        parts = fab.parts(path, fab.HOLE_DIAMETER if hole_diameter is None else hole_diameter)
    except fab.FabricationError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_INVALID
    s = fab.summary(parts)
    for f in fab.write_cut_files(parts, folder).values():
        print(f"wrote {f} ({f.stat().st_size / 1e3:.0f} kB)")
    holes = sum(p.holes.shape[0] for p in parts)
    print(f"cut files: {s.parts} parts in {s.strips} strips, {holes} holes; {s.distinct_outlines} distinct "
          f"outlines, {s.distinct_parts} distinct parts (outline and holes, to {fab.DISTINCT_TOL:g} m); "
          f"{s.length:.4g} m of strip, {s.area:.4g} m2, {s.mass:.4g} kg")
    return EXIT_OK


def _importable(module: str) -> bool:
    import importlib.util

    return importlib.util.find_spec(module) is not None


def beside(run: Path, out: str) -> Path:
    """Where a picture named on the command line goes: a bare file name (no folder) next to the run file, so
    reviewing a run leaves nothing in the working folder; a path with a folder as given."""
    p = Path(out)
    return run.parent / p if p.parent == Path(".") and not p.is_absolute() else p


def _export(path: Path, stages, fmt: str):
    """Write each stage's file and yield its path once it is whole (each written through
    :func:`outfile.replacing`: a full disk raises OutputError and leaves no part of that file)."""
    from sequencer import store

    from . import outfile

    model = store.read_model(path)
    names = [str(n.decode() if isinstance(n, bytes) else n) for n in model["rod_names"]]
    for s in stages:
        x = store.read_stage(path, s.key)["final/positions"]
        f = path.with_name(f"{path.stem}.{s.key}.{fmt}")
        with outfile.replacing(f) as work:
            if fmt == "csv":
                with work.open("w", newline="") as fh:
                    w = csv.writer(fh)
                    w.writerow(["rod", "index", "node", "x", "y", "z"])
                    for name, r in zip(names, model["rod_nodes"]):
                        for k, node in enumerate(r[r >= 0]):
                            w.writerow([name, k, int(node), *(f"{v:.17g}" for v in x[node])])
            else:
                rods = {name: x[r[r >= 0]].tolist() for name, r in zip(names, model["rod_nodes"])}
                work.write_text(json.dumps({"stage": s.attrs["name"], "positions": x.tolist(), "rods": rods}))
        yield f



scenario_history_main = main
"""The name the command had in sequencer.cli."""


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
