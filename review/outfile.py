"""Writing a review file (a picture, a viewer, an export) whole or not at all.

Every writer of :mod:`review` writes to a working file beside its target (``.NAME.PID.part.SUFFIX``, the
suffix kept so a writer that picks its format by name still picks it) and renames it over the target
only when it is complete: a full disk or a killed process leaves the old file (or none), never a 0-byte
or half-written one. A failure is an :class:`OutputError` (``store.OutputError``) naming the target.
"""

from __future__ import annotations

import contextlib
import errno
import os
from pathlib import Path
from typing import Iterator

from sequencer import store


def problem(out: Path) -> str | None:
    """Why ``out`` cannot be written as a review file (None when it can): an existing directory, device or
    other file that is not a regular file (``/dev/full``, a pipe) is refused, never written or replaced."""
    if out.is_dir():
        return "is a directory; give a file name"
    if out.exists() and not out.is_file():
        return "exists and is not a regular file (a device or a pipe); give a file name"
    return None


def error(out: Path, e: OSError) -> store.OutputError:
    """The one-sentence error of a write to ``out`` that failed with ``e``."""
    full = " (the disk is full)" if getattr(e, "errno", None) == errno.ENOSPC else ""
    return store.OutputError(out, f"cannot write: {e.strerror or e}{full}; nothing was written")


@contextlib.contextmanager
def replacing(out: str | Path) -> Iterator[Path]:
    """A working path beside ``out`` to write to; renamed over ``out`` (through a symlink: over its
    target, the link kept) when the block ends without an error, removed when it raises.

    Raises :class:`OutputError` for a target that is not a regular file (:func:`problem`) and for an
    ``OSError`` while writing (the folder created, the working file written, the rename)."""
    out = Path(out)
    why = problem(out)
    if why:
        raise store.OutputError(out, why)
    real = Path(os.path.realpath(out))
    work = real.with_name(f".{real.stem}.{os.getpid()}.part{real.suffix}")
    try:
        real.parent.mkdir(parents=True, exist_ok=True)
        yield work
        os.replace(work, real)
    except OSError as e:
        raise error(out, e) from None
    finally:
        with contextlib.suppress(OSError):
            work.unlink()
