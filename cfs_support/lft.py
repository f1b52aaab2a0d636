"""Linear fractional transformations (thesis Section 4.2, eq. 4.1).

The lower LFT of a partitioned system ``G`` with a lower block ``K`` is

.. math::

    \\mathcal{F}_l(G, K) = G_{11} + G_{12} K (I - G_{22} K)^{-1} G_{21}
    \\qquad (4.1)

i.e. ``K`` reads the *last* outputs of ``G`` and drives the *last* inputs of
``G`` (Fig. 4.1).  The upper LFT closes the *first* channels instead,

.. math::

    \\mathcal{F}_u(G, \\Delta) = G_{22} + G_{21} \\Delta (I - G_{11} \\Delta)^{-1} G_{12},

and the Redheffer star product joins the lower loop of ``P`` to the upper
loop of ``K`` and keeps the remaining channels of both.

Every operation is available on two representations:

* python-control :class:`control.StateSpace` objects (the package currency);
  the lower block may also be a static gain given as a 2-D array.  The result
  is a state-space realisation whose state is ``(x_G, x_K)``.
* frequency-response data: complex arrays of shape ``(nf, ny, nu)``; the lower
  block may be FRD on the same grid or a constant matrix.  The computation is
  vectorised over frequency (``np.linalg.solve`` on stacks of matrices).

Partition sizes are implied by the lower block: ``K`` with ``K.ninputs``
inputs and ``K.noutputs`` outputs takes the last ``K.ninputs`` outputs of
``G`` and drives its last ``K.noutputs`` inputs (:func:`lft_lower`), or the
first ones (:func:`lft_upper`).  :func:`star_product` accepts explicit sizes.

Interconnections that are not well posed -- ``I - D22 K(inf)`` singular for
state space, ``I - G22 K`` singular at some frequency for FRD -- raise
:class:`IllPosedInterconnectionError`.  Singularity is judged by a
condition number relative to the size of the terms
(:func:`relative_condition` ``> cond_limit``), never by an exact zero test.

python-control has ``StateSpace.lft``; it is not used here because it gives
no well-posedness check, no FRD counterpart and no static-matrix block.  The
test-suite uses it as an independent reference.
"""
from __future__ import annotations

import numbers
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
import control

from .validation import as_frd_array, as_finite_matrix, as_frequency_grid
from .systems import channel_indices, make_ss, norm2, ss_matrices

__all__ = [
    "relative_condition",
    "LFTDimensionError",
    "IllPosedInterconnectionError",
    "DEFAULT_COND_LIMIT",
    "frd",
    "static_system",
    "lft_lower",
    "lft_upper",
    "star_product",
    "feedback_static",
]

#: Condition number above which ``I - D22 K`` (or ``I - G22 K``) is
#: considered singular, i.e. the interconnection is ill posed.
DEFAULT_COND_LIMIT = 1e12


class LFTDimensionError(ValueError):
    """The partition sizes of an LFT or star product do not fit."""


class IllPosedInterconnectionError(ValueError):
    """``I - G22 K`` is singular (at infinite frequency or on the grid)."""


# ---------------------------------------------------------------------------
# small helpers
# ---------------------------------------------------------------------------
def static_system(K: npt.ArrayLike, dt: float | None = 0) -> control.StateSpace:
    """Return the static gain matrix ``K`` as a zero-state StateSpace.

    Parameters
    ----------
    K : array_like
        2-D gain matrix (a scalar is read as 1 x 1).
    dt : float or None
        Time base of the result (0: continuous).
    """
    K = as_finite_matrix(np.asarray(K, dtype=float), name="K")
    p, m = K.shape
    return make_ss(np.zeros((0, 0)), np.zeros((0, m)), np.zeros((p, 0)), K, dt)


