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
- "superlu": scipy's SuperLU in symmetric mode (diagonal pivots only, MMD
  ordering on A + A^T); by Sylvester's law of inertia the signs of U's
  diagonal count the negative eigenvalues. Always available.
- "auto": cholmod for systems above ``CHOLMOD_ABOVE`` unknowns when it is
  installed, else superlu; small systems (every bundled scenario) then give
  the same bytes with or without the optional backend.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

try:  # optional
    from sksparse.cholmod import CholmodError, CholmodNotPositiveDefiniteError, analyze as _cholmod_analyze
    from sksparse.cholmod import cholesky as _cholmod_cholesky
except ImportError:  # pragma: no cover - depends on the machine
    _cholmod_cholesky = None

# CHOLMOD's symbolic analysis (ordering, elimination tree) depends only on the
# pattern, which stays the same over the iterations and increments of a solve
_SYMBOLIC: dict[tuple, object] = {}

Solve = Callable[[np.ndarray], np.ndarray]

BACKENDS = ("auto", "cholmod", "superlu")
CHOLMOD_ABOVE = 20_000


def has_cholmod() -> bool:
    return _cholmod_cholesky is not None


def resolve_backend(name: str, size: int = 0) -> str:
    if name not in BACKENDS:
        raise ValueError(f"unknown linear solver {name!r}; choose from {list(BACKENDS)}")
    if name == "auto":
        return "cholmod" if has_cholmod() and size > CHOLMOD_ABOVE else "superlu"
    if name == "cholmod" and not has_cholmod():
        raise ValueError("linear solver 'cholmod' needs scikit-sparse: pip install '.[fast]' "
                         "(after apt-get install libsuitesparse-dev)")
    return name


def factor_pd(A: sp.spmatrix, backend: str = "auto") -> Solve | None:
    """A solver for the symmetric matrix A, or None if A is not positive definite."""
    backend = resolve_backend(backend, A.shape[0])
    if A.shape[0] == 0:
        return lambda b: np.zeros(0)
    if backend == "cholmod":
        A = sp.csc_matrix(A)
        A.sort_indices()
        key = (A.shape[0], A.nnz, hash(A.indptr.tobytes()), hash(A.indices.tobytes()))
        try:  # supernodal L L^T: refuses a matrix that is not positive definite
            symbolic = _SYMBOLIC.get(key)
            if symbolic is None:
                if len(_SYMBOLIC) > 8:
                    _SYMBOLIC.clear()
                symbolic = _SYMBOLIC[key] = _cholmod_analyze(A, mode="supernodal")
            return symbolic.cholesky(A)
        except (CholmodNotPositiveDefiniteError, CholmodError):
            return None
    try:
        lu = splu(sp.csc_matrix(A), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                  options={"SymmetricMode": True})
    except RuntimeError:  # exactly singular
        return None
    d = lu.U.diagonal()
    if not np.all(np.isfinite(d)) or np.any(d <= 0):
        return None
    return lu.solve
