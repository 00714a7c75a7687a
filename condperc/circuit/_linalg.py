"""Symmetric positive-definite sparse solves for reduced Laplacians.

The methods, chosen by size and by what is installed
(:class:`~condperc.circuit.SolverOptions` holds the thresholds):

``"cholmod"``
    Supernodal Cholesky from SuiteSparse CHOLMOD through scikit-sparse
    (optional, the ``cholmod`` extra: a source build against Debian's
    libsuitesparse-dev).  With node coordinates (lattice networks) the
    matrix is first permuted by a geometric nested dissection; otherwise
    CHOLMOD's AMD ordering is used.
``"qdldl"``
    The LDL^T factorisation of the ``qdldl`` package (a default
    dependency, installed from wheels) with its AMD ordering: the
    factorisation used when scikit-sparse is not installed.
``"splu"``
    SciPy's SuperLU in symmetric mode (no pivoting, minimum degree on
    ``A + A^T``), always available; the fallback when neither of the
    above is installed.
``"amg"``
    Conjugate gradients preconditioned by smoothed-aggregation algebraic
    multigrid (pyamg), for networks too large to factorise.
``"spectral"``
    Conjugate gradients preconditioned by the exact inverse of the uniform
    lattice Laplacian (free top and bottom edges, electrodes left and
    right), applied with fast cosine and sine transforms in O(n log n).
    "auto" takes it for complete lattices (the last etch times, when every
    contact has formed; ``SolverOptions.spectral_fill``), where it converges
    in one or two iterations; it falls back to a factorisation if it does
    not converge.
"""

from __future__ import annotations

import importlib.util

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy import fft

from .._errors import BackendUnavailableError, ConvergenceError
from ._options import DEFAULT_OPTIONS, SolverOptions

__all__ = ["default_method", "nested_dissection", "spd_solve"]


def _have(module: str) -> bool:
    return importlib.util.find_spec(module) is not None


def default_method(n_unknowns: int, options: SolverOptions = DEFAULT_OPTIONS) -> str:
    """The factorisation (or AMG) ``"auto"`` picks for a system of this size."""
    if n_unknowns > options.amg_threshold and _have("pyamg"):
        return "amg"
    if _have("sksparse"):
        return "cholmod"
    return "qdldl" if _have("qdldl") else "splu"


def nested_dissection(coords: np.ndarray, leaf: int = 64) -> np.ndarray:
    """A nested-dissection ordering of points from their lattice coordinates.

    The box of the points is cut in two along its longer side; the points on
    the cut line are the separator, numbered after both halves, which are
    ordered the same way recursively down to ``leaf`` points.  On a
    lattice graph (edges between neighbouring sites) the cut lines are
    true separators, and the Cholesky factor of an ``L x L`` lattice has
    O(L^2 log L) entries instead of the O(L^3) of a band ordering.

    Parameters
    ----------
    coords : ndarray of int, shape (n, 2)
        Integer coordinates (row, col) of each unknown.
    leaf : int
        Size below which a box is not cut any more.

    Returns
    -------
    ndarray of int64, shape (n,)
        ``perm`` such that ``A[perm][:, perm]`` is to be factorised.

    Notes
    -----
    Complexity O(n log n).
    """
    r = np.asarray(coords[:, 0], dtype=np.int64)
    c = np.asarray(coords[:, 1], dtype=np.int64)
    out: list[np.ndarray] = []
    stack = [(np.arange(r.size, dtype=np.int64), 0)]
    # explicit stack; a separator is emitted after both of its halves
    while stack:
        idx, state = stack.pop()
        if state == 1:
            out.append(idx)
            continue
        if idx.size <= leaf:
            out.append(idx)
            continue
        rr, cc = r[idx], c[idx]
        r0, r1, c0, c1 = rr.min(), rr.max(), cc.min(), cc.max()
        if r1 - r0 >= c1 - c0:
            key, mid = rr, (r0 + r1) // 2
        else:
            key, mid = cc, (c0 + c1) // 2
        if r1 == r0 and c1 == c0:
            out.append(idx)
            continue
        stack.append((idx[key == mid], 1))
        stack.append((idx[key > mid], 0))
        stack.append((idx[key < mid], 0))
    return np.concatenate(out) if out else np.empty(0, np.int64)


