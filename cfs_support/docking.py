"""Structural-modification ("docking") uncertainty of thesis Section 7.3.1.

Thesis Section 7.3.1 (Figs. 7.7-7.9) models the docking of a secondary
structure ``K`` (force-to-acceleration transfer matrix at its attachment
point) to a plant ``P`` (whose port channels -- force in, acceleration out --
are the connection location) as one member of a *family* of plants

.. math::

    \\mathcal{F}_l(P, -K^{-1}\\hat\\Delta), \\qquad
    \\hat\\Delta = \\hat\\delta I,\\; \\hat\\delta \\in [0, 1],

which is ``P11`` (undocked) at ``delta_hat = 0`` and the connected structure
``F_l(P, -K^-1) = P11 - P12 (K + P22)^-1 P21`` (eq. 7.1 = eq. 4.12) at
``delta_hat = 1``.  With ``delta_hat = (1 - delta)/2`` (Fig. 7.7) the family
is written as a standard LFT in ``delta in [-1, 1]`` (the mu-synthesis
normalisation), ``F_l(P_hat, delta I)``, and ``P_hat`` is computed without
inverting ``K``: the only inversion is ``[K + P22/2]^-1`` (static level
``Q = (H + D22/2)^-1``).

Contents
--------
* :func:`docking_uncertainty` -- ``P_hat`` of Figs. 7.8-7.9 (state space or
  FRD); :func:`structural_spec` -- the ``structural=`` dict for
  :func:`cfs_support.synthesis.synthesis_setup`;
  :func:`docking_extremes`, :func:`docked_family` -- the plants at
  ``delta = +-1`` and in between; :func:`delta_hat_from_delta`,
  :func:`delta_from_delta_hat` -- the map of Fig. 7.7.
* :func:`lft_docking_pair` -- the undocked and the docked plant of the
  identified models with a common state, for the time-domain docking of
  :func:`cfs_support.docking_simulation.docking_simulation`.

The Chapter 7 evaluation helpers (peak reduction, poles nearest the axis)
are in :mod:`cfs_support.evaluation`, the 200 Hz time-domain docking
simulation of Section 7.3.2 in :mod:`cfs_support.docking_simulation`.

Which ``delta`` is which (the thesis text is inconsistent)
----------------------------------------------------------
Section 7.3.1 says both "When delta = -1, the resulting transfer function
gives the original plant P" and "delta = -1 generates the attached system".
With the map of Fig. 7.7, ``delta_hat = (1 - delta)/2``, **delta = +1 gives
the original plant P11 and delta = -1 gives the docked structure
F_l(P, -K^-1)** (this module's default, verified in the tests to machine
precision).  The printed Fig. 7.9 has the opposite sign in its whole
``Delta``-input column; that realisation is the same family with
``delta -> -delta`` (``delta_hat = (1 + delta)/2``), for which the first
sentence would be right.  ``convention="fig7.9"`` builds that variant.

Derivation of Fig. 7.8 (done here, the printed figure has sign damage)
----------------------------------------------------------------------
Let ``u2`` be the force on ``P``'s port and ``y2`` the port acceleration.
The lower block ``u2 = -K^-1 delta_hat y2`` reads ``K u2 + delta_hat y2 = 0``;
with ``delta_hat = (1 - delta)/2``::

    K u2 + y2/2 = w,      w = delta z,      z = y2/2.

Solving with ``y2 = P21 f1 + P22 u2`` and ``S = K + P22/2`` (the one
inversion): ``u2 = S^-1 (w - P21 f1 / 2)``, hence::

    P_hat = [[P11 - P12 S^-1 P21/2,   +P12 S^-1      ],
             [K S^-1 P21/2,           P22 S^-1 / 2   ]]

(using ``I - (P22/2) S^-1 = K S^-1``).  The nominal plant ``P_hat11``
(``delta = 0``, ``delta_hat = 1/2``) is ``F_l(P, -(2K)^-1)``: ``P`` docked
with "1/2 the attached plant" (7.3.1) -- for M, D, K structures, structure
II with halved mass, damping and stiffness.  Printed Fig. 7.8 has ``-P12 S^-1``
in the (1,2) block; with that sign ``F_l(P_hat, delta) = 2 P_hat11 -
(the family)``, which is not the docking family (``2 P_hat11 - P11`` at
``delta = +1``); its other three blocks agree with the above.

State space (Fig. 7.9, derived)
-------------------------------
``P = (A, [B1 B2], [C1; C2], [[D11, D12], [D21, D22]])``,
``K = (E, F, G, H)`` with ``K``'s input the force ``u2`` of the formula
above (the thesis's convention: ``K`` driven by ``u2``), and
``Q = (H + D22/2)^-1``::

    state x  : A - B2 Q C2/2   -B2 Q G    | B1 - B2 Q D21/2    +B2 Q
    state xk : -F Q C2/2       E - F Q G  | -F Q D21/2         +F Q
    out y1   : C1 - D12 Q C2/2 -D12 Q G   | D11 - D12 Q D21/2  +D12 Q
    out z    : H Q C2/2        -D22 Q G/2 | H Q D21/2          +D22 Q/2

Differences from the printed Fig. 7.9: (i) the last (``w``) column is
printed with a minus sign throughout (``-B2 Q, -F Q, -D12 Q, -D22 Q/2``):
that is the ``delta -> -delta`` variant discussed above; (ii) the ``(z,
xk)`` entry is printed ``-1/2 D12 Q G`` -- ``D12`` has the wrong dimensions
there, it is ``D22``.  All other entries agree.  ``P_hat`` has
``n_P + n_K`` states (7.3.1: "the sum of the numbers of states in P and K").

Well-posedness.  ``F_l(P_hat, delta I)`` is well posed at infinite
frequency iff ``I - (D22 Q/2) delta = (H + delta_hat D22) Q`` is
nonsingular, i.e. iff ``H + delta_hat D22`` is nonsingular for the
``delta_hat`` in use.  :func:`docking_uncertainty` checks ``Q`` itself and
the whole segment ``delta_hat in [0, 1]`` (real generalised eigenvalues of
the pencil ``(H, -D22)`` in ``[0, 1]``); ``delta_hat = 1`` is ``H + D22``,
the ``Q`` of Fig. 4.13, and ``delta_hat = 0`` is ``H`` (``K`` invertible
at infinity, 4.4.3's assumption; acceleration-output models).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import scipy.linalg as sla
import control

from .validation import as_frd_array, as_frequency_grid
from .assembly import Port, connect_lft, non_port_channels, port_indices
from .lft import (
    DEFAULT_COND_LIMIT,
    IllPosedInterconnectionError,
    frd as _frd,
    lft_lower,
    relative_condition,
)
from .systems import make_ss, norm2, ss_matrices

__all__ = [
    "W_NAME",
    "Z_NAME",
    "delta_hat_from_delta",
    "delta_from_delta_hat",
    "docking_uncertainty",
    "structural_spec",
    "DockingExtremes",
    "docking_extremes",
    "docked_family",
    "lft_docking_pair",
]

#: Signal-name prefixes of the Delta channels of ``P_hat``.
W_NAME, Z_NAME = "w_dock", "z_dock"

_CONVENTIONS = ("fig7.7", "fig7.9")


# ---------------------------------------------------------------------------
# Fig. 7.7 map
# ---------------------------------------------------------------------------
def delta_hat_from_delta(delta: npt.ArrayLike) -> np.ndarray:
    """``delta_hat = (1 - delta)/2`` (Fig. 7.7): ``delta = 1 -> 0``, ``-1 -> 1``.

    Parameters
    ----------
    delta : array_like
        Normalised docking parameter(s) in ``[-1, 1]`` (the mu-synthesis scaling).

    Returns
    -------
    ndarray
        ``delta_hat`` (0: undocked, 1: docked).
    """
    return (1.0 - np.asarray(delta, dtype=float)) / 2.0


def delta_from_delta_hat(delta_hat: npt.ArrayLike) -> np.ndarray:
    """Inverse of :func:`delta_hat_from_delta` (Fig. 7.7): ``delta = 1 - 2 delta_hat``.

    Parameters
    ----------
    delta_hat : array_like
        Docking fraction(s) in ``[0, 1]``.

    Returns
    -------
    ndarray
        ``delta``.
    """
    return 1.0 - 2.0 * np.asarray(delta_hat, dtype=float)


# ---------------------------------------------------------------------------
# P_hat (Figs. 7.8-7.9)
# ---------------------------------------------------------------------------
def _resolve_port(P, n, p_port):
    """Port of P: given, or the last n inputs/outputs (7.3.1)."""
    if isinstance(P, np.ndarray):
        p, m = P.shape[1], P.shape[2]
    else:
        p, m = P.noutputs, P.ninputs
    if p_port is None:
        if n > min(p, m):
            raise ValueError(
                f"K is {n}x{n} but P has only {p} outputs and {m} inputs: "
                "P needs at least as many port channels as K"
            )
        p_port = Port(tuple(range(m - n, m)), tuple(range(p - n, p)))
    pin, pout = port_indices(p_port, P, "p_port")
    if pin.size != n:
        raise ValueError(
            f"p_port has {pin.size} directions but K is the {n}x{n} attachment "
            "model: the port sizes must match"
        )
    r_in, r_out = non_port_channels(pin, pout, m, p)
    if r_in.size == 0 or r_out.size == 0:
        raise ValueError(
            "P has no channels besides the connection port: P_hat would have no "
            "regular inputs/outputs"
        )
    return pin, pout, r_in, r_out


def _k11(K, k_port):
    """Square attachment transfer matrix K11 (StateSpace or FRD)."""
    if isinstance(K, np.ndarray):
        if K.ndim == 2:
            K = K[None]
        K = as_frd_array(K, name="K")
        if k_port is None:
            if K.shape[1] != K.shape[2]:
                raise ValueError(
                    f"K must be a square attachment transfer matrix, got {K.shape[1]}x"
                    f"{K.shape[2]}; give k_port to pick K11 of a larger model"
                )
            return K
        kin, kout = port_indices(k_port, K, "k_port")
        return K[:, kout][:, :, kin]
    if isinstance(K, control.TransferFunction):
        K = control.ss(K)
    if not isinstance(K, control.StateSpace):
        raise TypeError(
            f"K must be a control.StateSpace (or FRD array), got {type(K).__name__}"
        )
    if k_port is None:
        if K.ninputs != K.noutputs:
            raise ValueError(
                f"K must be a square attachment transfer matrix, got {K.noutputs}x"
                f"{K.ninputs} (outputs x inputs); give k_port to pick K11 of a larger model"
            )
        return K
    kin, kout = port_indices(k_port, K, "k_port")
    E, F, G, H = ss_matrices(K)
    return make_ss(E, F[:, kin], G[kout], H[np.ix_(kout, kin)], K.dt)


def _check_static(H, D22, cond_limit):
    """Q = (H + D22/2)^-1 must exist; H + delta_hat*D22 nonsingular on [0, 1]."""
    n = H.shape[0]
    Qinv = H + 0.5 * D22
    c = float(relative_condition(Qinv, norm2(H) + 0.5 * norm2(D22)))
    if c > cond_limit:
        raise IllPosedInterconnectionError(
            "ill-posed docking model: the static term K(inf) + P22(inf)/2 = H + D22/2 "
            f"({n}x{n}) is singular (condition number {c:.3g}), so Q = (H + D22/2)^-1 "
            "of Fig. 7.9 does not exist. Use force-input/acceleration-output models at "
            "the attachment (4.4.3)"
        )
    # singular points of H + t D22 for real t: generalised eigenvalues of (H, -D22)
    scale = norm2(H) + norm2(D22)
    for t, what in ((0.0, "H = K(inf) (the undocked end, delta = +1: K must be "
                          "invertible at infinite frequency)"),
                    (1.0, "H + D22 = K(inf) + P22(inf) (the docked end, delta = -1: "
                          "Q of Fig. 4.13)")):
        ct = float(relative_condition(H + t * D22, scale))
        if ct > cond_limit:
            raise IllPosedInterconnectionError(
                f"ill-posed docking family: {what} is singular (condition number "
                f"{ct:.3g})"
            )
    with np.errstate(all="ignore"):
        lam = sla.eigvals(H, -D22)
    lam = lam[np.isfinite(lam)]
    tol = 1e-9
    bad = lam[(np.abs(lam.imag) <= tol * (1 + np.abs(lam))) & (lam.real > 0) & (lam.real < 1)]
    for t in np.sort(bad.real):
        ct = float(relative_condition(H + t * D22, scale))
        if ct > 1e-4 * cond_limit:
            raise IllPosedInterconnectionError(
                f"ill-posed docking family: H + delta_hat*D22 is singular at delta_hat = "
                f"{t:.6g} (delta = {1 - 2 * t:.6g}); the LFT F_l(P_hat, delta I) has no "
                "well-defined direct feedthrough there"
            )
    return Qinv


def docking_uncertainty(P: control.StateSpace | np.ndarray, K: control.StateSpace | np.ndarray,
                        p_port: Port | tuple | None = None,
                        k_port: Port | tuple | None = None, convention: str = "fig7.7",
                        cond_limit: float = DEFAULT_COND_LIMIT) -> control.StateSpace | np.ndarray:
    """Nominal plant ``P_hat`` of the docking uncertainty (Figs. 7.7-7.9).

    ``F_l(P_hat, delta I) = F_l(P, -K^-1 delta_hat I)`` with
    ``delta_hat = (1 - delta)/2``: **delta = +1 is the original plant P11,
    delta = -1 the docked structure F_l(P, -K^-1)** (module docstring for
    the thesis's contradictory sentence and the derivation).

    Parameters
    ----------
    P : control.StateSpace or ndarray (nf, ny, nu)
        Primary structure (e.g. the identified CFS model); its port channels
        are force inputs and colocated acceleration outputs.
    K : control.StateSpace or ndarray (nf, n, n)
        Secondary structure's force-to-acceleration model at its attachment
        point (square ``n x n``), or a larger model whose ``K11`` is picked
        with ``k_port``.  Same representation as ``P`` (FRD on the same
        grid; a 2-D matrix is a constant FRD).
    p_port : Port or (inputs, outputs), optional
        Connection channels of ``P``; default its last ``n`` inputs and
        outputs (7.3.1: "the last set of inputs and outputs of P are the
        connection location").
    k_port : Port or (inputs, outputs), optional
        Attachment channels of a larger ``K`` (default: ``K`` is square and
        is the attachment model).
    convention : {"fig7.7", "fig7.9"}
        ``"fig7.7"`` (default): the map of Fig. 7.7, delta = +1 original,
        delta = -1 docked.  ``"fig7.9"``: the sign of the printed Fig. 7.9
        (its ``w`` column negated), delta = -1 original, delta = +1 docked.
    cond_limit : float
        Condition-number limit of the static checks.

    Returns
    -------
    control.StateSpace or ndarray
        ``P_hat``.  Inputs: ``P``'s non-port inputs (increasing index, labels
        kept), then ``w_dock[0..n-1]``; outputs: ``P``'s non-port outputs,
        then ``z_dock[0..n-1]`` (``z = y2/2``, the half port acceleration).
        The last ``n`` outputs and inputs are fed through
        ``Delta = delta I`` (``w = delta z``), i.e. the family is the lower
        LFT :func:`cfs_support.lft.lft_lower` ``(P_hat, delta*I)``.  State
        ``(x_P, x_K)`` with ``x_K`` the state of ``K`` driven by the force
        ``u2`` on ``P``'s port (Fig. 7.9's convention; structure II's own
        state, driven by the reaction ``-u2``, is ``-x_K``).  For FRD input,
        the FRD of ``P_hat`` (Fig. 7.8 evaluated per frequency).

    Raises
    ------
    IllPosedInterconnectionError (a ValueError)
        The static term ``H + D22/2`` is singular (no ``Q``), or ``H +
        delta_hat D22`` is singular somewhere on ``delta_hat in [0, 1]``
        (FRD: ``K + P22/2`` singular at a frequency).
    ValueError, TypeError
        Port sizes, a non-square ``K`` without ``k_port``, mixed
        representations.
    """
    if convention not in _CONVENTIONS:
        raise ValueError(f"convention must be one of {_CONVENTIONS}, got {convention!r}")
    wsign = 1.0 if convention == "fig7.7" else -1.0
    frd_mode = isinstance(P, np.ndarray)
    if frd_mode:
        P = as_frd_array(P, name="P")
        if isinstance(K, (control.StateSpace, control.TransferFunction)):
            raise TypeError("P is FRD data but K is a system: evaluate K on the grid first (lft.frd)")
        K11 = _k11(np.asarray(K), k_port)
        if K11.shape[0] == 1 and P.shape[0] != 1:
            K11 = np.broadcast_to(K11, (P.shape[0],) + K11.shape[1:])
        if K11.shape[0] != P.shape[0]:
            raise ValueError(f"K has {K11.shape[0]} frequencies but P has {P.shape[0]}")
        n = K11.shape[1]
        pin, pout, r_in, r_out = _resolve_port(P, n, p_port)
        return _phat_frd(P, K11, pin, pout, r_in, r_out, wsign, cond_limit)
    if isinstance(P, control.TransferFunction):
        P = control.ss(P)
    if not isinstance(P, control.StateSpace):
        raise TypeError(f"P must be a control.StateSpace or an FRD array, got {type(P).__name__}")
    if isinstance(K, np.ndarray):
        raise TypeError("P is a StateSpace but K is FRD data: evaluate P on the grid first (lft.frd)")
    K11 = _k11(K, k_port)
    if K11.dt != P.dt and not (K11.dt in (0, None) and P.dt in (0, None)):
        raise ValueError(f"time bases differ: P.dt={P.dt!r}, K.dt={K11.dt!r}")
    n = K11.ninputs
    pin, pout, r_in, r_out = _resolve_port(P, n, p_port)
    A, B, C, D = ss_matrices(P)
    E, F, G, H = ss_matrices(K11)
    B1, B2 = B[:, r_in], B[:, pin]
    C1, C2 = C[r_out], C[pout]
    D11, D12 = D[np.ix_(r_out, r_in)], D[np.ix_(r_out, pin)]
    D21, D22 = D[np.ix_(pout, r_in)], D[np.ix_(pout, pin)]
    Qinv = _check_static(H, D22, cond_limit)
    # u2 = Q (w - G xk - C2 x/2 - D21 f1/2)
    QC2 = np.linalg.solve(Qinv, 0.5 * C2)
    QG = np.linalg.solve(Qinv, G)
    QD21 = np.linalg.solve(Qinv, 0.5 * D21)
    Q = np.linalg.solve(Qinv, np.eye(n))
    HQ = H @ Q
    Ah = np.block([[A - B2 @ QC2, -B2 @ QG], [-F @ QC2, E - F @ QG]])
    Bh = np.block([[B1 - B2 @ QD21, wsign * B2 @ Q], [-F @ QD21, wsign * F @ Q]])
    Ch = np.block([[C1 - D12 @ QC2, -D12 @ QG], [0.5 * HQ @ C2, -0.5 * D22 @ QG]])
    Dh = np.block([[D11 - D12 @ QD21, wsign * D12 @ Q],
                   [0.5 * HQ @ D21, wsign * 0.5 * D22 @ Q]])
    in_names = [P.input_labels[i] for i in r_in] + [f"{W_NAME}[{k}]" for k in range(n)]
    out_names = [P.output_labels[i] for i in r_out] + [f"{Z_NAME}[{k}]" for k in range(n)]
    return make_ss(Ah, Bh, Ch, Dh, P.dt, inputs=in_names, outputs=out_names)


def _phat_frd(P, K, pin, pout, r_in, r_out, wsign, cond_limit):
    P11 = P[:, r_out][:, :, r_in]
    P12 = P[:, r_out][:, :, pin]
    P21 = P[:, pout][:, :, r_in]
    P22 = P[:, pout][:, :, pin]
    S = K + 0.5 * P22
    c = relative_condition(S, norm2(K) + 0.5 * norm2(P22))
    if np.any(c > cond_limit):
        k = int(np.argmax(c > cond_limit))
        raise IllPosedInterconnectionError(
            f"ill-posed docking model: K + P22/2 is singular at frequency index {k} "
            f"(condition number {c[k]:.3g})"
        )
    X21 = np.linalg.solve(S, 0.5 * P21)          # S^-1 P21 / 2
    Sinv = np.linalg.solve(S, np.broadcast_to(np.eye(S.shape[1]), S.shape))
    top = np.concatenate([P11 - P12 @ X21, wsign * P12 @ Sinv], axis=2)
    bot = np.concatenate([K @ X21, wsign * 0.5 * P22 @ Sinv], axis=2)
    return np.concatenate([top, bot], axis=1)


def _n_dock(P_hat, n):
    if n is not None:
        n = int(n)
        if n < 1:
            raise ValueError(f"n must be >= 1, got {n}")
        return n
    if isinstance(P_hat, control.StateSpace):
        nz = sum(1 for s in P_hat.output_labels if s.startswith(Z_NAME + "["))
        nw = sum(1 for s in P_hat.input_labels if s.startswith(W_NAME + "["))
        if nz and nz == nw:
            return nz
    raise ValueError(
        "cannot tell the number of docking channels: P_hat has no "
        f"'{W_NAME}[k]'/'{Z_NAME}[k]' labels; give n"
    )


def structural_spec(P_hat: control.StateSpace, n: int | None = None, kind: str = "repeated_real") -> dict:
    """The ``structural=`` dict of :func:`cfs_support.synthesis.synthesis_setup`.

    The docking channels are the last ``n`` inputs and outputs of ``P_hat``
    (found from the ``w_dock``/``z_dock`` labels if ``n`` is not given).

    Parameters
    ----------
    P_hat : control.StateSpace
    n : int, optional
    kind : {"repeated_real", "full", "repeated_complex"}
        ``"repeated_real"`` is the exact structure ``delta I``, delta real
        (7.3.1 note); the thesis computed with a full complex block
        ("computation of the D-scales is not yet available for real scalar
        times identity blocks"), ``kind="full"``.

    Returns
    -------
    dict
        ``{"inputs": [...], "outputs": [...], "kind": kind}``.
    """
    n = _n_dock(P_hat, n)
    m, p = P_hat.ninputs, P_hat.noutputs
    if n >= m or n >= p:
        raise ValueError(f"P_hat has {p} outputs and {m} inputs: too few for {n} docking channels")
    return {"inputs": list(range(m - n, m)), "outputs": list(range(p - n, p)), "kind": kind}


class DockingExtremes(NamedTuple):
    """The two ends of the docking family (:func:`docking_extremes`).

    Attributes
    ----------
    original : control.StateSpace or ndarray
        ``F_l(P_hat, delta I)`` at the delta that gives ``P11``.
    docked : control.StateSpace or ndarray
        ... at the delta that gives ``F_l(P, -K^-1)``.
    delta_original, delta_docked : float
        +1 and -1 for the default convention (-1, +1 for ``"fig7.9"``).
    """

    original: object
    docked: object
    delta_original: float
    delta_docked: float


def _close(P_hat, delta, n, cond_limit):
    Dl = float(delta) * np.eye(n)
    return lft_lower(P_hat, Dl, cond_limit=cond_limit)


def docking_extremes(P_hat: control.StateSpace | np.ndarray, n: int | None = None, convention: str = "fig7.7",
                     cond_limit: float = DEFAULT_COND_LIMIT) -> DockingExtremes:
    """``F_l(P_hat, +I)`` and ``F_l(P_hat, -I)``, labelled original / docked.

    For the default convention ``delta = +1`` gives the original plant
    ``P11`` (the ``x_K`` states become uncontrollable: ``K u2 = 0``) and
    ``delta = -1`` the docked structure (same realisation, up to the sign
    of ``x_K``, as :func:`cfs_support.assembly.connect_lft`).

    Parameters
    ----------
    P_hat : control.StateSpace or ndarray (nf, ny, nu)
        From :func:`docking_uncertainty`.
    n : int, optional
        Number of docking channels (default from the labels; required for FRD).
    convention : {"fig7.7", "fig7.9"}
        The convention ``P_hat`` was built with.

    Returns
    -------
    DockingExtremes
    """
    if convention not in _CONVENTIONS:
        raise ValueError(f"convention must be one of {_CONVENTIONS}, got {convention!r}")
    n = _n_dock(P_hat, n)
    d_orig = 1.0 if convention == "fig7.7" else -1.0
    return DockingExtremes(original=_close(P_hat, d_orig, n, cond_limit),
                           docked=_close(P_hat, -d_orig, n, cond_limit),
                           delta_original=d_orig, delta_docked=-d_orig)


def docked_family(P_hat: control.StateSpace | np.ndarray, deltas: npt.ArrayLike, n: int | None = None,
                  omega: npt.ArrayLike | None = None,
                  cond_limit: float = DEFAULT_COND_LIMIT) -> list[control.StateSpace] | np.ndarray:
    """Members ``F_l(P_hat, delta I)`` of the docking family for real deltas.

    For ``delta`` in ``[-1, 1]`` this is ``F_l(P, -K^-1 delta_hat)`` with
    ``delta_hat = (1 - delta)/2``: a secondary structure "scaled" by
    ``1/delta_hat`` (e.g. mass ``delta_hat * m`` for a rigid mass), passing
    through the original (``delta = 1``) and the docked plant
    (``delta = -1``).

    Parameters
    ----------
    P_hat : control.StateSpace or ndarray (nf, ny, nu)
    deltas : array_like of float
    n : int, optional
        Docking channels (default from labels; needed for FRD ``P_hat``).
    omega : array_like, optional
        If given (and ``P_hat`` is a StateSpace), return FRDs on this grid.

    Returns
    -------
    list of control.StateSpace, or ndarray (len(deltas), nf, ny, nu)
    """
    d = np.atleast_1d(np.asarray(deltas, dtype=float))
    if d.ndim != 1 or not np.all(np.isfinite(d)):
        raise ValueError("deltas must be a 1-D sequence of finite real numbers")
    n = _n_dock(P_hat, n) if isinstance(P_hat, control.StateSpace) or n is None else int(n)
    if isinstance(P_hat, np.ndarray):
        H = as_frd_array(P_hat, name="P_hat")
        return np.stack([_close(H, x, n, cond_limit) for x in d])
    fam = [_close(P_hat, x, n, cond_limit) for x in d]
    if omega is None:
        return fam
    w = as_frequency_grid(omega)
    return np.stack([_frd(s, w) for s in fam])


# ---------------------------------------------------------------------------
# the docking pair for the time-domain simulation (7.3.2)
# ---------------------------------------------------------------------------
def lft_docking_pair(P: control.StateSpace, K: control.StateSpace, p_port: Port | tuple | None = None,
                     k_port: Port | tuple | None = None, cond_limit: float = DEFAULT_COND_LIMIT
                     ) -> tuple[control.StateSpace, control.StateSpace, np.ndarray]:
    """Undocked and docked plants from models ``P``, ``K`` with a common state.

    For :func:`docking_simulation` with identified (input/output) models:

    * ``free``: ``P``'s non-port channels (``P11``) with structure II's
      state appended, undriven and unobserved (``x_K' = E x_K``);
    * ``docked``: :func:`cfs_support.assembly.connect_lft` ``(P, K11)``,
      state ``(x_P, x_K)``, structure II's state driven by the reaction force;
    * ``switch_map``: the identity (the state carries over unchanged).

    The accelerance connection (4.4.3) constrains only the joint's
    *accelerations*; a relative joint displacement/velocity present at the
    switch stays in the ``2n`` dropped (uncontrollable) states of the docked
    model (:func:`cfs_support.assembly.remove_dropped_modes`).  Starting
    structure II at rest (``x_K = 0``) is the natural choice; the notebook
    truth models are better switched with :func:`mdk_switch_map`.

    Returns
    -------
    free, docked : control.StateSpace
        Same inputs/outputs (``P``'s non-port channels, increasing index).
    switch_map : ndarray
        Identity of size ``n_P + n_K``.
    """
    if not isinstance(P, control.StateSpace):
        raise TypeError(f"P must be a control.StateSpace, got {type(P).__name__}")
    K11 = _k11(K, k_port)
    n = K11.ninputs
    pin, pout, r_in, r_out = _resolve_port(P, n, p_port)
    docked = connect_lft(P, K11, Port(tuple(pin), tuple(pout)), cond_limit=cond_limit)
    A, B, C, D = ss_matrices(P)
    E = ss_matrices(K11)[0]
    nP, nK = A.shape[0], E.shape[0]
    Af = sla.block_diag(A, E).reshape(nP + nK, nP + nK)
    Bf = np.vstack([B[:, r_in], np.zeros((nK, r_in.size))])
    Cf = np.hstack([C[r_out], np.zeros((r_out.size, nK))])
    free = make_ss(Af, Bf, Cf, D[np.ix_(r_out, r_in)], P.dt)
    return free, docked, np.eye(nP + nK)