def _as_system_or_matrix(K, name):
    """Classify ``K``: ('ss', StateSpace) / ('static', 2-D) / ('frd', 3-D)."""
    if isinstance(K, control.StateSpace):
        return "ss", K
    if isinstance(K, control.TransferFunction):
        return "ss", control.ss(K)
    if isinstance(K, numbers.Number) and not isinstance(K, bool):
        return "static", as_finite_matrix(np.array([[K]]), name=name)
    if isinstance(K, np.ndarray) or isinstance(K, (list, tuple)):
        arr = np.asarray(K)
        if arr.ndim == 3:
            return "frd", as_frd_array(arr, name=name)
        if arr.ndim <= 2:
            return "static", as_finite_matrix(arr, name=name)
        raise LFTDimensionError(
            f"{name} must be a StateSpace, a 2-D matrix or an FRD array "
            f"(nf, ny, nu); got an array of shape {arr.shape}"
        )
    raise TypeError(
        f"{name} must be a control.StateSpace, a 2-D matrix or an FRD array of "
        f"shape (nf, ny, nu); got {type(K).__name__}"
    )


def relative_condition(S: npt.ArrayLike, scale: float | npt.ArrayLike) -> np.ndarray:
    """Condition of a (stack of) matrix ``S`` relative to the size of its terms.

    ``S = I - G22 K`` (or ``D22 + H11``) is judged by
    ``scale / sigma_min(S)`` where ``scale`` is the size (2-norm) of the
    terms that were added to form ``S``.  Unlike ``np.linalg.cond`` this
    also flags a 1 x 1 ``S`` that is zero up to rounding (e.g.
    ``1 - (1 + 1e-15)``).  Returns ``inf`` for an exactly singular ``S``.
    """
    S = np.asarray(S)
    with np.errstate(all="ignore"):
        sv = np.linalg.svd(S, compute_uv=False)
        smin = sv[..., -1]
        smax = sv[..., 0]
        scale = np.maximum(np.asarray(scale, dtype=float), smax)
        c = np.where(smin > 0, scale / np.where(smin > 0, smin, 1.0), np.inf)
    return np.where(np.isfinite(c), c, np.inf)


def _check_cond(M, what, where, cond_limit, terms=None):
    """Raise IllPosedInterconnectionError if ``M`` (or a stack of M) is singular.

    ``terms`` are the matrices summed to form ``M`` (their norms set the
    scale, see :func:`relative_condition`); default ``M`` itself plus 1
    (for ``M = I - G22 K``).
    """
    if M.size == 0:
        return
    if terms is None:
        scale = 1.0 + norm2(M - np.eye(M.shape[-1]))
    else:
        scale = sum(norm2(np.asarray(t)) for t in terms)
    c = relative_condition(M, scale)
    if np.ndim(c) == 0:
        if c > cond_limit:
            raise IllPosedInterconnectionError(
                f"ill-posed interconnection: {what} is singular {where} "
                f"(condition number {float(c):.3g} > {cond_limit:.3g})"
            )
    else:
        bad = np.nonzero(c > cond_limit)[0]
        if bad.size:
            k = int(bad[0])
            raise IllPosedInterconnectionError(
                f"ill-posed interconnection: {what} is singular at frequency "
                f"index {k}{where} (condition number {c[k]:.3g} > "
                f"{cond_limit:.3g}; {bad.size} of {c.size} frequencies affected)"
            )


def _common_dt(G, K):
    if isinstance(K, np.ndarray):
        return G.dt
    dg, dk = G.dt, K.dt
    if dk is None or (dk == dg):
        return dg
    if dg is None:
        return dk
    if dg == 0 and dk == 0:
        return 0
    raise ValueError(f"time bases differ: G.dt={dg!r}, K.dt={dk!r}")


# ---------------------------------------------------------------------------
# frequency response
# ---------------------------------------------------------------------------
def frd(sys: control.StateSpace | control.TransferFunction, omega: npt.ArrayLike) -> np.ndarray:
    """Evaluate a system on a frequency grid: FRD array ``(nf, ny, nu)``.

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction or array_like
        Continuous-time system (evaluated at ``s = j omega``), or a constant
        2-D matrix (repeated at every frequency).
    omega : array_like
        Frequencies in rad/s, 1-D strictly increasing.

    Returns
    -------
    ndarray, complex, shape (nf, ny, nu)
    """
    w = as_frequency_grid(omega)
    kind, S = _as_system_or_matrix(sys, "sys")
    if kind == "frd":
        raise TypeError("frd(sys, omega) needs a system or a static matrix, not FRD data")
    if kind == "static":
        return np.broadcast_to(S.astype(complex), (w.size,) + S.shape).copy()
    if S.isdtime(strict=True):
        raise ValueError("frd() evaluates continuous-time systems only (s = j*omega)")
    p, m = S.noutputs, S.ninputs
    if S.nstates == 0:
        D = ss_matrices(S)[3]
        return np.broadcast_to(D.astype(complex), (w.size, p, m)).copy()
    H = np.asarray(S(1j * w, squeeze=False, warn_infinite=False))
    H = H.reshape(p, m, w.size)
    return np.ascontiguousarray(np.moveaxis(H, 2, 0))


