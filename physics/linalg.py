"""Sparse symmetric factorisations with a positive-definiteness test.

``factor_pd(A)`` factors a symmetric matrix and returns a solver, or None when
A is not positive definite (or singular). Newton's method only needs to know
whether its (shifted) Hessian is positive definite, which is also the
stability test of an equilibrium.

Backends:
- "cholmod": supernodal Cholesky of SuiteSparse (scikit-sparse), with a fill-
  reducing ordering; tens of times faster than SuperLU on gridshell-sized
  systems. Optional: ``pip install '.[fast]'`` after the SuiteSparse headers
  (Debian: ``apt-get install libsuitesparse-dev``).
- "qdldl": LDL^T of OSQP's QDLDL (pip package ``qdldl``, a core dependency with
  wheels for every common platform) with an AMD ordering, for mid-size systems:
  the ordering and symbolic analysis once per pattern, then only the numeric
  factorisation per matrix; positive definite when every pivot of D is
  positive (Sylvester). On the pavilion's Newton systems (19,920 unknowns,
  360,000 nonzeros) 2-6 ms a factorisation against SuperLU's 22-39 ms.
- "superlu": scipy's SuperLU in symmetric mode (diagonal pivots only, MMD
  ordering on A + A^T); by Sylvester's law of inertia the signs of U's
  diagonal count the negative eigenvalues. Always available.
- "pardiso": MKL PARDISO (pypardiso) in real positive definite mode with a
  METIS ordering: analysis once per pattern, numeric factorisation per
  matrix, error -4 (non-positive pivot) means "not positive definite". About
  2x faster than CHOLMOD on OpenBLAS for the 1e5-node gridshell's Newton
  systems (benchmarks/linear_solvers.py), but about 700 MB of MKL and x86
  only. Optional: ``pip install '.[pardiso]'``.
- "auto": for systems above ``CHOLMOD_ABOVE`` unknowns pardiso when it is
  installed, else cholmod when installed, else qdldl up to ``QDLDL_BELOW`` unknowns, else superlu;
  mid-size systems (above ``QDLDL_ABOVE``: the pavilion) qdldl (superlu if it is missing); small ones
  (every other bundled scenario) superlu, as before: the same bytes with or without any of them, and
  either takes well under a millisecond there. A pattern whose QDLDL factor comes out dense (more than
  ``QDLDL_FILL`` entries per unknown: a fine gridshell, where an LDL^T without supernodes is the slower
  one) goes to superlu after its first factorisation. Measured on the plain install: the pavilion at 80
  and 160 segments per strip (26,320 and 51,920 unknowns, 9 entries of L per unknown) 9 and 16 ms a
  factorisation against SuperLU's 42 and 89 ms; the gridshell of ``benchmarks/scaling.py`` at 28,812
  unknowns (167 per unknown) 1.47 s against 1.25 s.

Matrices in the form ``SymmetricPattern.matrix`` makes (the Newton Hessian,
``physics.system``) are recognised by the identity of their index arrays: no
conversion, sort or hash per factorisation, and the symbolic analyses are
cached on the pattern object. For qdldl a matrix whose index arrays equal
those of the newest pattern of its size (a shifted copy, H + mu D or H - tau I)
is recognised by comparing them, and shares that pattern's analysis. Any other
matrix is converted, sorted and its pattern hashed, as before; every route
hands a backend the same arrays.

CHOLMOD's supernodal factorisation is dense BLAS work (dsyrk, dgemm, dtrsm)
on the system's BLAS. Debian's SuiteSparse links the reference BLAS
(libblas3) unless an optimised one is installed, which makes a 1e5-node
gridshell stage about 4x slower; ``blas_info()`` tells which BLAS CHOLMOD got
and the first CHOLMOD factorisation warns once (``ReferenceBLASWarning``)
when it is the reference one.
"""

from __future__ import annotations

import ctypes
import functools
import os
import re
import threading
import warnings
import weakref
from functools import cached_property
from typing import Callable

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

try:  # optional
    from sksparse.cholmod import CholmodError, CholmodNotPositiveDefiniteError, analyze as _cholmod_analyze
    from sksparse.cholmod import cholesky as _cholmod_cholesky
except ImportError:  # pragma: no cover - depends on the machine
    _cholmod_cholesky = None

try:  # a core dependency; SuperLU stands in where its wheel is missing
    import qdldl as _qdldl
except ImportError:  # pragma: no cover - depends on the machine
    _qdldl = None

