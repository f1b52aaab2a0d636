"""Lower bound of the structured singular value: power iteration and real-parameter search (Section 6.3.3).

The left side of eq. 6.5, ``max_{Q in Q} rho(Q M) <= mu_Delta(M)``: every
candidate is an explicit structured perturbation, so the bound is always
valid.  The public entry point is :func:`lower_bound_search`;
:func:`cfs_support.mu.mu_lower_bound` and :func:`cfs_support.mu.mu_bounds`
wrap it.

Lower bound (left side of eq. 6.5): the power iteration of Packard & Doyle
(1993) for complex blocks, started from the top singular vectors of the
scaled matrix of the upper bound plus seeded random restarts.  Every candidate
``Q`` is evaluated exactly (``rho(M Q)`` by an eigenvalue decomposition), so
the reported lower bound is always valid.  With real blocks only real
eigenvalues of ``M Delta`` count (``Delta / lambda`` must stay in the real
structure).  The real parameters are then scanned (each real block alone,
the sign pattern of the power iteration and the sign vertices, magnitudes on
a grid relative to the complex-mu lower bound) and refined by a seeded random
hill climb; for each value the real loop is closed and the complex blocks of
the resulting LFT are handled by the power iteration, which gives an explicit
destabilising ``Delta``.  Without complex blocks the vertices
``delta_i = +-1`` are tried (exact for a single real block:
``mu = max |real eigenvalue|``).  This mixed lower bound is a heuristic: on
random problems it is within 0-8 % of the upper bound (a brute-force grid
over the real parameters does not do better by more than ~5 %), and for
several purely real blocks facing a complex ``M`` it is usually 0 (finding
``delta`` with ``det(I - M Delta) = 0`` then needs a root search in the real
parameters, not implemented).

References
----------
Packard, A. and Doyle, J. C. (1993), "The complex structured singular value",
Automatica 29(1), 71-109.
"""
from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

from .mu_structure import BlockStructure

__all__ = ["lower_bound_search"]


def _q_from_vectors(b, w, s, real_as_complex=False):
    """Structured Q (nf, sum p, sum q) aligning b (Delta input) to w (Delta output)."""
    nf = b.shape[0]
    Q = np.zeros((nf, s.n_cols, s.n_rows), complex)
    for k, kind in enumerate(s.kinds):
        r, c = s.rows[k], s.cols[k]
        bk, wk = b[:, r], w[:, c]
        if kind == "full":
            nb_ = np.linalg.norm(bk, axis=1)
            nw_ = np.linalg.norm(wk, axis=1)
            den = np.maximum(nb_ * nw_, 1e-300)
            Q[:, c, r] = wk[:, :, None] * np.conj(bk)[:, None, :] / den[:, None, None]
            bad = (nb_ * nw_) < 1e-300
            if np.any(bad):
                Q[bad, c, r] = 0.0
        else:
            ip = np.einsum("fi,fi->f", np.conj(bk), wk)
            ph = np.where(np.abs(ip) > 1e-300, ip / np.maximum(np.abs(ip), 1e-300), 1.0)
            if kind == "real" and not real_as_complex:
                ph = np.sign(ph.real) + (ph.real == 0)
            n = s.p[k]
            Q[:, c, r] = ph[:, None, None] * np.eye(n)
    return Q


def _rho(M, Q, real):
    lam = np.linalg.eigvals(M @ Q)
    if not real:
        return np.abs(lam).max(axis=1)
    isreal = np.abs(lam.imag) <= 1e-9 * np.maximum(np.abs(lam), 1e-300)
    return np.where(isreal, np.abs(lam.real), 0.0).max(axis=1)