# ---------------------------------------------------------------------------
# state-space core: lower LFT with a dynamic (or static) K
# ---------------------------------------------------------------------------
def _lft_lower_ss(G, K, cond_limit, label="G", klabel="K"):
    """State-space lower LFT; K is a StateSpace or a 2-D static matrix.

    With y = G22 channel (fed to K) and u = K output (driving G):
    ``(I - D22 Dk) y = C2 x + D21 w + D22 Ck xk``, ``u = Ck xk + Dk y``.
    """
    A, B, C, D = ss_matrices(G)
    if isinstance(K, np.ndarray):
        Dk = K
        Ak = np.zeros((0, 0))
        Bk = np.zeros((0, Dk.shape[1]))
        Ck = np.zeros((Dk.shape[0], 0))
    else:
        Ak, Bk, Ck, Dk = ss_matrices(K)
    nu2, ny2 = Dk.shape  # K has ny2 inputs, nu2 outputs
    p, m = D.shape
    if ny2 > p or nu2 > m:
        raise LFTDimensionError(
            f"{klabel} has {ny2} inputs and {nu2} outputs, but {label} has only "
            f"{p} outputs and {m} inputs: {klabel} must read at most {p} outputs "
            f"and drive at most {m} inputs of {label}"
        )
    p1, m1 = p - ny2, m - nu2
    B1, B2 = B[:, :m1], B[:, m1:]
    C1, C2 = C[:p1], C[p1:]
    D11, D12 = D[:p1, :m1], D[:p1, m1:]
    D21, D22 = D[p1:, :m1], D[p1:, m1:]
    n, nk = A.shape[0], Ak.shape[0]

    S = np.eye(ny2) - D22 @ Dk
    _check_cond(S, f"I - D22 K(inf) (size {ny2}x{ny2})",
                "at infinite frequency (direct feedthrough loop)", cond_limit)
    # y = Y_x x + Y_k xk + Y_w w
    Yx = np.linalg.solve(S, C2)
    Yk = np.linalg.solve(S, D22 @ Ck)
    Yw = np.linalg.solve(S, D21)
    # u = Ck xk + Dk y
    Ux, Uk, Uw = Dk @ Yx, Ck + Dk @ Yk, Dk @ Yw

    Acl = np.block([[A + B2 @ Ux, B2 @ Uk], [Bk @ Yx, Ak + Bk @ Yk]])
    Bcl = np.vstack([B1 + B2 @ Uw, Bk @ Yw])
    Ccl = np.hstack([C1 + D12 @ Ux, D12 @ Uk])
    Dcl = D11 + D12 @ Uw
    Acl = Acl.reshape(n + nk, n + nk)
    return make_ss(Acl, Bcl.reshape(n + nk, m1), Ccl.reshape(p1, n + nk), Dcl,
                    _common_dt(G, K))


def _lft_lower_frd(G, K, cond_limit, label="G", klabel="K"):
    """FRD lower LFT, vectorised over frequency."""
    nf, p, m = G.shape
    if K.ndim == 2:
        K = np.broadcast_to(K.astype(complex), (nf,) + K.shape)
    elif K.shape[0] != nf:
        raise LFTDimensionError(
            f"{klabel} has {K.shape[0]} frequencies but {label} has {nf}: "
            "both FRD arrays must be on the same frequency grid"
        )
    nu2, ny2 = K.shape[1], K.shape[2]
    if ny2 > p or nu2 > m:
        raise LFTDimensionError(
            f"{klabel} has {ny2} inputs and {nu2} outputs, but {label} has only "
            f"{p} outputs and {m} inputs"
        )
    p1, m1 = p - ny2, m - nu2
    G11, G12 = G[:, :p1, :m1], G[:, :p1, m1:]
    G21, G22 = G[:, p1:, :m1], G[:, p1:, m1:]
    S = np.eye(ny2)[None] - G22 @ K
    _check_cond(S, f"I - G22 K (size {ny2}x{ny2})", "", cond_limit)
    X = np.linalg.solve(S, G21) if ny2 else np.zeros((nf, 0, m1), complex)
    return G11 + G12 @ K @ X


