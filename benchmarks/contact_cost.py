"""What contact costs: the same solves with contact on and off, and the share of contact in contact scenes.

Two measurements; the figures are medians of ``--repeat`` runs made in one run of this script (one
process, so the ratios compare like with like; each scenario run starts without the contact state a run
before it left: bodies, certificates, neighbour lists):

1. Scenes where nothing comes near (bundled scenarios whose bodies never touch): wall time per Newton
   iteration with contact on and off, and the CPU time of the Newton solves per iteration (steadier on a
   shared machine). The iterations are the same (the barrier is exactly zero beyond its reach), so the
   ratio is the overhead of showing that nothing is near (physics.contact's certificate, its broad phases
   and the collision filter's checks).
2. Contact scenes (tests/physics/test_contact.py's cases): the solve's wall time and the share of it spent in
   physics.contact (profiled, cumulative time of the module's functions).

    python benchmarks/contact_cost.py [--repeat 3] [--out results/contact_cost.csv]
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks._common import write_csv  # noqa: E402

NOTHING_NEAR = ["elastica.yaml", "cantilever.yaml", "spatial_elastica.yaml", "euler.yaml", "gridshell.yaml",
                "gridshell_erection.yaml", "catenary.yaml"]


def _run(name: str, contact: bool, folder: Path) -> tuple[float, float, int]:
    """(wall time of the stages' solves [s], CPU time of the Newton solves [s], Newton iterations)."""
    from physics import contact as contact_module, solvers, system as system_module
    from sequencer import store
    from sequencer.cli import run_scenario_main

    # a cold start: no bodies, certificates or neighbour lists kept from a run before
    system_module._BODIES_BY_INPUT.clear()
    contact_module._SHARED.clear()
    contact_module._STATIC.clear()
    # the process time of the Newton solves too: on a machine shared with other work the wall time of a
    # millisecond iteration varies by tens of per cent from run to run
    cpu = [0.0]
    newton, settings = solvers.SOLVERS["newton"]

    def timed(*args, **kwargs):
        t0 = time.process_time()
        try:
            return newton(*args, **kwargs)
        finally:
            cpu[0] += time.process_time() - t0

    solvers.SOLVERS["newton"] = (timed, settings)
    try:
        out = folder / f"{Path(name).stem}_{contact}.h5"
        rc = run_scenario_main([name, "-o", str(out), "--quiet", "--set", f"contact.enabled={str(contact).lower()}"])
    finally:
        solvers.SOLVERS["newton"] = (newton, settings)
    if rc not in (0, 1):
        raise RuntimeError(f"{name}: run-scenario exited {rc}")
    _, infos = store.read_run(out)
    return (sum(float(i.attrs["wall_s"]) for i in infos), cpu[0], sum(int(i.attrs["iterations"]) for i in infos))


def nothing_near(repeat: int) -> list[dict]:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in NOTHING_NEAR:
            times = {True: [], False: []}
            cpus = {True: [], False: []}
            its = {}
            for _ in range(repeat):
                for contact in (False, True):
                    wall, cpu, n = _run(name, contact, Path(tmp))
                    times[contact].append(wall)
                    cpus[contact].append(cpu)
                    its[contact] = n
            on, off = statistics.median(times[True]), statistics.median(times[False])
            per_on, per_off = on / max(its[True], 1), off / max(its[False], 1)
            cpu_on = statistics.median(cpus[True]) / max(its[True], 1)
            cpu_off = statistics.median(cpus[False]) / max(its[False], 1)
            rows.append({"case": name, "iterations_on": its[True], "iterations_off": its[False],
                         "ms_per_iteration_on": round(1e3 * per_on, 3), "ms_per_iteration_off": round(1e3 * per_off, 3),
                         "overhead": round(per_on / per_off - 1.0, 3),
                         "cpu_ms_per_iteration_on": round(1e3 * cpu_on, 3),
                         "cpu_ms_per_iteration_off": round(1e3 * cpu_off, 3),
                         "cpu_overhead": round(cpu_on / cpu_off - 1.0, 3)})
    return rows


def _contact_share(fn) -> tuple[float, float]:
    prof = cProfile.Profile()
    t0 = time.perf_counter()
    prof.enable()
    fn()
    prof.disable()
    wall = time.perf_counter() - t0
    stats = pstats.Stats(prof)
    # time spent in physics.contact: the cumulative time of its functions over the calls that come from
    # outside the module (calls within it are inside those already)
    share = 0.0
    for (file, _, func), (_, _, _, _, callers) in stats.stats.items():
        if file.endswith("physics/contact.py"):
            share += sum(ct for caller, (_, _, _, ct) in callers.items() if not caller[0].endswith("physics/contact.py"))
    return wall, share / stats.total_tt if stats.total_tt else 0.0


def contact_scenes(repeat: int) -> list[dict]:
    sys.path.insert(0, str(ROOT / "tests" / "physics"))
    import test_contact as cases  # the test file's scenes, run as they are tested

    scenes = {
        "crossing rods pressed together": lambda: cases._crossing(),
        "strip lifted off the ground": lambda: cases.test_heavy_strip_lifted_off_the_ground(100),
        "rope over a drum with friction": cases.test_capstan_friction_holds_exp_mu_theta,
        "rod turned four times (self-contact)": lambda: cases.test_twisted_rod_keeps_its_turns_only_as_a_solid(True),
    }
    rows = []
    for name, fn in scenes.items():
        walls = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            fn()
            walls.append(time.perf_counter() - t0)
        _, share = _contact_share(fn)
        rows.append({"case": name, "wall_s": round(statistics.median(walls), 3), "contact_share": round(share, 3)})
    return rows


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--out", default=str(ROOT / "results" / "contact_cost.csv"))
    args = p.parse_args(argv)
    rows = nothing_near(args.repeat)
    print(f"{'scene (nothing near)':28s} {'its on/off':>11s} {'ms/it on':>9s} {'ms/it off':>9s} {'overhead':>8s} "
          f"{'cpu on':>7s} {'cpu off':>7s} {'cpu over':>8s}")
    for r in rows:
        print(f"{r['case']:28s} {r['iterations_on']:>5d}/{r['iterations_off']:<5d} {r['ms_per_iteration_on']:9.3f} "
              f"{r['ms_per_iteration_off']:9.3f} {100 * r['overhead']:7.0f}% {r['cpu_ms_per_iteration_on']:7.3f} "
              f"{r['cpu_ms_per_iteration_off']:7.3f} {100 * r['cpu_overhead']:7.0f}%")
    scenes = contact_scenes(args.repeat)
    print(f"\n{'contact scene':40s} {'wall_s':>7s} {'in contact':>10s}")
    for r in scenes:
        print(f"{r['case']:40s} {r['wall_s']:7.3f} {100 * r['contact_share']:9.0f}%")
    columns = ["case", "iterations_on", "iterations_off", "ms_per_iteration_on", "ms_per_iteration_off", "overhead",
               "cpu_ms_per_iteration_on", "cpu_ms_per_iteration_off", "cpu_overhead", "wall_s", "contact_share"]
    write_csv(Path(args.out), rows + scenes, columns)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