def _lattice_box(coords: np.ndarray, nnz_offdiag: int, fill: float):
    """Bounding box of the unknowns if they fill at least ``fill`` of a lattice, else None."""
    r, c = coords[:, 0], coords[:, 1]
    if r.min() < 0 or c.min() < 0:
        return None
    rows, cols = int(r.max() - r.min() + 1), int(c.max() - c.min() + 1)
    sites = rows * cols
    bonds = rows * (cols - 1) + (rows - 1) * cols
    if coords.shape[0] < fill * sites or nnz_offdiag < fill * 2 * bonds \
            or nnz_offdiag > 2 * bonds:
        return None
    return int(r.min()), int(c.min()), rows, cols


def _spectral_pcg(a, b, coords, box, tol: float, maxiter: int):
    """PCG with the fast-transform inverse of the uniform lattice Laplacian.

    The preconditioner is ``g0 (L_rows (x) I + I (x) L_cols)^-1`` on the
    bounding box, ``L_rows`` the path Laplacian with free ends
    (diagonalised by the DCT-II), ``L_cols`` the path Laplacian with
    fixed potentials beyond both ends (the electrodes; DST-I), ``g0`` the
    median conductance.  Returns ``(x, converged)``.
    """
    r0, c0, rows, cols = box
    ri, ci = coords[:, 0] - r0, coords[:, 1] - c0
    off = -a.data[a.data < 0]
    g0 = float(np.median(off)) if off.size else 1.0
    lam_r = 2.0 - 2.0 * np.cos(np.pi * np.arange(rows) / rows)
    lam_c = 2.0 - 2.0 * np.cos(np.pi * np.arange(1, cols + 1) / (cols + 1))
    denom = g0 * (lam_r[:, None] + lam_c[None, :])

    def precondition(x):
        grid = np.zeros((rows, cols))
        grid[ri, ci] = x
        y = fft.dst(fft.dct(grid, type=2, axis=0, norm="ortho"), type=1, axis=1, norm="ortho")
        y /= denom
        y = fft.idct(fft.idst(y, type=1, axis=1, norm="ortho"), type=2, axis=0, norm="ortho")
        return y[ri, ci]

    # a is symmetric: its CSC arrays are also its CSR arrays
    a = sp.csr_matrix((a.data, a.indices, a.indptr), shape=a.shape) if sp.isspmatrix_csc(a) \
        else sp.csr_matrix(a)
    x = np.zeros_like(b)
    res = b.copy()
    z = precondition(res)
    d = z.copy()
    rz = float(res @ z)
    bn = float(np.linalg.norm(b)) or 1.0
    for _ in range(maxiter):
        ad = a @ d
        alpha = rz / float(d @ ad)
        x += alpha * d
        res -= alpha * ad
        if float(np.linalg.norm(res)) <= tol * bn:
            # confirm with the true residual
            if float(np.linalg.norm(b - a @ x)) <= 10 * tol * bn:
                return x, True
        z = precondition(res)
        rz_new = float(res @ z)
        d = z + (rz_new / rz) * d
        rz = rz_new
    return x, False


def _qdldl(a, b):
    """LDL^T of qdldl (AMD ordering) on the upper triangle of ``a``."""
    import qdldl  # optional at run time: without it "auto" uses SuperLU

    upper = sp.triu(sp.csc_matrix(a), format="csc")
    return qdldl.Solver(upper, upper=True).solve(b)


class _NoFactor(Exception):
    """CHOLMOD could not factorise (problem too large, out of memory, ...)."""


def _cholmod(a, b, coords, nd_min: int):
    """CHOLMOD with nested dissection (large lattices) or AMD; its errors as _NoFactor."""
    from sksparse.cholmod import CholmodError, analyze  # optional: scikit-sparse

    n = a.shape[0]
    try:
        if coords is not None and n >= nd_min:
            perm = nested_dissection(coords)
            ap = a[perm][:, perm].tocsc()
            factor = analyze(ap, ordering_method="natural")
            factor.cholesky_inplace(ap)
            x = np.empty(n)
            x[perm] = factor(b[perm])
            return x, "cholmod+nd"
        factor = analyze(a, ordering_method="amd")
        factor.cholesky_inplace(a)
        return factor(b), "cholmod+amd"
    except CholmodError as exc:  # "problem too large", out of memory, not positive definite
        raise _NoFactor(str(exc)) from None