# ---------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------
def _dispatch(G, K, gname="G", kname="K"):
    gk, Gv = _as_system_or_matrix(G, gname)
    kk, Kv = _as_system_or_matrix(K, kname)
    if gk == "static":
        raise TypeError(
            f"{gname} must be a StateSpace or an FRD array (nf, ny, nu); "
            f"got a static matrix of shape {Gv.shape} (use static_system())"
        )
    if gk == "ss" and kk == "frd":
        raise TypeError(
            f"{gname} is a StateSpace but {kname} is FRD data: evaluate "
            f"{gname} on the grid first with frd({gname}, omega)"
        )
    if gk == "frd" and kk == "ss":
        raise TypeError(
            f"{gname} is FRD data but {kname} is a StateSpace: evaluate "
            f"{kname} on the grid first with frd({kname}, omega)"
        )
    return gk, Gv, kk, Kv


def lft_lower(G: control.StateSpace | np.ndarray, K: control.StateSpace | npt.ArrayLike,
              cond_limit: float = DEFAULT_COND_LIMIT) -> control.StateSpace | np.ndarray:
    """Lower LFT :math:`\\mathcal{F}_l(G, K)` of eq. (4.1), Fig. 4.1.

    ``K`` reads the last ``K.ninputs`` outputs of ``G`` and drives the last
    ``K.noutputs`` inputs of ``G``.

    Parameters
    ----------
    G : control.StateSpace or ndarray (nf, ny, nu)
        Partitioned system ``[[G11, G12], [G21, G22]]``.
    K : control.StateSpace or ndarray
        Lower block: a StateSpace or a static 2-D matrix (for state-space
        ``G``), an FRD array on the same grid or a static matrix (for FRD
        ``G``).
    cond_limit : float
        Condition number of ``I - D22 K(inf)`` (state space) or of
        ``I - G22 K`` at each frequency (FRD) above which the loop is
        declared ill posed.

    Returns
    -------
    control.StateSpace or ndarray
        Same representation as ``G``; the state of a state-space result is
        ``(x_G, x_K)``.

    Raises
    ------
    LFTDimensionError
        ``K`` has more inputs/outputs than ``G`` has outputs/inputs, or the
        grids differ.
    IllPosedInterconnectionError
        ``I - D22 K(inf)`` (or ``I - G22 K`` at a frequency) is singular.
    """
    gk, Gv, kk, Kv = _dispatch(G, K)
    if gk == "ss":
        return _lft_lower_ss(Gv, Kv if kk == "ss" else Kv.astype(float), cond_limit)
    return _lft_lower_frd(Gv, Kv, cond_limit)


def _flip(G, ny1, nu1):
    """Reorder the channels of G: first ny1 outputs / nu1 inputs go last."""
    if isinstance(G, np.ndarray):
        p, m = G.shape[1:]
        po = np.r_[ny1:p, 0:ny1]
        pi = np.r_[nu1:m, 0:nu1]
        return G[:, po][:, :, pi]
    A, B, C, D = ss_matrices(G)
    p, m = D.shape
    po = np.r_[ny1:p, 0:ny1].astype(int)
    pi = np.r_[nu1:m, 0:nu1].astype(int)
    return make_ss(A, B[:, pi], C[po], D[np.ix_(po, pi)], G.dt)


def _io(sysobj, kind):
    """(noutputs, ninputs) of a system, FRD array or static matrix."""
    if kind == "ss":
        return sysobj.noutputs, sysobj.ninputs
    if kind == "frd":
        return sysobj.shape[1], sysobj.shape[2]
    return sysobj.shape


