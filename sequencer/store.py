"""HDF5 stage histories: the only module that imports h5py.

Layout::

    /                       attrs: scenario (YAML text as run), scenario_sha256, version, created, complete
    /model/                 node_positions0 (n,3) [m], node_mass (n,) [kg], rod_names (r,), rod_nodes (r,kmax)
                            padded with -1, bar_nodes (m,2), bar_rest_length (m,), bar_area (m,) [m2],
                            hinge_nodes (h,3), hinge_section_modulus (h,) [m3] (I / c), hinge_strength (h,) [Pa]
                            (NaN where the material has none), rod_model (r,) (which model each rod got);
                            with framed rods also edge_nodes (t,2), edge_director0 (t,3), hinge_framed (h,),
                            rod_framed (r,), rod_width (r,) [m] (the section width, for ribbons),
                            hinge_rest_strain (h,3) (rest kappa1, kappa2, twist: the rest shape, for cut files)
    /stages/NN_<name>/      attrs: name, index, solver, converged, reason, iterations, residual, wall_s,
                            increments, passed, failures, complete (set last), warnings (the sentences the
                            console printed, one a line), settings (JSON: every option of the stage's solver
                            settings as resolved, defaults included; read with read_stage_settings);
                            stability ("stable", "mechanism", "unstable"), lowest_eigenvalues [N/m] of the
                            free Hessian (empty when stable with a margin), stability_threshold [N/m] (the
                            neutral band), stability_mode (the mode in words) for Newton stages
        frames/positions    (F,n,3) [m] chunked, gzip;  frames/iteration (F,);  frames/increment (F,)
        frames/axial_force  (F,m) [N], frames/bending_moment (F,h) [N m]: member forces of each frame
        history/residual    (iterations,);  history/kinetic_energy (explicit solvers);  history/increment_end
        final/positions (n,3) [m], final/reactions (n,3) [N], final/axial_force (m,) [N],
        final/bending_moment (h,) [N m] (for framed rods the resultant of both axes),
        final/hinge_utilisation (h,) (normal stress |N|/A + |M|/W over strength; NaN without a strength),
        final/joint_moment (k,3), final/joint_utilisation (k,) at rigid frame joints (framed splices), if any,
        final/rod_axial_stress (r,) [Pa] (mean N/A over each rod's segments), final/rod_bending_stress (r,)
                            [Pa] (peak |M1|/W1 + |M2|/W2), final/rod_class (r,) (codes into attrs
                            segment_classes: bending, tensile, compressive; attrs segment_counts (JSON),
                            segment_ratio (the threshold, physics.design.BENDING_RATIO))
        final/hinge_design_utilisation (h,), hinge_design_interaction (h,), hinge_design_torsion (h,),
                            bar_design_utilisation (m,), joint_design_utilisation (k,): EN 1995-1-1 design
                            utilisation (physics.design), with attrs design_duration, max_design_utilisation,
                            design_governing; only where a material gives design data
        final/mode (rows,3) the first eigenvector of a state that is not stable (node displacements, then a
                            framed rod's director turns l theta in the first column), scaled to max 1
        final/buckling_modes (k,rows,3) the modes of attrs buckling_factors (the stage's lowest linear buckling
                            factors, ascending; stages with ``buckling: true`` or a buckling_factor expectation)
        final/clamp_moment (c,) [N m] (the bending moment at each clamp, supports/clamp_nodes order; stages
                            with clamps only)
        final/director (t,3), final/hinge_moment (h,3) [N m] (about the weak and strong axes, and the
                            torque), frames/director (F,t,3), supports/clamp_normal (c,3), supports/fork_nodes:
                            only for models with framed rods (older files lack them and stay readable)
        supports/fixed (n,3), supports/target (n,3) [m], supports/clamp_nodes (c,2), supports/clamp_tangent (c,3)
        loads/force (n,3) [N], loads/gravity (3,) [m/s2], loads/moment_nodes (k,), loads/moment (k,3) [N m] (if any)
        model/bar_nodes, bar_rest_length, bar_active, bar_tension_only, link_nodes, link_active  (as in the stage)
        model/joint_nodes (k,4) (A, B, B2, C of each rigid frame joint, in final/joint_* order), if any

A stage group is written in one go after the stage finished and its
``complete`` attribute is set last: an interrupted run leaves every finished
stage readable and the root ``complete`` false.

Safe writing. A run writes a private working file beside the target
(``.NAME.PID.part``); after each finished stage (and at the end) it is
closed, copied to ``.NAME.PID.snap``, synced and renamed over the target
(``os.replace``, atomic on POSIX), then reopened. So the target is always
either the previous result or a complete snapshot of this run; a reader that
holds the old file open keeps reading the old file; a crash leaves at worst a
stale dot-file. One writer per target: ``.NAME.lock`` beside it is locked
(``fcntl.flock``) for the whole run, and a second writer is refused with
:class:`sequencer.errors.OutputError` naming the process that holds it.
Paths are resolved first (symlinks followed): the lock, the working file
and the rename act on the real file, so two spellings of one file (a
symlink) share one lock and a symlinked target stays a symlink. Whoever
takes the lock afresh removes the working files (``.NAME.*.part``,
``.snap``) a killed run left: their owner cannot be alive, since it would
hold the lock. The writer opens its private working file without HDF5's
own file locking, so a reader that opens it anyway cannot make the writer's
next reopen fail; readers should read the published target. A write that
fails (a full disk) is an :class:`OutputError` naming the file, the target
keeping its last snapshot.
Resuming copies the target to the working file first, after
:func:`check_run` found every kept stage whole.
Datasets hold no times (``track_times=False``), so the same scenario gives
identical datasets; only the ``created`` and ``wall_s`` attributes differ.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from .errors import OutputError

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no locking
    fcntl = None  # type: ignore[assignment]

_STR = h5py.string_dtype()


def _ds(group, name: str, data, compress: bool = False) -> None:
    arr = np.asarray(data)
    kw: dict[str, Any] = {"track_times": False}
    if compress and arr.size:
        kw.update(chunks=(1,) + arr.shape[1:] if arr.ndim >= 2 else True, compression="gzip",
                  compression_opts=4, shuffle=True)
    if arr.dtype.kind in "UO":
        group.create_dataset(name, data=np.asarray(arr, dtype=object), dtype=_STR, **{"track_times": False})
    else:
        group.create_dataset(name, data=arr, **kw)


def stage_key(index: int, name: str) -> str:
    return f"{index:02d}_{name}"


_HELD: dict[str, list] = {}
"""Locks this process holds: {resolved target: [fd, count]} (re-entrant: the CLI locks, then the writer)."""


def _lock_path(path: Path) -> Path:
    return path.with_name(f".{path.name}.lock")


def real_path(path: str | Path) -> Path:
    """The file a path names: absolute, symlinks followed (also a dangling one's target)."""
    return Path(os.path.realpath(path))


def _remove_stale(real: Path) -> list[Path]:
    """Remove the working files (``.NAME.PID.part`` / ``.snap``) of earlier writers of ``real``.

    Called by the holder of a fresh lock: every writer holds the lock while it has working files, so
    theirs are left by killed runs. Returns the files removed."""
    gone = []
    try:
        names = os.listdir(real.parent)
    except OSError:
        return gone
    head = f".{real.name}."
    for n in names:
        if not n.startswith(head) or not (n.endswith(".part") or n.endswith(".snap")):
            continue
        if not n[len(head):-5].isdigit():  # only NAME.PID.part: not another file's working files
            continue
        try:
            os.unlink(real.parent / n)
            gone.append(real.parent / n)
        except OSError:
            pass
    return gone


def _write_error(path, e: OSError) -> OutputError:
    return OutputError(path, f"cannot write: {e.strerror or e}"
                       + (" (the disk is full)" if getattr(e, "errno", None) == 28 else "")
                       + "; the file keeps the stages written before")


class OutputLock:
    """Exclusive lock of one output file for one writer (re-entrant within a process).

    ``acquire`` raises :class:`OutputError` at once (no waiting) when another
    process writes the same file, and ``OSError`` when the lock file beside it cannot be made or written
    (a read-only folder, a full disk: nothing of it is left). The lock file is removed on release.
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.real = real_path(self.path)  # one lock per file, whatever its spelling (a symlink)
        self.key = str(self.real)
        self.held = False
        self.removed: list[Path] = []
        """Stale working files of killed runs removed when the lock was taken."""

    def acquire(self) -> "OutputLock":
        if self.held:
            return self
        if self.key in _HELD:
            _HELD[self.key][1] += 1
            self.held = True
            return self
        if fcntl is None:  # pragma: no cover
            _HELD[self.key] = [-1, 1]
            self.held = True
            return self
        lock = _lock_path(self.real)
        while True:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                try:
                    holder = os.read(fd, 64).decode(errors="replace").strip()
                except OSError:
                    holder = ""
                os.close(fd)
                raise OutputError(self.path, "another run is writing this file"
                                  + (f" (process {holder})" if holder else "")
                                  + "; wait for it to finish or choose another output file") from None
            try:  # the lock file may have been removed by its last holder meanwhile: lock the current one
                same = os.path.samestat(os.fstat(fd), os.stat(lock))
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        try:
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
        except OSError:
            try:
                os.unlink(lock)
            except OSError:
                pass
            os.close(fd)
            raise
        _HELD[self.key] = [fd, 1]
        self.held = True
        self.removed = _remove_stale(self.real)
        return self

    def release(self) -> None:
        if not self.held:
            return
        self.held = False
        entry = _HELD[self.key]
        entry[1] -= 1
        if entry[1] > 0:
            return
        del _HELD[self.key]
        fd = entry[0]
        if fd >= 0:
            try:
                os.unlink(_lock_path(self.real))
            except OSError:
                pass
            os.close(fd)

    def __enter__(self) -> "OutputLock":
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()


_STAGE_DATASETS = ("final/positions", "final/reactions", "final/axial_force", "final/bending_moment",
                   "supports/fixed", "supports/target", "loads/force", "loads/gravity", "model/bar_rest_length",
                   "frames/positions", "history/residual")
_STAGE_ATTRS = ("name", "index", "solver", "converged", "reason", "iterations", "residual", "passed")
_MODEL_DATASETS = ("node_positions0", "node_mass", "rod_names", "rod_nodes", "bar_nodes", "bar_rest_length",
                   "hinge_nodes")


def check_run(path: str | Path) -> None:
    """Raise :class:`OutputError` unless ``path`` is a whole run file: a run-scenario root, its model and
    every stage marked complete with all its attributes and datasets, each readable to the end."""
    path = Path(path)
    if not path.is_file():
        raise OutputError(path, "not a regular file")
    if not h5py.is_hdf5(str(path)):
        raise OutputError(path, "not an HDF5 file")
    try:
        with h5py.File(path, "r") as f:
            missing = [k for k in ("scenario", "scenario_sha256", "complete") if k not in f.attrs]
            if missing or "model" not in f or "stages" not in f:
                raise OutputError(path, "not a run written by run-scenario (no scenario attributes, model or "
                                        "stages)")
            for k in _MODEL_DATASETS:
                if not isinstance(f["model"].get(k), h5py.Dataset):
                    raise OutputError(path, f"damaged: /model/{k} is missing")
                f["model"][k][()]
            for key in f["stages"]:
                g = f["stages"][key]
                if not g.attrs.get("complete", False):
                    continue  # an unfinished stage is dropped on resume
                for k in _STAGE_ATTRS:
                    if k not in g.attrs:
                        raise OutputError(path, f"damaged: stage {key} lacks its attribute {k!r}")
                for k in _STAGE_DATASETS:
                    if not isinstance(g.get(k), h5py.Dataset):
                        raise OutputError(path, f"damaged: stage {key} lacks its dataset {k}")

                def read(name, obj):
                    if isinstance(obj, h5py.Dataset):
                        obj[()]
                g.visititems(read)
    except OutputError:
        raise
    except Exception as e:  # noqa: BLE001 - h5py raises OSError, KeyError, RuntimeError... on damaged files
        raise OutputError(path, f"damaged or unreadable HDF5 file ({type(e).__name__}: {e})") from None


def _stage_attrs(a, r) -> None:
    """A stage's attributes: its solve (reason, iterations, ...), key figures, snap, warnings, settings,
    stability verdict and clearance."""
    for k in ("name", "index", "solver", "converged", "reason", "iterations", "residual", "wall_s",
              "increments", "passed"):
        a[k] = getattr(r, k)
    a["failures"] = "\n".join(r.failures)
    a["max_displacement"] = r.max_displacement
    a["max_reaction"] = r.max_reaction
    a["max_utilisation"] = r.max_utilisation
    a["snapped"] = int(getattr(r, "snapped", 0))  # the increment that snapped through, 0: none
    if getattr(r, "limit_kind", ""):  # a limit point or bifurcation passed: its stage load factor
        a["limit_load_factor"] = float(r.limit_factor)
        a["limit_kind"] = r.limit_kind
    if getattr(r, "snap_reason", ""):
        a["snap_reason"] = r.snap_reason
    a["warnings"] = "\n".join(getattr(r, "warnings", ()) or ())
    a["settings"] = json.dumps(getattr(r, "settings", {}) or {}, sort_keys=True)
    if getattr(r, "stability", ""):  # which equilibrium (physics.stability): verdict, lowest eigenvalues [N/m]
        a["stability"] = r.stability
        a["lowest_eigenvalues"] = np.asarray(r.lowest_eigenvalues, float)
        a["stability_threshold"] = float(r.stability_threshold)
        if r.stability_words:
            a["stability_mode"] = r.stability_words
    c = getattr(r, "clearance", None)
    if c is not None:  # the smallest gap between bodies [m] (inf: nothing near) and where, as JSON
        a["min_clearance"] = float(c["gap"])
        a["clearance"] = json.dumps({k: v for k, v in c.items() if k != "gap"})


def _checks(fi, a, checks) -> None:
    """The engineering checks of a stage (sequencer.checks, physics.design): per rod its mean axial stress,
    peak bending stress and class (bows and strings), and the EN 1995-1-1 design utilisation beside the
    characteristic one."""
    seg = checks.segments  # per rod: mean axial stress, peak bending stress, class (bows and strings)
    _ds(fi, "rod_axial_stress", seg.rod_axial_stress)
    _ds(fi, "rod_bending_stress", seg.rod_bending_stress)
    _ds(fi, "rod_class", seg.rod_class)
    a["segment_classes"] = ",".join(seg.names)
    a["segment_counts"] = json.dumps(seg.counts())
    a["segment_ratio"] = float(seg.ratio)
    des = checks.design
    if des is not None:  # EN 1995-1-1 design utilisation, beside the characteristic one
        a["design_duration"] = des.duration
        a["max_design_utilisation"] = des.max_utilisation
        a["design_governing"] = des.governing
        _ds(fi, "hinge_design_utilisation", des.hinge_utilisation)
        _ds(fi, "hinge_design_interaction", des.hinge_interaction)
        _ds(fi, "hinge_design_torsion", des.hinge_torsion)
        _ds(fi, "bar_design_utilisation", des.bar_utilisation)
        if des.joint_utilisation.size:
            _ds(fi, "joint_design_utilisation", des.joint_utilisation)


def _supports_loads_model(g, r) -> None:
    """A stage's supports (with its obstacles), loads and the model arrays that change between stages."""
    s = g.create_group("supports")
    sup = r.supports
    _ds(s, "fixed", sup.fixed)
    _ds(s, "target", sup.target)
    _ds(s, "clamp_nodes", sup.clamp_nodes)
    _ds(s, "clamp_tangent", sup.clamp_tangent)
    if r.model.framed:
        _ds(s, "clamp_normal", sup.clamp_normal)
        _ds(s, "fork_nodes", sup.fork_nodes)
    obstacles = getattr(sup, "obstacles", ())
    if obstacles:  # rigid contact partners: kind 0 plane, 1 cylinder, 2 box (physics.contact.Obstacle)
        kinds = {"plane": 0, "cylinder": 1, "box": 2}
        _ds(s, "obstacle_kind", np.array([kinds[o.kind] for o in obstacles], np.int64))
        _ds(s, "obstacle_point", np.array([o.point for o in obstacles], float))
        _ds(s, "obstacle_normal", np.array([o.normal for o in obstacles], float))
        _ds(s, "obstacle_radius", np.array([o.radius for o in obstacles], float))
        _ds(s, "obstacle_half_size", np.array([o.half_size for o in obstacles], float))
        _ds(s, "obstacle_axes", np.array([o.axes for o in obstacles], float))
    lo = g.create_group("loads")
    _ds(lo, "force", r.loads.force)
    _ds(lo, "gravity", r.loads.gravity)
    if getattr(r.loads, "moment_count", 0):  # moments at rod ends [N m] (physics.terms.moments)
        _ds(lo, "moment_nodes", r.loads.moment_nodes)
        _ds(lo, "moment", r.loads.moment)
    m = g.create_group("model")
    for k in ("bar_nodes", "bar_rest_length", "bar_active", "bar_tension_only", "link_nodes", "link_active",
              "node_mass"):
        _ds(m, k, getattr(r.model, k))
    if r.model.joint_count:  # rigid frame joints (A, B, B2, C): which rods are spliced, where joint values sit
        _ds(m, "joint_nodes", r.model.joint_nodes)


class RunWriter:
    """Writes a run stage by stage. ``keep_stages``: resume, keeping that many stages of an existing file.

    The target is replaced atomically by a snapshot after every stage (see the module docstring);
    raises :class:`OutputError` when another process writes the same file or the target cannot be
    written or resumed.
    """

    def __init__(self, path: str | Path, *, scenario_text: str, sha256: str, version: str, model,
                 keep_stages: int | None = None):
        self.path = Path(path)
        self.f = None
        if self.path.exists() and not self.path.is_file():
            raise OutputError(self.path, "exists and is not a regular file (a directory or a device)")
        if keep_stages is None:
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as e:
                raise OutputError(self.path, f"cannot create its folder: {e.strerror or e}") from None
        try:
            self.lock = OutputLock(self.path).acquire()
        except OSError as e:
            raise OutputError(self.path, f"cannot write the lock beside it: {e.strerror or e}") from None
        self.real = self.lock.real  # write through a symlink to its target, never replace the link
        self.work = self.real.with_name(f".{self.real.name}.{os.getpid()}.part")
        try:
            self._open(scenario_text, sha256, version, model, keep_stages)
        except OutputError:
            self.close()
            raise
        except OSError as e:  # a full disk while writing the header
            self.close()
            raise _write_error(self.path, e) from None
        except BaseException:
            self.close()
            raise

    def _open(self, scenario_text, sha256, version, model, keep_stages) -> None:
        if keep_stages is None:
            try:
                self.f = h5py.File(self.work, "w", track_order=True, locking=False)
            except OSError as e:
                raise OutputError(self.path, f"cannot write here: {e}") from None
            a = self.f.attrs
            a["scenario"] = scenario_text
            a["scenario_sha256"] = sha256
            a["version"] = version
            a["created"] = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
            a["complete"] = False
            g = self.f.create_group("model")
            _ds(g, "node_positions0", model.node_position0)
            _ds(g, "node_mass", model.node_mass)
            _ds(g, "rod_names", np.array(model.rod_names, dtype=object))
            _ds(g, "rod_nodes", model.rod_nodes_padded())
            _ds(g, "bar_nodes", model.bar_nodes)
            _ds(g, "bar_rest_length", model.bar_rest_length)
            _ds(g, "bar_rod", model.bar_rod)
            _ds(g, "hinge_nodes", model.hinge_nodes)
            _ds(g, "hinge_rod", model.hinge_rod)
            _ds(g, "bar_area", model.bar_area)
            _ds(g, "hinge_section_modulus", model.hinge_section_modulus)
            _ds(g, "hinge_strength", model.hinge_strength)
            _ds(g, "rod_model", np.array(model.rod_model, dtype=object))
            if model.framed:  # rods with a material frame: frame edges, their directors, section widths
                _ds(g, "edge_nodes", model.edge_nodes)
                _ds(g, "edge_director0", model.edge_director0)
                _ds(g, "hinge_framed", model.hinge_framed)
                _ds(g, "rod_framed", model.rod_framed)
                _ds(g, "rod_width", model.rod_width)
                _ds(g, "hinge_rest_strain", model.hinge_rest_strain)
            self.f.create_group("stages", track_order=True)
        else:
            check_run(self.path)
            try:
                shutil.copyfile(self.real, self.work)
            except OSError as e:
                raise _write_error(self.path, e) from None
            self.f = h5py.File(self.work, "r+", locking=False)
            stages = self.f["stages"]
            for key in list(stages):
                if not stages[key].attrs.get("complete", False) or int(stages[key].attrs["index"]) >= keep_stages:
                    del stages[key]
            self.f.attrs["complete"] = False
        self.f.flush()

    def write_stage(self, r) -> None:
        """Write one finished stage (a sequencer.runner.StageResult) as a complete group.

        Raises :class:`OutputError` when it cannot be written (a full disk); the target keeps the stages
        published before."""
        try:
            self._write_stage(r)
        except OSError as e:
            raise _write_error(self.path, e) from None
        self.publish()

    def _write_stage(self, r) -> None:
        g = self.f["stages"].create_group(stage_key(r.index, r.name))
        a = g.attrs
        _stage_attrs(a, r)
        fr = g.create_group("frames")
        _ds(fr, "positions", r.frames_positions, compress=True)
        _ds(fr, "iteration", r.frames_iteration)
        _ds(fr, "increment", r.frames_increment)
        if getattr(r, "frames_axial_force", None) is not None:
            _ds(fr, "axial_force", r.frames_axial_force, compress=True)
            _ds(fr, "bending_moment", r.frames_bending_moment, compress=True)
        h = g.create_group("history")
        for k, v in r.history.items():
            _ds(h, k, v)
        fi = g.create_group("final")
        _ds(fi, "positions", r.final_positions)
        _ds(fi, "reactions", r.reactions)
        _ds(fi, "axial_force", r.axial_force)
        _ds(fi, "bending_moment", r.bending_moment)
        if getattr(r, "clamp_moment", None) is not None and np.size(r.clamp_moment):
            _ds(fi, "clamp_moment", r.clamp_moment)  # (c,) [N m], in supports/clamp_nodes order
        if getattr(r, "contact_force", None) is not None:
            _ds(fi, "contact_force", r.contact_force)  # (n, 3) [N] force contact exerts on each node
        if getattr(r, "hinge_utilisation", None) is not None:
            _ds(fi, "hinge_utilisation", r.hinge_utilisation)  # (axial + bending stress) / strength
        if getattr(r, "joint_moment", None) is not None:  # rigid frame joints (splices of framed rods)
            _ds(fi, "joint_moment", r.joint_moment)
            _ds(fi, "joint_utilisation", r.joint_utilisation)
        if getattr(r, "checks", None) is not None:  # engineering checks (sequencer.checks, physics.design)
            _checks(fi, a, r.checks)
        if getattr(r, "mode", None) is not None:  # the first mode of a state that is not stable (rows, 3)
            _ds(fi, "mode", r.mode)
        if getattr(r, "buckling_factors", None) is not None:  # linear buckling (physics.stability.buckling)
            a["buckling_factors"] = np.asarray(r.buckling_factors, float)
            if r.buckling_note:
                a["buckling_note"] = r.buckling_note
            if r.buckling_modes is not None and len(r.buckling_modes):
                _ds(fi, "buckling_modes", r.buckling_modes)
        if getattr(r, "final_director", None) is not None:  # rods with a material frame
            _ds(fi, "director", r.final_director)
            _ds(fi, "hinge_moment", r.hinge_moment)
            if r.frames_director is not None:
                _ds(fr, "director", r.frames_director, compress=True)
        _supports_loads_model(g, r)
        a["complete"] = True

    def finish(self) -> None:
        try:
            self.f.attrs["complete"] = True
        except OSError as e:
            raise _write_error(self.path, e) from None
        self.publish()

    def publish(self) -> None:
        """Replace the target by a snapshot of the working file (closed, copied, synced, renamed).

        Through a symlink the link's target is replaced (the link stays). A failed write (a full disk)
        leaves the target as it was and raises :class:`OutputError`."""
        snap = self.real.with_name(f".{self.real.name}.{os.getpid()}.snap")
        try:
            self.f.close()
            shutil.copyfile(self.work, snap)
            with open(snap, "rb+") as fh:
                os.fsync(fh.fileno())
            os.replace(snap, self.real)
        except OSError as e:
            raise _write_error(self.path, e) from None
        finally:
            if snap.exists():
                snap.unlink()
        self.f = h5py.File(self.work, "r+", locking=False)

    def close(self) -> None:
        """Close and remove the working file (the target keeps the last snapshot) and release the lock."""
        try:
            if self.f is not None and self.f.id.valid:
                self.f.close()
        except OSError:  # a full disk fails the flush on close: the working file is removed anyway
            pass
        finally:
            try:
                self.work.unlink()
            except (FileNotFoundError, AttributeError):
                pass
            self.lock.release()


@dataclass
class StageInfo:
    key: str
    attrs: dict


class DamagedRunError(OutputError, OSError):
    """A run file that cannot be read: not HDF5, damaged (a flipped bit, a truncation) or not written by
    run-scenario. An :class:`OutputError` (exit code 2 in the CLIs) naming the file and what is wrong, and
    an ``OSError`` for callers that treat unreadable files as missing."""


#: Stage attributes a reader relies on (besides ``complete``).
READ_STAGE_ATTRS = _STAGE_ATTRS + ("wall_s", "max_displacement", "max_reaction")

_ATTR_KINDS = {"name": "str", "solver": "str", "reason": "str", "index": "int", "iterations": "int",
               "converged": "bool", "passed": "bool", "residual": "float", "wall_s": "float",
               "max_displacement": "float", "max_reaction": "float"}
"""What each of :data:`READ_STAGE_ATTRS` must be (an altered file is refused, not read as a wrong number)."""


def _attr_kind_ok(value, kind: str) -> bool:
    if kind == "str":
        return isinstance(value, str)
    if kind == "bool":
        return isinstance(value, bool)
    if kind == "int":
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _a(word: str) -> str:
    return f"{'an' if word[:1] in 'aeiou' else 'a'} {word}"


def _bad_stage_attrs(a: dict) -> list[str]:
    """The attributes of :data:`READ_STAGE_ATTRS` in ``a`` that are not of their kind, as "index (a str
    where an int is expected)"."""
    out = []
    for k in READ_STAGE_ATTRS:
        kind = _ATTR_KINDS.get(k)
        if kind and not _attr_kind_ok(a[k], kind):
            got = f"an array of shape {a[k].shape}" if isinstance(a[k], np.ndarray) else _a(type(a[k]).__name__)
            out.append(f"{k} ({got} where {_a(kind)} is expected)")
    return out


@contextlib.contextmanager
def _reading(path):
    """Turn h5py's errors on a damaged or foreign file into :class:`DamagedRunError` naming ``path``."""
    try:
        yield
    except OutputError:
        raise
    except KeyError as e:  # h5py: a missing object, or one whose header is damaged
        raise DamagedRunError(path, f"damaged, or not a whole run written by run-scenario "
                                    f"({e.args[0] if e.args else e})") from None
    except Exception as e:  # noqa: BLE001 - h5py raises OSError, RuntimeError, ValueError... on damaged files
        raise DamagedRunError(path, f"damaged or unreadable HDF5 file ({type(e).__name__}: {e})") from None


def working_file_of(path: str | Path) -> str | None:
    """The published file's name when ``path`` is a writer's private working file (``.NAME.PID.part`` or
    ``.snap``), else None."""
    name = Path(path).name
    for tail in (".part", ".snap"):
        if name.startswith(".") and name.endswith(tail):
            stem, _, pid = name[1:-len(tail)].rpartition(".")
            if stem and pid.isdigit():
                return stem
    return None


def _open_run(path: str | Path):
    path = Path(path)
    if not path.is_file():
        raise DamagedRunError(path, "no such file" if not path.exists() else "not a regular file")
    published = working_file_of(path)
    if published is not None:  # written to while it is read: read the published snapshot instead
        raise DamagedRunError(path, f"the private working file of a run (in progress or killed); read the "
                                    f"published file {path.with_name(published)}")
    if not h5py.is_hdf5(str(path)):
        raise DamagedRunError(path, "not an HDF5 file")
    return h5py.File(path, "r")


def read_run(path: str | Path) -> tuple[dict, list[StageInfo]]:
    """(root attrs, complete stages in order) of a stored run.

    Raises :class:`DamagedRunError` when ``path`` is not HDF5, damaged, or not a run (no ``stages`` group,
    or a complete stage that lacks one of :data:`READ_STAGE_ATTRS` or holds one of another kind: a string
    index, an array residual).
    """
    with _reading(path), _open_run(path) as f:
        attrs = {k: _py(v) for k, v in f.attrs.items()}
        if not isinstance(f.get("stages"), h5py.Group):
            raise DamagedRunError(path, "not a run written by run-scenario (no /stages group)")
        stages = []
        for key in f["stages"]:
            a = {k: _py(v) for k, v in f["stages"][key].attrs.items()}
            if a.get("complete"):
                missing = [k for k in READ_STAGE_ATTRS if k not in a]
                if missing:
                    raise DamagedRunError(path, f"damaged: stage {key} lacks the attribute"
                                                f"{'s' if len(missing) > 1 else ''} {', '.join(missing)}")
                bad = _bad_stage_attrs(a)
                if bad:
                    raise DamagedRunError(path, f"damaged or altered: stage {key} has the attribute"
                                                f"{'s' if len(bad) > 1 else ''} {'; '.join(bad)}")
                stages.append(StageInfo(key, a))
    stages.sort(key=lambda s: s.attrs["index"])
    return attrs, stages


def read_stage_settings(path: str | Path, key: str) -> dict | None:
    """The resolved solver settings of one stage ({"tol": 1e-08, "max_iter": 100, ...}, every option the
    solve used, defaults included), or None for a file written before they were stored
    (:class:`DamagedRunError` when the file is unreadable or the stored text is not a JSON mapping)."""
    with _reading(path), _open_run(path) as f:
        text = _py(f["stages"][key].attrs.get("settings", ""))
    if not text:
        return None
    try:
        out = json.loads(text)
    except ValueError:
        out = None
    if not isinstance(out, dict):
        raise DamagedRunError(path, f"damaged: stage {key} has unreadable settings")
    return out


def read_stage(path: str | Path, key: str) -> dict[str, np.ndarray]:
    """Every dataset of one stage as {"final/positions": array, ...} (:class:`DamagedRunError` when unreadable)."""
    out: dict[str, np.ndarray] = {}
    with _reading(path), _open_run(path) as f:
        g = f["stages"][key]

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                out[name] = obj[()]
        g.visititems(visit)
    return out


def read_model(path: str | Path) -> dict[str, np.ndarray]:
    """The /model datasets (:class:`DamagedRunError` when unreadable)."""
    with _reading(path), _open_run(path) as f:
        return {k: f["model"][k][()] for k in f["model"]}


def dataset_shapes(path: str | Path) -> dict[str, tuple[tuple[int, ...], str]]:
    """{"/stages/01_buckle/frames/positions": (shape, dtype name), ...} of every dataset, without reading data."""
    out: dict[str, tuple[tuple[int, ...], str]] = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                out["/" + name] = (tuple(int(d) for d in obj.shape), obj.dtype.name)
        f.visititems(visit)
    return out


def read_datasets(path: str | Path, names: list[str]) -> dict[str, np.ndarray]:
    """The named datasets ("/stages/01_buckle/final/positions", ...); missing ones are left out."""
    out: dict[str, np.ndarray] = {}
    with h5py.File(path, "r") as f:
        for name in names:
            obj = f.get(name)
            if isinstance(obj, h5py.Dataset):
                out[name] = obj[()]
    return out


def write_arrays(path: str | Path, datasets: dict[str, np.ndarray], attrs: dict | None = None) -> Path:
    """Write a small derived HDF5 file (a review sidecar, never a run file): ``{"/stages/00_x/final/corners":
    array, ...}`` (groups created; arrays of 2 or more dimensions chunked and gzipped) and root ``attrs``.

    Written to ``.NAME.PID.part`` beside it and renamed over ``path``, so a reader sees the old or the new
    file whole. Raises :class:`OutputError` when it cannot be written.
    """
    path = Path(path)
    work = path.with_name(f".{path.name}.{os.getpid()}.part")
    try:
        with h5py.File(work, "w", track_order=True) as f:
            for k, v in (attrs or {}).items():
                f.attrs[k] = v
            for name, data in datasets.items():
                parent, _, leaf = name.strip("/").rpartition("/")
                _ds(f.require_group(parent) if parent else f, leaf, data, compress=np.ndim(data) >= 2)
        os.replace(work, path)
    except OSError as e:
        raise OutputError(path, f"cannot write here: {e.strerror or e}") from None
    finally:
        if work.exists():
            work.unlink()
    return path


def _py(v):
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, np.generic):
        return v.item()
    return v


def is_hdf5(path: str | Path) -> bool:
    return h5py.is_hdf5(str(path))


def ribbon_corners(x: np.ndarray, edge_nodes: np.ndarray, director: np.ndarray, width: np.ndarray) -> np.ndarray:
    """(t, 4, 3) [m] corners of each frame edge's quad, as the readers of a stored run draw a strip: node 0 - w/2 d2,
    node 1 - w/2 d2, node 1 + w/2 d2, node 0 + w/2 d2 (``x`` positions, ``director`` the stored d1, ``width`` per
    edge: the rod's ``rod_width``).

    d2 = t x d1 normalised (t the unit edge tangent), so the corners lie at width/2 from the centreline and
    normal to the edge even where a recorded iterate's director is not exactly unit or normal to it.
    """
    p0, p1 = x[edge_nodes[:, 0]], x[edge_nodes[:, 1]]
    t = p1 - p0
    t = t / np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-300)
    d2 = np.cross(t, director)
    d2 = d2 / np.maximum(np.linalg.norm(d2, axis=1, keepdims=True), 1e-300)
    h = 0.5 * np.asarray(width, float)[:, None] * d2
    return np.stack([p0 - h, p1 - h, p1 + h, p0 + h], axis=1)