def _power_iteration(M, s, a, z, iters):
    """Packard-Doyle power iteration for complex mu (real blocks treated as complex)."""
    MH = np.conj(np.swapaxes(M, 1, 2))
    w = np.einsum("fij,fj->fi", MH, z)
    b = None
    for _ in range(iters):
        b = np.einsum("fij,fj->fi", M, a)
        b /= np.maximum(np.linalg.norm(b, axis=1), 1e-300)[:, None]
        z = np.empty_like(b)
        for k, kind in enumerate(s.kinds):
            r, c = s.rows[k], s.cols[k]
            if kind == "full":
                f = np.linalg.norm(w[:, c], axis=1) / np.maximum(np.linalg.norm(b[:, r], axis=1), 1e-300)
                z[:, r] = f[:, None] * b[:, r]
            else:
                ip = np.einsum("fi,fi->f", np.conj(b[:, r]), w[:, c])
                q = ip / np.maximum(np.abs(ip), 1e-300)
                z[:, r] = np.conj(q)[:, None] * w[:, c]
        w = np.einsum("fij,fj->fi", MH, z)
        w /= np.maximum(np.linalg.norm(w, axis=1), 1e-300)[:, None]
        a = np.empty_like(w)
        for k, kind in enumerate(s.kinds):
            r, c = s.rows[k], s.cols[k]
            if kind == "full":
                f = np.linalg.norm(b[:, r], axis=1) / np.maximum(np.linalg.norm(w[:, c], axis=1), 1e-300)
                a[:, c] = f[:, None] * w[:, c]
            else:
                ip = np.einsum("fi,fi->f", np.conj(b[:, r]), w[:, c])
                q = ip / np.maximum(np.abs(ip), 1e-300)
                a[:, c] = q[:, None] * b[:, r]
    return b, w, z