def lft_upper(G: control.StateSpace | np.ndarray, Delta: control.StateSpace | npt.ArrayLike,
              cond_limit: float = DEFAULT_COND_LIMIT) -> control.StateSpace | np.ndarray:
    """Upper LFT :math:`\\mathcal{F}_u(G, \\Delta) = G_{22} + G_{21}\\Delta(I - G_{11}\\Delta)^{-1}G_{12}`.

    ``Delta`` reads the *first* ``Delta.ninputs`` outputs of ``G`` and drives
    its first ``Delta.noutputs`` inputs (the uncertainty loop of Chapter 7).
    Computed as :func:`lft_lower` of ``G`` with its channel blocks swapped.

    Parameters, returns and raises as for :func:`lft_lower`.
    """
    gk, Gv, kk, Dv = _dispatch(G, Delta, "G", "Delta")
    ny_d, nu_d = _io(Dv, kk)  # Delta: ny_d outputs, nu_d inputs
    p, m = _io(Gv, gk)
    if nu_d > p or ny_d > m:
        raise LFTDimensionError(
            f"Delta has {nu_d} inputs and {ny_d} outputs, but G has only "
            f"{p} outputs and {m} inputs"
        )
    Gf = _flip(Gv, nu_d, ny_d)
    if gk == "ss":
        return _lft_lower_ss(Gf, Dv if kk == "ss" else Dv.astype(float), cond_limit,
                             klabel="Delta")
    return _lft_lower_frd(Gf, Dv, cond_limit, klabel="Delta")


def star_product(P: control.StateSpace | np.ndarray, K: control.StateSpace | np.ndarray, n_outputs: int | None = None,
                 n_inputs: int | None = None,
                 cond_limit: float = DEFAULT_COND_LIMIT) -> control.StateSpace | np.ndarray:
    """Redheffer star product ``P * K``.

    The last ``n_outputs`` outputs of ``P`` feed the first ``n_outputs``
    inputs of ``K``; the first ``n_inputs`` outputs of ``K`` drive the last
    ``n_inputs`` inputs of ``P``.  With ``P = [[P11, P12], [P21, P22]]`` and
    ``K = [[K11, K12], [K21, K22]]``:

    .. math::

        P \\star K = \\begin{bmatrix}
        P_{11} + P_{12}K_{11}(I - P_{22}K_{11})^{-1}P_{21} & P_{12}(I - K_{11}P_{22})^{-1}K_{12} \\\\
        K_{21}(I - P_{22}K_{11})^{-1}P_{21} & K_{22} + K_{21}P_{22}(I - K_{11}P_{22})^{-1}K_{12}
        \\end{bmatrix}

    Outputs of the result are ``(z_P1, z_K2)``, inputs ``(w_P1, w_K2)``.
    If ``K`` has no extra channels this is :func:`lft_lower`; if ``P`` has
    none it is :func:`lft_upper` of ``K`` by ``P``.

    Parameters
    ----------
    P, K : control.StateSpace or ndarray (nf, ny, nu)
        Both state space or both FRD (a constant 2-D matrix is accepted for
        ``K``).
    n_outputs : int, optional
        Number of ``P`` outputs fed to ``K``.
    n_inputs : int, optional
        Number of ``P`` inputs driven by ``K``.
        Default for both: if ``K`` fits inside ``P`` (``K.ninputs <=
        P.noutputs`` and ``K.noutputs <= P.ninputs``) all of ``K``'s channels
        are used (a lower LFT); else if ``P`` fits inside ``K`` all of
        ``P``'s channels are used; otherwise the sizes must be given.
    cond_limit : float
        See :func:`lft_lower`.

    Returns
    -------
    control.StateSpace (state ``(x_P, x_K)``) or ndarray.

    Notes
    -----
    The state-space result is computed as the lower LFT of the block-diagonal
    ``diag(P, K)`` (channels reordered) with the static permutation
    ``[[0, I], [I, 0]]``, reusing the well-posedness check of
    :func:`lft_lower` (``I - D_P22 D_K11`` singular <=> ill posed).
    """
    pk, Pv, kk, Kv = _dispatch(P, K, "P", "K")
    pP, mP = _io(Pv, pk)
    pK, mK = _io(Kv, kk)
    if n_outputs is None and n_inputs is None:
        if mK <= pP and pK <= mP:
            n_outputs, n_inputs = mK, pK
        elif pP <= mK and mP <= pK:
            n_outputs, n_inputs = pP, mP
        else:
            raise LFTDimensionError(
                f"cannot infer the star-product partition of P ({pP} outputs, "
                f"{mP} inputs) and K ({pK} outputs, {mK} inputs): give n_outputs "
                "and n_inputs"
            )
    elif n_outputs is None or n_inputs is None:
        raise LFTDimensionError("give both n_outputs and n_inputs, or neither")
    ny, nu = int(n_outputs), int(n_inputs)
    if ny < 0 or nu < 0 or ny > pP or nu > mP or ny > mK or nu > pK:
        raise LFTDimensionError(
            f"star product with n_outputs={ny}, n_inputs={nu} does not fit P "
            f"({pP} outputs, {mP} inputs) and K ({pK} outputs, {mK} inputs)"
        )
    if pk == "frd":
        return _star_frd(Pv, Kv, ny, nu, cond_limit)
    if kk == "static":
        Kv = static_system(Kv, dt=Pv.dt)
    return _star_ss(Pv, Kv, ny, nu, cond_limit)