# MKL's runtime library (mkl_rt), loaded on first use of PARDISO: small scenes, solved by SuperLU, never load it
_MKL = None
_MKL_LOCK = threading.Lock()


_BLAS_POOL = None


def one_blas_thread():
    """A context in which the BLAS libraries run on one thread (threadpoolctl).

    ARPACK's Lanczos steps (eigsh) are level-1 and level-2 BLAS on vectors of a few ten thousand numbers:
    microseconds of work, which a multi-threaded BLAS (OpenBLAS on every thread by default) hands to a
    second thread and waits for; on a machine whose cores are busy with anything else each wait is a time
    slice. The pavilion's buckling factors: 0.95 s an eigen-solve with OpenBLAS's two threads on a loaded
    2-core machine, 0.11 s on one (the same 70 solves). Sparse factorisations keep their threads."""
    global _BLAS_POOL
    from threadpoolctl import ThreadpoolController

    if _BLAS_POOL is None:
        _BLAS_POOL = ThreadpoolController()  # inspects the loaded libraries once
    return _BLAS_POOL.limit(limits=1, user_api="blas")


class PardisoError(RuntimeError):
    """PARDISO returned a non-zero error code (``value``)."""

    def __init__(self, value: int):
        super().__init__(f"PARDISO error {value}")
        self.value = value


def _mkl_rt_path() -> str | None:
    """The file of MKL's runtime library: ``PYPARDISO_MKL_RT``, else the file list of the installed ``mkl``
    distribution (what the extra ``pardiso`` installs: a few ms), else the loader's search path.

    pypardiso itself searches the whole of ``sys.prefix`` with a recursive glob when mkl_rt is not on the
    loader path, twice (on import and for every solver it makes): about 2 s of a 1e5-node stage."""
    path = os.environ.get("PYPARDISO_MKL_RT")
    if path:
        return path
    try:
        import importlib.metadata as md

        files = md.files("mkl") or []
    except Exception:  # not installed through pip, or unreadable metadata
        files = []
    found = sorted((str(f.locate()) for f in files if _MKL_RT_FILE.search(str(f))), key=len)
    for path in found:
        if os.path.exists(path):
            return os.path.realpath(path)
    from ctypes.util import find_library

    return find_library("mkl_rt") or find_library("mkl_rt.2") or None


_MKL_RT_FILE = re.compile(r"(^|/)(lib)?mkl_rt([.]\d+)*[.](so|dylib|dll)([.]\d+)*$")


def _mkl():
    """mkl_rt as a ctypes library with ``pardiso``'s argument types set (loaded once)."""
    global _MKL
    with _MKL_LOCK:
        if _MKL is None:
            path = _mkl_rt_path()
            if path is None:  # leave the search to pypardiso (slow, but it knows more layouts)
                import pypardiso

                path = pypardiso.ps.libmkl._name
            lib = ctypes.CDLL(path)
            i32 = ctypes.POINTER(ctypes.c_int32)
            lib.pardiso.argtypes = [ctypes.POINTER(ctypes.c_int64), i32, i32, i32, i32, i32, ctypes.c_void_p, i32, i32,
                                    i32, i32, i32, i32, ctypes.c_void_p, ctypes.c_void_p, i32]
            lib.pardiso.restype = None
            _MKL = lib
    return _MKL


def pardiso_threads() -> int | None:
    """The number of threads MKL (PARDISO) uses (``MKL_NUM_THREADS``; by default one per physical core), or
    None when PARDISO is not installed."""
    if not has_pardiso():
        return None
    try:
        return int(_mkl().MKL_Get_Max_Threads())
    except (OSError, AttributeError, ImportError):
        return None


def pardiso_version() -> str:
    """MKL's version string ("" when unknown)."""
    try:
        buf = ctypes.create_string_buffer(256)
        _mkl().MKL_Get_Version_String(buf, ctypes.c_int(len(buf)))
    except (OSError, AttributeError, ImportError):
        return ""
    m = re.search(r"Version\s+([0-9][\w.]*)", buf.value.decode(errors="replace"))
    return m.group(1) if m else buf.value.decode(errors="replace").strip()


# CHOLMOD's symbolic analysis (ordering, elimination tree) depends only on the
# pattern, which stays the same over the iterations and increments of a solve, and its factor's memory is
# reused (_Cholmod); keyed by the SymmetricPattern itself (identity) or, for other matrices, by a hash of
# the pattern
_SYMBOLIC: dict = {}

