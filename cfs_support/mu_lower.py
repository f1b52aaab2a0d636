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
``mu = max |real eigenvalue|``).

Local refinement (:func:`refine_real_eigenvalue`, real blocks present): the
best perturbation found, and seeded random structured ones, are refined by
following one eigenvalue ``lambda`` of ``M Q`` and moving the structured
coordinates of ``Q`` (real ``u`` in [-1, 1]; ``w b^*`` for a complex full
block; ``z I`` for a complex scalar) by least-norm steps that raise ``Re
lambda`` and drive ``Im lambda`` to 0 (first-order eigenvalue perturbation),
inside the unit ball of the structure.  A real ``lambda > 0`` gives the
destabilising ``Delta = Q / lambda`` (``det(I - M Delta) = 0``,
``sigma_max(Delta) = 1 / lambda`` after the normalisation of
:func:`orient_perturbation`), which ``MuResult.delta`` returns.

This mixed lower bound is a local search, not a guarantee of tightness.
Measured (``benchmarks/results_mu.json``, ``issue13.mixed_lower_bound``: 60
seeded random mixed structures, 1-3 real 1x1 blocks and 1-2 complex full
blocks, complex ``M``): ``1 - lower/upper`` has median 0.4 %, 90th
percentile 6 %, maximum 10 %; on the 37 cases with one complex block an
independent Nelder-Mead search for a destabilising perturbation is at most
1/0.957 of our lower bound, so much of the remaining gap is the D-G upper
bound's conservatism, not the lower bound's.  The tests show a seeded case
where a fine grid does 12 % better (``tests/test_mu.py``).  For several
purely real blocks facing a complex ``M`` the lower bound can be 0 (no
perturbation found).

