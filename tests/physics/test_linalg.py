"""physics.linalg: which BLAS the large factorisations run on, and the once-only warning for the reference one."""

import warnings

import numpy as np
import pytest
import scipy.sparse as sp

from physics import linalg


def test_blas_info_reports_name_version_threads():
    info = linalg.blas_info()
    assert {"name", "version", "threads", "library", "used_by"} <= set(info)
    assert isinstance(info["name"], str) and info["name"]
    assert isinstance(info["version"], str)
    assert info["threads"] is None or (isinstance(info["threads"], int) and info["threads"] >= 1)
    assert info["used_by"] == ("cholmod" if linalg.has_cholmod() else "numpy")


REFERENCE = {"name": "reference", "version": "3.11.0", "threads": 1, "library": "libblas.so.3", "used_by": "cholmod"}


@pytest.fixture
def reference_blas(monkeypatch):
    monkeypatch.setattr(linalg, "_detect_blas", lambda: dict(REFERENCE))
    monkeypatch.setattr(linalg, "_BLAS_CHECKED", False)


def _reference_warnings(record) -> list:
    return [w for w in record if issubclass(w.category, linalg.ReferenceBLASWarning)]


def test_reference_blas_warns_once_naming_the_fix(reference_blas):
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        for _ in range(3):
            assert linalg.check_blas()["name"] == "reference"
    found = _reference_warnings(record)
    assert len(found) == 1
    assert "libopenblas0-pthread" in str(found[0].message)


def test_optimised_blas_does_not_warn(monkeypatch):
    monkeypatch.setattr(linalg, "_detect_blas", lambda: dict(REFERENCE, name="openblas", threads=2))
    monkeypatch.setattr(linalg, "_BLAS_CHECKED", False)
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        linalg.check_blas()
    assert not _reference_warnings(record)


def test_first_cholmod_factorisation_warns_once_on_reference_blas(reference_blas):
    if not linalg.has_cholmod():
        pytest.skip("CHOLMOD is not installed (pip install '.[fast]' after apt-get install libsuitesparse-dev)")
    n = 30
    A = sp.diags([-np.ones(n - 1), 2.5 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1]).tocsr()
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        for _ in range(3):
            assert linalg.factor_pd(A, "cholmod") is not None
        assert linalg.factor_pd(A, "superlu") is not None
    assert len(_reference_warnings(record)) == 1


def test_superlu_never_checks_the_blas(reference_blas):
    n = 10
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        assert linalg.factor_pd(sp.eye(n).tocsr(), "superlu") is not None
    assert not _reference_warnings(record)
    assert linalg._BLAS_CHECKED is False


def test_the_references_are_outside_the_runtime():
    import subprocess
    import sys

    # importing physics loads no reference solution (scipy.integrate, optimize, special); the tests reach them
    code = ("import sys, physics; assert not [m for m in sys.modules if m.startswith('reference')]; "
            "assert not hasattr(physics, 'closed_form'); "
            "from reference import closed_form; assert closed_form.pinned_elastica is not None")
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize("backend", ["pardiso", "cholmod", "qdldl", "superlu"])
def test_backends_refuse_indefinite_and_keep_earlier_solvers_valid(backend):
    if backend == "pardiso" and not linalg.has_pardiso():
        pytest.skip("PARDISO is not installed (pip install '.[pardiso]', x86 only)")
    if backend == "cholmod" and not linalg.has_cholmod():
        pytest.skip("CHOLMOD is not installed")
    if backend == "qdldl" and not linalg.has_qdldl():
        pytest.skip("qdldl is not installed (a core dependency: pip install qdldl)")
    n = 40
    lap = sp.diags([-np.ones(n - 1), 2 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1]).tocsr()
    b = np.random.default_rng(1).normal(size=n)
    first = linalg.factor_pd(lap, backend)
    assert linalg.factor_pd(lap - 0.01 * sp.eye(n), backend) is None  # same pattern, one eigenvalue below 0
    second = linalg.factor_pd(lap + sp.eye(n), backend)  # same pattern, refactored
    np.testing.assert_allclose(lap @ first(b), b, atol=1e-10)
    np.testing.assert_allclose((lap + sp.eye(n)) @ second(b), b, atol=1e-10)
    assert linalg.factor_pd(sp.diags(np.r_[np.ones(n - 1), -1e-9]).tocsr(), backend) is None


def test_auto_takes_qdldl_for_mid_size_and_superlu_for_small_systems():
    assert linalg.resolve_backend("auto", linalg.CHOLMOD_ABOVE) == ("qdldl" if linalg.has_qdldl() else "superlu")
    assert linalg.resolve_backend("auto", linalg.QDLDL_ABOVE + 1) == ("qdldl" if linalg.has_qdldl() else "superlu")
    assert linalg.resolve_backend("auto", linalg.QDLDL_ABOVE) == "superlu"
    big = linalg.resolve_backend("auto", linalg.CHOLMOD_ABOVE + 1)
    fast = "pardiso" if linalg.has_pardiso() else "cholmod" if linalg.has_cholmod() else None
    assert big == (fast or ("qdldl" if linalg.has_qdldl() else "superlu"))
    assert linalg.resolve_backend("auto", linalg.QDLDL_BELOW + 1) == (fast or "superlu")