Solve = Callable[[np.ndarray], np.ndarray]

BACKENDS = ("auto", "pardiso", "cholmod", "qdldl", "superlu")
CHOLMOD_ABOVE = 20_000
QDLDL_ABOVE = 2_000
QDLDL_BELOW = 60_000
"""Without PARDISO or CHOLMOD, "auto" takes qdldl up to this many unknowns (a dense first factor costs
seconds there, once per pattern), SuperLU above."""
QDLDL_FILL = 50.0
"""Entries of a QDLDL factor per unknown (its mean column count) above which "auto" leaves the pattern to
SuperLU, whose supernodes make long columns cheap (the pavilion: 9; the gridshell of 28,812 unknowns: 167)."""


def has_cholmod() -> bool:
    return _cholmod_cholesky is not None


def has_qdldl() -> bool:
    return _qdldl is not None


@functools.lru_cache(maxsize=1)
def has_pardiso() -> bool:
    """Whether pypardiso is installed (found without importing it)."""
    import importlib.util

    return importlib.util.find_spec("pypardiso") is not None


# ------------------------------------------------------------------ the BLAS
BLAS_FIX = ("install an optimised BLAS: on Debian/Ubuntu `apt-get install libopenblas0-pthread` "
            "(update-alternatives then points libblas.so.3 and liblapack.so.3 at OpenBLAS)")


class ReferenceBLASWarning(RuntimeWarning):
    """CHOLMOD runs on the reference (unoptimised) BLAS."""


_BLAS_CHECKED = False
# libraries bundled inside wheels (numpy.libs, scipy.libs, ...) carry their own, renamed symbols and are
# not what a system SuiteSparse links against
_BUNDLED = re.compile(r"[.]libs/|site-packages/[^/]*openblas[^/]*/")
_BLAS_FILE = re.compile(r"lib(blas|openblas[^/]*|scipy_openblas[^/]*|mkl_rt|mkl_core|blis[^/]*|flexiblas|satlas|tatlas"
                        r"|cblas)[.]so[^/]*$")


def _maps() -> list[str]:
    try:
        with open("/proc/self/maps") as fh:
            return fh.read().splitlines()
    except OSError:  # not Linux
        return []


def _mapped_blas_files() -> list[str]:
    """Shared objects loaded into this process that look like a BLAS, in load order (Linux only)."""
    out: list[str] = []
    for line in _maps():
        path = line.split(maxsplit=5)[-1] if line.count(" ") >= 5 else ""
        if path.startswith("/") and _BLAS_FILE.search(path) and path not in out:
            out.append(path)
    return out


class _DlInfo(ctypes.Structure):
    _fields_ = [("dli_fname", ctypes.c_char_p), ("dli_fbase", ctypes.c_void_p), ("dli_sname", ctypes.c_char_p),
                ("dli_saddr", ctypes.c_void_p)]


def _cholmod_blas_file() -> str | None:
    """The file whose ``dgemm_`` CHOLMOD binds to: dlsym in libcholmod's dependency order, then dladdr."""
    cholmod = next((line.split()[-1] for line in _maps() if re.search(r"/libcholmod[.]so[^/]*$", line)), None)
    if cholmod is None:
        return None
    try:
        addr = ctypes.cast(ctypes.CDLL(cholmod).dgemm_, ctypes.c_void_p).value
        found = _DlInfo()
        if not addr or not ctypes.CDLL(None).dladdr(ctypes.c_void_p(addr), ctypes.byref(found)):
            return None
        return os.path.realpath(found.dli_fname.decode()) if found.dli_fname else None
    except (OSError, AttributeError):
        return None


def _symbol(lib, *names):
    for name in names:
        try:
            return getattr(lib, name)
        except AttributeError:
            continue
    return None