References
----------
Packard, A. and Doyle, J. C. (1993), "The complex structured singular value",
Automatica 29(1), 71-109.
"""
from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

from .mu_structure import BlockStructure, power_of_two_scale

__all__ = ["lower_bound_search", "refine_real_eigenvalue", "random_structured", "orient_perturbation"]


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
                       gap: float = 1e-6, n_refine: int = 4) -> tuple[np.ndarray, np.ndarray]:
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
    # scale invariance: search on M / c (c a power of two per frequency, exact)
    c = power_of_two_scale(M)
    lower, Q = _search(M / c[:, None, None], s, starts, iters, rng, n_random,
                       None if upper is None else upper / c, gap, n_refine)
    return lower * c, Q


def _search(M, s, starts, iters, rng, n_random, upper, gap, n_refine):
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
        return orient_perturbation(M, s, bestQ)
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
        # local refinement (det(I - M Q / lambda) = 0) of the best perturbation found
        # and of seeded random structured starts
        starts_q = [(bestQ[need], "modulus"), (bestQ[need], "real")]
        starts_q += [(random_structured(s, need.size, rng), "real") for _ in range(n_refine)]
        for Q0, track in starts_q:
            lb, Q = refine_real_eigenvalue(M[need], s, Q0, track=track)
            imp = lb > best[need]
            best[need[imp]] = lb[imp]
            bestQ[need[imp]] = Q[imp]
    return orient_perturbation(M, s, bestQ)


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


# --------------------------------------------------------------------------
# local refinement of a destabilising perturbation (mixed structures)
# --------------------------------------------------------------------------
class _Perturbation:
    """Structured ``Q`` (``sigma_max <= 1``) in local coordinates, batched over frequencies.

    Real block: ``u I`` (``u`` in [-1, 1]); complex full block: ``w b^*``
    (``|w| <= 1``, ``|b| = 1``); complex repeated scalar: ``z I`` (``|z| <= 1``).
    """

    def __init__(self, Q, s):
        self.s = s
        self.u, self.w, self.b, self.z = {}, {}, {}, {}
        for k, kind in enumerate(s.kinds):
            Qk = Q[:, s.cols[k], s.rows[k]]
            if kind == "real":
                self.u[k] = np.clip(Qk[:, 0, 0].real, -1.0, 1.0)
            elif kind == "scalar":
                self.z[k] = Qk[:, 0, 0].copy()
            else:
                U, sv, Vh = np.linalg.svd(Qk)
                self.w[k] = U[:, :, 0] * np.minimum(sv[:, :1], 1.0)
                self.b[k] = np.conj(Vh[:, 0, :])
        self._project()

    def copy(self):
        new = _Perturbation.__new__(_Perturbation)
        new.s = self.s
        new.u = {k: v.copy() for k, v in self.u.items()}
        new.w = {k: v.copy() for k, v in self.w.items()}
        new.b = {k: v.copy() for k, v in self.b.items()}
        new.z = {k: v.copy() for k, v in self.z.items()}
        return new

    def take(self, idx):
        new = self.copy()
        for d in (new.u, new.w, new.b, new.z):
            for k in d:
                d[k] = d[k][idx]
        return new

    def put(self, idx, other):
        for d, o in ((self.u, other.u), (self.w, other.w), (self.b, other.b), (self.z, other.z)):
            for k in d:
                d[k][idx] = o[k]

    def _project(self):
        for k in self.u:
            self.u[k] = np.clip(self.u[k], -1.0, 1.0)
        for k in self.w:
            nw = np.linalg.norm(self.w[k], axis=1, keepdims=True)
            self.w[k] = self.w[k] / np.maximum(nw, 1.0)
            nb = np.linalg.norm(self.b[k], axis=1, keepdims=True)
            self.b[k] = self.b[k] / np.maximum(nb, 1e-300)
        for k in self.z:
            self.z[k] = self.z[k] / np.maximum(np.abs(self.z[k]), 1.0)

    def Q(self):
        s = self.s
        nf = next(iter({**self.u, **self.w, **self.z}.values())).shape[0]
        Q = np.zeros((nf, s.n_cols, s.n_rows), complex)
        for k, kind in enumerate(s.kinds):
            c, r = s.cols[k], s.rows[k]
            if kind == "real":
                Q[:, c, r] = self.u[k][:, None, None] * np.eye(s.p[k])
            elif kind == "scalar":
                Q[:, c, r] = self.z[k][:, None, None] * np.eye(s.p[k])
            else:
                Q[:, c, r] = self.w[k][:, :, None] * np.conj(self.b[k])[:, None, :]
        return Q

    def derivatives(self, ell, x):
        """Complex derivatives of a simple eigenvalue ``lambda`` of ``M Q`` w.r.t. the real
        coordinates (``d lambda = ell dQ x``, ``ell = y^* M / (y^* x)``): (nf, ncoord)."""
        s = self.s
        cols = []
        for k, kind in enumerate(s.kinds):
            lk, xk = ell[:, s.cols[k]], x[:, s.rows[k]]
            if kind == "real":
                cols.append(np.sum(lk * xk, axis=1)[:, None])
            elif kind == "scalar":
                t = np.sum(lk * xk, axis=1)[:, None]
                cols += [t, 1j * t]
            else:
                bx = np.einsum("fi,fi->f", np.conj(self.b[k]), xk)[:, None]
                lw = np.einsum("fi,fi->f", lk, self.w[k])[:, None]
                cols += [lk * bx, 1j * lk * bx, lw * xk, -1j * lw * xk]
        return np.concatenate(cols, axis=1)

    def constrain(self, J, dp=None):
        """Columns of ``J`` (na, 2, ncoord) restricted to the feasible directions.

        ``b`` (unit) and ``w``, ``z`` on their bound move in the tangent space
        of the sphere; a real ``u`` at +-1 whose step ``dp`` would push it out
        is frozen.
        """
        s = self.s
        J = J.copy()
        j = 0

        def tangent(jj, vec, active):
            om = np.concatenate([vec.real, vec.imag], axis=1)
            om = om / np.maximum(np.linalg.norm(om, axis=1, keepdims=True), 1e-300)
            blk = J[:, :, jj]
            proj = blk - np.einsum("fab,fb->fa", blk, om)[:, :, None] * om[:, None, :]
            J[:, :, jj] = np.where(active[:, None, None], proj, blk)

        for k, kind in enumerate(s.kinds):
            if kind == "real":
                if dp is not None:
                    u = self.u[k]
                    out = (np.abs(u) >= 1 - 1e-12) & (np.sign(dp[:, j]) == np.sign(u))
                    J[out, :, j] = 0.0
                j += 1
            elif kind == "scalar":
                z = self.z[k][:, None]
                tangent(np.arange(j, j + 2), z, np.abs(z[:, 0]) >= 1 - 1e-12)
                j += 2
            else:
                p, q = s.p[k], s.q[k]
                w = self.w[k]
                tangent(np.arange(j, j + 2 * p), w, np.linalg.norm(w, axis=1) >= 1 - 1e-12)
                j += 2 * p
                tangent(np.arange(j, j + 2 * q), self.b[k], np.ones(w.shape[0], bool))
                j += 2 * q
        return J

    def step(self, dp):
        """New perturbation after the coordinate step ``dp`` (nf, ncoord), projected."""
        new = self.copy()
        s = self.s
        j = 0
        for k, kind in enumerate(s.kinds):
            if kind == "real":
                new.u[k] = new.u[k] + dp[:, j]
                j += 1
            elif kind == "scalar":
                new.z[k] = new.z[k] + dp[:, j] + 1j * dp[:, j + 1]
                j += 2
            else:
                p, q = s.p[k], s.q[k]
                new.w[k] = new.w[k] + dp[:, j:j + p] + 1j * dp[:, j + p:j + 2 * p]
                j += 2 * p
                new.b[k] = new.b[k] + dp[:, j:j + q] + 1j * dp[:, j + q:j + 2 * q]
                j += 2 * q
        new._project()
        return new


def orient_perturbation(M: np.ndarray, s: BlockStructure, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Normalise structured ``Q`` to ``sigma_max(Q) = 1`` and turn it so that ``M Q`` has the eigenvalue ``+lower``.

    ``lower`` is the largest modulus of an eigenvalue of ``M Q`` (real
    eigenvalues only with real blocks, relative imaginary part <= 1e-9).  The
    turn is a sign (real blocks present) or a phase ``e^{-j arg lambda}``
    (complex blocks only), both inside the structure.  Then ``Delta = Q /
    lower`` has ``sigma_max(Delta) = 1 / lower`` and ``I - M Delta`` is
    singular (to rounding), the certificate of ``mu >= lower`` (eq. 6.4).

    Parameters
    ----------
    M : ndarray, shape (nf, nz, nw)
    s : BlockStructure
    Q : ndarray, shape (nf, nw, nz)

    Returns
    -------
    lower : ndarray, shape (nf,)
    Q : ndarray, shape (nf, nw, nz)
    """
    nf = M.shape[0]
    nrm = np.linalg.norm(Q, 2, axis=(1, 2)) if Q.size else np.zeros(nf)
    Q = np.where((nrm > 0)[:, None, None], Q / np.where(nrm > 0, nrm, 1.0)[:, None, None], Q)
    lam = np.linalg.eigvals(M @ Q)
    if s.has_real:
        ok = np.abs(lam.imag) <= 1e-9 * np.maximum(np.abs(lam), 1e-300)
        score = np.where(ok, np.abs(lam.real), -1.0)
    else:
        score = np.abs(lam)
    i = np.argmax(score, axis=1)
    l1 = lam[np.arange(nf), i]
    lower = np.maximum(score[np.arange(nf), i], 0.0)
    if s.has_real:
        turn = np.where(l1.real < 0, -1.0, 1.0).astype(complex)
    else:
        turn = np.where(np.abs(l1) > 0, np.conj(l1) / np.maximum(np.abs(l1), 1e-300), 1.0)
    return lower, Q * turn[:, None, None]


