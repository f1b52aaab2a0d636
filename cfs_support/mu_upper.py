"""Upper bound of the structured singular value: optimal D (and D-G) scaling (thesis Section 6.3.3).

The right side of eq. 6.5, ``mu_Delta(M) <= inf_{D in D} sigma_max(D M D^-1)``,
computed at every frequency of a grid, with the optimal scales returned (the
D-step of the D-K iteration, Section 6.3.4, fits them).  The public entry
point is :func:`dscale_upper_bound`; :func:`cfs_support.mu.mu_upper_bound` and
:func:`cfs_support.mu.mu_bounds` wrap it into a :class:`~cfs_support.mu.MuResult`.

This module holds one idea -- the minimisation of ``lambda_max`` of the
scaled matrix over the D (and G) scalings -- and stays in one piece although
it is long: the state of the scalings, the exact gradient/Hessian of the
smoothed objective (three specialisations of one formula), the damped Newton
continuation and the frequency warm start are all parts of that one
optimisation and share its state object.

Upper bound (right side of eq. 6.5).  The thesis (following the mu-Tools
[Bmu]) starts from a generalisation of Osborne's balancing.  Here:

1. Osborne balancing of the matrix of squared block Frobenius norms gives the
   exact minimiser of ``||D M D^-1||_F`` over one scalar per block: the start.
2. ``sigma_max(D M D^-1)^2 = lambda_max(N)``, ``N = A^* A`` with
   ``A = D_L M D_R^-1``, is minimised by a damped Newton method on the smooth
   log-sum-exp approximation ``g_tau = lambda_1 + log(sum_i exp(tau (lambda_i
   - lambda_1))) / tau`` (``lambda_max <= g_tau <= lambda_max + log(n)/tau``),
   with per-frequency continuation ``tau = t / lambda_max``,
   ``t = 30, 1e3, 3e4, 1e6, 3e7`` (a frequency moves on when its Newton
   decrement is below 1 % of the smoothing error).  The exact gradient and
   Hessian come from one decomposition per iteration (Daleckii-Krein formula
   for the second derivative of ``tr F(N)``; for full blocks only, directly
   in the singular-vector basis of ``A`` with block Gram matrices, O(n^2) per
   pair of blocks), batched over the frequencies with numpy; a per-direction
   trust region and ``|eigenvalue|`` of the Hessian keep the steps sane where
   the problem is flat or only quasi-convex.  The variables are
   multiplicative updates ``D <- expm(E) D`` with ``E`` block-diagonal
   Hermitian in the structure (a real scalar per full block, a Hermitian
   matrix per repeated-scalar block); in these coordinates the full-block
   problem is convex (log of a diagonal scaling).
3. Warm start across frequencies: every 4th frequency is solved first
   (recursively), the others start from the interpolated log-D of their
   neighbours at a sharper smoothing level (about half the work).

   This is written here (rather than calling SLICOT AB13MD per frequency)
   because it is vectorised over the frequency grid (>10x faster than an
   AB13MD loop on CFS-sized problems, see ``benchmarks/bench_mu.py``),
   supports non-square full blocks and repeated complex scalars, which AB13MD
   does not, and returns the D-scales directly.  Any D gives a valid upper
   bound; the reported value is ``sigma_max`` at the best D found, so the
   optimiser's accuracy affects tightness only (complex structures: the
   tests assert never above AB13MD by more than 1e-6 relative and agreement
   to 1e-4; the benchmark measures the differences in
   ``benchmarks/results_mu.json``).  The ">10x" holds for complex
   structures; see item 4 for real blocks.
4. With real repeated-scalar blocks (the docking block of Section 7.3, which
   the thesis replaced by a full complex block for lack of software) the
   bound is the D-G bound of Fan, Tits & Doyle (1991)::

       mu <= beta  if  M^* X_L M + j(G M - M^* G) - beta^2 X_R <= 0,

   minimised in the same way over ``(D, G~)`` with ``N = A^* A + j(G~ A -
   A^* G~)``, ``G = D^* G~ D`` (``lambda_max(N)`` is quasi-convex in the
   original ``(X, G)``).  The D-G optimisation starts from the better of
   the complex-only optimum and, where SLICOT AB13MD handles the structure
   (square full blocks, 1x1 real blocks), AB13MD's own certificate ``(D,
   G)`` at that frequency, and keeps the best point it visits: the mixed
   bound is never above the complex bound nor above AB13MD's certificate.
   Tested (``tests/test_mu.py``, seeded random complex ``M``, real-only
   structures of 2-5 real blocks and mixed ones): never above AB13MD's
   reported bound by more than 1e-6 relative, with a certificate that
   checks out.  For structures AB13MD does not handle (repeated real
   scalars ``delta I_n``, n > 1, repeated complex scalars, non-square
   blocks) only this module's optimisation runs; on purely real structures
   it can stop in long curved valleys (``|G| -> infinity``), still a valid,
   certified bound.
5. Scale: every frequency's ``M`` is divided by the power of two nearest
   ``||M||_F`` (exact in floating point); the optimisation then runs on
   scale-free data (:func:`cfs_support.mu_structure.scale_free_data`: divided
   by the largest entry modulus and rounded to 30 mantissa bits), which are
   the same for ``M`` and ``c M`` for any ``c > 0`` unless an entry lies
   within a few roundings of a rounding boundary (probability ~4e-6 per
   entry part).  The optimiser therefore returns the same certificate ``(D,
   G~)`` for ``M`` and ``c M`` even where it stops in a flat D-G valley, and
   the reported bound is that certificate evaluated on the exact (power-of-two
   normalised) ``M``: every returned bound is certified by the returned
   scalings, and ``upper(c M) / c`` equals ``upper(M)`` to rounding
   (``tests/test_mu.py``: c = 1e-8..1e8 every decade, to a tolerance derived
   from the certificate's sensitivity, ~1e-15..1e-9; before, purely real
   structures moved by up to ~3e-4).  The rounding to 30 bits changes the
   data by at most ``2**-30`` elementwise relative, which changes the bound
   by about that much times the certificate's conditioning.  The tolerances
   inside (Newton decrement, floors) are relative to ``lambda_max``.

Measured against AB13MD (``tests/test_mu.py::test_upper_bound_never_above_ab13md``,
seeded random complex ``M``: purely real structures of 2-5 1x1 real blocks,
mixed ones, complex-only ones): never above AB13MD's reported bound by more
than 1e-6 relative (at most ~3e-9 measured), up to 2.5e-3 below it on purely
real structures where AB13MD stops early.  ``benchmarks/results_mu.json``
(``issue13``) records the distributions.

Speed for single matrices: the optimisation is batched over frequencies
(numpy calls on ``(nf, n, n)`` stacks), so for one matrix the per-call
overhead of some hundred numpy calls dominates, not arithmetic.  For one
matrix with real blocks and an AB13MD structure the default is therefore
AB13MD's certificate, followed by one probe Newton step at the sharpest
smoothing level and the full D-G polish only where that step lowers the bound
(``_PROBE_GAIN``) or where the certificate certifies more than AB13MD
reports.  Measured (``benchmarks/results_mu.json``,
``issue13.single_matrix_seconds``: 30 seeded matrices of 2-5 real 1x1 blocks
or 1-3 real 1x1 + 1-2 full blocks, best of 3 each, on a shared machine):
AB13MD ~2 ms per matrix; the default a median 4.6x AB13MD's time (the probe
step costs a few ms of numpy calls whatever the size) and 0.3-1 s on the 4 of
30 matrices where the polish runs -- exactly those where it ends 0.1-0.5 %
below AB13MD; ``method="ab13md"`` a median 1.6x, never below AB13MD.  So the
default is not within 2x of AB13MD's time; ``method="ab13md"`` is, at the
price of AB13MD's early stops.  Frequency grids use the batched
optimisation, with AB13MD's certificate as a start at every frequency where
AB13MD applies: a mixed sweep then costs an AB13MD loop plus the
optimisation (``issue13.mixed_sweep_seconds``: 200 frequencies, 24x24, one
real block: 42 s against 22 s for a warm-started AB13MD loop, never above
it).  ``mu_bounds`` adds the mixed lower bound
(AB13MD has none).

References
----------
Fan, M. K. H., Tits, A. L. and Doyle, J. C. (1991), "Robustness in the
presence of mixed parametric uncertainty and unmodeled dynamics", IEEE TAC 36,
25-38.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from tqdm import tqdm

from .mu_structure import BlockStructure, frequency_chunks, power_of_two_scale, scale_free_data

__all__ = ["UpperBoundSolution", "dscale_upper_bound", "ab13md_supported", "ab13md_state"]


class UpperBoundSolution(NamedTuple):
    """Result of :func:`dscale_upper_bound`.

    Attributes
    ----------
    upper : ndarray, shape (nf,)
        Upper bound of eq. 6.5 at every frequency.
    d_scales : list
        Per block: ``(nf,)`` scale (full block) or ``(nf, n, n)`` Hermitian
        positive-definite matrix; the last block's scale is 1.
    g_scales : list
        Per real block the Hermitian ``G_k`` ``(nf, n, n)`` of the D-G bound;
        ``None`` for complex blocks.
    scaled : ndarray, shape (nf, nz, nw)
        ``D_L M D_R^-1`` at the returned scales.
    """

    upper: np.ndarray
    d_scales: list
    g_scales: list
    scaled: np.ndarray

def _herm_basis(n):
    """Real basis of n x n Hermitian matrices (orthonormal in <X,Y> = Re tr XY)."""
    out = []
    for i in range(n):
        B = np.zeros((n, n), complex)
        B[i, i] = 1
        out.append(B)
    r = 1 / np.sqrt(2)
    for i in range(n):
        for j in range(i + 1, n):
            B = np.zeros((n, n), complex)
            B[i, j] = B[j, i] = r
            out.append(B)
            B = np.zeros((n, n), complex)
            B[i, j] = -1j * r
            B[j, i] = 1j * r
            out.append(B)
    return out


class _Generators:
    """Directions of the local (multiplicative) D update and additive G~ update."""

    def __init__(self, s, use_g):
        gens = []  # (type, block, B) ; B None -> scalar identity (full block)
        nb = len(s)
        for k in range(nb):
            kind = s.kinds[k]
            last = k == nb - 1
            if kind == "full":
                if not last:
                    gens.append(("D", k, None))
            else:
                basis = _herm_basis(s.p[k])
                if last:
                    basis = basis[:s.p[k] - 1] + basis[s.p[k]:]   # drop E_nn (gauge)
                gens += [("D", k, B) for B in basis]
        if use_g:
            for k in range(nb):
                if s.kinds[k] == "real":
                    gens += [("G", k, B) for B in _herm_basis(s.p[k])]
        self.gens = gens
        self.n = len(gens)
        # groups of generators per block with stacked basis matrices (for the
        # vectorised Hessian): (block, generator indices, B_L stack, B_R stack)
        self.dgroups, self.ggroups = [], []
        for k in range(nb):
            idx = np.array([j for j, g in enumerate(gens) if g[0] == "D" and g[1] == k], int)
            if idx.size:
                if s.kinds[k] == "full":
                    BL = np.eye(s.q[k])[None].astype(complex)
                    BR = np.eye(s.p[k])[None].astype(complex)
                else:
                    BL = BR = np.stack([gens[j][2] for j in idx])
                self.dgroups.append((k, idx, BL, BR))
            idx = np.array([j for j, g in enumerate(gens) if g[0] == "G" and g[1] == k], int)
            if idx.size:
                self.ggroups.append((k, idx, np.stack([gens[j][2] for j in idx])))
        self.nd = sum(g[1].size for g in self.dgroups)


class _State:
    """Per-frequency D (and G~) scaling state."""

    def __init__(self, s, nf):
        self.s = s
        self.logd = np.zeros((nf, len(s)))        # full blocks (and scalar start)
        self.Dk = {}                                # scalar/real blocks: (nf, n, n) D_k
        self.Dki = {}
        self.Gt = {}                                # real blocks: G~_k (nf, n, n)
        for k, kind in enumerate(s.kinds):
            if kind != "full":
                n = s.p[k]
                self.Dk[k] = np.broadcast_to(np.eye(n, dtype=complex), (nf, n, n)).copy()
                self.Dki[k] = self.Dk[k].copy()
            if kind == "real":
                n = s.p[k]
                self.Gt[k] = np.zeros((nf, n, n), complex)

    def take(self, idx):
        new = _State.__new__(_State)
        new.s = self.s
        new.logd = self.logd[idx].copy()
        new.Dk = {k: v[idx].copy() for k, v in self.Dk.items()}
        new.Dki = {k: v[idx].copy() for k, v in self.Dki.items()}
        new.Gt = {k: v[idx].copy() for k, v in self.Gt.items()}
        return new

    def put(self, idx, other):
        self.logd[idx] = other.logd
        for k in self.Dk:
            self.Dk[k][idx] = other.Dk[k]
            self.Dki[k][idx] = other.Dki[k]
        for k in self.Gt:
            self.Gt[k][idx] = other.Gt[k]

    def scaled(self, M):
        """A = D_L M D_R^-1 (full-block scalars use logd; matrix blocks use D_k)."""
        s = self.s
        ld = self.logd
        # scalar blocks: the logd entry is folded into D_k at init (kept 0 afterwards)
        rs = np.exp(ld[:, s.row_block])
        cs = np.exp(-ld[:, s.col_block])
        A = M * rs[:, :, None] * cs[:, None, :]
        for k in self.Dk:
            r, c = s.rows[k], s.cols[k]
            A[:, r, :] = self.Dk[k] @ A[:, r, :]
            A[:, :, c] = A[:, :, c] @ self.Dki[k]
        return A

    def N(self, A):
        N = np.conj(np.swapaxes(A, 1, 2)) @ A
        if self.Gt:
            X = self._GA(A)
            N = N + 1j * (X - np.conj(np.swapaxes(X, 1, 2)))
        return N

    def _GA(self, A, Gt=None):
        s = self.s
        Gt = self.Gt if Gt is None else Gt
        X = np.zeros((A.shape[0], s.n_cols, s.n_cols), complex)
        for k, g in Gt.items():
            X[:, s.cols[k], :] = g @ A[:, s.rows[k], :]
        return X

    def fold_scalars(self):
        """Move logd of matrix blocks into D_k (after the Osborne start)."""
        for k in self.Dk:
            f = np.exp(self.logd[:, k])[:, None, None]
            self.Dk[k] = self.Dk[k] * f
            self.Dki[k] = self.Dki[k] / f
            self.logd[:, k] = 0.0

    def step(self, gens, x):
        """Return a new state after the update with coefficients x (nf, ngen)."""
        new = self.take(slice(None))
        E = {}
        for j, (typ, k, B) in enumerate(gens.gens):
            if typ == "D":
                if B is None:
                    new.logd[:, k] += x[:, j]
                else:
                    E[k] = E.get(k, 0) + x[:, j, None, None] * B
            else:
                new.Gt[k] = new.Gt[k] + x[:, j, None, None] * B
        for k, Ek in E.items():
            w, V = np.linalg.eigh(Ek)
            ex = (V * np.exp(w)[:, None, :]) @ np.conj(np.swapaxes(V, 1, 2))
            exi = (V * np.exp(-w)[:, None, :]) @ np.conj(np.swapaxes(V, 1, 2))
            new.Dk[k] = ex @ new.Dk[k]
            new.Dki[k] = new.Dki[k] @ exi
        return new


def _osborne(M, s, sweeps=30):
    """Osborne balancing of block Frobenius norms: minimises ||D M D^-1||_F.

    Returns log-scales (nf, nblocks) with the last block at 0.
    """
    nf = M.shape[0]
    nb = len(s)
    B = np.zeros((nf, nb, nb))
    a2 = np.abs(M) ** 2
    for k in range(nb):
        for l in range(nb):
            B[:, k, l] = a2[:, s.rows[k], s.cols[l]].sum(axis=(1, 2))
    x = np.zeros((nf, nb))
    if nb == 1:
        return x
    tiny = 1e-300
    off = ~np.eye(nb, dtype=bool)
    for _ in range(sweeps):
        for k in range(nb):
            m = off[k]
            num = (np.exp(2 * x[:, m]) * B[:, m, k]).sum(axis=1)
            den = (np.exp(-2 * x[:, m]) * B[:, k, m]).sum(axis=1)
            x[:, k] = np.where((num > tiny) & (den > tiny),
                               0.25 * np.log(np.maximum(num, tiny) / np.maximum(den, tiny)), x[:, k])
        x = np.clip(x - x[:, -1:], -300, 300)
    return x


def _smooth_derivs(A, N, st, gens, tau, need_hess=True, pre=None):
    """Value, gradient and Hessian of g_tau at the current point (per frequency).

    General path (any block kinds, D and G~ generators).  ``pre`` is the
    tau-independent part (the eigendecomposition of N) of a previous call at
    the same point.  Returns ``(g, grad, hess, lambda_max, pre)``.
    """
    s = st.s
    nf, nz, nw = A.shape
    if pre is None:
        pre = np.linalg.eigh(N)
    lam, W = pre
    l1 = lam[:, -1]
    F = np.exp(tau[:, None] * (lam - l1[:, None]))          # <= 1
    Phi = F.sum(axis=1)
    g = l1 + np.log(Phi) / tau
    Fp = tau[:, None] * F                                     # F'(lambda)
    Wh = np.conj(np.swapaxes(W, 1, 2))
    AH = np.conj(np.swapaxes(A, 1, 2))
    ng = gens.n
    K = np.empty((nf, ng, nw, nw), complex)
    avec = {}
    for j, (typ, k, B) in enumerate(gens.gens):
        r, c = s.rows[k], s.cols[k]
        if typ == "D":
            a = np.zeros_like(A)
            if B is None:
                a[:, r, :] += A[:, r, :]
                a[:, :, c] -= A[:, :, c]
            else:
                a[:, r, :] += B @ A[:, r, :]
                a[:, :, c] -= A[:, :, c] @ B
            avec[j] = a
            dN = np.conj(np.swapaxes(a, 1, 2)) @ A
            dN = dN + np.conj(np.swapaxes(dN, 1, 2))
            if st.Gt:
                X = st._GA(a)
                dN = dN + 1j * (X - np.conj(np.swapaxes(X, 1, 2)))
        else:
            X = np.zeros((nf, nw, nw), complex)
            X[:, c, :] = B @ A[:, r, :]
            dN = 1j * (X - np.conj(np.swapaxes(X, 1, 2)))
        K[:, j] = Wh @ dN @ W
    Kd = np.real(np.einsum("fjii->fji", K))                  # (nf, ng, nw)
    dPhi = np.einsum("fi,fji->fj", Fp, Kd)
    grad = dPhi / (tau[:, None] * Phi[:, None])
    if not need_hess:
        return g, grad, None, l1, pre
    # divided differences of F' : tau (F_i - F_k)/(lam_i - lam_k)
    dl = lam[:, :, None] - lam[:, None, :]
    Fmax = np.maximum(F[:, :, None], F[:, None, :])
    DD = tau[:, None, None] ** 2 * Fmax * _exprel(-tau[:, None, None] * np.abs(dl))
    Ks = (K * np.sqrt(DD)[:, None]).reshape(nf, ng, -1)      # DD >= 0
    H1 = np.real(Ks @ np.conj(np.swapaxes(Ks, 1, 2)))
    Psi = (W * Fp[:, None, :]) @ Wh                          # W F'(L) W^*
    H2 = np.zeros((nf, ng, ng))
    # C~ = Psi (A^* + j G^)  (nw x nz)
    Ghat = np.zeros((nf, nw, nz), complex)
    for k, gk in st.Gt.items():
        Ghat[:, s.cols[k], s.rows[k]] = gk
    Ct = Psi @ (AH + 1j * Ghat)
    Y = A @ Ct            # (nz, nz): tr(C~ S_L A) = tr(Y S_L)
    Z = Ct @ A            # (nw, nw): tr(C~ A S_R) = tr(Z S_R)
    nd = gens.nd
    if nd:
        a_all = np.stack([avec[j] for j in range(nd)], axis=1)          # (nf, nd, nz, nw)
        aP = (a_all @ Psi[:, None]).reshape(nf, nd, -1)
        # 2 Re tr(Psi a_j^* a_l)
        DDp = 2 * np.real(np.conj(a_all.reshape(nf, nd, -1)) @ np.swapaxes(aP, 1, 2))
        # b_jl part: 2 Re [delta_blocks (tr(Y S_L) + tr(Z S_R)) - cross(j,l) - cross(l,j)]
        tb = np.zeros((nf, nd, nd), complex)
        cross = np.zeros((nf, nd, nd), complex)
        for kj, ij, BLj, BRj in gens.dgroups:
            rj, cj = s.rows[kj], s.cols[kj]
            E = np.einsum("fab,jbc,lca->fjl", Y[:, rj, rj], BLj, BLj)
            E = E + np.einsum("fab,jbc,lca->fjl", Z[:, cj, cj], BRj, BRj)
            tb[:, ij[:, None], ij[None, :]] += 0.5 * (E + np.swapaxes(E, 1, 2))
            for kl, il, _BLl, BRl in gens.dgroups:
                cl = s.cols[kl]
                # cross(j, l) = tr(B^R_l C~[c_l, r_j] B^L_j A[r_j, c_l])
                X = np.einsum("lab,fbc,jcd,fda->fjl", BRl, Ct[:, cl, rj], BLj, A[:, rj, cl])
                cross[:, ij[:, None], il[None, :]] = X
        H2[:, :nd, :nd] = DDp + 2 * np.real(tb - cross - np.swapaxes(cross, 1, 2))
        # D-G pairs: -2 Im tr(Psi HG_l a_j)
        for kl, il, BG in gens.ggroups:
            r, c = s.rows[kl], s.cols[kl]
            V = -2 * np.imag(np.einsum("fab,lbc,fjca->fjl", Psi[:, :, c], BG, a_all[:, :, r, :]))
            H2[:, :nd, il] = V
            H2[:, il, :nd] = np.swapaxes(V, 1, 2)
    d2Phi = H1 + H2
    hess = (d2Phi / Phi[:, None, None]
            - dPhi[:, :, None] * dPhi[:, None, :] / Phi[:, None, None] ** 2) / tau[:, None, None]
    return g, grad, hess, l1, pre


def _exprel(x):
    """(exp(x) - 1) / x, elementwise (faster than scipy.special.exprel)."""
    small = np.abs(x) < 1e-6
    xs = np.where(small, 1.0, x)
    return np.where(small, 1.0 + 0.5 * x, np.expm1(xs) / xs)


def _fit(X, r, c):
    """Crop / zero-pad the last two axes of X to (r, c)."""
    R, C = X.shape[-2:]
    if (R, C) == (r, c):
        return X
    out = np.zeros(X.shape[:-2] + (r, c), X.dtype)
    rr, cc = min(r, R), min(c, C)
    out[..., :rr, :cc] = X[..., :rr, :cc]
    return out


def _smooth_derivs_full(A, st, gens, tau, need_hess=True, pre=None):
    """Fast path of :func:`_smooth_derivs` for complex full blocks only.

    Works in the singular-vector basis ``A = U S V^*``: the generator of
    block j gives ``U^* a_j V = P_j S - S Q_j`` with the block Gram matrices
    ``P_j = U_j^* U_j``, ``Q_j = V_j^* V_j``, so that the derivative of
    ``N = A^* A`` in its eigenbasis is ``K_j = S^T X_j + X_j^* S`` and all
    Hessian terms are elementwise (O(n^2) per pair of blocks).  ``pre`` holds
    the tau-independent part of a previous call at the same point.
    """
    s_ = st.s
    nf, nq, npp = A.shape
    ng = gens.n
    if pre is None:
        U, sv, Vh = np.linalg.svd(A)
        k = sv.shape[1]
        sq = np.zeros((nf, nq))
        sq[:, :k] = sv
        sp = np.zeros((nf, npp))
        sp[:, :k] = sv
        X = np.empty((nf, ng, nq, npp), complex)
        P = np.empty((nf, ng, nq, nq), complex)
        Q = np.empty((nf, ng, npp, npp), complex)
        for j, (_, kb, _) in enumerate(gens.gens):
            Uj = U[:, s_.rows[kb], :]
            Vj = np.swapaxes(np.conj(Vh[:, :, s_.cols[kb]]), 1, 2)   # rows c_j of V
            P[:, j] = np.conj(np.swapaxes(Uj, 1, 2)) @ Uj
            Q[:, j] = np.conj(np.swapaxes(Vj, 1, 2)) @ Vj
            X[:, j] = _fit(P[:, j], nq, npp) * sp[:, None, :] - sq[:, :, None] * _fit(Q[:, j], nq, npp)
        SX = _fit(X, npp, npp) * sp[:, None, :, None]
        K = SX + np.conj(np.swapaxes(SX, 2, 3))
        Kd = np.real(np.einsum("fjii->fji", K))
        lam = sp ** 2
        pre = dict(sv=sv, k=k, P=P, Q=Q, X=X, K=K, Kd=Kd, lam=lam)
    sv, k, P, Q, X, K, Kd, lam = (pre[n] for n in ("sv", "k", "P", "Q", "X", "K", "Kd", "lam"))
    l1 = lam[:, 0]
    F = np.exp(tau[:, None] * (lam - l1[:, None]))
    Phi = F.sum(axis=1)
    g = l1 + np.log(Phi) / tau
    Fp = tau[:, None] * F
    dPhi = np.einsum("fi,fji->fj", Fp, Kd)
    grad = dPhi / (tau[:, None] * Phi[:, None])
    if not need_hess:
        return g, grad, None, l1, pre
    dl = lam[:, :, None] - lam[:, None, :]
    Fmax = np.maximum(F[:, :, None], F[:, None, :])
    DD = tau[:, None, None] ** 2 * Fmax * _exprel(-tau[:, None, None] * np.abs(dl))
    Ks = (K * np.sqrt(DD)[:, None]).reshape(nf, ng, -1)
    H1 = np.real(Ks @ np.conj(np.swapaxes(Ks, 1, 2)))
    # 2 Re sum_i F'_i sum_m conj(X_j[m,i]) X_l[m,i]
    Xw = X * np.sqrt(Fp)[:, None, None, :]
    Xw = Xw.reshape(nf, ng, -1)
    Ta = 2 * np.real(np.conj(Xw) @ np.swapaxes(Xw, 1, 2))
    # b-term: 2 Re[ delta_jl sum_i w_i (P_j,ii + Q_j,ii) s_i - sum_i w_i (P_j S Q_l + P_l S Q_j)_ii ]
    wgt = Fp[:, :k] * sv                                         # F'_i s_i, i < k
    Pk = P[:, :, :k, :k]
    Qk = Q[:, :, :k, :k]
    Pt = Pk * wgt[:, None, :, None] * sv[:, None, None, :]      # w_i P_j[i,m] s_m
    T = np.einsum("fjim,flmi->fjl", Pt, Qk)                     # sum_i w_i (P_j S Q_l)_ii
    diagPQ = np.real(np.einsum("fjii->fji", Pk) + np.einsum("fjii->fji", Qk))
    Tb = -2 * np.real(T + np.swapaxes(T, 1, 2))
    Tb += np.einsum("fjl,fj->fjl", np.broadcast_to(np.eye(ng), (nf, ng, ng)),
                    2 * np.einsum("fi,fji->fj", wgt * sv, diagPQ))
    d2Phi = H1 + Ta + Tb
    hess = (d2Phi / Phi[:, None, None]
            - dPhi[:, :, None] * dPhi[:, None, :] / Phi[:, None, None] ** 2) / tau[:, None, None]
    return g, grad, hess, l1, pre


def _smooth_derivs_sq(A, st, gens, tau, need_hess=True, pre=None, cut=40.0):
    """:func:`_smooth_derivs_full` for square A, restricted to the active spectrum.

    Only the ``r`` largest singular values with ``tau (lambda_1 - lambda_i) <
    cut`` carry weight (``exp(-40) ~ 4e-18``), so only rows ``i < r`` of the
    block Gram matrices ``P_j = U_j^* U_j``, ``Q_j = V_j^* V_j`` are formed;
    with ``K_j[i, k] = 2 s_i s_k P_j[i, k] - (s_i^2 + s_k^2) Q_j[i, k]`` the
    Daleckii-Krein term counts the pairs (active, inactive) twice.  At the
    sharp smoothing levels ``r`` is 1-3, which makes an iteration cost little
    more than its SVD.  ``pre`` is valid for any larger ``tau`` (``r`` only
    shrinks as ``tau`` grows).
    """
    s_ = st.s
    nf, n, _ = A.shape
    ng = gens.n
    if pre is None:
        U, sv, Vh = np.linalg.svd(A)
        lam = sv ** 2
        gapt = tau[:, None] * (lam[:, :1] - lam)
        r = int(max(1, (gapt < cut).sum(axis=1).max()))
        Ur = np.conj(np.swapaxes(U[:, :, :r], 1, 2))          # (nf, r, n) = U[:, :, :r]^*
        Vr = Vh[:, :r, :]                                      # rows of V^* = conj(V[:, :r])^T
        P = np.empty((nf, ng, r, n), complex)
        Q = np.empty((nf, ng, r, n), complex)
        for j, (_, kb, _) in enumerate(gens.gens):
            rows, cols = s_.rows[kb], s_.cols[kb]
            P[:, j] = Ur[:, :, rows] @ U[:, rows, :]
            # Q_j = V_j^* V_j with V_j = V[cols, :]: rows i < r are Vh[i, cols] @ V[cols, :]
            Q[:, j] = Vr[:, :, cols] @ np.conj(np.swapaxes(Vh[:, :, cols], 1, 2))
        sr = sv[:, :r]
        K = (2 * (sr[:, None, :, None] * sv[:, None, None, :]) * P
             - (sr[:, None, :, None] ** 2 + sv[:, None, None, :] ** 2) * Q)
        Kd = np.real(np.einsum("fjii->fji", K[:, :, :, :r]))
        pre = dict(sv=sv, r=r, P=P, Q=Q, K=K, Kd=Kd, lam=lam)
    sv, r, P, Q, K, Kd, lam = (pre[n_] for n_ in ("sv", "r", "P", "Q", "K", "Kd", "lam"))
    l1 = lam[:, 0]
    F = np.exp(tau[:, None] * (lam - l1[:, None]))
    Phi = F.sum(axis=1)
    g = l1 + np.log(Phi) / tau
    Fp = tau[:, None] * F
    dPhi = np.einsum("fi,fji->fj", Fp[:, :r], Kd)
    grad = dPhi / (tau[:, None] * Phi[:, None])
    if not need_hess:
        return g, grad, None, l1, pre
    dl = lam[:, :r, None] - lam[:, None, :]
    Fmax = np.maximum(F[:, :r, None], F[:, None, :])
    DD = tau[:, None, None] ** 2 * Fmax * _exprel(-tau[:, None, None] * np.abs(dl))
    DD[:, :, r:] *= 2.0                       # (i active, k inactive) and its mirror
    Ks = (K * np.sqrt(DD)[:, None]).reshape(nf, ng, -1)
    H1 = np.real(Ks @ np.conj(np.swapaxes(Ks, 1, 2)))
    # Ta = 2 Re sum_i F'_i sum_m conj(X_j[m,i]) X_l[m,i], X[m, i] = conj(P[i, m]) s_i - s_m conj(Q[i, m])
    Xc = np.conj(P) * sv[:, None, :r, None] - sv[:, None, None, :] * np.conj(Q)   # (nf, ng, r, n)
    Xw = (Xc * np.sqrt(Fp[:, :r])[:, None, :, None]).reshape(nf, ng, -1)
    Ta = 2 * np.real(np.conj(Xw) @ np.swapaxes(Xw, 1, 2))
    # Tb: 2 Re[delta_jl sum_i w_i s_i (P_j,ii + Q_j,ii) - sum_i w_i (P_j S Q_l + P_l S Q_j)_ii]
    wgt = Fp[:, :r] * sv[:, :r]
    Pt = P * (wgt[:, None, :, None] * sv[:, None, None, :])
    T = np.einsum("fjim,flim->fjl", Pt, np.conj(Q))          # (P_j S Q_l)_ii, Q_l[m,i] = conj(Q_l[i,m])
    diagPQ = np.real(np.einsum("fjii->fji", P[:, :, :, :r]) + np.einsum("fjii->fji", Q[:, :, :, :r]))
    Tb = -2 * np.real(T + np.swapaxes(T, 1, 2))
    Tb[:, np.arange(ng), np.arange(ng)] += 2 * np.einsum("fi,fji->fj", wgt * sv[:, :r], diagPQ)
    d2Phi = H1 + Ta + Tb
    hess = (d2Phi / Phi[:, None, None]
            - dPhi[:, :, None] * dPhi[:, None, :] / Phi[:, None, None] ** 2) / tau[:, None, None]
    return g, grad, hess, l1, pre


def _g_value(st, M, tau, fast=False):
    """Smooth value g_tau and lambda_max at a state (for the line search)."""
    A = st.scaled(M)
    if fast:
        sv = np.linalg.svd(A, compute_uv=False)
        lam = np.zeros((A.shape[0], A.shape[2]))
        lam[:, :sv.shape[1]] = sv ** 2
    else:
        lam = np.linalg.eigvalsh(st.N(A))
    l1 = lam.max(axis=1)
    g = l1 + np.log(np.exp(tau[:, None] * (lam - l1[:, None])).sum(axis=1)) / tau
    return g, l1


def _gen_scales(st, gens):
    """Variable scaling per generator: 1 for D, max(1, ||G~_k||_2) for G~ of block k."""
    nf = st.logd.shape[0]
    sc = np.ones((nf, gens.n))
    if st.Gt:
        norms = {k: np.maximum(1.0, np.linalg.norm(g, 2, axis=(1, 2))) for k, g in st.Gt.items()}
        for j, (typ, k, _) in enumerate(gens.gens):
            if typ == "G":
                sc[:, j] = norms[k]
    return sc


def _take_pre(pre, idx):
    if isinstance(pre, dict):
        return {k: (v if k in ("k", "r") else v[idx]) for k, v in pre.items()}
    return tuple(v[idx] for v in pre)


def _newton(M, st, gens, t_levels, best, stats, max_iter=80, ctol=1e-2, max_per_level=12,
            max_halvings=12, max_step=1.0):
    """Damped Newton on g_tau with per-frequency continuation in tau.

    Each frequency starts at smoothing level ``t_levels[0]`` (``tau = t /
    lambda_max``); once its Newton decrement is below ``ctol * lambda / t``
    (the optimum of g_tau is then found to a small fraction of its smoothing
    error ``log(n) lambda / t``) it moves to the next level, reusing the same
    decomposition.  Frequencies converged at the last level leave the active
    set.  A level is also left after ``max_per_level`` Newton steps or a line
    search failing after ``max_halvings`` halvings (slowly converging valleys
    when the bound is attained only in the limit; the value is then already
    converged to far better than the smoothing error).  ``st`` and ``best`` are
    updated in place.
    """
    nf = M.shape[0]
    fast = not st.Gt and all(k == "full" for k in st.s.kinds)
    levels = np.asarray(t_levels, float)
    lev = np.zeros(nf, int)
    lev_it = np.zeros(nf, int)        # Newton iterations at the current level
    # lambda_max can reach <= 0 with G-scales (mu = 0, e.g. a real block facing
    # a complex M); stop a frequency once lambda_max < floor
    floor = np.maximum(1e-14 * np.abs(best["l1"]), 1e-250)
    tau = levels[0] / np.maximum(best["l1"], floor)
    active = np.nonzero(best["l1"] > floor)[0]        # M = 0: nothing to do
    for _ in range(max_iter):
        if active.size == 0:
            break
        sub = st.take(active)
        Ms = M[active]
        A = sub.scaled(Ms)
        N = None if fast else sub.N(A)
        pre = None
        ta = tau[active]
        todo = np.arange(active.size)        # positions (in active) needing derivatives
        g = np.empty(active.size)
        grad = np.empty((active.size, gens.n))
        hess = np.empty((active.size, gens.n, gens.n))
        l1 = np.empty(active.size)
        finished = np.zeros(active.size, bool)
        while todo.size:
            pt = None if pre is None else _take_pre(pre, todo)
            if fast:
                fn = _smooth_derivs_sq if A.shape[1] == A.shape[2] else _smooth_derivs_full
                out = fn(A[todo], sub, gens, ta[todo], pre=pt)
            else:
                subt = sub if todo.size == active.size else sub.take(todo)
                out = _smooth_derivs(A[todo], N[todo], subt, gens, ta[todo], pre=pt)
            if pre is None:
                pre = out[4]
                _update_best(best, active, out[3], sub)
                stats["decompositions"] = stats.get("decompositions", 0) + active.size
            g[todo], grad[todo], hess[todo], l1[todo] = out[:4]
            stats["iterations"] += 1
            stats["work"] += todo.size
            bad = ~(np.isfinite(hess[todo]).all(axis=(1, 2)) & np.isfinite(grad[todo]).all(axis=1))
            bad |= l1[todo] <= floor[active[todo]]
            if np.any(bad):
                finished[todo[bad]] = True
                hess[todo[bad]] = np.eye(gens.n)
                grad[todo[bad]] = 0.0
                todo = todo[~bad]
                if not todo.size:
                    break
            # regularised Newton decrement
            w, V = np.linalg.eigh(hess[todo])
            wmax = np.maximum(np.abs(w).max(axis=1, keepdims=True), 1e-300)
            w = np.maximum(np.abs(w), 1e-10 * wmax + 1e-14 * np.abs(l1[todo])[:, None])
            gV = np.einsum("fij,fi->fj", V, grad[todo])
            dec = np.einsum("fj,fj->f", gV, gV / w)
            lv = lev[active[todo]]
            conv = dec <= ctol * np.abs(l1[todo]) / levels[lv]
            conv |= lev_it[active[todo]] >= max_per_level
            up = conv & (lv < levels.size - 1)
            finished[todo[conv & ~up]] = True
            if not np.any(up):
                break
            ii = active[todo[up]]
            lev[ii] += 1
            lev_it[ii] = 0
            tau[ii] = levels[lev[ii]] / np.maximum(best["l1"][ii], floor[ii])
            ta = tau[active]
            todo = todo[up]
        # Newton step for the unfinished
        run = np.nonzero(~finished)[0]
        lev_it[active[run]] += 1
        if run.size:
            # G~ directions are scaled by the current size of G~ (the D-G
            # optimum may lie far out, |G~| -> infinity when mu -> 0)
            sc = _gen_scales(sub.take(run), gens)
            hs = hess[run] * sc[:, :, None] * sc[:, None, :]
            w, V = np.linalg.eigh(hs)
            wmax = np.maximum(np.abs(w).max(axis=1, keepdims=True), 1e-300)
            # |w| on directions of negative curvature (the D-G problem is only
            # quasi-convex), floored
            w = np.maximum(np.abs(w), 1e-10 * wmax + 1e-14 * np.abs(l1[run])[:, None])
            gV = np.einsum("fij,fi->fj", V, grad[run] * sc)
            # per-direction trust region: at most `max_step` along flat eigen-directions
            w = np.maximum(w, np.abs(gV) / max_step)
            dx = -np.einsum("fij,fj->fi", V, gV / w)
            nrm = np.abs(dx).max(axis=1)
            dx = dx * np.minimum(1.0, 3.0 / np.maximum(nrm, 1e-300))[:, None] * sc
            slope = np.einsum("fi,fi->f", grad[run], dx)
            alpha = np.ones(run.size)
            newsub = sub.take(slice(None))
            pend = np.arange(run.size)
            for _ls in range(max_halvings):
                if pend.size == 0:
                    break
                rp = run[pend]
                trial = sub.take(rp).step(gens, alpha[pend, None] * dx[pend])
                gt, l1t = _g_value(trial, Ms[rp], ta[rp], fast)
                stats["line_search"] = stats.get("line_search", 0) + rp.size
                ok = np.isfinite(gt) & (gt <= g[rp] + 1e-4 * alpha[pend] * slope[pend])
                if np.any(ok):
                    okk = np.nonzero(ok)[0]
                    tk = trial.take(okk)
                    newsub.put(rp[okk], tk)
                    _update_best(best, active[rp[okk]], l1t[okk], tk)
                pend = pend[~ok]
                alpha[pend] *= 0.5
            # line-search failure: the level is solved to rounding precision
            fail = np.zeros(active.size, bool)
            fail[run[pend]] = True
            ii = active[fail]
            last = lev[ii] >= levels.size - 1
            finished[fail] = last
            lev[ii[~last]] += 1
            lev_it[ii[~last]] = 0
            tau[ii[~last]] = levels[lev[ii[~last]]] / np.maximum(best["l1"][ii[~last]], floor[ii[~last]])
            st.put(active, newsub)
        active = active[~finished]
    return st


def _update_best(best, idx, l1, sub):
    improve = l1 < best["l1"][idx]
    if np.any(improve):
        ii = idx[improve]
        best["l1"][ii] = l1[improve]
        best["state"].put(ii, sub.take(np.nonzero(improve)[0]))


def _optimise_upper(M, s, use_g, state0=None, t_levels=(30, 1e3, 3e4, 1e6, 3e7), max_iter=None):
    """Minimise lambda_max(N) over the scalings; returns the best state per frequency.

    ``max_iter`` (default 300 with G, 80 without) bounds the Newton iterations.
    """
    nf = M.shape[0]
    if state0 is None:
        st = _State(s, nf)
        st.logd = _osborne(M, s)
        st.fold_scalars()
    else:
        st = state0
    gens = _Generators(s, use_g)
    A = st.scaled(M)
    l1 = np.linalg.eigvalsh(st.N(A))[:, -1]
    best = {"l1": l1.copy(), "state": st.take(slice(None)),
            "stats": {"iterations": 0, "work": 0}}
    if gens.n == 0:
        return best
    # the D-G problem has long curved valleys (|G| large): allow more steps per level
    if max_iter is None:
        max_iter = 300 if use_g else 80
    _newton(M, st, gens, t_levels, best, best["stats"], max_per_level=50 if use_g else 12,
            max_iter=max_iter)
    return best


def _export_scales(st, s):
    """Normalised per-block D-scales from a state (last block scale 1)."""
    nf = st.logd.shape[0]
    d = []
    for k, kind in enumerate(s.kinds):
        if kind == "full":
            d.append(np.exp(st.logd[:, k]))
        else:
            X = np.conj(np.swapaxes(st.Dk[k], 1, 2)) @ st.Dk[k]       # D^* D
            w, V = np.linalg.eigh(X)
            P = (V * np.sqrt(np.maximum(w, 0))[:, None, :]) @ np.conj(np.swapaxes(V, 1, 2))
            d.append(P * np.exp(st.logd[:, k])[:, None, None])
    last = len(s) - 1
    if s.kinds[last] == "full":
        c = d[last].copy()
    else:
        n = s.p[last]
        c = np.abs(np.linalg.det(d[last])) ** (1.0 / n)
    out = []
    for k, kind in enumerate(s.kinds):
        if kind == "full":
            out.append(d[k] / c)
        else:
            out.append(d[k] / c[:, None, None])
    # G = D^* G~ D for real blocks, for the normalised D (G scales like D^2)
    g = []
    for k, kind in enumerate(s.kinds):
        if kind == "real" and k in st.Gt:
            Dn = st.Dk[k] * (np.exp(st.logd[:, k]) / c)[:, None, None]
            g.append(np.conj(np.swapaxes(Dn, 1, 2)) @ st.Gt[k] @ Dn)
        else:
            g.append(np.zeros((nf, s.p[k], s.p[k]), complex) if kind == "real" else None)
    return out, g


_WARM_LEVELS = (1e3, 3e4, 1e6, 3e7)


def _solve_subset(M, s, mixed, warm=None):
    """Complex (then, with real blocks, D-G) upper-bound optimisation of a set of M's.

    With real blocks and a structure SLICOT AB13MD accepts (square full
    blocks, 1x1 real blocks), AB13MD's D-G certificate at each frequency is
    a second start: the D-G optimisation starts from the better of it and the
    complex optimum, and keeps the best point it visits, so the result is
    never above either.
    """
    if warm is None:
        best = _optimise_upper(M, s, use_g=False)
    else:
        best = _optimise_upper(M, s, use_g=False, state0=warm, t_levels=_WARM_LEVELS)
    if mixed and s.has_real:
        # start at the complex optimum with G~ = 0: the mixed bound never exceeds it
        start = best["state"].take(slice(None))
        if ab13md_supported(s):
            st_ab, _ = ab13md_state(M, s)
            l_c = np.linalg.eigvalsh(start.N(start.scaled(M)))[:, -1]
            l_ab = np.linalg.eigvalsh(st_ab.N(st_ab.scaled(M)))[:, -1]
            better = np.nonzero(l_ab < l_c)[0]
            start.put(better, st_ab.take(better))
        best = _optimise_upper(M, s, use_g=True, state0=start)
    return best["state"]


#: A probe step must lower lambda_max by more than this (relative) for the full polish to run.
_PROBE_GAIN = 1e-9


def _ab13md_polished(M, s, probe):
    """AB13MD's D-G certificate per frequency, polished where that certifies a lower bound.

    Frequencies whose certificate certifies more than AB13MD reports are
    polished (D-G Newton from the certificate).  With ``probe``, every other
    frequency gets one Newton step at the sharpest smoothing level; where it
    lowers ``lambda_max`` by more than ``_PROBE_GAIN`` relative (AB13MD
    stopped early, as on some purely real structures) the full polish runs
    from there.  The best point visited is kept: never above the certificate.
    Where AB13MD fails (SLICOT error, no certificate) this module's own
    optimisation (:func:`_solve_subset`) gives the bound.
    """
    st, rep = ab13md_state(M, s)
    failed = ~np.isfinite(rep)
    if np.any(failed):
        idx = np.nonzero(failed)[0]
        st.put(idx, _solve_subset(M[idx], s, True))
    l_ab = np.linalg.eigvalsh(st.N(st.scaled(M)))[:, -1]
    loose = (np.sqrt(np.maximum(l_ab, 0)) > rep * (1 + 1e-7)) & ~failed
    if probe and np.any(~loose & ~failed):
        idx = np.nonzero(~loose & ~failed)[0]
        pr = _optimise_upper(M[idx], s, use_g=True, state0=st.take(idx), t_levels=_WARM_LEVELS[-1:],
                             max_iter=1)
        gain = pr["l1"] < l_ab[idx] * (1 - _PROBE_GAIN)
        st.put(idx, pr["state"])
        loose[idx[gain]] = True
    if np.any(loose):
        idx = np.nonzero(loose)[0]
        pol = _optimise_upper(M[idx], s, use_g=True, state0=st.take(idx), t_levels=_WARM_LEVELS)
        st.put(idx, pol["state"])
    return st


def ab13md_supported(s: BlockStructure) -> bool:
    """True if SLICOT AB13MD accepts the structure (square full blocks, 1x1 real blocks)."""
    return all((kind == "full" and p == q) or (kind == "real" and p == 1) for p, q, kind in s.blocks)


def ab13md_state(M: np.ndarray, s: BlockStructure) -> tuple[_State, np.ndarray]:
    """D-G scaling state from SLICOT AB13MD's certificate at every frequency, and AB13MD's bounds.

    AB13MD returns diagonal ``D``, ``G`` with ``M^* D^2 M + j(G M - M^* G) -
    mu^2 D^2 <= 0``; in the variables of this module ``D`` gives the block
    scales and ``G~ = D^-1 G D^-1``.  Consecutive frequencies are warm started
    (AB13MD's ``x``).  A frequency where AB13MD fails keeps ``D = I, G = 0``
    (and its reported bound is ``inf``).  The reported bound is returned
    separately: on some purely real problems the returned ``D, G`` certify
    up to ~0.4 % more than AB13MD reports.  Consecutive frequencies are warm
    started only when ``||M_f - M_{f-1}||_F <= 0.1 ||M_f||_F``.
    """
    import slycot

    nf = M.shape[0]
    nblock, itype = s.to_ab13md()
    st = _State(s, nf)
    reported = np.full(nf, np.inf)
    x = None
    for f in range(nf):
        # warm start only from a close neighbour (AB13MD's x must come from a
        # "close" Z; from an unrelated one it can iterate for minutes)
        if f and x is not None and (np.linalg.norm(M[f] - M[f - 1])
                                    > 0.1 * max(np.linalg.norm(M[f]), 1e-300)):
            x = None
        try:
            if x is None:
                bnd, d, g, x = slycot.ab13md(M[f], nblock, itype)
            else:
                bnd, d, g, x = slycot.ab13md(M[f], nblock, itype, x)
        except Exception:          # noqa: BLE001 - SLICOT arithmetic errors: keep the identity
            x = None
            continue
        reported[f] = bnd
        d = np.asarray(d, float)
        if not (np.all(np.isfinite(d)) and np.all(d > 0) and np.all(np.isfinite(g))):
            x = None
            continue
        for k, kind in enumerate(s.kinds):
            r = s.rows[k]
            if kind == "full":
                st.logd[f, k] = np.log(d[r]).mean()
            else:
                st.Dk[k][f] = d[r][:, None] * np.eye(1)
                st.Dki[k][f] = 1.0 / d[r][:, None] * np.eye(1)
                st.Gt[k][f] = (np.asarray(g, float)[r] / d[r] ** 2)[:, None] * np.eye(1)
    return st, reported


def _interp_state(stc, coarse, rest, s):
    """Warm start at indices ``rest`` from the solution at ``coarse`` (sorted) indices.

    Log-scales of full blocks are interpolated linearly in the index (the grid
    is ordered in frequency); matrix D-blocks are copied from the nearest
    coarse frequency; G~ starts at zero.
    """
    st = _State(s, rest.size)
    for k in range(len(s)):
        st.logd[:, k] = np.interp(rest, coarse, stc.logd[:, k])
    if stc.Dk:
        pos = np.clip(np.searchsorted(coarse, rest), 1, coarse.size - 1)
        left = coarse[pos - 1]
        near = np.where(rest - left <= coarse[pos] - rest, pos - 1, pos)
        for k in stc.Dk:
            st.Dk[k] = stc.Dk[k][near].copy()
            st.Dki[k] = stc.Dki[k][near].copy()
    return st


def _multilevel(M, s, mixed, bar, stride=4, min_size=48):
    """Coarse-to-fine solution over the (ordered) frequency grid.

    Every ``stride``-th frequency is solved first (recursively), the others
    start from the interpolated coarse D-scales at a sharper smoothing level,
    which roughly halves the work compared with an Osborne start everywhere.
    """
    nf = M.shape[0]
    if nf <= min_size:
        st = _solve_subset(M, s, mixed)
        bar.update(nf)
        return st
    coarse = np.unique(np.r_[np.arange(0, nf, stride), nf - 1])
    rest = np.setdiff1d(np.arange(nf), coarse)
    stc = _multilevel(M[coarse], s, mixed, bar, stride, min_size)
    warm = _interp_state(stc, coarse, rest, s)
    str_ = _solve_subset(M[rest], s, mixed, warm)
    bar.update(rest.size)
    st = _State(s, nf)
    st.put(coarse, stc)
    st.put(rest, str_)
    return st


def dscale_upper_bound(M: np.ndarray, s: BlockStructure, *, progress: bool = True, chunk: int = 2000,
                       mixed: bool = True, method: str = "auto") -> UpperBoundSolution:
    """Optimal D (or D-G) scaling upper bound of eq. 6.5 at every frequency.

    Parameters
    ----------
    M : ndarray, shape (nf, nz, nw)
        Validated complex data (see :func:`cfs_support.mu_structure.as_mu_matrix`),
        frequencies in grid order (warm starts use neighbours).
    s : BlockStructure
    progress : bool
        tqdm progress bar over the frequencies solved.
    chunk : int
        At most this many frequencies are processed together (memory).
    mixed : bool
        With real blocks, the D-G bound of Fan, Tits & Doyle (True) or the
        complex bound treating them as complex repeated scalars (False).
    method : {"auto", "ab13md"}
        ``"auto"``: the optimisation of this module (with AB13MD's
        certificate as a start for real blocks where AB13MD applies); for a
        single matrix (``nf == 1``) with real blocks and an AB13MD structure,
        AB13MD's certificate polished only where a probe Newton step improves
        it (see the module docstring).  ``"ab13md"``: AB13MD's certificate,
        polished only where it certifies more than AB13MD reports (only with
        real blocks and an AB13MD structure).

    Returns
    -------
    UpperBoundSolution

    Raises
    ------
    ValueError
        ``method`` unknown, or ``"ab13md"`` for a structure AB13MD does not
        handle or without real blocks / with ``mixed=False``.
    """
    if method not in ("auto", "ab13md"):
        raise ValueError(f"method must be 'auto' or 'ab13md', got {method!r}")
    if method == "ab13md" and not (mixed and s.has_real and ab13md_supported(s)):
        raise ValueError("method='ab13md' needs mixed=True, a real block, and only square full blocks "
                         f"and 1x1 real blocks (AB13MD's structures); got {s!r}")
    nf = M.shape[0]
    upper = np.empty(nf)
    full_state = _State(s, nf)
    # scale invariance: M / c (c a power of two per frequency) is exact; the
    # optimisation runs on scale-free data Mq ~ (M / c) / sq (rounded to
    # SCALE_FREE_BITS mantissa bits, the same for M and any multiple of M up
    # to rare rounding ties), so its path -- and the certificate (D, G~) it
    # returns -- does not depend on the scale of M even where it stops in a
    # flat valley.  The certificate is then evaluated on the exact M / c
    # (G~ scaled by sq) and the bound, G and D M D^-1 multiplied by c.
    c = power_of_two_scale(M)
    M = M / c[:, None, None]
    Mq, sq = scale_free_data(M)
    # a single matrix with an AB13MD mixed structure: AB13MD's certificate,
    # polished only where a probe shows the polish improves it (the batched
    # optimisation's per-call overhead dominates for one matrix)
    single = (method == "auto" and nf == 1 and mixed and s.has_real and ab13md_supported(s))
    with tqdm(total=nf, desc="mu upper bound", disable=not progress, unit="freq") as bar:
        for sl in frequency_chunks(nf, chunk):
            if method == "ab13md" or single:
                st = _ab13md_polished(Mq[sl], s, probe=single)
                bar.update(sl.stop - sl.start)
            else:
                st = _multilevel(Mq[sl], s, mixed, bar)
            full_state.put(np.arange(sl.start, sl.stop), st)
    for k in full_state.Gt:
        full_state.Gt[k] = full_state.Gt[k] * sq[:, None, None]
    d, g = _export_scales(full_state, s)
    A = full_state.scaled(M)
    if mixed and s.has_real:
        l1 = np.linalg.eigvalsh(full_state.N(A))[:, -1]
        upper[:] = np.sqrt(np.maximum(l1, 0.0))
    else:
        upper[:] = np.linalg.svd(A, compute_uv=False)[:, 0]
        g = [np.zeros((nf, s.p[k], s.p[k]), complex) if kind == "real" else None
             for k, kind in enumerate(s.kinds)]
    g = [None if gk is None else gk * c[:, None, None] for gk in g]
    return UpperBoundSolution(upper=upper * c, d_scales=d, g_scales=g, scaled=A * c[:, None, None])
