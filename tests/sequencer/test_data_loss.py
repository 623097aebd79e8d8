"""No run of run-scenario destroys data: one row per way a file could be lost or a run killed.

Each row prepares a folder, runs ``run-scenario s.yaml ARGS`` in it and states the exit code, a phrase of
the message and what must hold afterwards (the scenario intact, a symlink still a symlink, no stale
working file, no traceback).
"""

from __future__ import annotations

import errno
import os
import pathlib
import subprocess
import sys
import textwrap
from dataclasses import dataclass, field
from typing import Callable

import h5py
import pytest

import scenarios
from sequencer import store
from sequencer.cli import run_scenario_main

SRC = (pathlib.Path(scenarios.__file__).parent / "elastica.yaml").read_text()
TEXT = b"someone's notes, not a run"


def _dot_files(folder: pathlib.Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def _stages(path) -> list[str]:
    with h5py.File(path, "r") as f:
        return list(f["stages"])


def _holder(path: pathlib.Path):
    """Another process holding the output lock of ``path`` (a second writer at work)."""
    code = textwrap.dedent(f"""
        import sys, time
        from sequencer.store import OutputLock
        OutputLock({str(path)!r}).acquire()
        print("locked", flush=True)
        sys.stdin.read()
    """)
    p = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "locked"
    return p


@dataclass
class Row:
    id: str
    args: list[str]
    code: int
    phrase: str
    setup: Callable | None = None
    """setup(folder, monkeypatch) -> optional context (a process to stop afterwards)."""
    check: Callable | None = None
    """check(folder) after the run."""
    untouched: list[str] = field(default_factory=list)
    """Files that must be byte for byte as before."""


def _link_to_scenario(d, mp):
    (d / "link.h5").symlink_to("s.yaml")


def _text_output(d, mp):
    (d / "notes.h5").write_bytes(TEXT)


def _held_through_a_symlink(d, mp):
    (d / "real").mkdir()
    (d / "link.h5").symlink_to(d / "real" / "out.h5")
    return _holder(d / "real" / "out.h5")


def _symlinked_output(d, mp):
    (d / "real").mkdir()
    (d / "link.h5").symlink_to(pathlib.Path("real") / "out.h5")


def _check_symlink_kept(d):
    assert (d / "link.h5").is_symlink() and os.readlink(d / "link.h5") == os.path.join("real", "out.h5")
    assert _stages(d / "real" / "out.h5") == ["00_pin-ends", "01_buckle", "02_self-weight"]
    assert _dot_files(d / "real") == []


def _stale_files(d, mp):
    dead = 2 ** 22 + 12345  # above the default pid_max: no live process has it
    for name in (f".out.h5.{dead}.part", f".out.h5.{dead}.snap", ".out.h5.lock"):
        (d / name).write_bytes(b"left by a killed run " * 1000)
    (d / f".other.h5.{dead}.part").write_bytes(b"another output's working file")


def _check_stale_removed(d):
    assert _dot_files(d) == [f".other.h5.{2 ** 22 + 12345}.part"]  # only another output's file is left
    assert _stages(d / "out.h5") == ["00_pin-ends", "01_buckle", "02_self-weight"]


def _disk_full_after_stage_0(d, mp):
    real = store.shutil.copyfile
    calls = []

    def copy(a, b, *args, **kw):
        calls.append(b)
        if str(b).endswith(".snap") and len(calls) >= 2:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(a, b, *args, **kw)

    mp.setattr(store.shutil, "copyfile", copy)


def _check_first_stage_kept(d):
    assert _stages(d / "out.h5") == ["00_pin-ends"]
    assert _dot_files(d) == []


def _disk_full_at_once(d, mp):
    def full(*args, **kw):
        raise OSError(errno.ENOSPC, "No space left on device")

    mp.setattr(store, "_ds", full)


def _disk_full_at_the_lock(d, mp):
    def full(*args, **kw):  # the lock file is created (an inode is free) but its first write finds no room
        raise OSError(errno.ENOSPC, "No space left on device")

    mp.setattr(store.os, "ftruncate", full)


def _check_nothing_written(d):
    assert not (d / "out.h5").exists() and _dot_files(d) == []


ROWS = [
    Row("output-is-the-scenario", ["-o", "s.yaml"], 2, "is the scenario file itself", untouched=["s.yaml"]),
    Row("output-is-the-scenario-through-a-symlink", ["-o", "link.h5"], 2, "is the scenario file itself",
        setup=_link_to_scenario, untouched=["s.yaml"]),
    Row("output-not-an-hdf5-name", ["-o", "s.out"], 2, "not an HDF5 file name",
        check=lambda d: not (d / "s.out").exists()),
    Row("output-an-existing-text-file", ["-o", "notes.h5"], 2, "exists and is not an HDF5 file",
        setup=_text_output, untouched=["notes.h5"]),
    Row("two-writers-through-a-symlink", ["-o", "link.h5"], 2, "another run is writing this file (process",
        setup=_held_through_a_symlink,
        check=lambda d: (d / "link.h5").is_symlink() and not (d / "real" / "out.h5").exists()),
    Row("write-through-a-symlink", ["-o", "link.h5"], 0, "wrote link.h5", setup=_symlinked_output,
        check=_check_symlink_kept),
    Row("stale-working-files-of-a-killed-run", ["-o", "out.h5"], 0,
        "removed 2 working file(s) of an earlier run of out.h5 that was killed", setup=_stale_files,
        check=_check_stale_removed),
    Row("disk-full-during-the-run", ["-o", "out.h5"], 2, "No space left on device (the disk is full)",
        setup=_disk_full_after_stage_0, check=_check_first_stage_kept),
    Row("disk-full-at-the-first-stage", ["-o", "out.h5"], 2, "No space left on device (the disk is full)",
        setup=_disk_full_at_once, check=_check_nothing_written),
    Row("disk-full-at-the-lock", ["-o", "out.h5"], 2, "cannot write the lock beside out.h5: No space left on device",
        setup=_disk_full_at_the_lock, check=_check_nothing_written),
]


@pytest.mark.parametrize("row", ROWS, ids=[r.id for r in ROWS])
def test_no_data_is_lost(row: Row, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.yaml").write_text(SRC)
    helper = row.setup(tmp_path, monkeypatch) if row.setup else None
    before = {name: (tmp_path / name).read_bytes() for name in row.untouched}
    try:
        code = run_scenario_main(["s.yaml", *row.args])
    finally:
        if helper is not None:
            helper.communicate("")
    out = capsys.readouterr()
    text = out.out + out.err
    assert code == row.code, text
    assert row.phrase in text, text
    assert "Traceback" not in text
    for name, data in before.items():
        assert (tmp_path / name).read_bytes() == data, name
    if row.check:
        assert row.check(tmp_path) is not False


def test_a_reader_of_the_working_file_does_not_stop_the_writer(tmp_path):
    """Another process opens the run's private working file read-only and keeps it open: the writer goes on."""
    from sequencer import load_scenario, run

    out = tmp_path / "out.h5"
    reader = []
    code = ("import sys, h5py\nf = h5py.File(sys.argv[1], 'r')\nprint('open', len(f['stages']), flush=True)\n"
            "sys.stdin.read()\n")

    def progress(ev):
        if ev.kind == "stage_end" and ev.index == 0:
            work = [p for p in tmp_path.iterdir() if p.name.endswith(".part")]
            assert len(work) == 1
            p = subprocess.Popen([sys.executable, "-c", code, str(work[0])], stdin=subprocess.PIPE,
                                 stdout=subprocess.PIPE, text=True)
            reader.append(p)
            assert p.stdout.readline().split()[0] == "open"

    try:
        r = run(load_scenario("elastica.yaml"), out, progress=progress)
    finally:
        for p in reader:
            p.communicate("")
    assert reader and r.ok, r.message
    assert _stages(out) == ["00_pin-ends", "01_buckle", "02_self-weight"]
    # and a reader of the published file, open during the whole run, neither
    with h5py.File(out, "r") as f:
        assert run(load_scenario("elastica.yaml"), out).ok
        assert f.attrs["complete"]


def test_scenario_history_reads_the_published_file_not_the_working_file(tmp_path, capsys):
    from review.cli import main as scenario_history_main
    from sequencer import load_scenario, run

    out = tmp_path / "out.h5"
    assert run(load_scenario("elastica.yaml"), out).ok
    work = tmp_path / f".out.h5.{os.getpid()}.part"
    work.write_bytes(out.read_bytes())  # as a writer's working file would be
    assert scenario_history_main([str(work)]) == 2
    err = capsys.readouterr().err
    assert "private working file of a run" in err and f"read the published file {out}" in err, err
    assert scenario_history_main([str(out)]) == 0


# ---------------------------------------------------------------------- scenario-history's own files
def _enospc_after(write_some):
    """A writer that puts a few bytes into its target, then finds the disk full (as a real full disk does)."""
    def writer(self, target, *args, **kw):
        write_some(target)
        raise OSError(errno.ENOSPC, "No space left on device")
    return writer


def _partial(target) -> None:
    pathlib.Path(str(target)).write_bytes(b"half a file")


def _full_savefig(mp):
    import matplotlib.figure

    mp.setattr(matplotlib.figure.Figure, "savefig", _enospc_after(_partial))


def _full_gif(mp):
    import matplotlib.animation

    def finish(self):  # the frames are drawn; writing the GIF finds the disk full
        _partial(self.outfile)
        raise OSError(errno.ENOSPC, "No space left on device")

    mp.setattr(matplotlib.animation.PillowWriter, "finish", finish)


def _full_html(mp):
    import plotly.graph_objects as go

    mp.setattr(go.Figure, "write_html", _enospc_after(_partial))


def _full_text(mp):
    real = pathlib.Path.write_text

    def write_text(self, data, *args, **kw):
        real(self, data[:10], *args, **kw)
        raise OSError(errno.ENOSPC, "No space left on device")

    mp.setattr(pathlib.Path, "write_text", write_text)


def _full_csv(mp):
    import csv

    class Full:
        def __init__(self, fh, *a, **kw):
            self.fh = fh

        def writerow(self, row):
            self.fh.write("rod,")
            raise OSError(errno.ENOSPC, "No space left on device")

    mp.setattr(csv, "writer", Full)


@dataclass
class ReviewRow:
    id: str
    args: list[str]
    target: str
    """The file that must not be left behind (or, with ``old``, must keep its old bytes)."""
    phrase: str
    full: Callable | None = None
    """full(monkeypatch): make the writer find the disk full."""
    old: bytes | None = None
    """The target's content before the run (a picture from an earlier review)."""


FULL = "No space left on device (the disk is full); nothing was written"
REVIEW_ROWS = [
    ReviewRow("plot-disk-full", ["--plot", "p.png"], "p.png", FULL, _full_savefig),
    ReviewRow("plot-disk-full-keeps-the-old-picture", ["--plot", "p.png"], "p.png", FULL, _full_savefig,
              old=b"an earlier picture"),
    ReviewRow("plot-to-dev-full", ["--plot", "/dev/full"], "/dev/full",
              "/dev/full: exists and is not a regular file (a device or a pipe)"),
    ReviewRow("animate-disk-full", ["--animate", "buckle", "b.gif"], "b.gif", FULL, _full_gif),
    ReviewRow("animate-to-dev-full", ["--animate", "buckle", "/dev/full"], "/dev/full", "not a regular file"),
    ReviewRow("html-disk-full", ["--html", "v.html"], "v.html", FULL, _full_html),
    ReviewRow("export-json-disk-full", ["--export", "json"], "e.00_pin-ends.json", FULL, _full_text),
    ReviewRow("export-csv-disk-full", ["--export", "csv"], "e.00_pin-ends.csv", FULL, _full_csv),
    ReviewRow("xdmf-disk-full", ["--xdmf", "e.xdmf"], "e.xdmf", FULL, _full_text),
    ReviewRow("plot-into-a-folder", ["--plot", "sub"], "sub", "sub: is a directory"),
]


@pytest.fixture(scope="module")
def review_run(tmp_path_factory):
    from sequencer import load_scenario, run

    out = tmp_path_factory.mktemp("review") / "e.h5"
    assert run(load_scenario("elastica.yaml"), out).ok
    return out


@pytest.mark.parametrize("row", REVIEW_ROWS, ids=[r.id for r in REVIEW_ROWS])
def test_review_files_are_whole_or_not_written(row: ReviewRow, review_run, tmp_path, monkeypatch, capsys):
    """A full disk while scenario-history writes a picture, viewer or export: exit 2, one sentence, no
    0-byte or half file (an earlier one kept as it was), no working file, and no "wrote" for it."""
    from review.cli import main as scenario_history_main

    run_file = tmp_path / "e.h5"
    run_file.write_bytes(review_run.read_bytes())
    (tmp_path / "sub").mkdir()
    target = pathlib.Path(row.target) if row.target.startswith("/") else tmp_path / row.target
    if row.old is not None:
        target.write_bytes(row.old)
    if row.full:
        row.full(monkeypatch)
    code = scenario_history_main([str(run_file), *row.args])
    monkeypatch.undo()
    out = capsys.readouterr()
    assert code == 2, out.out + out.err
    assert row.phrase in out.err, out.err
    assert "Traceback" not in out.err and f"wrote {target}" not in out.out, out.out
    assert len(out.err.strip().splitlines()) == 1, out.err  # one sentence
    if row.old is not None:
        assert target.read_bytes() == row.old
    elif target.is_relative_to(tmp_path) and not target.is_dir():
        assert not target.exists()
    assert _dot_files(tmp_path) == [], _dot_files(tmp_path)


def test_review_files_are_written_whole_where_there_is_room(review_run, tmp_path, capsys):
    """The same outputs on a disk with room: written, named, and no working file left."""
    from review.cli import main as scenario_history_main

    run_file = tmp_path / "e.h5"
    run_file.write_bytes(review_run.read_bytes())
    (tmp_path / "old.png").write_bytes(b"an earlier picture")
    (tmp_path / "link.png").symlink_to("old.png")
    assert scenario_history_main([str(run_file), "--plot", "link.png", "--export", "json", "--xdmf", "e.xdmf"]) == 0
    out = capsys.readouterr().out
    assert f"wrote {tmp_path / 'link.png'}" in out and f"wrote {tmp_path / 'e.00_pin-ends.json'}" in out
    assert (tmp_path / "link.png").is_symlink()  # written through the link: the picture replaces its target
    assert (tmp_path / "old.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "e.xdmf").read_text().startswith("<?xml")
    assert _dot_files(tmp_path) == []