def _probe(path: str, prefixes=("",), suffixes=("",)) -> dict:
    """name, version and threads of the BLAS in ``path`` from its own report functions."""
    info = {"name": "unknown", "version": "", "threads": None}
    try:
        lib = ctypes.CDLL(path)
    except OSError:
        return info
    names = lambda base: [p + base + s for p in prefixes for s in suffixes]  # noqa: E731
    f = _symbol(lib, *names("openblas_get_num_threads"))
    if f is not None:
        info.update(name="openblas", threads=int(f()))
        cfg = _symbol(lib, *names("openblas_get_config"))
        if cfg is not None:
            cfg.restype = ctypes.c_char_p
            m = re.search(r"OpenBLAS\s+([0-9][\w.]*)", (cfg() or b"").decode(errors="replace"))
            info["version"] = m.group(1) if m else ""
        return info
    f = _symbol(lib, "MKL_Get_Max_Threads", "mkl_get_max_threads")
    if f is not None:
        info.update(name="mkl", threads=int(f()))
        v = _symbol(lib, "MKL_Get_Version_String", "mkl_get_version_string")
        if v is not None:
            buf = ctypes.create_string_buffer(256)
            v(buf, ctypes.c_int(len(buf)))
            info["version"] = buf.value.decode(errors="replace").strip()
        return info
    f = _symbol(lib, "bli_thread_get_num_threads")
    if f is not None:
        info.update(name="blis", threads=int(f()))
        v = _symbol(lib, "bli_info_get_version_str")
        if v is not None:
            v.restype = ctypes.c_char_p
            info["version"] = (v() or b"").decode(errors="replace")
        return info
    if _symbol(lib, "flexiblas_exit") is not None:
        info.update(name="flexiblas")
        return info
    if _symbol(lib, "dgemm_") is not None:  # a Fortran BLAS with no report functions: the reference one
        m = re.search(r"[.]so[.](\d[\d.]*)$", os.path.realpath(path))
        info.update(name="reference", version=m.group(1) if m else "", threads=1)
    return info


def _detect_blas() -> dict:
    """Which BLAS CHOLMOD's dense kernels call, or numpy's when CHOLMOD is not installed."""
    if has_cholmod():
        exact = _cholmod_blas_file()
        for path in ([exact] if exact else []) + _mapped_blas_files():
            if _BUNDLED.search(path):
                continue
            info = _probe(path)
            if info["name"] != "unknown":
                return dict(info, library=os.path.basename(path), used_by="cholmod")
        return {"name": "unknown", "version": "", "threads": None, "library": "", "used_by": "cholmod"}
    # numpy's own (bundled, symbol-suffixed) BLAS: what SuperLU's few BLAS calls and numpy use
    try:
        cfg = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
    except Exception:  # pragma: no cover - numpy < 1.26 or an unusual build
        cfg = {}
    info = {"name": str(cfg.get("name", "unknown")), "version": str(cfg.get("version", "")), "threads": None,
            "library": "", "used_by": "numpy"}
    for path in _mapped_blas_files():
        if _BUNDLED.search(path):
            probed = _probe(path, prefixes=("", "scipy_"), suffixes=("", "64_"))
            if probed["threads"] is not None:
                info.update(threads=probed["threads"], library=os.path.basename(path))
                break
    return info


def blas_info() -> dict:
    """The BLAS the large factorisations run on.

    Keys: ``name`` ("openblas", "mkl", "blis", "flexiblas", "reference" or
    "unknown"; numpy's build name when CHOLMOD is not installed), ``version``
    (string, "" when unknown), ``threads`` (int, None when unknown),
    ``library`` (file name of the shared object) and ``used_by`` ("cholmod"
    or, without CHOLMOD, "numpy").
    """
    return _detect_blas()


def check_blas() -> dict:
    """``blas_info()``; warns (once per process) when CHOLMOD runs on the reference BLAS."""
    global _BLAS_CHECKED
    info = _detect_blas()
    if not _BLAS_CHECKED:
        _BLAS_CHECKED = True
        if info.get("used_by") == "cholmod" and info.get("name") == "reference":
            warnings.warn(f"CHOLMOD runs on the reference BLAS ({info.get('library') or 'libblas'}), several times "
                          f"slower on large systems; to fix, {BLAS_FIX}", ReferenceBLASWarning, stacklevel=3)
    return info


def faster_solver_hint(unknowns: int) -> str | None:
    """A sentence for a model of about ``unknowns`` Newton unknowns when a faster sparse solver exists for
    it than the ones installed (above ``CHOLMOD_ABOVE`` without PARDISO or CHOLMOD), else None."""
    if unknowns <= CHOLMOD_ABOVE or has_pardiso() or has_cholmod():
        return None
    return (f"about {unknowns:,} unknowns: a faster sparse solver exists for models this size; "
            f"pip install '.[pardiso]' (MKL PARDISO, x86-64, about 700 MB) or, after apt-get install "
            f"libsuitesparse-dev, pip install '.[fast]' (CHOLMOD); without either Newton uses "
            + ("QDLDL, or SuperLU where its factor is dense" if unknowns <= QDLDL_BELOW and has_qdldl()
               else "SuperLU"))


