"""Shared pieces of two-node elements (bars, links, clamps): d = x_b - x_a."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


def incidence(nodes: np.ndarray, n: int) -> sp.csr_matrix:
    """(e, n) operator whose row k gives x_b - x_a of element k."""
    e = nodes.shape[0]
    return sp.csr_matrix((np.tile([-1.0, 1.0], e), (np.repeat(np.arange(e), 2), nodes.ravel())), shape=(e, n))


def blocks(K: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """(e, 6, 6) Hessian [[K, -K], [-K, K]] of an energy of d = x_b - x_a with d2E/dd2 = K (e, 3, 3).

    ``out``: an (e, 6, 6) array to write into (reused over Newton's iterations: for 2e5 bars it is 58 MB,
    which fresh would be mapped and touched anew on every assembly)."""
    H = np.empty((K.shape[0], 6, 6)) if out is None else out
    H[:, :3, :3] = K
    H[:, 3:, 3:] = K
    H[:, :3, 3:] = -K
    H[:, 3:, :3] = -K
    return H
