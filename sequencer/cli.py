"""Command ``run-scenario``: the only code of the sequencer that prints (``scenario-history`` is :mod:`review.cli`).

Exit codes of run-scenario: 0 success; 1 a stage diverged, did not converge or
failed an expectation (earlier stages are kept in the file); 2 invalid input
(nothing written, an existing output file untouched); 130 interrupted (Ctrl-C): before any stage
finished nothing is written, later the finished stages are kept (the message prints the command that
continues the run with --resume).

The output is an HDF5 file (``.h5``/``.hdf5``): the scenario file itself, another name or an existing file
that is not HDF5 is refused (exit 2) and never overwritten. ``--resume`` without ``-o`` continues the default
output, results/<scenario file stem>.h5, the file the interrupted run wrote.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from .errors import ScenarioError
from .tables import STAGE_HEADER, stage_row as _stage_row, table as _table

EXIT_OK, EXIT_FAILED, EXIT_INVALID, EXIT_INTERRUPTED = 0, 1, 2, 130
REFINE_METRICS = ("displacement", "reaction", "moment", "all")


# ------------------------------------------------------------ run-scenario
def _refine_main(args) -> int:
    from .refine import refine

    rows = []

    def progress(level) -> None:
        change = "" if level.change is None else f"{level.change:.2e}"
        driver = "" if level.change is None else f"{level.metric} of {level.stage}"
        rows.append([str(level.level), str(level.nodes), "yes" if level.ok else "NO", change, driver,
                     f"{level.wall_s:.2f}"])
        if not args.quiet:
            print(f"level {level.level}: {level.nodes} nodes, "
                  + ("converged" if level.ok else "FAILED")
                  + (f", results changed by {change} ({driver})" if change else ""), flush=True)

    try:
        result = refine(args.scenario, args.overrides, tol=args.refine_tol, progress=progress,
                        metric=args.refine_metric)
    except ScenarioError as e:
        print(f"error: invalid scenario\n{e}", file=sys.stderr)
        return EXIT_INVALID
    print()
    print(_table(rows, ["level", "nodes", "converged", "change", "largest change in", "wall_s"]))
    if result.coarsest is None:
        print(f"error: {result.message}", file=sys.stderr)
        return EXIT_FAILED
    print(result.message)
    for line in result.coarsest.overrides:
        print(f"  --set {line}")
    return EXIT_OK


def run_scenario_main(argv: list[str] | None = None) -> int:
    from .refine import refine_tol_arg

    p = argparse.ArgumentParser(prog="run-scenario", description="Run a staged form-finding scenario.")
    p.add_argument("scenario", help="a scenario YAML file, or the file name of a bundled scenario")
    p.add_argument("-o", "--output", help="output HDF5 file (default: results/<scenario file stem>.h5, e.g. results/my.h5 "
                        "for my.yaml, whatever its name: says)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario field by dotted path, e.g. geometry.rods.0.segments=16; a stage, "
                        "rod or action by its index or its name, e.g. stages.bend.solver.tol=1e-9")
    p.add_argument("--resume", action="store_true",
                   help="continue from the last completed stage in the output (-o, or the default "
                        "results/<scenario file stem>.h5)")
    p.add_argument("--quiet", action="store_true", help="print only errors and the final line")
    p.add_argument("--check", action="store_true",
                   help="run the scenario and compare each stage's key numbers with its committed golden values "
                        "(tests/golden/<name>.json next to the bundled scenarios, or --golden FILE; a golden made at a "
                        "test resolution names its --set overrides and is checked with them); exit 0 on a "
                        "match, 1 with the differences")
    p.add_argument("--golden", metavar="FILE", help="the golden JSON file for --check")
    p.add_argument("--validate", action="store_true", help="validate only, do not solve")
    p.add_argument("--allow-files", action="append", default=[], metavar="PATH",
                   help="file: and rhino: sources may also read this file or folder (repeatable; or the "
                        "environment variable BENDFORM_ALLOW_FILES, paths separated by ':'); otherwise a "
                        "scenario reads only files in its own folder and its subfolders")
    p.add_argument("--max-nodes", type=int, metavar="N",
                   help="refuse models estimated above N nodes before building them (default 800,000, or the "
                        "environment variable BENDFORM_MAX_NODES; at least 20 kB of memory per node)")
    p.add_argument("--refine", action="store_true",
                   help="convergence study: double the segments until the stage results settle; report the "
                        "coarsest resolution that meets --refine-tol")
    p.add_argument("--refine-tol", type=refine_tol_arg, default=1e-3, metavar="TOL",
                   help="relative discretisation error wanted by --refine (default 1e-3)")
    p.add_argument("--refine-metric", choices=REFINE_METRICS, default="all",
                   help="the stage results --refine compares between levels: max displacement, max reaction, "
                        "max bending moment, or all of them with the max axial force (default all: the metric "
                        "that changes most decides)")
    args = p.parse_args(argv)
    if args.max_nodes is not None and args.max_nodes < 1:
        p.error("--max-nodes must be at least 1")
    try:
        return _run_scenario(args)
    except KeyboardInterrupt:  # Ctrl-C while loading, validating or preparing: nothing was written
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


def _run_scenario(args) -> int:
    from .build import allow_files, node_limit

    if args.refine:
        with node_limit(args.max_nodes), allow_files(args.allow_files):
            return _refine_main(args)

    from .load import load_scenario

    if args.check and not args.overrides:
        # a golden file made at a test resolution (the pavilion's fast version) names its overrides
        from . import golden

        gf = Path(args.golden) if args.golden else golden.golden_path(args.scenario)
        try:
            made_with = golden.read(gf).get("overrides", []) if gf.is_file() else []
        except OSError:
            made_with = []
        except ValueError as e:  # not JSON, or JSON that is not a golden file: refused, never run anyway
            print(f"error: --check: cannot read {gf}: {e}", file=sys.stderr)
            return EXIT_INVALID
        if made_with:
            args.overrides = list(made_with)
            if not args.quiet:
                print(f"--check: {gf.name} holds the test run's version of this scenario; running it with "
                      + " ".join(f"--set {o}" for o in made_with), flush=True)
    try:
        with node_limit(args.max_nodes), allow_files(args.allow_files):
            loaded = load_scenario(args.scenario, args.overrides)
    except ScenarioError as e:
        print(f"error: invalid scenario\n{e}", file=sys.stderr)
        return EXIT_INVALID
    if args.validate:
        print(f"{args.scenario}: valid ({len(loaded.spec.stages)} stages, {loaded.compiled.model.node_count} nodes)")
        return EXIT_OK
    golden_file = None
    if args.check:
        from . import golden

        golden_file = Path(args.golden) if args.golden else golden.golden_path(args.scenario)
        if not golden_file.is_file():
            print(f"error: --check: no golden file {golden_file}"
                  + ("" if args.golden else " (give one with --golden FILE)"), file=sys.stderr)
            return EXIT_INVALID
        if args.resume:
            print("error: --check runs the whole scenario; it cannot be combined with --resume", file=sys.stderr)
            return EXIT_INVALID
        try:  # before solving: a file that is not a golden file is refused, not found out after the run
            golden.read(golden_file)
        except (OSError, ValueError) as e:
            print(f"error: --check: cannot read {golden_file}: {e}", file=sys.stderr)
            return EXIT_INVALID
    # the default is named from the scenario file, not its name: (a copy my.yaml of elastica.yaml must not
    # overwrite results/elastica.h5)
    out = Path(args.output) if args.output else Path("results") / f"{Path(args.scenario).stem}.h5"
    problem = _output_problem(out, explicit=bool(args.output),
                              scenario=str(loaded.source.directory / Path(loaded.source.name).name))
    if problem:
        print(f"error: {problem}", file=sys.stderr)
        return EXIT_INVALID
    from . import store
    from .errors import OutputError

    lock = store.OutputLock(out)
    if not args.output:
        try:
            out.parent.mkdir(parents=True, exist_ok=True)  # the default results/ folder
        except OSError as e:
            print(f"error: cannot create the folder {out.parent}: {e.strerror or e}", file=sys.stderr)
            return EXIT_INVALID
    try:
        lock.acquire()  # held for the whole run: a second writer of the same file is refused
    except OutputError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_INVALID
    except OSError as e:  # the lock file cannot be made (a full disk, a read-only folder)
        print(f"error: cannot write the lock beside {out}: {e.strerror or e}", file=sys.stderr)
        return EXIT_INVALID
    if lock.removed and not args.quiet:
        print(f"removed {len(lock.removed)} working file(s) of an earlier run of {out} that was killed: "
              + ", ".join(p.name for p in lock.removed), flush=True)
    # --resume onto a damaged or foreign file: refused by runner.run (store.check_run) before anything is written
    if args.resume and not out.exists() and not args.quiet:
        print(f"{out} does not exist yet: nothing to resume, starting from the first stage", flush=True)
    if not args.quiet:
        for line in rod_model_lines(loaded.compiled.model):
            print(line, flush=True)
    try:
        return _run_and_report(args, loaded, out, golden_file)
    finally:
        lock.release()


def rod_model_lines(model) -> list[str]:
    """Which mechanical model each rod got and why, one line per kind ("rods a, b, ... (80): ...")."""
    groups: dict[str, list[str]] = {}
    for name, why in zip(model.rod_names, model.rod_model):
        groups.setdefault(why, []).append(name)
    out = []
    for why, names in groups.items():
        shown = ", ".join(names[:3]) + (", ..." if len(names) > 3 else "")
        out.append(f"rod{'s' if len(names) > 1 else ''} {shown} ({len(names)}): {why}")
    return out


HDF5_SUFFIXES = (".h5", ".hdf5", ".he5", ".hdf")


def _output_problem(out: Path, explicit: bool, scenario: str | None = None) -> str | None:
    """Why ``out`` cannot be the output file (None when it can), before anything is solved.

    Refused: a directory or device, the scenario file itself (also through a symlink), a name that is not
    an HDF5 file name, and an existing file that is not HDF5 (never overwritten: it is someone's data)."""
    import os

    from .store import is_hdf5, real_path

    if out.is_dir():
        return f"-o {out}: is a directory; give a file name, e.g. -o {out / 'run.h5'}"
    if out.exists() and not out.is_file():
        return f"-o {out}: exists and is not a regular file"
    if scenario is not None and out.exists() and os.path.exists(scenario) and os.path.samefile(out, scenario):
        instead = out.parent / (Path(scenario).stem + ".h5")
        return f"-o {out}: is the scenario file itself; give an HDF5 file name, e.g. -o {instead}"
    if out.suffix.lower() not in HDF5_SUFFIXES:
        return (f"-o {out}: not an HDF5 file name (the output is HDF5: give a name ending in .h5, e.g. "
                f"-o {out.with_suffix('.h5')})")
    if out.is_file() and out.stat().st_size and not is_hdf5(real_path(out)):
        return (f"-o {out}: exists and is not an HDF5 file; it would be overwritten, so nothing is run "
                f"(remove it or choose another name)")
    if explicit and not out.parent.is_dir():
        if out.parent.exists():
            return f"-o {out}: {out.parent} is not a directory"
        return f"-o {out}: the folder {out.parent} does not exist (create it first)"
    return None


def _solver_hint(stages) -> str | None:
    """Once per run: where a faster sparse solver than the installed ones exists for the largest of the
    stages' Newton systems (physics.linalg.faster_solver_hint), which sentence says so."""
    import numpy as np

    from physics import faster_solver_hint

    sizes = [3 * r.model.node_count - int(np.count_nonzero(r.supports.fixed)) + r.model.edge_count
             for r in stages if r.solver == "newton"]
    return faster_solver_hint(max(sizes)) if sizes else None


def _run_and_report(args, loaded, out: Path, golden_file: Path | None) -> int:
    from .runner import run

    tty = sys.stdout.isatty()

    def progress(ev) -> None:
        if args.quiet:
            return
        if ev.kind == "resumed":
            print(f"resuming {out}: {ev.index} stage(s) already done", flush=True)
        elif ev.kind == "stage_start" and tty:
            print(f"[{ev.index + 1}/{ev.stage_count}] {ev.name} ...", end="\r", flush=True)
        elif ev.kind == "increment" and tty:
            print(f"[{ev.index + 1}/{ev.stage_count}] {ev.name} increment {ev.increment}/{ev.increments}",
                  end="\r", flush=True)
        elif ev.kind == "stage_end":
            r = ev.result
            state = "converged" if r.converged else "FAILED"
            touching = (getattr(r, "clearance", None) or {}).get("contacts") or []
            contact = ("; in contact: " + ", ".join(f"{a}/{b}" for a, b, _ in touching[:4])
                       + (f" and {len(touching) - 4} more" if len(touching) > 4 else "")) if touching else ""
            print(f"[{ev.index + 1}/{ev.stage_count}] {ev.name}: {state}, {r.iterations} iterations, "
                  f"residual {r.residual:.2e}, {r.wall_s:.2f} s{contact}" + (" " * 10 if tty else ""), flush=True)

    def warn(ev) -> None:
        if ev.kind == "stage_end":  # warnings are printed even with --quiet
            for w in ev.result.warnings:
                print(f"warning: stage {ev.index} {ev.name!r}: {w}", file=sys.stderr, flush=True)

    finished = []

    def report(ev) -> None:
        if ev.kind == "stage_end":
            finished.append(ev.index)
        progress(ev)
        warn(ev)

    try:
        result = run(loaded, out, resume=args.resume, progress=report)
    except ScenarioError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_INVALID
    except KeyboardInterrupt:
        kept = bool(finished) or (args.resume and out.is_file())
        if not kept:
            print(f"\ninterrupted before a stage finished: {out} is unchanged", file=sys.stderr)
        else:
            print(f"\ninterrupted: finished stages are kept in {out} (marked incomplete); continue with\n"
                  f"  {resume_command(args, out)}", file=sys.stderr)
        return EXIT_INTERRUPTED
    if not args.quiet and result.stages:
        rows = [_stage_row(r.name, r.solver, r.converged, r.iterations, r.residual, r.wall_s, r.max_displacement,
                           r.max_reaction, r.max_utilisation,
                           (getattr(r, "clearance", None) or {}).get("gap"), r.max_design_utilisation,
                           r.checks.segments.counts() if r.checks is not None else None,
                           getattr(r, "buckling_factors", None)) for r in result.stages]
        print()
        print(_table(rows, STAGE_HEADER))
        hint = _solver_hint(result.stages)
        if hint:
            print(f"note: {hint}")
    if not result.ok:
        print(f"error: {result.message}", file=sys.stderr)
        print(f"stages up to the failure are kept in {out}", file=sys.stderr)
        return EXIT_FAILED
    print(f"wrote {out}")
    if golden_file is not None:
        return _check_golden(out, golden_file)
    return EXIT_OK


def resume_command(args, out: Path) -> str:
    """The command line that continues an interrupted run: the scenario, --resume, the output and every
    --set, --allow-files and --max-nodes given (shell-quoted)."""
    parts = ["run-scenario", str(args.scenario), "--resume", "-o", str(out)]
    for o in args.overrides:
        parts += ["--set", o]
    for a in getattr(args, "allow_files", None) or ():
        parts += ["--allow-files", str(a)]
    if args.max_nodes is not None:
        parts += ["--max-nodes", str(args.max_nodes)]
    return " ".join(shlex.quote(p) for p in parts)


def _check_golden(out: Path, golden_file: Path) -> int:
    from . import golden

    try:
        expected = golden.read(golden_file)
    except (OSError, ValueError) as e:
        print(f"error: --check: cannot read {golden_file}: {e}", file=sys.stderr)
        return EXIT_INVALID
    problems = golden.diff(golden.key_numbers(out), expected, golden.stage_scales(out))
    if problems:
        print(f"check FAILED: {len(problems)} difference(s) from {golden_file}:", file=sys.stderr)
        for line in problems:
            print(f"  {line}", file=sys.stderr)
        return EXIT_FAILED
    print(f"check passed: every stage matches {golden_file}")
    return EXIT_OK


if __name__ == "__main__":  # pragma: no cover
    sys.exit(run_scenario_main())