def random_structured(s: BlockStructure, nf: int, rng: np.random.Generator) -> np.ndarray:
    """Seeded random structured perturbations of unit norm, shape (nf, sum p, sum q).

    Real blocks ``u I`` with ``u`` uniform in [-1, 1], complex full blocks
    ``w b^*`` with unit random ``w``, ``b``, complex scalars ``e^{j theta} I``.
    """
    Q = np.zeros((nf, s.n_cols, s.n_rows), complex)
    for k, kind in enumerate(s.kinds):
        c, r = s.cols[k], s.rows[k]
        if kind == "real":
            Q[:, c, r] = rng.uniform(-1, 1, nf)[:, None, None] * np.eye(s.p[k])
        elif kind == "scalar":
            Q[:, c, r] = np.exp(2j * np.pi * rng.uniform(size=nf))[:, None, None] * np.eye(s.p[k])
        else:
            w = rng.standard_normal((nf, s.p[k])) + 1j * rng.standard_normal((nf, s.p[k]))
            b = rng.standard_normal((nf, s.q[k])) + 1j * rng.standard_normal((nf, s.q[k]))
            w /= np.linalg.norm(w, axis=1, keepdims=True)
            b /= np.linalg.norm(b, axis=1, keepdims=True)
            Q[:, c, r] = w[:, :, None] * np.conj(b)[:, None, :]
    return Q