def resolve_backend(name: str, size: int = 0) -> str:
    if name not in BACKENDS:
        raise ValueError(f"unknown linear solver {name!r}; choose from {list(BACKENDS)}")
    if name == "auto":
        if size <= CHOLMOD_ABOVE:
            return "qdldl" if size > QDLDL_ABOVE and has_qdldl() else "superlu"
        if has_pardiso():
            return "pardiso"
        if has_cholmod():
            return "cholmod"
        return "qdldl" if size <= QDLDL_BELOW and has_qdldl() else "superlu"
    if name == "cholmod" and not has_cholmod():
        raise ValueError("linear solver 'cholmod' needs scikit-sparse: pip install '.[fast]' "
                         "(after apt-get install libsuitesparse-dev)")
    if name == "qdldl" and not has_qdldl():
        raise ValueError("linear solver 'qdldl' needs the qdldl package: pip install qdldl")
    if name == "pardiso" and not has_pardiso():
        raise ValueError("linear solver 'pardiso' needs pypardiso (MKL, x86 only): pip install '.[pardiso]'")
    return name


# ------------------------------------------------------- a known pattern
_KNOWN: "weakref.WeakValueDictionary[int, SymmetricPattern]" = weakref.WeakValueDictionary()
# the newest pattern of each (size, nnz): a shifted copy of a Hessian (H + mu D, H - tau I) has new index
# arrays with the same entries, recognised by comparing them (a tenth of a millisecond for the pavilion)
# instead of hashing them and analysing the pattern a second time
_NEWEST: "weakref.WeakValueDictionary[tuple, SymmetricPattern]" = weakref.WeakValueDictionary()