def lower_bound_search(M: np.ndarray, s: BlockStructure, starts: Sequence[tuple[np.ndarray, np.ndarray]],
                       iters: int, rng: np.random.Generator, n_random: int, upper: np.ndarray | None = None,
                       gap: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """Best valid lower bound of eq. 6.5 over power-iteration runs (and, with real blocks, the real scan).

    Parameters
    ----------
    M : ndarray, shape (nf, nz, nw)
        Validated complex data.
    s : BlockStructure
    starts : sequence of (a, z)
        Start vectors ``a`` (nf, nw) and ``z`` (nf, nz) of the power iteration.
    iters : int
        Power iterations per run.
    rng : numpy.random.Generator
        Source of the seeded random restarts.
    n_random : int
        Random restarts.
    upper : ndarray, shape (nf,), optional
        Upper bound: restarts are spent only where the bound is below it.
    gap : float
        Relative gap below ``upper`` that triggers restarts.

    Returns
    -------
    lower : ndarray, shape (nf,)
    delta : ndarray, shape (nf, nw, nz)
        Structured perturbations, ``sigma_max <= 1``, with ``rho(M delta)``
        (real eigenvalues only with real blocks) equal to ``lower``.

    Notes
    -----
    The given ``starts`` are run at every frequency; the ``n_random`` seeded
    random restarts (and, with real blocks, the real-parameter scan) only
    where the lower bound is still below ``upper * (1 - gap)``.
    """
    nf = M.shape[0]
    real = s.has_real
    best = np.zeros(nf)
    bestQ = np.zeros((nf, s.n_cols, s.n_rows), complex)
    cplx_best = np.zeros(nf)       # complex mu lower bound (real blocks as complex)
    signs = []

    def run(idx, a, z):
        Mi = M[idx]
        b, w, _ = _power_iteration(Mi, s, a, z, iters)
        Q = _q_from_vectors(b, w, s)
        r = _rho(Mi, Q, real)
        imp = r > best[idx]
        best[idx[imp]] = r[imp]
        bestQ[idx[imp]] = Q[imp]
        if real:
            cplx_best[idx] = np.maximum(
                cplx_best[idx], _rho(Mi, _q_from_vectors(b, w, s, real_as_complex=True), False))
            sg = np.ones((nf, sum(k == "real" for k in s.kinds)))
            sg[idx] = np.stack([Q[:, s.cols[k], s.rows[k]][:, 0, 0].real
                                for k, kind in enumerate(s.kinds) if kind == "real"], axis=1)
            signs.append(sg)

    allf = np.arange(nf)
    for a, z in starts:
        run(allf, a, z)
    need = allf if upper is None else np.nonzero(best < upper * (1 - gap))[0]
    if need.size == 0:
        return best, bestQ
    for _ in range(n_random):
        a = rng.standard_normal((need.size, s.n_cols)) + 1j * rng.standard_normal((need.size, s.n_cols))
        z = rng.standard_normal((need.size, s.n_rows)) + 1j * rng.standard_normal((need.size, s.n_rows))
        run(need, a, z)
    if real:
        lb, Q = _mixed_lower(M[need], s, cplx_best[need], [sg[need] for sg in signs], rng, iters,
                             upper=None if upper is None else upper[need])
        imp = lb > best[need]
        best[need[imp]] = lb[imp]
        bestQ[need[imp]] = Q[imp]
    return best, bestQ


def _mixed_lower(M, s, scale, signs, rng, iters,
                 multipliers=(0.8, 0.9, 1.0, 1.1, 1.25, 1.5, 2.0, 3.0, 5.0, 10.0), n_climb=40,
                 upper=None, start=None, climb_steps=0, inner_iters=10):
    """Lower bound with real blocks: scan the real parameters, complex mu of the rest.

    For real values ``delta_R`` (``max |delta_i| = rho``) the loop through the
    real blocks is closed, ``T = M_CC + M_CR D_R (I - M_RR D_R)^-1 M_RC``, and
    a complex-block perturbation ``Q_C / beta`` with ``det(I - T Q_C/beta) = 0``
    is found by power iteration on ``T``.  ``Delta = diag(D_R, Q_C / beta)``
    then makes ``I - M Delta`` singular, so ``mu >= 1 / max(rho, 1/beta)``.
    ``rho`` is scanned on a grid relative to ``1 / scale`` (``scale`` = complex
    mu lower bound, an upper estimate of the mixed mu), along each real
    block alone and along the sign pattern of the complex power iteration.
    Without complex blocks the vertices ``delta_i = +-1`` (all of them for at
    most 6 real blocks) and the same one-block scans are used, scored by the
    largest real eigenvalue of ``M Delta``.
    """
    nf = M.shape[0]
    real_k = [k for k, kind in enumerate(s.kinds) if kind == "real"]
    cplx_k = [k for k, kind in enumerate(s.kinds) if kind != "real"]
    best = np.zeros(nf)
    bestQ = np.zeros((nf, s.n_cols, s.n_rows), complex)
    nr = len(real_k)
    # directions of the real parameter vector
    dirs = [np.eye(nr)[i] for i in range(nr)]
    dirs += [-d for d in dirs]
    if nr > 1:
        seen = []
        for sg in signs:
            sg = np.where(sg >= 0, 1.0, -1.0)     # per-frequency (nf, nr)
            sg = sg * sg[:, :1]                   # sign of the first block +1 (pairs +-)
            if not any(np.array_equal(sg, o) for o in seen):
                seen.append(sg)
                dirs += [sg, -sg]
    if not cplx_k:
        if nr <= 6:
                    dirs += [np.array(v, float) for v in itertools.product((-1.0, 1.0), repeat=nr)]
        for d in dirs:
            d = np.broadcast_to(d, (nf, nr))
            Q = np.zeros((nf, s.n_cols, s.n_rows), complex)
            for i, k in enumerate(real_k):
                Q[:, s.cols[k], s.rows[k]] = d[:, i, None, None] * np.eye(s.p[k])
            # scale so that the real block of largest |delta| is +-1
            m = np.maximum(np.abs(d).max(axis=1), 1e-300)
            Q /= m[:, None, None]
            r = _rho(M, Q, True)
            imp = r > best
            best[imp] = r[imp]
            bestQ[imp] = Q[imp]
        return best, bestQ
    rR = np.concatenate([np.arange(s.rows[k].start, s.rows[k].stop) for k in real_k])
    cR = np.concatenate([np.arange(s.cols[k].start, s.cols[k].stop) for k in real_k])
    rC = np.concatenate([np.arange(s.rows[k].start, s.rows[k].stop) for k in cplx_k])
    cC = np.concatenate([np.arange(s.cols[k].start, s.cols[k].stop) for k in cplx_k])
    sC = BlockStructure([s.blocks[k] for k in cplx_k])
    M_RR = M[:, rR][:, :, cR]
    M_RC = M[:, rR][:, :, cC]
    M_CR = M[:, rC][:, :, cR]
    M_CC = M[:, rC][:, :, cC]
    nR = rR.size
    rep = np.concatenate([np.full(s.p[k], i) for i, k in enumerate(real_k)])
    state = {"a": rng.standard_normal((nf, sC.n_cols)) + 1j * rng.standard_normal((nf, sC.n_cols)),
             "z": rng.standard_normal((nf, sC.n_rows)) + 1j * rng.standard_normal((nf, sC.n_rows))}
    best_d = np.zeros((nf, nr))

    def evaluate(dv):
        """Candidate for real values dv (nf, nr); updates best / bestQ / best_d."""
        rho = np.maximum(np.abs(dv).max(axis=1), 1e-300)
        dR = dv[:, rep]                                       # (nf, nR) diagonal of D_R
        Iz = np.eye(nR) - M_RR * dR[:, None, :]
        try:
            X = np.linalg.solve(Iz, M_RC)
        except np.linalg.LinAlgError:
            return
        T = M_CC + (M_CR * dR[:, None, :]) @ X
        b, w, zz = _power_iteration(T, sC, state["a"], state["z"], inner_iters)
        QC = _q_from_vectors(b, w, sC)
        lam = np.linalg.eigvals(T @ QC)
        l1 = lam[np.arange(nf), np.argmax(np.abs(lam), axis=1)]
        beta = np.abs(l1)
        ok = beta > 1e-300
        ph = np.where(ok, np.conj(l1) / np.maximum(beta, 1e-300), 1.0)
        sig = np.maximum(rho, 1.0 / np.maximum(beta, 1e-300))     # sigma_max(Delta)
        Q = np.zeros((nf, s.n_cols, s.n_rows), complex)
        for i, k in enumerate(real_k):
            Q[:, s.cols[k], s.rows[k]] = (dv[:, i] / sig)[:, None, None] * np.eye(s.p[k])
        # Q_C e^{-i arg l1} / beta, normalised by sig
        QCn = QC * (ph / (np.maximum(beta, 1e-300) * sig))[:, None, None]
        for j, k in enumerate(cplx_k):
            Q[:, s.cols[k], s.rows[k]] = QCn[:, sC.cols[j], sC.rows[j]]
        # I - M Q / (1/sig) is singular by construction: value 1/sig; verify the
        # improving candidates exactly (largest real eigenvalue of M Q)
        cand = np.where(ok, 1.0 / sig, 0.0)
        ii = np.nonzero(cand > best * (1 + 1e-12))[0]
        if ii.size:
            r = _rho(M[ii], Q[ii], True)
            imp = r > best[ii]
            jj = ii[imp]
            best[jj] = r[imp]
            bestQ[jj] = Q[jj]
            best_d[jj] = dv[jj]
        state["a"] = np.einsum("fij,fj->fi", QC, b)       # warm start the next run
        state["z"] = zz

    if start is not None:                      # hill-climb only (recursive call)
        best[:], bestQ[:], best_d[:] = start
        for it in range(climb_steps):
            step = 0.3 * 0.9 ** it * np.abs(best_d).max(axis=1, keepdims=True)
            evaluate(best_d + step * rng.standard_normal((nf, nr)))
        return best, bestQ
    if nr <= 4:
            dirs += [np.array(v, float) for v in itertools.product((-1.0, 1.0), repeat=nr)][1:-1]
    inv_scale = 1.0 / np.maximum(scale, 1e-300)
    for d in dirs:
        d = np.broadcast_to(d, (nf, nr))
        for mult in multipliers:
            evaluate(d * (mult * inv_scale)[:, None])
    # random hill climb in the real parameters around the best point, where
    # the bound is not yet within 1e-4 of the upper bound
    climb = np.ones(nf, bool) if upper is None else best < upper * (1 - 1e-4)
    sel = np.nonzero(climb)[0]
    if sel.size and n_climb:
        sub = _mixed_lower(M[sel], s, scale[sel], [], rng, iters, multipliers=(), n_climb=0,
                           start=(best[sel], bestQ[sel], best_d[sel]), climb_steps=n_climb,
                           inner_iters=inner_iters)
        best[sel], bestQ[sel] = sub
    return best, bestQ