def _star_frd(P, K, ny, nu, cond_limit):
    nf, pP, mP = P.shape
    if K.ndim == 2:
        K = np.broadcast_to(K.astype(complex), (nf,) + K.shape)
    elif K.shape[0] != nf:
        raise LFTDimensionError(
            f"K has {K.shape[0]} frequencies but P has {nf}: both FRD arrays "
            "must be on the same frequency grid"
        )
    p1, m1 = pP - ny, mP - nu
    P11, P12, P21, P22 = P[:, :p1, :m1], P[:, :p1, m1:], P[:, p1:, :m1], P[:, p1:, m1:]
    K11, K12, K21, K22 = K[:, :nu, :ny], K[:, :nu, ny:], K[:, nu:, :ny], K[:, nu:, ny:]
    S = np.eye(ny)[None] - P22 @ K11            # ny x ny
    _check_cond(S, f"I - P22 K11 (size {ny}x{ny})", "", cond_limit)
    T = np.eye(nu)[None] - K11 @ P22            # nu x nu (nonsingular iff S is)
    X21 = np.linalg.solve(S, P21) if ny else np.zeros((nf, 0, m1), complex)
    X12 = np.linalg.solve(T, K12) if nu else np.zeros((nf, 0, K.shape[2] - ny), complex)
    top = np.concatenate([P11 + P12 @ K11 @ X21, P12 @ X12], axis=2)
    bot = np.concatenate([K21 @ X21, K22 + K21 @ P22 @ X12], axis=2)
    return np.concatenate([top, bot], axis=1)