class SymmetricPattern:
    """The sparsity pattern of a symmetric matrix, built once and shared by every matrix on it.

    ``indptr`` and ``indices`` are compressed columns with sorted row indices,
    no duplicates and every diagonal entry stored. The pattern is symmetric,
    so the same arrays are also the compressed rows. They are int32 (what
    scipy and the backends use, so nothing is converted per call) and read
    only: an in-place change (``eliminate_zeros``) raises instead of
    corrupting the pattern of every matrix sharing it.

    ``matrix(data)`` wraps a data array (CSC order, ``nnz`` values) as a
    ``csc_matrix`` in O(1); ``factor_pd`` recognises such a matrix by the
    identity of its index arrays.
    """

    def __init__(self, indptr: np.ndarray, indices: np.ndarray, size: int):
        self.size = int(size)
        self.indptr = np.ascontiguousarray(indptr, dtype=np.int32)
        self.indices = np.ascontiguousarray(indices, dtype=np.int32)
        self.indptr.flags.writeable = False
        self.indices.flags.writeable = False
        self.nnz = int(self.indices.size)
        _KNOWN[id(self.indices)] = self
        _NEWEST[(self.size, self.nnz)] = self

    def matrix(self, data: np.ndarray) -> sp.csc_matrix:
        """(size, size) csc_matrix on this pattern with the given data (not copied)."""
        M = sp.csc_matrix((data, self.indices, self.indptr), shape=(self.size, self.size), copy=False)
        M.indices, M.indptr = self.indices, self.indptr  # the very arrays: how factor_pd knows the pattern
        M.has_sorted_indices = True
        M.has_canonical_format = True
        return M

    @cached_property
    def upper(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(indptr, indices, take): the upper triangle in CSR (PARDISO's input) and where each of its
        values is in the CSC data: ``data[take]``, the values of A's own upper triangle."""
        col = np.repeat(np.arange(self.size, dtype=np.int32), np.diff(self.indptr))
        lower = self.indices >= col  # column j, rows i >= j: as CSR arrays, row j's columns i >= j
        counts = np.bincount(col[lower], minlength=self.size)
        indptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int32)
        # the value of A[j, i] (upper triangle) sits at the CSC slot of the transposed entry
        T = sp.csc_matrix((np.arange(self.nnz, dtype=np.int64), self.indices, self.indptr),
                          shape=(self.size, self.size)).tocsr().data  # CSR order = CSC slots of the transpose
        take = T[lower]
        return indptr, self.indices[lower], take


def known_pattern(A) -> SymmetricPattern | None:
    """The SymmetricPattern a matrix was made on (``SymmetricPattern.matrix``), else None."""
    if getattr(A, "format", None) != "csc":
        return None
    p = _KNOWN.get(id(A.indices))
    if p is None or p.indices is not A.indices or p.indptr is not A.indptr or A.shape != (p.size, p.size):
        return None
    return p


def same_pattern(A) -> SymmetricPattern | None:
    """``known_pattern(A)``, else the newest SymmetricPattern whose index arrays equal A's (then A's data is
    in that pattern's order), else None."""
    p = known_pattern(A)
    if p is not None or getattr(A, "format", None) != "csc" or A.shape[0] != A.shape[1]:
        return p
    p = _NEWEST.get((A.shape[0], A.nnz))
    if p is None or not (np.array_equal(A.indptr, p.indptr) and np.array_equal(A.indices, p.indices)):
        return None
    return p


class _Pardiso:
    """One PARDISO handle per pattern (upper triangle, CSR): phase 11 once, 22 per matrix, 33 per solve.

    Real symmetric positive definite mode (mtype 2), sequential METIS nested dissection (iparm[1] = 2:
    the same ordering every run), zero-based index arrays (iparm[34] = 1: no converted copies) and no
    iterative refinement (iparm[7] = 0). MKL's defaults refine every solve twice, which made a solve of
    the 1e5-node gridshell's 295,788 unknowns 0.18-0.20 s instead of 0.07 s; a positive definite
    Cholesky factor has no perturbed pivots to repair, and Newton corrects what a solve leaves over in its
    next iteration (its convergence test is on the true residual).

    The handle holds one numeric factor; a solver whose matrix is no longer the
    one factored refactors it first, so every returned solver stays valid.
    """

    MTYPE = 2

    def __init__(self, indptr: np.ndarray, indices: np.ndarray, data: np.ndarray):
        self.lock = threading.Lock()
        self.n = indptr.size - 1
        self.lib = _mkl()
        self.pt = np.zeros(64, dtype=np.int64)
        self.iparm = np.zeros(64, dtype=np.int32)
        self.iparm[0] = 1  # the values below, not MKL's defaults
        self.iparm[1] = 2  # METIS nested dissection (sequential: deterministic)
        self.iparm[7] = 0  # no iterative refinement
        self.iparm[9] = 8  # pivot perturbation 1e-8 (MKL's default for symmetric matrices; unused in mode 2)
        self.iparm[34] = 1  # zero-based indexing
        self.ia = np.ascontiguousarray(indptr, dtype=np.int32)
        self.ja = np.ascontiguousarray(indices, dtype=np.int32)
        self.perm = np.zeros(0, dtype=np.int32)
        self.current = None
        self._call(11, data, np.zeros(self.n))

    def _call(self, phase: int, data: np.ndarray, b: np.ndarray) -> np.ndarray:
        data = np.ascontiguousarray(data, dtype=np.float64)
        b = np.asfortranarray(b, dtype=np.float64)
        x = np.zeros_like(b)
        error = ctypes.c_int32(0)
        i32 = ctypes.POINTER(ctypes.c_int32)
        one = ctypes.c_int32(1)
        self.lib.pardiso(self.pt.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)), ctypes.byref(one), ctypes.byref(one),
                         ctypes.byref(ctypes.c_int32(self.MTYPE)), ctypes.byref(ctypes.c_int32(phase)),
                         ctypes.byref(ctypes.c_int32(self.n)), data.ctypes.data, self.ia.ctypes.data_as(i32),
                         self.ja.ctypes.data_as(i32), self.perm.ctypes.data_as(i32),
                         ctypes.byref(ctypes.c_int32(1 if b.ndim == 1 else b.shape[1])), self.iparm.ctypes.data_as(i32),
                         ctypes.byref(ctypes.c_int32(0)), b.ctypes.data, x.ctypes.data, ctypes.byref(error))
        if error.value != 0:
            raise PardisoError(error.value)
        return np.ascontiguousarray(x)

    def factor(self, data: np.ndarray) -> bool:
        try:
            self._call(22, data, np.zeros(self.n))
        except PardisoError as e:
            self.current = None
            if e.value == -4:  # zero or negative pivot: not positive definite
                return False
            raise
        self.current = data
        return True

    def solver(self, data: np.ndarray) -> Solve:
        def solve(b: np.ndarray) -> np.ndarray:
            with self.lock:
                if self.current is not data and not self.factor(data):  # pragma: no cover - was definite
                    raise RuntimeError("PARDISO: refactorisation failed")
                return self._call(33, data, b)
        return solve

    def __del__(self):
        try:  # phase -1: release all memory of this handle
            self._call(-1, np.zeros(0), np.zeros(self.n))
        except Exception:  # pragma: no cover - interpreter shutdown
            pass