def _least_norm_step(J, rhs):
    """Least-norm ``dp`` with ``J dp = rhs`` (J: (n, 2, k)), regularised where J is rank deficient."""
    JJ = J @ np.swapaxes(J, 1, 2)
    reg = 1e-12 * np.maximum(np.trace(JJ, axis1=1, axis2=2), 1e-300)
    sol = np.linalg.solve(JJ + reg[:, None, None] * np.eye(2), rhs[:, :, None])[:, :, 0]
    return np.einsum("fij,fi->fj", J, sol)


def _tracked_eig(MQ, target):
    """Eigenvalue of each ``MQ`` nearest ``target``, its right vector and its left row (y^*/(y^* x))."""
    lam, V = np.linalg.eig(MQ)
    i = np.argmin(np.abs(lam - target[:, None]), axis=1)
    f = np.arange(MQ.shape[0])
    try:
        Vi = np.linalg.inv(V)
    except np.linalg.LinAlgError:
        Vi = np.linalg.pinv(V)
    return lam[f, i], V[f, :, i], Vi[f, i, :]


def refine_real_eigenvalue(M: np.ndarray, s: BlockStructure, Q0: np.ndarray, *, iters: int = 40,
                           track: str = "real") -> tuple[np.ndarray, np.ndarray]:
    """Local refinement of a destabilising perturbation for a mixed structure.

    Starting from structured ``Q0`` (``sigma_max <= 1``), follow one
    eigenvalue ``lambda`` of ``M Q`` (``track="real"``: the one nearest to a
    large real one, largest ``|Re lambda| - 10 |Im lambda|``; ``"modulus"``:
    the largest; sign flipped to ``Re lambda > 0``) and move the
    structured coordinates of ``Q`` (see :class:`_Perturbation`) by
    least-norm steps that increase ``Re lambda`` while driving ``Im lambda``
    to 0 (first-order eigenvalue perturbation, ``d lambda = y^* M dQ x /
    y^* x``), within the unit ball of the structure.  A real eigenvalue
    ``lambda > 0`` of ``M Q`` makes ``I - M (Q / lambda)`` singular with
    ``sigma_max(Q / lambda) <= 1 / lambda``: the lower bound ``lambda``.

    Parameters
    ----------
    M : ndarray, shape (nf, nz, nw)
    s : BlockStructure
    Q0 : ndarray, shape (nf, nw, nz)
        Start perturbations (structured, ``sigma_max <= 1``).
    iters : int
        Steps per frequency.
    track : {"real", "modulus"}
        Which eigenvalue of ``M Q0`` to follow.

    Returns
    -------
    lower : ndarray, shape (nf,)
        ``lambda`` where the final eigenvalue is real (relative imaginary
        part <= 1e-9, as in the rest of this module), else 0.
    Q : ndarray, shape (nf, nw, nz)
        The refined perturbations (sign chosen so that ``lambda > 0``).
    """
    nf = M.shape[0]
    pert = _Perturbation(Q0, s)
    Q = pert.Q()
    lam = np.linalg.eigvals(M @ Q)
    if track == "modulus":
        score = np.abs(lam)
    else:                  # the eigenvalue nearest to a large real one
        score = np.abs(lam.real) - 10.0 * np.abs(lam.imag)
    lam0 = lam[np.arange(nf), np.argmax(score, axis=1)]
    # orient so that the tracked eigenvalue has a positive real part
    flip = lam0.real < 0
    if np.any(flip):
        for d in (pert.u, pert.w):
            for k in d:
                d[k][flip] = -d[k][flip]
        for k in pert.z:
            pert.z[k][flip] = -pert.z[k][flip]
        lam0 = np.where(flip, -lam0, lam0)
    lam, x, ell = _tracked_eig(M @ pert.Q(), lam0)
    eta = np.full(nf, 0.1)
    kappa = 10.0

    def merit(lv):
        return lv.real - kappa * np.abs(lv.imag)

    for _ in range(iters):
        act = np.nonzero(eta > 1e-7)[0]
        if act.size == 0:
            break
        pa = pert.take(act)
        c = pa.derivatives(np.einsum("fi,fij->fj", ell[act], M[act]), x[act])
        J0 = np.stack([c.real, c.imag], axis=1)                         # (na, 2, ncoord)
        la = lam[act]
        rhs = np.stack([eta[act] * np.abs(la), -la.imag], axis=1)     # raise Re, kill Im
        dp = None
        for _a in range(3):                                             # active set of the box
            J = pa.constrain(J0, dp)
            dp = _least_norm_step(J, rhs)
        trial = pa.step(dp)
        pred = la + np.einsum("fj,fj->f", c, dp)
        lt, xt, et = _tracked_eig(M[act] @ trial.Q(), pred)
        ok = np.isfinite(lt) & (merit(lt) > merit(la))
        ia = act[ok]
        pert.put(ia, trial.take(np.nonzero(ok)[0]))
        lam[ia], x[ia], ell[ia] = lt[ok], xt[ok], et[ok]
        eta[ia] = np.minimum(eta[ia] * 2.0, 0.5)
        eta[act[~ok]] *= 0.25
    # final corrections: Im lambda -> 0 at fixed Re lambda
    for _ in range(4):
        c = pert.derivatives(np.einsum("fi,fij->fj", ell, M), x)
        J0 = np.stack([c.real, c.imag], axis=1)
        rhs = np.stack([np.zeros(nf), -lam.imag], axis=1)
        dp = None
        for _a in range(3):
            J = pert.constrain(J0, dp)
            dp = _least_norm_step(J, rhs)
        trial = pert.step(dp)
        lt, xt, et = _tracked_eig(M @ trial.Q(), lam.real.astype(complex))
        ok = np.isfinite(lt) & (np.abs(lt.imag) < np.abs(lam.imag)) & (lt.real > 0.999 * lam.real)
        ii = np.nonzero(ok)[0]
        pert.put(ii, trial.take(ii))
        lam[ii], x[ii], ell[ii] = lt[ok], xt[ok], et[ok]
    Q = pert.Q()
    return _rho(M, Q, True), Q