def _star_ss(P, K, ny, nu, cond_limit):
    Ap, Bp, Cp, Dp = ss_matrices(P)
    Ak, Bk, Ck, Dk = ss_matrices(K)
    pP, mP = Dp.shape
    pK, mK = Dk.shape
    p1, m1 = pP - ny, mP - nu
    # check well-posedness on the natural matrix for a clear message
    S = np.eye(ny) - Dp[p1:, m1:] @ Dk[:nu, :ny]
    _check_cond(S, f"I - D_P22 D_K11 (size {ny}x{ny})",
                "at infinite frequency (direct feedthrough loop)", cond_limit)
    n, nk = Ap.shape[0], Ak.shape[0]
    # augmented system: outputs (zP1, zK2, yP2, yK1), inputs (wP1, wK2, uP2, uK1)
    Aa = np.block([[Ap, np.zeros((n, nk))], [np.zeros((nk, n)), Ak]])
    Bpa = Bp[:, :m1]
    Ba = np.zeros((n + nk, m1 + (mK - ny) + nu + ny))
    Ba[:n, :m1] = Bpa
    Ba[n:, m1:m1 + mK - ny] = Bk[:, ny:]
    Ba[:n, m1 + mK - ny:m1 + mK - ny + nu] = Bp[:, m1:]
    Ba[n:, m1 + mK - ny + nu:] = Bk[:, :ny]
    rows = [np.hstack([Cp[:p1], np.zeros((p1, nk))]),
            np.hstack([np.zeros((pK - nu, n)), Ck[nu:]]),
            np.hstack([Cp[p1:], np.zeros((ny, nk))]),
            np.hstack([np.zeros((nu, n)), Ck[:nu]])]
    Ca = np.vstack(rows).reshape(p1 + pK - nu + ny + nu, n + nk)
    Da = np.zeros((Ca.shape[0], Ba.shape[1]))
    ro = [0, p1, p1 + pK - nu, p1 + pK - nu + ny, Ca.shape[0]]
    co = [0, m1, m1 + mK - ny, m1 + mK - ny + nu, Ba.shape[1]]

    def put(r, c, M):
        Da[ro[r]:ro[r + 1], co[c]:co[c + 1]] = M

    put(0, 0, Dp[:p1, :m1])
    put(0, 2, Dp[:p1, m1:])
    put(2, 0, Dp[p1:, :m1])
    put(2, 2, Dp[p1:, m1:])
    put(1, 1, Dk[nu:, ny:])
    put(1, 3, Dk[nu:, :ny])
    put(3, 1, Dk[:nu, ny:])
    put(3, 3, Dk[:nu, :ny])
    Ga = make_ss(Aa, Ba, Ca, Da, _common_dt(P, K))
    Pi = np.zeros((nu + ny, ny + nu))
    Pi[:nu, ny:] = np.eye(nu)   # uP2 = yK1
    Pi[nu:, :ny] = np.eye(ny)   # uK1 = yP2
    return _lft_lower_ss(Ga, Pi, np.inf)


def feedback_static(G: control.StateSpace | np.ndarray, F: npt.ArrayLike, out_idx: Sequence[int] | int,
                    in_idx: Sequence[int] | int,
                    cond_limit: float = DEFAULT_COND_LIMIT) -> control.StateSpace | np.ndarray:
    """Close a static feedback ``u[in_idx] += F @ y[out_idx]`` around ``G``.

    A convenience on top of :func:`lft_lower` for assembly work (Figs. 4.4-
    4.7): the channels ``out_idx`` of ``G`` are measured, multiplied by
    ``F`` and added to the inputs ``in_idx``.  All channels of ``G`` are
    kept as external channels of the result (same ordering as ``G``).

    Parameters
    ----------
    G : control.StateSpace or ndarray (nf, ny, nu)
    F : array_like, shape (len(in_idx), len(out_idx))
    out_idx, in_idx : sequence of int
        Output and input channel indices of ``G`` (may repeat channels).

    Returns
    -------
    Same representation as ``G``: ``F_l(G_aug, F)`` where ``G_aug`` has the
    extra outputs ``y[out_idx]`` and extra inputs duplicating ``u[in_idx]``.
    """
    gk, Gv = _as_system_or_matrix(G, "G")
    if gk not in ("ss", "frd"):
        raise TypeError("G must be a StateSpace or an FRD array (nf, ny, nu)")
    p, m = _io(Gv, gk)
    out_idx = channel_indices(out_idx, p, "out_idx", "outputs")
    in_idx = channel_indices(in_idx, m, "in_idx", "inputs")
    F = as_finite_matrix(np.asarray(F), name="F", shape=(in_idx.size, out_idx.size))
    if gk == "ss":
        A, B, C, D = ss_matrices(Gv)
        Ga = make_ss(A, np.hstack([B, B[:, in_idx]]), np.vstack([C, C[out_idx]]),
                      np.block([[D, D[:, in_idx]], [D[out_idx], D[np.ix_(out_idx, in_idx)]]]),
                      Gv.dt)
        return _lft_lower_ss(Ga, F.astype(float), cond_limit, klabel="F")
    Ha = np.concatenate([np.concatenate([Gv, Gv[:, :, in_idx]], axis=2),
                         np.concatenate([Gv[:, out_idx], Gv[:, out_idx][:, :, in_idx]], axis=2)],
                        axis=1)
    return _lft_lower_frd(Ha, F, cond_limit, klabel="F")