class _Cholmod:
    """One CHOLMOD factor per pattern: the symbolic analysis once, every numeric factorisation in place.

    CHOLMOD's supernodal factor of the 1e5-node gridshell's Hessian holds 81 million values (650 MB); a
    new factor object per Newton iteration is 650 MB of new memory to map and touch each time (about 1 s
    of the 3.5-4.7 s a factorisation took on this machine), refactoring the one factor in place
    (``Factor.cholesky_inplace``) reuses it. As for PARDISO, the factor holds one matrix at a time: a
    solver whose matrix is no longer the one factored refactors it first, so every returned solver stays
    valid.
    """

    def __init__(self, A: sp.csc_matrix):
        self.lock = threading.Lock()
        self.symbolic = _cholmod_analyze(A, mode="supernodal")
        self.numeric = None  # a Factor with numeric values, refactored in place
        self.current = None

    def factor(self, A: sp.csc_matrix) -> bool:
        """Factor A (supernodal L L^T); False when it is not positive definite."""
        self.current = None
        try:
            if self.numeric is None:
                self.numeric = self.symbolic.cholesky(A)
            else:
                self.numeric.cholesky_inplace(A)
        except (CholmodNotPositiveDefiniteError, CholmodError):
            return False
        self.current = A
        return True

    def solver(self, A: sp.csc_matrix) -> Solve:
        def solve(b: np.ndarray) -> np.ndarray:
            with self.lock:
                if self.current is not A and not self.factor(A):  # pragma: no cover - was definite
                    raise RuntimeError("CHOLMOD: refactorisation failed")
                return self.numeric(b)
        return solve


class _Qdldl:
    """One QDLDL factor per pattern: the AMD ordering and symbolic analysis once, every numeric
    factorisation in place (``Solver.update``).

    QDLDL takes the upper triangle in compressed columns: for a symmetric pattern in CSC with sorted rows,
    the entries with row <= column, gathered by ``take`` (made once). Positive definite means every pivot
    of D positive and finite. As for CHOLMOD, the factor holds one matrix at a time: a solver whose matrix
    is no longer the one factored refactors it first, so every returned solver stays valid.
    """

    def __init__(self, indptr: np.ndarray, indices: np.ndarray):
        self.lock = threading.Lock()
        n = self.n = indptr.size - 1
        col = np.repeat(np.arange(n, dtype=np.int32), np.diff(indptr))
        self.take = np.flatnonzero(indices <= col)
        counts = np.bincount(col[self.take], minlength=n)
        self.indptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int32)
        self.indices = np.ascontiguousarray(indices[self.take], dtype=np.int32)
        # every diagonal entry stored (the last of each upper column): what QDLDL's pivots need
        self.usable = bool(np.all(counts > 0) and np.array_equal(self.indices[self.indptr[1:] - 1], np.arange(n)))
        # the upper triangle as one csc_matrix whose values are refilled per factorisation (QDLDL copies
        # them): no scipy constructor and its format checks per call
        self.upper = sp.csc_matrix((np.zeros(self.take.size), self.indices, self.indptr), shape=(n, n))
        self.solver = None
        self.current = None
        self.fill = None  # entries of L per unknown (its mean column count), from the first factorisation

    def factor(self, data: np.ndarray) -> bool:
        """Factor the matrix with CSC values ``data`` (LDL^T); False when it is not positive definite."""
        self.current = None
        U = self.upper
        np.take(data, self.take, out=U.data)
        try:
            if self.solver is None:
                self.solver = _qdldl.Solver(U, upper=True)
                if self.fill is None:
                    self.fill = self.solver.factors()[0].nnz / max(self.n, 1)
            else:
                self.solver.update(U, upper=True)
        except (ValueError, RuntimeError):  # a zero pivot
            self.solver = None
            return False
        d = self.solver.factors()[1]
        if not (np.all(np.isfinite(d)) and np.all(d > 0)):
            return False
        self.current = data
        return True

    def solver_for(self, data: np.ndarray) -> Solve:
        def solve(b: np.ndarray) -> np.ndarray:
            with self.lock:
                if self.current is not data and not self.factor(data):  # pragma: no cover - was definite
                    raise RuntimeError("QDLDL: refactorisation failed")
                return self.solver.solve(np.ascontiguousarray(b, dtype=np.float64))
        return solve


