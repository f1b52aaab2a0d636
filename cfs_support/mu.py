"""Structured singular value (mu) bounds on frequency-response data (Chapter 6).

API summary (for :mod:`cfs_support.dk` and the notebooks)
---------------------------------------------------------
::

    from cfs_support.mu import BlockStructure, mu_bounds
    structure = BlockStructure([(6, 6), (6, 6), (3, 3), (9, 9)])  # 4 full blocks
    res = mu_bounds(M_frd, structure, progress=False)  # M_frd: (nf, nz, nw) complex
    res.upper, res.lower   # (nf,) upper and lower bounds of eq. 6.5
    res.d_scales[k]        # block k: (nf,) positive scale d_k(w) for a full block,
                           # (nf, n, n) Hermitian PD matrix for a scalar block;
                           # normalised so that the LAST block's scale is 1
    res.D_left, res.D_right  # (nf, nz, nz), (nf, nw, nw) block-diagonal D's:
                             # upper == sigma_max(D_left @ M @ inv(D_right))
    res.delta              # (nf, nw, nz) perturbation achieving the lower bound

Performance note: everything is batched small-matrix LAPACK, which gains
nothing from BLAS threads; on a busy machine ``OPENBLAS_NUM_THREADS=1`` (set
before numpy is imported) avoids a large slowdown from OpenBLAS threading.

The D-scaled closed loop is ``D_left M D_right^-1``: the outputs ``z_k`` of
``M`` (inputs of ``Delta_k``) are multiplied by ``d_k`` and its inputs ``w_k``
divided by ``d_k``.  ``mu_upper_bound`` alone is about twice as fast as
``mu_bounds`` (no lower bound).

* ``BlockStructure(blocks)``: ``blocks`` is a list of ``(p, q)`` (complex full
  block ``Delta_k`` of size ``p x q``), ``(n, n, "scalar")`` (complex repeated
  scalar ``delta I_n``), ``(n, n, "real")`` (real repeated scalar
  ``delta I_n``, ``delta in [-1, 1]``) or a plain int ``n`` (``n x n`` full).
  ``Delta = diag(Delta_k)``; ``M`` maps the outputs ``w`` of ``Delta`` to its
  inputs ``z`` (``z = M w``, ``w = Delta z``), so ``M`` has ``sum(q)`` rows and
  ``sum(p)`` columns. ``BlockStructure.from_ab13md(nblock, itype)`` converts
  SLICOT's description.
* ``mu_bounds(M, structure, progress=True, ...) -> MuResult`` -- both bounds of
  eq. 6.5 (plus the D-G upper bound of Fan, Tits & Doyle when real blocks are
  present) at every frequency.
* ``mu_upper_bound(M, structure, ...)`` / ``mu_lower_bound(M, structure, ...)``
  -- the two halves separately (return ``MuResult`` with the other half NaN).
* ``scaled_matrix(M, res)`` -- ``D_left M D_right^-1`` (recomputes the bound).

For D-K iteration: fit ``res.d_scales[k]`` for the full uncertainty blocks
with stable minimum-phase rational functions; the last block (normally the
performance block of Figure 6.10, which is not fitted) is 1 by construction.

Theory (thesis Section 6.3.2-6.3.3)
-----------------------------------
``mu_Delta(M) = 1 / min{ sigma_max(Delta) : det(I - M Delta) = 0 }`` (eq. 6.4;
the sign convention inside the determinant is immaterial because the
uncertainty sets are symmetric) is bounded as in eq. 6.5::

    max_{Q in Q} rho(Q M) <= mu_Delta(M) <= inf_{D in D} sigma_max(D M D^-1).

The two bounds live in their own modules:

* :mod:`cfs_support.mu_upper` -- the right side of eq. 6.5: Osborne start,
  smoothed Newton over the D (and, with real blocks, D-G) scalings, warm
  starts across the frequency grid;
* :mod:`cfs_support.mu_lower` -- the left side: Packard-Doyle power iteration
  and, with real blocks, a search over the real parameters;
* :mod:`cfs_support.mu_structure` -- the block structure both share.

This module is the public API (:func:`mu_bounds`, :func:`mu_upper_bound`,
:func:`mu_lower_bound`, :class:`MuResult`, :func:`scaled_matrix`) and
re-exports :class:`BlockStructure`.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import partial
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from tqdm import tqdm

from .mu_lower import lower_bound_search
from .mu_structure import BlockStructure, as_mu_matrix, as_structure, block_diag_scales, frequency_chunks
from .mu_upper import dscale_upper_bound

__all__ = [
    "BlockStructure",
    "MuResult",
    "mu_bounds",
    "mu_upper_bound",
    "mu_lower_bound",
    "scaled_matrix",
]


class _Deferred:
    """A :class:`MuResult` field (``lower``, ``delta``) that a deferred lower bound fills on first read.

    A data descriptor on a dataclass field (no default: ``__get__(None, cls)``
    raises ``AttributeError``).  The value lives in the instance's
    ``__dict__``; while it is missing, the first read runs the pending
    computation ``__dict__["_pending_lower"]`` (which returns both fields).
    """

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    def __get__(self, obj: Any, objtype: type | None = None) -> Any:
        if obj is None:
            raise AttributeError(self.name)
        d = obj.__dict__
        if self.name not in d:
            d.update(d.pop("_pending_lower")())
        return d[self.name]

    def __set__(self, obj: Any, value: Any) -> None:
        obj.__dict__[self.name] = value


@dataclass
class MuResult:
    """Bounds of eq. 6.5 at each frequency.

    Attributes
    ----------
    upper, lower : ndarray, shape (nf,)
        Upper and lower bounds on ``mu``.
    d_scales : list
        One entry per block: ``(nf,)`` positive scale for a full block,
        ``(nf, n, n)`` Hermitian positive-definite matrix for a repeated scalar
        block; normalised so that the last block's scale is 1 (determinant 1
        for a matrix block).
    g_scales : list
        For real blocks, the Hermitian ``G_k`` ``(nf, n, n)`` of the D-G bound
        (``M^* X_L M + j(G M - M^* G) <= upper^2 X_R`` with ``X = D^* D``);
        ``None`` for complex blocks.
    delta : ndarray, shape (nf, sum p, sum q)
        Structured perturbation with ``sigma_max(delta) <= 1`` whose
        ``rho(M delta)`` (real eigenvalues only with real blocks) is ``lower``.
    structure : BlockStructure

    Notes
    -----
    From ``mu_bounds(..., defer_lower=True)`` the lower bound (``lower`` and
    ``delta``) is computed when one of them is first read.
    """

    upper: np.ndarray
    lower: np.ndarray = _Deferred()
    d_scales: list
    g_scales: list
    delta: np.ndarray = _Deferred()
    structure: BlockStructure
    info: dict = field(default_factory=dict)

    @property
    def D_left(self) -> np.ndarray:
        """Block-diagonal ``D_L`` (nf, sum q, sum q) acting on the rows of M."""
        return block_diag_scales(self.d_scales, self.structure, left=True)

    @property
    def D_right(self) -> np.ndarray:
        """Block-diagonal ``D_R`` (nf, sum p, sum p) acting on the columns of M."""
        return block_diag_scales(self.d_scales, self.structure, left=False)

    @property
    def G(self) -> np.ndarray:
        """Block-diagonal ``G`` (nf, sum p, sum q) of the D-G bound (zero for complex blocks)."""
        s = self.structure
        nf = self.upper.shape[0]
        G = np.zeros((nf, s.n_cols, s.n_rows), complex)
        for k, g in enumerate(self.g_scales):
            if g is not None:
                G[:, s.cols[k], s.rows[k]] = g
        return G


def scaled_matrix(M: ArrayLike, result: MuResult) -> np.ndarray:
    """Return ``D_L M D_R^-1`` for the D-scales of ``result`` (eq. 6.5).

    Parameters
    ----------
    M : array_like, shape (nf, nz, nw) or (nz, nw)
        The data ``result`` was computed for.
    result : MuResult

    Returns
    -------
    ndarray, shape (nf, nz, nw)
        ``sigma_max`` of these matrices equals ``result.upper`` for complex
        structures.
    """
    s = result.structure
    M = as_mu_matrix(M, s)
    return result.D_left @ M @ np.linalg.inv(result.D_right)


def mu_upper_bound(M: ArrayLike, structure: BlockStructure | Sequence, *, progress: bool = True,
                   chunk: int = 2000, mixed: bool = True, method: str = "auto") -> MuResult:
    """Upper bound ``inf_D sigma_max(D M D^-1)`` of eq. 6.5 at every frequency.

    Parameters
    ----------
    M : array_like, shape (nf, nz, nw) or (nz, nw)
        Closed-loop frequency-response data ("M" of Figure 6.1).
    structure : BlockStructure or sequence
        Uncertainty structure (see :class:`BlockStructure`).
    progress : bool
        Show a tqdm progress bar (frequencies solved; the coarse-to-fine
        scheme solves every 4th frequency first).
    chunk : int
        At most this many frequencies are processed together (memory).
    mixed : bool
        With real blocks, use the D-G bound (True) or treat them as complex
        repeated scalars (False: a valid but more conservative bound).
    method : {"auto", "ab13md"}
        See :func:`cfs_support.mu_upper.dscale_upper_bound`; ``"ab13md"``
        returns SLICOT AB13MD's certificate (polished only where it
        certifies more than AB13MD reports).  Single matrices with real
        blocks and an AB13MD structure: the default starts from AB13MD's
        certificate too (timings in ``benchmarks/results_mu.json``).

    Returns
    -------
    MuResult
        ``lower`` and ``delta`` are NaN; see :func:`mu_bounds` for both bounds.

    Raises
    ------
    ValueError
        ``M`` has NaN/inf entries, the wrong number of dimensions, or a shape
        that does not match the block sizes.

    Notes
    -----
    The frequency axis is assumed ordered (warm starts use neighbours); the
    bound is valid for any order.  Ctrl-C raises ``KeyboardInterrupt`` (no
    partial result).  The method is described in the module docstring
    (Osborne start, smoothed Newton with continuation, eq. 6.5).
    """
    s = as_structure(structure)
    M = as_mu_matrix(M, s)
    return _upper_result(M, s, progress, chunk, mixed, method)[0]


def _upper_result(M, s, progress, chunk, mixed, method="auto"):
    """MuResult of the upper bound (lower bound NaN) and the scaled matrices."""
    nf = M.shape[0]
    sol = dscale_upper_bound(M, s, progress=progress, chunk=chunk, mixed=mixed, method=method)
    res = MuResult(upper=sol.upper, lower=np.full(nf, np.nan), d_scales=sol.d_scales,
                   g_scales=sol.g_scales, delta=np.full((nf, s.n_cols, s.n_rows), np.nan + 0j),
                   structure=s)
    return res, sol.scaled


def mu_lower_bound(M: ArrayLike, structure: BlockStructure | Sequence, *, progress: bool = True,
                   n_restarts: int = 3, iters: int = 30, seed: int = 0, chunk: int = 2000,
                   _starts: list | None = None, _upper: np.ndarray | None = None) -> MuResult:
    """Lower bound ``max_Q rho(Q M)`` of eq. 6.5 by power iteration.

    Parameters
    ----------
    M : array_like, shape (nf, nz, nw) or (nz, nw)
    structure : BlockStructure or sequence
    progress : bool
        tqdm progress bar over frequency chunks.
    n_restarts : int
        Random restarts (seeded by ``seed``) besides the given starts.
    iters : int
        Power iterations per run.
    seed : int
        Seed of the random restarts.

    Returns
    -------
    MuResult
        ``upper`` is NaN.
    """
    s = as_structure(structure)
    M = as_mu_matrix(M, s)
    nf = M.shape[0]
    rng = np.random.default_rng(seed)
    lower = np.zeros(nf)
    delta = np.zeros((nf, s.n_cols, s.n_rows), complex)
    with tqdm(total=nf, desc="mu lower bound", disable=not progress, unit="freq") as bar:
        for sl in frequency_chunks(nf, chunk):
            starts = []
            if _starts is not None:
                starts = [(a[sl], z[sl]) for a, z in _starts]
            lb, Q = lower_bound_search(M[sl], s, starts, iters, rng, n_restarts,
                           upper=None if _upper is None else _upper[sl])
            lower[sl] = lb
            delta[sl] = Q
            bar.update(sl.stop - sl.start)
    d = [np.full(nf, np.nan) if kind == "full" else np.full((nf, s.p[k], s.p[k]), np.nan)
         for k, kind in enumerate(s.kinds)]
    return MuResult(upper=np.full(nf, np.nan), lower=lower, d_scales=d,
                    g_scales=[None] * len(s), delta=delta, structure=s)


def mu_bounds(M: ArrayLike, structure: BlockStructure | Sequence, *, progress: bool = True,
              n_restarts: int = 3, iters: int = 30, seed: int = 0, chunk: int = 2000,
              mixed: bool = True, defer_lower: bool = False) -> MuResult:
    """Upper and lower bounds of mu (eq. 6.5) and the D-scales at every frequency.

    Parameters
    ----------
    M : array_like, shape (nf, nz, nw) or (nz, nw)
        Closed-loop frequency-response data (``M`` of Figure 6.1), ``nz =
        sum q_k`` rows, ``nw = sum p_k`` columns.
    structure : BlockStructure or sequence
        Uncertainty structure (see :class:`BlockStructure`).
    progress : bool
        tqdm progress bars (upper, then lower bound).
    n_restarts, iters, seed : int
        Lower-bound power iteration: random restarts, iterations, seed.  The
        first run starts from the top singular vectors of ``D M D^-1``; the
        seeded random restarts (and the real-parameter scan for real blocks)
        are only spent where that run is more than 1e-6 below the upper bound.
    chunk : int
        Frequencies processed together.
    mixed : bool
        With real blocks, use the D-G (mixed mu) upper bound.
    defer_lower : bool
        Compute the lower bound (``lower`` and ``delta``) only when one of
        them is first read, with the same numbers (the power iteration is
        seeded by ``seed`` and starts from this upper bound's scaled matrix).
        For callers that may need only the upper bound and its D-scales,
        such as the D-step of :func:`cfs_support.dk.dk_iteration`.

    Returns
    -------
    MuResult
        ``upper``, ``lower`` (``lower <= mu <= upper``; equal to rounding when
        the bounds meet), ``d_scales`` / ``g_scales`` of the upper bound and
        the perturbation ``delta`` of the lower bound.

    Raises
    ------
    ValueError
        Bad ``M`` (NaN/inf, dimensions, shape not matching the blocks).

    Examples
    --------
    >>> import numpy as np
    >>> M = np.array([[[0.5, 2.0], [0.0, 0.3]]], dtype=complex)
    >>> res = mu_bounds(M, [1, 1], progress=False)    # two 1x1 complex blocks
    >>> bool(abs(res.upper[0] - 0.5) < 1e-6), bool(abs(res.lower[0] - 0.5) < 1e-8)
    (True, True)
    """
    s = as_structure(structure)
    M = as_mu_matrix(M, s)
    res, A = _upper_result(M, s, progress, chunk, mixed)
    lower = partial(_lower_fields, M, s, res, A, progress=progress, n_restarts=n_restarts, iters=iters, seed=seed,
                    chunk=chunk)
    if defer_lower:
        del res.__dict__["lower"], res.__dict__["delta"]
        res.__dict__["_pending_lower"] = lower
    else:
        res.__dict__.update(lower())
    return res


def _lower_fields(M: np.ndarray, s: BlockStructure, res: MuResult, A: np.ndarray, *, progress: bool,
                  n_restarts: int, iters: int, seed: int, chunk: int) -> dict[str, np.ndarray]:
    """``lower`` and ``delta`` of :func:`mu_bounds`, from the upper bound ``res`` and its scaled matrices ``A``."""
    # start the power iteration from the top singular vectors of D M D^-1
    U, S, Vh = np.linalg.svd(A)
    u = U[:, :, 0]
    v = np.conj(Vh[:, 0, :])
    DL, DR = res.D_left, res.D_right
    a0 = np.linalg.solve(DR, v[:, :, None])[:, :, 0]
    z0 = np.einsum("fji,fj->fi", np.conj(DL), u)
    lo = mu_lower_bound(M, s, progress=progress, n_restarts=n_restarts, iters=iters, seed=seed,
                        chunk=chunk, _starts=[(a0, z0)], _upper=res.upper)
    # not clipped: may exceed upper by rounding (~1e-14)
    return {"lower": lo.lower, "delta": lo.delta}



# ---------------------------------------------------------------------------
# Nested frequency grids for the grid-resolution study of 6.5.4 (kept
# self-contained at the end of the file; appended for notebook 06)
# ---------------------------------------------------------------------------
__all__ += ["nested_log_grids"]


def nested_log_grids(w_min: float, w_max: float, n_coarse: int, n_fine: int) -> tuple[np.ndarray, np.ndarray]:
    """A coarse and a fine log-spaced grid, the fine one containing the coarse one (6.5.4).

    "Frequencies where mu > 1 can be missed" on a coarse grid (6.5.4); to
    see it, mu is computed on a coarse grid and on a finer grid that contains
    every coarse point, so the fine peak can only be larger.  The fine grid
    has ``(n_coarse - 1) * ceil((n_fine - 1) / (n_coarse - 1)) + 1 >= n_fine``
    points: every ``k``-th of them is a coarse point (up to round-off of
    :func:`numpy.geomspace`).

    Parameters
    ----------
    w_min, w_max : float
        Range [rad/s], ``0 < w_min < w_max``.
    n_coarse : int
        Points of the coarse grid (>= 2).
    n_fine : int
        Minimum number of points of the fine grid (>= n_coarse).

    Returns
    -------
    coarse, fine : ndarray
        ``np.geomspace`` grids.

    Raises
    ------
    ValueError
        A bad range or bad point counts.
    """
    if not (np.isfinite(w_min) and np.isfinite(w_max) and 0 < w_min < w_max):
        raise ValueError(f"need 0 < w_min < w_max, got {w_min!r}, {w_max!r}")
    if int(n_coarse) != n_coarse or int(n_fine) != n_fine or not 2 <= n_coarse <= n_fine:
        raise ValueError(f"need integers 2 <= n_coarse <= n_fine, got {n_coarse!r}, {n_fine!r}")
    n_coarse, n_fine = int(n_coarse), int(n_fine)
    n_nested = (n_coarse - 1) * int(np.ceil((n_fine - 1) / (n_coarse - 1))) + 1
    return np.geomspace(w_min, w_max, n_coarse), np.geomspace(w_min, w_max, n_nested)