def spd_solve(a: sp.spmatrix, b: np.ndarray, *, options: SolverOptions = DEFAULT_OPTIONS,
              coords: np.ndarray | None = None,
              method: str | None = None) -> tuple[np.ndarray, str]:
    """Solve ``a x = b`` for a symmetric positive-definite sparse ``a``.

    Parameters
    ----------
    a : sparse matrix, shape (n, n)
    b : ndarray, shape (n,)
    options : SolverOptions
        ``options.method`` (``"spectral"`` falls back to the default
        factorisation when the unknowns are not a nearly complete lattice or
        PCG does not converge), the thresholds and ``iterative_tol``.
    coords : ndarray of int, shape (n, 2), optional
        Lattice coordinates of the unknowns, for the nested-dissection
        ordering and spectral PCG.
    method : str, optional
        Overrides ``options.method``.

    Returns
    -------
    x : ndarray
    used : str
        The method that ran, e.g. ``"cholmod+nd"`` or ``"spectral-pcg"``.

    Raises
    ------
    BackendUnavailableError
        When the method asked for is not installed.
    ConvergenceError
        When AMG-CG does not reach ``options.iterative_tol``.
    """
    if method is None:
        method = options.method
    tol = options.iterative_tol
    n = a.shape[0]
    if coords is not None and (method == "spectral"
                               or (method == "auto" and n >= options.spectral_min)):
        box = _lattice_box(coords, int(np.count_nonzero(a.data < 0)), options.spectral_fill)
        if box is not None:
            x, ok = _spectral_pcg(a, b, coords, box, tol, maxiter=options.spectral_maxiter)
            if ok:
                return x, "spectral-pcg"
    if method in ("auto", "spectral"):
        method = default_method(n, options)
    if method == "cholmod":
        if not _have("sksparse"):
            raise BackendUnavailableError(
                "method 'cholmod' needs scikit-sparse: apt-get install libsuitesparse-dev; "
                "pip install 'condperc[cholmod]'"
            )
        try:
            return _cholmod(sp.csc_matrix(a), b, coords, options.nested_dissection_min)
        except (_NoFactor, MemoryError) as exc:
            if _have("pyamg"):  # no factorisation: the iterative method needs O(n) memory
                return spd_solve(a, b, options=options, method="amg")
            raise ConvergenceError(
                f"CHOLMOD cannot factorise the {n}-unknown system ({' '.join(str(exc).split())});"
                " install pyamg for AMG-CG (pip install pyamg)") from None
    if method == "qdldl":
        if not _have("qdldl"):
            raise BackendUnavailableError("method 'qdldl' needs qdldl: pip install qdldl")
        return _qdldl(a, b), "qdldl"
    if method == "splu":
        a = sp.csc_matrix(a)
        lu = spla.splu(a, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                       options=dict(SymmetricMode=True))
        return lu.solve(b), "splu"
    if method == "amg":
        if not _have("pyamg"):
            raise BackendUnavailableError("method 'amg' needs pyamg: pip install pyamg")
        import pyamg  # optional: the fast extra

        a = sp.csr_matrix(a)
        ml = pyamg.smoothed_aggregation_solver(a, symmetry="symmetric")
        residuals: list[float] = []
        x = ml.solve(b, tol=tol, accel="cg", maxiter=500, residuals=residuals)
        bn = float(np.linalg.norm(b)) or 1.0
        if float(np.linalg.norm(b - a @ x)) > 10 * tol * bn:
            raise ConvergenceError(
                f"AMG-CG did not reach relative residual {tol:g} in {len(residuals)} iterations"
            )
        return x, "amg-cg"
    raise ValueError(f"unknown method {method!r}")  # pragma: no cover (validated by callers)