_QDLDL: dict = {}
QDLDL_KEEP = 3  # handles kept (Newton's matrix on a pattern, its shifted copies, one more)


def _factor_qdldl(A: sp.spmatrix, sparse_only: bool = False) -> Solve | None | bool:
    """QDLDL solver, None if not positive definite, False if the pattern does not suit it (with
    ``sparse_only``: also when an earlier factor on it was dense, ``QDLDL_FILL``)."""
    key = same_pattern(A)
    if key is None:
        A = sp.csc_matrix(A)
        if not A.has_canonical_format:  # sorted rows, no duplicates (on a copy: A may be the caller's)
            A = A.copy()
            A.sum_duplicates()
        key = same_pattern(A) or (A.shape[0], A.nnz, hash(A.indptr.tobytes()), hash(A.indices.tobytes()))
    h = _QDLDL.get(key)
    if h is None:
        # a handle holds its factor and workspace (about 10 MB for the pavilion); the stages of a run each
        # have their own pattern, so only the newest few are kept (a pattern seen again is analysed again:
        # 10-25 ms for the pavilion)
        while len(_QDLDL) >= QDLDL_KEEP:
            _QDLDL.pop(next(iter(_QDLDL)))
        h = _QDLDL[key] = _Qdldl(A.indptr, A.indices)
    if not h.usable or (sparse_only and h.fill is not None and h.fill > QDLDL_FILL):
        return False
    data = np.ascontiguousarray(A.data, dtype=np.float64)
    with h.lock:
        if not h.factor(data):
            return None
    return h.solver_for(data)


_PARDISO: dict = {}


def _pardiso_handle(key, indptr: np.ndarray, indices: np.ndarray, data: np.ndarray) -> _Pardiso:
    h = _PARDISO.get(key)
    if h is None:
        if len(_PARDISO) > 4:
            _PARDISO.clear()
        h = _PARDISO[key] = _Pardiso(indptr, indices, data)
    return h


def _factor_pardiso(A: sp.spmatrix) -> Solve | None | bool:
    """PARDISO solver, None if not positive definite, False if the pattern does not suit it."""
    pat = known_pattern(A)
    if pat is not None:  # sorted, every diagonal stored; its upper triangle's arrays made once
        indptr, indices, take = pat.upper
        data = A.data[take]
        h = _pardiso_handle(pat, indptr, indices, data)
    else:
        U = sp.triu(A, format="csr")
        U.sort_indices()
        n = U.shape[0]
        rows = np.diff(U.indptr)
        if np.any(rows == 0) or np.any(U.indices[U.indptr[:-1]] != np.arange(n)):
            return False  # PARDISO's symmetric modes need every diagonal entry stored
        key = (n, U.nnz, hash(U.indptr.tobytes()), hash(U.indices.tobytes()))
        data = U.data
        h = _pardiso_handle(key, U.indptr, U.indices, data)
    with h.lock:
        if not h.factor(data):
            return None
    return h.solver(data)


def factor_pd(A: sp.spmatrix, backend: str = "auto") -> Solve | None:
    """A solver for the symmetric matrix A, or None if A is not positive definite."""
    auto = backend == "auto"
    backend = resolve_backend(backend, A.shape[0])
    if A.shape[0] == 0:
        return lambda b: np.zeros(0)
    if backend == "pardiso":
        out = _factor_pardiso(A)
        if out is not False:
            return out
        backend = "cholmod" if has_cholmod() else "superlu"
    if backend == "cholmod":
        if not _BLAS_CHECKED:
            check_blas()
        key = known_pattern(A)
        if key is None:
            A = sp.csc_matrix(A)
            A.sort_indices()
            key = (A.shape[0], A.nnz, hash(A.indptr.tobytes()), hash(A.indices.tobytes()))
        h = _SYMBOLIC.get(key)
        if h is None:
            if len(_SYMBOLIC) > 8:
                _SYMBOLIC.clear()
            h = _SYMBOLIC[key] = _Cholmod(A)
        with h.lock:
            if not h.factor(A):
                return None
        return h.solver(A)
    if backend == "qdldl":
        out = _factor_qdldl(A, sparse_only=auto and A.shape[0] > CHOLMOD_ABOVE)
        if out is not False:
            return out
    try:
        lu = splu(sp.csc_matrix(A), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                  options={"SymmetricMode": True})
    except RuntimeError:  # exactly singular
        return None
    d = lu.U.diagonal()
    if not np.all(np.isfinite(d)) or np.any(d <= 0):
        return None
    return lu.solve