def test_auto_leaves_a_pattern_with_a_dense_qdldl_factor_to_superlu():
    """Above CHOLMOD_ABOVE on the plain install: a chain (a rod's pattern) keeps QDLDL; a 3D grid, whose
    factor has long columns (185 entries per unknown), goes to SuperLU after its first factorisation."""
    pytest.importorskip("qdldl")
    if linalg.has_pardiso() or linalg.has_cholmod():
        pytest.skip("auto takes PARDISO or CHOLMOD at this size")
    k = 28  # 21,952 unknowns
    n = k ** 3
    T = sp.diags([-np.ones(k - 1), 2 * np.ones(k), -np.ones(k - 1)], [-1, 0, 1])
    eye = sp.eye(k)
    grid = (sp.kron(sp.kron(T, eye), eye) + sp.kron(sp.kron(eye, T), eye) + sp.kron(sp.kron(eye, eye), T)
            + 0.01 * sp.eye(n)).tocsc()
    chain = sp.diags([-np.ones(n - 1), 2.01 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1]).tocsc()
    b = np.ones(n)
    for A, dense in ((chain, False), (grid, True)):
        A.sort_indices()
        first = linalg.factor_pd(A)  # QDLDL, whatever its fill
        np.testing.assert_allclose(A @ first(b), b, atol=1e-8)
        assert (linalg._factor_qdldl(A, sparse_only=True) is False) == dense
        again = linalg.factor_pd(A)  # SuperLU for the dense one
        np.testing.assert_allclose(A @ again(b), b, atol=1e-8)
        assert linalg.factor_pd((A - 0.1 * sp.eye(n)).tocsc()) is None  # still a definiteness test


def test_qdldl_counts_a_zero_pivot_as_not_definite_and_recovers():
    pytest.importorskip("qdldl")
    n = 6
    lap = sp.diags([-np.ones(n - 1), 2 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1]).tocsc()
    singular = lap.copy()
    singular.data[singular.indices == np.repeat(np.arange(n), np.diff(singular.indptr))] = [1, 2, 2, 2, 2, 1]
    assert linalg.factor_pd(singular, "qdldl") is None  # the path Laplacian: one zero eigenvalue
    b = np.arange(1.0, n + 1)
    solve = linalg.factor_pd(lap, "qdldl")  # same pattern after the failure
    np.testing.assert_allclose(lap @ solve(b), b, atol=1e-12)


def test_a_shifted_copy_of_a_pattern_matrix_shares_its_qdldl_analysis():
    """H + mu D and H - tau I have new index arrays with the pattern's entries: recognised by value, they are
    factored on the pattern's own handle (no second ordering and symbolic analysis), and solve right."""
    pytest.importorskip("qdldl")
    n = 50
    lap = sp.diags([-np.ones(n - 1), 2.0 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1]).tocsc()
    lap.sort_indices()
    pat = linalg.SymmetricPattern(lap.indptr, lap.indices, n)
    H = pat.matrix(lap.data.copy())
    linalg._QDLDL.clear()
    assert linalg.factor_pd(H, "qdldl") is not None and list(linalg._QDLDL) == [pat]
    shifted = H + sp.diags(0.5 * np.ones(n))
    assert linalg.known_pattern(shifted) is None and linalg.same_pattern(shifted) is pat
    b = np.cos(np.arange(n))
    solve = linalg.factor_pd(shifted, "qdldl")
    assert list(linalg._QDLDL) == [pat]
    np.testing.assert_allclose(shifted @ solve(b), b, atol=1e-12)
    assert linalg.factor_pd(H - 0.001 * sp.identity(n, format="csc"), "qdldl") is not None  # lowest 0.0038
    assert linalg.factor_pd(H - 0.01 * sp.identity(n, format="csc"), "qdldl") is None
    assert list(linalg._QDLDL) == [pat]
    other = sp.diags([-np.ones(n - 2), 2.0 * np.ones(n), -np.ones(n - 2)], [-2, 0, 2]).tocsc()
    assert linalg.same_pattern(other) is None  # the same size and count of entries, not the same pattern
    np.testing.assert_allclose(other @ linalg.factor_pd(other, "qdldl")(b), b, atol=1e-12)
    assert len(linalg._QDLDL) == 2


def test_the_run_is_told_of_a_faster_solver_only_where_one_would_be():
    assert linalg.faster_solver_hint(linalg.CHOLMOD_ABOVE) is None  # qdldl or SuperLU serve this size anyway
    hint = linalg.faster_solver_hint(linalg.CHOLMOD_ABOVE + 1)
    if linalg.has_pardiso() or linalg.has_cholmod():
        assert hint is None  # the faster one is installed and chosen
    else:
        assert "pip install '.[pardiso]'" in hint and "pip install '.[fast]'" in hint and "libsuitesparse-dev" in hint
