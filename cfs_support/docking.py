"""Structural-modification ("docking") uncertainty and Chapter 7 evaluation helpers.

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
* Chapter 7 evaluation: :func:`peak_reduction` ("at least 10:1 on the first
  five modes", Figs. 7.1-7.3), :func:`nearest_axis_poles` ("closed-loop
  poles nearest the imaginary axis"), :func:`docking_simulation` (200 Hz
  closed loop while the secondary structure docks) with the state-map
  helpers :func:`lft_docking_pair`, :func:`append_secondary`,
  :func:`mdk_switch_map` and :func:`assemble_state_map`.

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

Sign convention of the evaluation helpers: ``u = sign * K y`` with
``sign = +1`` as in :mod:`cfs_support.implementation`.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import warnings

import numpy as np
import scipy.linalg as sla
import control

from .validation import as_finite_matrix, as_frd_array, as_frequency_grid
from .assembly import Port, _port, _partition, connect_lft
from .lft import (
    DEFAULT_COND_LIMIT,
    IllPosedInterconnectionError,
    _make_ss,
    _ss_mats,
    frd as _frd,
    lft_lower,
    relative_condition,
)
from .implementation import highest_mode_hz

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
    "PeakReduction",
    "peak_reduction",
    "AxisPoles",
    "nearest_axis_poles",
    "least_damped_near",
    "lft_docking_pair",
    "append_secondary",
    "mdk_switch_map",
    "assemble_state_map",
    "DockingSimulation",
    "docking_simulation",
]

#: Signal-name prefixes of the Delta channels of ``P_hat``.
W_NAME, Z_NAME = "w_dock", "z_dock"

_CONVENTIONS = ("fig7.7", "fig7.9")


# ---------------------------------------------------------------------------
# Fig. 7.7 map
# ---------------------------------------------------------------------------
def delta_hat_from_delta(delta):
    """``delta_hat = (1 - delta)/2`` (Fig. 7.7): ``delta = 1 -> 0``, ``-1 -> 1``."""
    return (1.0 - np.asarray(delta, dtype=float)) / 2.0


def delta_from_delta_hat(delta_hat):
    """Inverse of :func:`delta_hat_from_delta`: ``delta = 1 - 2 delta_hat``."""
    return 1.0 - 2.0 * np.asarray(delta_hat, dtype=float)


# ---------------------------------------------------------------------------
# P_hat (Figs. 7.8-7.9)
# ---------------------------------------------------------------------------
def _n2(X):
    X = np.asarray(X)
    if X.size == 0:
        return np.zeros(X.shape[:-2]) if X.ndim > 2 else 0.0
    return np.linalg.norm(X, ord=2, axis=(-2, -1))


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
    pin, pout = _port(p_port, P, "p_port")
    if pin.size != n:
        raise ValueError(
            f"p_port has {pin.size} directions but K is the {n}x{n} attachment "
            "model: the port sizes must match"
        )
    r_in, r_out = _partition(pin, pout, m, p)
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
        kin, kout = _port(k_port, K, "k_port")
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
    kin, kout = _port(k_port, K, "k_port")
    E, F, G, H = _ss_mats(K)
    return _make_ss(E, F[:, kin], G[kout], H[np.ix_(kout, kin)], K.dt)


def _check_static(H, D22, cond_limit):
    """Q = (H + D22/2)^-1 must exist; H + delta_hat*D22 nonsingular on [0, 1]."""
    n = H.shape[0]
    Qinv = H + 0.5 * D22
    c = float(relative_condition(Qinv, _n2(H) + 0.5 * _n2(D22)))
    if c > cond_limit:
        raise IllPosedInterconnectionError(
            "ill-posed docking model: the static term K(inf) + P22(inf)/2 = H + D22/2 "
            f"({n}x{n}) is singular (condition number {c:.3g}), so Q = (H + D22/2)^-1 "
            "of Fig. 7.9 does not exist. Use force-input/acceleration-output models at "
            "the attachment (4.4.3)"
        )
    # singular points of H + t D22 for real t: generalised eigenvalues of (H, -D22)
    scale = _n2(H) + _n2(D22)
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


def docking_uncertainty(P, K, p_port=None, k_port=None, convention="fig7.7",
                        cond_limit=DEFAULT_COND_LIMIT):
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
    A, B, C, D = _ss_mats(P)
    E, F, G, H = _ss_mats(K11)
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
    return _make_ss(Ah, Bh, Ch, Dh, P.dt, inputs=in_names, outputs=out_names)


def _phat_frd(P, K, pin, pout, r_in, r_out, wsign, cond_limit):
    P11 = P[:, r_out][:, :, r_in]
    P12 = P[:, r_out][:, :, pin]
    P21 = P[:, pout][:, :, r_in]
    P22 = P[:, pout][:, :, pin]
    S = K + 0.5 * P22
    c = relative_condition(S, _n2(K) + 0.5 * _n2(P22))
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


def structural_spec(P_hat, n=None, kind="repeated_real"):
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


def docking_extremes(P_hat, n=None, convention="fig7.7", cond_limit=DEFAULT_COND_LIMIT):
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


def docked_family(P_hat, deltas, n=None, omega=None, cond_limit=DEFAULT_COND_LIMIT):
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
# frequency-domain evaluation (Figs. 7.1-7.3)
# ---------------------------------------------------------------------------
@dataclass
class PeakReduction:
    """Per-mode peak reduction (:func:`peak_reduction`).

    Attributes
    ----------
    mode_freqs : ndarray
        Mode frequencies [rad/s] searched around.
    open_peak, closed_peak : ndarray
        Largest open-/closed-loop magnitude in each window.
    open_peak_freq, closed_peak_freq : ndarray
        Frequencies [rad/s] of those maxima.
    ratio : ndarray
        ``open_peak / closed_peak`` (10 means "10:1").
    ratio_db : ndarray
        ``20 log10(ratio)``.
    max_amplification : float
        Largest ``closed/open`` magnitude ratio over the whole grid ("energy
        removed from these peaks is shifted to the regions between the open
        loop modes", 7.2); > 1 means the controller amplifies somewhere.
    max_amplification_freq : float
        Where it occurs [rad/s].
    """

    mode_freqs: np.ndarray
    open_peak: np.ndarray
    closed_peak: np.ndarray
    open_peak_freq: np.ndarray
    closed_peak_freq: np.ndarray
    ratio: np.ndarray
    ratio_db: np.ndarray
    max_amplification: float = np.nan
    max_amplification_freq: float = np.nan

    def meets(self, target=10.0):
        """True if every mode is reduced by at least ``target`` (e.g. 10:1)."""
        return bool(np.all(self.ratio >= target))


def _magnitude(H, nf, name, outputs, inputs, combine):
    A = as_frd_array(H, nf=nf, name=name)
    if outputs is not None:
        o = np.atleast_1d(np.asarray(outputs, dtype=int))
        if o.size == 0 or o.min() < 0 or o.max() >= A.shape[1]:
            raise ValueError(f"outputs {o.tolist()} out of range for {name} with {A.shape[1]} outputs")
        A = A[:, o]
    if inputs is not None:
        i = np.atleast_1d(np.asarray(inputs, dtype=int))
        if i.size == 0 or i.min() < 0 or i.max() >= A.shape[2]:
            raise ValueError(f"inputs {i.tolist()} out of range for {name} with {A.shape[2]} inputs")
        A = A[:, :, i]
    if combine == "rms":
        return np.sqrt(np.sum(np.abs(A) ** 2, axis=(1, 2)))
    if combine == "max":
        return np.max(np.abs(A), axis=(1, 2))
    if combine == "sigma":
        return np.linalg.svd(A, compute_uv=False)[:, 0]
    raise ValueError(f"combine must be 'rms', 'max' or 'sigma', got {combine!r}")


def peak_reduction(omega, H_open, H_closed, mode_freqs, halfwidth=0.1, *, outputs=None,
                   inputs=None, combine="rms"):
    """Reduction of the modal peaks by control (Figs. 7.1-7.3: "at least 10:1").

    For each mode frequency ``w_i`` the largest magnitude of the open- and
    the closed-loop response in the window ``[w_i (1 - halfwidth),
    w_i (1 + halfwidth)]`` is found and their ratio returned.  The closed
    loop's largest value in the window is used (not its value at ``w_i``),
    so energy shifted to nearby frequencies counts against the controller.

    Parameters
    ----------
    omega : array_like
        Frequency grid [rad/s].
    H_open, H_closed : array_like, (nf,) or (nf, ny, nu)
        Open- and closed-loop FRD on ``omega``.
    mode_freqs : array_like
        Mode frequencies [rad/s] (e.g. the first five identified modes).
    halfwidth : float
        Relative half width of the search window (default 0.1 = +-10 %).
    outputs, inputs : sequence of int, optional
        Channels to use (default all), e.g. accelerometers 4-6 and proof
        mass 1 (Fig. 7.11).
    combine : {"rms", "max", "sigma"}
        How channels are combined per frequency: ``"rms"`` (default) the
        RMS sum ``sqrt(sum |H_ij|^2)`` of the thesis's plots ("RMS sum of
        the responses at all accelerometers", Fig. 7.5), ``"max"`` the
        largest entry, ``"sigma"`` the largest singular value.

    Returns
    -------
    PeakReduction

    Raises
    ------
    ValueError
        Bad grid, shapes that do not match it, a window containing no grid
        point, or a non-positive closed-loop peak.
    """
    w = as_frequency_grid(omega)
    mf = np.atleast_1d(np.asarray(mode_freqs, dtype=float))
    if mf.ndim != 1 or mf.size == 0 or not np.all(np.isfinite(mf)) or np.any(mf <= 0):
        raise ValueError("mode_freqs must be a non-empty 1-D sequence of positive frequencies [rad/s]")
    if not (np.isfinite(halfwidth) and 0 < halfwidth < 1):
        raise ValueError(f"halfwidth must be in (0, 1), got {halfwidth!r}")
    mo = _magnitude(H_open, w.size, "H_open", outputs, inputs, combine)
    mc = _magnitude(H_closed, w.size, "H_closed", outputs, inputs, combine)
    res = {k: np.empty(mf.size) for k in ("op", "cp", "of", "cf")}
    for i, f in enumerate(mf):
        sel = np.nonzero((w >= f * (1 - halfwidth)) & (w <= f * (1 + halfwidth)))[0]
        if sel.size == 0:
            raise ValueError(
                f"no frequency of the grid lies within +-{100 * halfwidth:.3g} % of mode "
                f"{i} at {f:.6g} rad/s (grid {w[0]:.6g}..{w[-1]:.6g} rad/s)"
            )
        jo, jc = sel[np.argmax(mo[sel])], sel[np.argmax(mc[sel])]
        res["op"][i], res["of"][i] = mo[jo], w[jo]
        res["cp"][i], res["cf"][i] = mc[jc], w[jc]
    if np.any(res["cp"] <= 0):
        raise ValueError("closed-loop peak magnitude is zero in a window: ratio undefined")
    ratio = res["op"] / res["cp"]
    amp, amp_w = np.nan, np.nan
    ok = mo > 0
    if np.any(ok):
        a = np.where(ok, mc / np.where(ok, mo, 1.0), -np.inf)
        j = int(np.argmax(a))
        amp, amp_w = float(a[j]), float(w[j])
    return PeakReduction(mode_freqs=mf, open_peak=res["op"], closed_peak=res["cp"],
                         open_peak_freq=res["of"], closed_peak_freq=res["cf"], ratio=ratio,
                         ratio_db=20 * np.log10(ratio), max_amplification=amp,
                         max_amplification_freq=amp_w)


# ---------------------------------------------------------------------------
# poles nearest the imaginary axis
# ---------------------------------------------------------------------------
@dataclass
class AxisPoles:
    """Poles nearest the stability boundary (:func:`nearest_axis_poles`).

    Attributes
    ----------
    poles : ndarray
        The poles as given (s-plane, or z-plane for discrete systems).
    s : ndarray
        Equivalent continuous poles (``s = log(z) * fs`` for discrete ones).
    frequency : ndarray
        ``|s|`` [rad/s].
    damping : ndarray
        ``-Re(s)/|s|`` (negative: unstable).
    stable : bool
        All *given* poles stable (not just the returned ones).
    """

    poles: np.ndarray
    s: np.ndarray
    frequency: np.ndarray
    damping: np.ndarray
    stable: bool


def nearest_axis_poles(sys_or_poles, n=5, dt=None, pairs=True):
    """Closed-loop poles nearest the imaginary axis (7.2: least damped first).

    Continuous poles are ranked by largest real part; discrete (z-plane)
    poles by largest ``|z|`` and also mapped to the equivalent
    ``s = log(z)/dt`` (principal branch).

    Parameters
    ----------
    sys_or_poles : control.StateSpace or array_like
        System (continuous or discrete, poles from ``A``) or a vector of poles.
    n : int
        Number of poles (pairs) returned.
    dt : float, optional
        Sample time for a vector of z-plane poles (``None``: the vector is
        continuous; for a discrete StateSpace ``sys.dt`` is used).
    pairs : bool
        Return one pole per complex-conjugate pair (``Im >= 0``) and real poles.

    Returns
    -------
    AxisPoles
    """
    if isinstance(sys_or_poles, (control.StateSpace, control.TransferFunction)):
        s_ = control.ss(sys_or_poles)
        A = np.asarray(s_.A, float)
        p = np.linalg.eigvals(A) if A.size else np.zeros(0, complex)
        if s_.isdtime(strict=True):
            if s_.dt is True:
                raise ValueError("discrete system has an unspecified sample time (dt=True)")
            dt = float(s_.dt)
        else:
            dt = None
    else:
        p = np.atleast_1d(np.asarray(sys_or_poles)).astype(complex)
        if p.ndim != 1 or not np.all(np.isfinite(p)):
            raise ValueError("poles must be a 1-D array of finite numbers")
        if dt is not None and not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a positive sample time, got {dt!r}")
    if int(n) != n or n < 1:
        raise ValueError(f"n must be a positive integer, got {n!r}")
    if dt is None:
        s = p
        key = -p.real
        stable = bool(np.all(p.real < 0))
    else:
        with np.errstate(divide="ignore"):
            s = np.log(p) / dt
        key = -np.abs(p)
        stable = bool(np.all(np.abs(p) < 1))
    if pairs:
        keep = s.imag >= -1e-12 * (1 + np.abs(s))
        if dt is not None:
            keep = p.imag >= -1e-12 * (1 + np.abs(p))
        p, s, key = p[keep], s[keep], key[keep]
    order = np.argsort(key, kind="stable")[: int(n)]
    p, s = p[order], s[order]
    fr = np.abs(s)
    with np.errstate(invalid="ignore", divide="ignore"):
        z = np.where(fr > 0, -s.real / np.where(fr > 0, fr, 1), np.nan)
    return AxisPoles(poles=p, s=s, frequency=fr, damping=z, stable=stable)


def least_damped_near(sys_or_poles, omega, dt=None, halfwidth=1.5):
    """Least-damped pole within ``halfwidth`` rad/s of ``omega`` (e.g. the Str2
    mode of a docked loop, Fig. 7.11: did the controller destabilise it?).

    Parameters
    ----------
    sys_or_poles, dt
        As in :func:`nearest_axis_poles` (all poles are considered).
    omega : float
        Frequency [rad/s] of the mode looked for.
    halfwidth : float
        Window half-width [rad/s].

    Returns
    -------
    (frequency, damping) : (float, float)
        Of the least-damped pole in the window, or of the pole nearest
        ``omega`` if the window is empty.
    """
    if not (np.isfinite(omega) and omega > 0 and np.isfinite(halfwidth) and halfwidth > 0):
        raise ValueError(f"omega and halfwidth must be positive (rad/s), got {omega!r}, {halfwidth!r}")
    n_all = (control.ss(sys_or_poles).nstates if isinstance(sys_or_poles, (control.StateSpace, control.TransferFunction))
             else np.size(sys_or_poles))
    ap = nearest_axis_poles(sys_or_poles, n=max(int(n_all), 1), dt=dt)
    near = np.flatnonzero(np.abs(ap.frequency - omega) < halfwidth)
    j = near[np.argmin(ap.damping[near])] if near.size else int(np.argmin(np.abs(ap.frequency - omega)))
    return float(ap.frequency[j]), float(ap.damping[j])


# ---------------------------------------------------------------------------
# time-domain docking simulation
# ---------------------------------------------------------------------------
def lft_docking_pair(P, K, p_port=None, k_port=None, cond_limit=DEFAULT_COND_LIMIT):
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
    A, B, C, D = _ss_mats(P)
    E = _ss_mats(K11)[0]
    nP, nK = A.shape[0], E.shape[0]
    Af = sla.block_diag(A, E).reshape(nP + nK, nP + nK)
    Bf = np.vstack([B[:, r_in], np.zeros((nK, r_in.size))])
    Cf = np.hstack([C[r_out], np.zeros((r_out.size, nK))])
    free = _make_ss(Af, Bf, Cf, D[np.ix_(r_out, r_in)], P.dt)
    return free, docked, np.eye(nP + nK)


def append_secondary(plant, secondary):
    """Free plant for :func:`docking_simulation`: ``plant`` and an undriven ``secondary``.

    States ``(x_plant, x_secondary)``; inputs: ``plant``'s; outputs:
    ``plant``'s then ``secondary``'s (e.g. Str2's accelerometers, zero while
    it rests before the docking).  ``secondary``'s inputs are dropped (it
    is not driven before docking); the result has the same channels as a
    docked truth model whose extra outputs are the secondary's sensors.

    Parameters
    ----------
    plant, secondary : control.StateSpace
        Continuous-time systems.

    Returns
    -------
    control.StateSpace
    """
    G = _cont_plant(plant, "plant")
    S = _cont_plant(secondary, "secondary")
    A, B, C, D = _ss_mats(G)
    As, _, Cs, _ = _ss_mats(S)
    n, ns = A.shape[0], As.shape[0]
    Af = sla.block_diag(A, As).reshape(n + ns, n + ns)
    Bf = np.vstack([B, np.zeros((ns, B.shape[1]))])
    Cf = sla.block_diag(C, Cs).reshape(C.shape[0] + Cs.shape[0], n + ns)
    Df = np.vstack([D, np.zeros((Cs.shape[0], D.shape[1]))])
    return _make_ss(Af, Bf, Cf, Df, 0, inputs=list(G.input_labels),
                    outputs=list(G.output_labels) + [f"sec_{s}" for s in S.output_labels])


def mdk_switch_map(L, M=None):
    """State map at a docking of M, D, K structures (state ``(q, q')`` both sides).

    The free structures have coordinates ``q_f`` (both structures stacked),
    the docked one ``r`` with ``q_f = L r`` (e.g. ``L`` of
    :func:`cfs_support.truth.bolted_assembly`, or ``[L1; L2]`` of
    :func:`cfs_support.assembly.join_mdk`).  At the switch
    ``r = Pm q_f`` and ``r' = Pm q_f'`` with

    * ``M`` given: ``Pm = (L^T M L)^-1 L^T M`` -- the perfectly inelastic
      (plastic) impact: generalised momentum ``L^T M q'`` is conserved
      (``L^T M L r' = L^T M q_f'``), kinetic energy is lost;
    * ``M`` None: ``Pm = pinv(L)`` (least squares; ``L^T`` for an
      orthonormal ``L``).

    If the free state already satisfies the constraint (``q_f = L r``,
    the structures touch with equal velocity), both maps give it exactly.

    Parameters
    ----------
    L : array_like (n_free, n_docked)
    M : array_like (n_free, n_free), optional
        Mass matrix of the free structures (block diagonal).

    Returns
    -------
    ndarray (2 n_docked, 2 n_free)
        ``blockdiag(Pm, Pm)``; embed it with :func:`assemble_state_map` when
        the plants have more states (actuator loops, filters) or another order.
    """
    L = as_finite_matrix(np.asarray(L, dtype=float), name="L")
    nf, nd = L.shape
    if nd > nf:
        raise ValueError(f"L must be tall (n_free x n_docked), got {nf} x {nd}")
    if np.linalg.matrix_rank(L) < nd:
        raise ValueError("L does not have full column rank: the docked coordinates are not independent")
    if M is None:
        Pm = np.linalg.pinv(L)
    else:
        M = as_finite_matrix(np.asarray(M, dtype=float), name="M", shape=(nf, nf))
        Mr = L.T @ M @ L
        try:
            np.linalg.cholesky(0.5 * (Mr + Mr.T))
        except np.linalg.LinAlgError:
            raise ValueError("L^T M L is not positive definite: M must be a mass matrix") from None
        Pm = np.linalg.solve(Mr, L.T @ M)
    return sla.block_diag(Pm, Pm)


def assemble_state_map(n_docked, n_free, pieces):
    """Build a ``(n_docked, n_free)`` switch map from blocks.

    Parameters
    ----------
    n_docked, n_free : int
        State dimensions of the docked and the free plant.
    pieces : sequence of (rows, cols, matrix)
        ``rows`` (docked state indices), ``cols`` (free state indices) and a
        ``len(rows) x len(cols)`` matrix (or the string ``"identity"``);
        e.g. for the CFS truth with Str2 appended:
        ``[(r_q_and_v, q_and_v_cols, mdk_switch_map(L, M)), (pm_rows, pm_cols, "identity")]``.
        Docked states covered by no piece start at zero.

    Returns
    -------
    ndarray (n_docked, n_free)
    """
    T = np.zeros((int(n_docked), int(n_free)))
    for k, piece in enumerate(pieces):
        try:
            rows, cols, X = piece
        except (TypeError, ValueError):
            raise ValueError(f"pieces[{k}] must be (rows, cols, matrix)") from None
        rows = np.atleast_1d(np.asarray(rows, dtype=int))
        cols = np.atleast_1d(np.asarray(cols, dtype=int))
        if rows.size and (rows.min() < 0 or rows.max() >= n_docked):
            raise ValueError(f"pieces[{k}]: rows out of range 0..{n_docked - 1}")
        if cols.size and (cols.min() < 0 or cols.max() >= n_free):
            raise ValueError(f"pieces[{k}]: cols out of range 0..{n_free - 1}")
        if isinstance(X, str):
            if X != "identity" or rows.size != cols.size:
                raise ValueError(f"pieces[{k}]: 'identity' needs len(rows) == len(cols)")
            X = np.eye(rows.size)
        X = as_finite_matrix(np.asarray(X, dtype=float), name=f"pieces[{k}] matrix",
                             shape=(rows.size, cols.size))
        T[np.ix_(rows, cols)] += X
    return T


@dataclass
class DockingSimulation:
    """Result of :func:`docking_simulation`.

    Attributes
    ----------
    t : ndarray (N+1,)
        Sample instants [s], ``t[k] = k/fs``.
    y : ndarray (N+1, p)
        All plant outputs (free plant for ``k < k_switch``, docked from
        ``k_switch`` on).
    u : ndarray (N+1, nu)
        Control inputs applied to the plant (held over each sample).
    x_free : ndarray (k_switch+1, n_free)
        Free-plant state for ``k = 0..k_switch`` (the last row is the state
        at the switch instant, before mapping).
    x_docked : ndarray (N-k_switch+1, n_docked)
        Docked-plant state for ``k = k_switch..N`` (first row =
        ``switch_map @ x_free[-1]``).
    x_controller : ndarray (N+1, nk)
    k_switch : int
    t_switch : float
        Actual switch instant ``k_switch/fs`` (``t0`` rounded to a sample).
    closed_loop_free, closed_loop_docked : control.StateSpace
        Discrete closed loops (state ``[x, x_K, u_delay]``, inputs
        ``[d, noise]``, outputs ``[y, u]``).
    stable_free, stable_docked : bool
        Spectral radius of each closed loop < 1.
    """

    t: np.ndarray
    y: np.ndarray
    u: np.ndarray
    x_free: np.ndarray
    x_docked: np.ndarray
    x_controller: np.ndarray
    k_switch: int
    t_switch: float
    closed_loop_free: control.StateSpace
    closed_loop_docked: control.StateSpace
    stable_free: bool
    stable_docked: bool

    def rms(self, t_start=None, t_stop=None, channels=None):
        """RMS of the recorded outputs over ``t_start <= t <= t_stop`` (per channel).

        E.g. ``sim.rms(None, sim.t_switch)`` against ``sim.rms(sim.t_switch)``
        for the response before and after the docking.
        """
        a = -np.inf if t_start is None else float(t_start)
        b = np.inf if t_stop is None else float(t_stop)
        sel = (self.t >= a - 1e-12) & (self.t <= b + 1e-12)
        if not np.any(sel):
            raise ValueError(f"no sample in [{t_start}, {t_stop}] (t = {self.t[0]}..{self.t[-1]} s)")
        Y = self.y[sel] if channels is None else self.y[sel][:, _idx_list(channels, self.y.shape[1], "channels")]
        return np.sqrt(np.mean(Y ** 2, axis=0))


def _idx_list(idx, n, what, default_all=True):
    if idx is None:
        return list(range(n)) if default_all else []
    out = [int(i) for i in np.atleast_1d(idx)]
    if any(i < 0 or i >= n for i in out):
        raise ValueError(f"{what}: channel indices must be in 0..{n - 1}, got {out}")
    return out


def _cl_matrices(Gd, Kd, cu, my, du, s, delay):
    """Closed-loop discrete matrices; inputs [d, noise], outputs [y_all, u]."""
    Ap, Bp, Cp, Dp = (np.asarray(M, float) for M in (Gd.A, Gd.B, Gd.C, Gd.D))
    Ak, Bk, Ck, Dk = (np.asarray(M, float) for M in (Kd.A, Kd.B, Kd.C, Kd.D))
    n, nk, nu, ny, nd, p = Ap.shape[0], Ak.shape[0], len(cu), len(my), len(du), Cp.shape[0]
    Bu, Bw = Bp[:, cu], Bp[:, du]
    Du, Dw = Dp[:, cu], Dp[:, du]               # all outputs
    Cy, Dyu, Dyw = Cp[my], Dp[np.ix_(my, cu)], Dp[np.ix_(my, du)]
    En = np.eye(ny)                              # measurement noise on y_meas
    if delay:
        A = np.block([[Ap, np.zeros((n, nk)), Bu],
                      [Bk @ Cy, Ak, Bk @ Dyu],
                      [s * Dk @ Cy, s * Ck, s * Dk @ Dyu]])
        B = np.block([[Bw, np.zeros((n, ny))],
                      [Bk @ Dyw, Bk @ En],
                      [s * Dk @ Dyw, s * Dk @ En]])
        C = np.block([[Cp, np.zeros((p, nk)), Du],
                      [np.zeros((nu, n + nk)), np.eye(nu)]])
        D = np.block([[Dw, np.zeros((p, ny))], [np.zeros((nu, nd + ny))]])
        return A, B, C, D
    Lm = np.eye(nu) - s * Dk @ Dyu
    if relative_condition(Lm, 1.0 + _n2(s * Dk @ Dyu)) > 1e12:
        raise ValueError("I - Dk*Dyu is singular: the loop without computation delay is ill-posed")
    Li = np.linalg.inv(Lm)
    Ux, Uk = Li @ (s * Dk @ Cy), Li @ (s * Ck)
    Uw, Un = Li @ (s * Dk @ Dyw), Li @ (s * Dk @ En)
    Yx, Yk, Yw, Yn = Cy + Dyu @ Ux, Dyu @ Uk, Dyw + Dyu @ Uw, En + Dyu @ Un
    A = np.block([[Ap + Bu @ Ux, Bu @ Uk], [Bk @ Yx, Ak + Bk @ Yk]])
    B = np.block([[Bw + Bu @ Uw, Bu @ Un], [Bk @ Yw, Bk @ Yn]])
    C = np.block([[Cp + Du @ Ux, Du @ Uk], [Ux, Uk]])
    D = np.block([[Dw + Du @ Uw, Du @ Un], [Uw, Un]])
    return A, B, C, D


def _cont_plant(G, name):
    if isinstance(G, control.TransferFunction):
        G = control.ss(G)
    if not isinstance(G, control.StateSpace):
        raise TypeError(f"{name} must be a continuous control.StateSpace, got {type(G).__name__}")
    if G.isdtime(strict=True):
        raise ValueError(f"{name} must be continuous-time (it is discretised exactly by ZOH here)")
    for M, nm in ((G.A, "A"), (G.B, "B"), (G.C, "C"), (G.D, "D")):
        if not np.all(np.isfinite(np.asarray(M, float))):
            raise ValueError(f"{name}.{nm} contains NaN or inf")
    return G


def _signal(sig, t, ncols, name):
    """Sampled signal (N+1, ncols) from None, an array or a callable of t."""
    N1 = t.size
    if sig is None:
        return np.zeros((N1, ncols))
    if callable(sig):
        vals = np.asarray(sig(t), dtype=float)
    else:
        vals = np.asarray(sig, dtype=float)
    if vals.ndim == 1 and ncols == 1:
        vals = vals[:, None]
    if vals.shape != (N1, ncols):
        raise ValueError(
            f"{name} must have shape (len(t), {ncols}) = ({N1}, {ncols}) (one row per "
            f"sample), got {vals.shape}"
        )
    if not np.all(np.isfinite(vals)):
        raise ValueError(f"{name} contains NaN or inf")
    return vals


def docking_simulation(plant_free, plant_docked, Kd, fs=200.0, *, t0, t_end,
                       disturbance=None, disturbance_inputs=None, control_inputs=None,
                       measured_outputs=None, switch_map=None, x0=None,
                       measurement_noise=None, computation_delay=True, sign=1,
                       alias_check="error"):
    """200 Hz closed-loop simulation while the secondary structure docks (7.3).

    The controller runs throughout; the plant is ``plant_free`` up to the
    sample instant ``k_switch = round(t0 fs)`` and ``plant_docked`` from it
    on, its state initialised as ``x_docked[k_switch] = switch_map @
    x_free[k_switch]``.  Both plants are discretised exactly by a zero-order
    hold at ``fs`` (inputs held between samples, as by the D/A converter);
    with ``computation_delay`` the controller output computed from
    ``y[k]`` is applied from sample ``k+1`` on (like
    :func:`cfs_support.implementation.closed_loop_discrete`)::

        y[k]   = C x[k] + D_u u[k] + D_d d[k]
        v[k]   = Kd(y[meas] + noise)[k]
        u[k+1] = sign * v[k]

    Implemented as a plain numpy loop over the samples on the closed-loop
    matrices of each phase (thousands of steps take milliseconds).

    Parameters
    ----------
    plant_free, plant_docked : control.StateSpace
        Continuous plants with the *same* inputs and outputs (same physical
        channels, same order) -- e.g. from :func:`lft_docking_pair`, or the
        CFS truth with the free Str2 appended (``control.append``) and the
        bolted truth, with a :func:`mdk_switch_map`-based state map.
    Kd : control.StateSpace
        Discrete controller, ``dt = 1/fs``, ``len(control_inputs)`` outputs
        and ``len(measured_outputs)`` inputs.
    fs : float
        Sampling rate [Hz] (default 200, the CFS computer, 6.5.1).
    t0 : float
        Docking instant [s] (rounded to the nearest sample; 0 <= t0 <= t_end).
    t_end : float
        End of the simulation [s].
    disturbance : array_like (N+1, nd) or callable, optional
        Disturbance at ``disturbance_inputs`` per sample ``t[k] = k/fs``
        (held over the sample), or ``f(t) -> (N+1, nd)``.  Default zero.
    disturbance_inputs : sequence of int, optional
        Plant inputs where the disturbance acts (default: none unless a
        disturbance is given, then the control inputs).
    control_inputs, measured_outputs : sequence of int, optional
        Channels used by the controller (default all inputs / outputs).
    switch_map : array_like (n_docked, n_free), optional
        State map at the switch; default the identity (only if both plants
        have the same number of states).
    x0 : array_like (n_free,), optional
        Initial free-plant state (default zero).  Controller and delay start
        at zero.
    measurement_noise : array_like (N+1, n_meas) or callable, optional
        Added to the measured outputs (not to the recorded ``y``).
    computation_delay : bool
        One-sample delay on the controller output (default True).
    sign : {1, -1}
        ``u = sign * Kd y``.
    alias_check : {"error", "warn", "off"}
        What to do if ``fs`` is below twice the highest modelled mode of a
        plant.  The exact ZOH discretisation stays exact at the samples, but
        the sampled loop cannot tell such a mode from an aliased one.
        Truth models with very stiff modes far above the band (e.g. the CFS
        with Str2 bolted on has a ~390 Hz Str2 mode) need ``"warn"`` or
        ``"off"``, a conscious choice.

    Returns
    -------
    DockingSimulation

    Raises
    ------
    ValueError
        Controller dimensions that do not match the channels, a controller
        sample time other than ``1/fs``, a sampling rate below twice the
        highest modelled mode of either plant, plants with different
        channels, a switch map of the wrong shape, ``t0`` outside
        ``[0, t_end]``, signals of the wrong shape or with NaN.
    """
    Gf = _cont_plant(plant_free, "plant_free")
    Gk = _cont_plant(plant_docked, "plant_docked")
    if not isinstance(Kd, control.StateSpace):
        if isinstance(Kd, control.TransferFunction):
            Kd = control.ss(Kd)
        else:
            raise TypeError(f"Kd must be a discrete control.StateSpace, got {type(Kd).__name__}")
    if not Kd.isdtime(strict=True) or Kd.dt is True:
        raise ValueError("Kd must be a discrete-time controller with a numeric dt (see "
                         "implementation.discretize)")
    if not (np.isfinite(fs) and fs > 0):
        raise ValueError(f"fs must be a positive sampling rate in Hz, got {fs!r}")
    dt = 1.0 / float(fs)
    if not np.isclose(float(Kd.dt), dt, rtol=1e-9, atol=0):
        raise ValueError(f"controller sample time Kd.dt={Kd.dt!r} s does not match fs={fs!r} Hz "
                         f"(1/fs = {dt!r} s)")
    if sign not in (1, -1):
        raise ValueError(f"sign must be +1 or -1, got {sign!r}")
    if alias_check not in ("error", "warn", "off"):
        raise ValueError(f"alias_check must be 'error', 'warn' or 'off', got {alias_check!r}")
    for G, nm in ((Gf, "plant_free"), (Gk, "plant_docked")):
        fmax = highest_mode_hz(G)
        if alias_check != "off" and fs < 2.0 * fmax:
            msg = (f"sampling rate {fs:.4g} Hz is below twice the highest modelled mode of {nm} "
                   f"({fmax:.4g} Hz): the discrete loop would alias it")
            if alias_check == "error":
                raise ValueError(msg + " (alias_check='warn' or 'off' to simulate anyway)")
            warnings.warn(msg, RuntimeWarning, stacklevel=2)
    if (Gf.ninputs, Gf.noutputs) != (Gk.ninputs, Gk.noutputs):
        raise ValueError(
            f"plant_free has {Gf.ninputs} inputs / {Gf.noutputs} outputs but plant_docked has "
            f"{Gk.ninputs} / {Gk.noutputs}: both must have the same channels"
        )
    m, p = Gf.ninputs, Gf.noutputs
    cu = _idx_list(control_inputs, m, "control_inputs")
    my = _idx_list(measured_outputs, p, "measured_outputs")
    if not cu or not my:
        raise ValueError("control_inputs and measured_outputs must not be empty")
    if disturbance_inputs is None:
        du = list(cu) if disturbance is not None else []
    else:
        du = _idx_list(disturbance_inputs, m, "disturbance_inputs")
    if Kd.ninputs != len(my) or Kd.noutputs != len(cu):
        raise ValueError(
            f"controller is {Kd.noutputs}x{Kd.ninputs} (outputs x inputs) but the loop needs "
            f"{len(cu)}x{len(my)} ({len(cu)} control inputs, {len(my)} measured outputs)"
        )
    if not (np.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end must be a positive time [s], got {t_end!r}")
    if not (np.isfinite(t0) and 0 <= t0 <= t_end):
        raise ValueError(f"t0={t0!r} must lie in [0, t_end={t_end!r}]")
    N = int(round(t_end * fs))
    k0 = int(round(t0 * fs))
    k0 = min(max(k0, 0), N)
    t = np.arange(N + 1) * dt
    nfr, ndk = Gf.nstates, Gk.nstates
    if switch_map is None:
        if nfr != ndk:
            raise ValueError(
                f"plant_free has {nfr} states and plant_docked {ndk}: give switch_map "
                f"({ndk} x {nfr}), e.g. from mdk_switch_map / assemble_state_map"
            )
        T = np.eye(ndk)
    else:
        T = as_finite_matrix(np.asarray(switch_map, dtype=float), name="switch_map",
                             shape=(ndk, nfr))
    xf0 = np.zeros(nfr) if x0 is None else np.asarray(x0, dtype=float).reshape(-1)
    if xf0.shape != (nfr,) or not np.all(np.isfinite(xf0)):
        raise ValueError(f"x0 must be a finite vector of length {nfr} (free-plant states)")
    d = _signal(disturbance, t, len(du), "disturbance")
    nz = _signal(measurement_noise, t, len(my), "measurement_noise")
    wv = np.hstack([d, nz])

    mats = []
    for G in (Gf, Gk):
        Gd = control.sample_system(control.StateSpace(G.A, G.B, G.C, G.D), dt, method="zoh")
        mats.append(_cl_matrices(Gd, Kd, cu, my, du, float(sign), computation_delay))
    nk, nu = Kd.nstates, len(cu)
    nextra = nk + (nu if computation_delay else 0)
    cls = [control.StateSpace(A, B, C, D, dt) for A, B, C, D in mats]
    stab = [(np.max(np.abs(np.linalg.eigvals(A))) < 1.0) if A.size else True
            for A, _, _, _ in mats]

    def run(A, B, C, D, xi0, ks):
        X = np.empty((ks.size, xi0.size))
        X[0] = xi0
        BW = wv[ks] @ B.T
        for j in range(ks.size - 1):
            X[j + 1] = A @ X[j] + BW[j]
        Y = X @ C.T + wv[ks] @ D.T
        return X, Y

    xi0 = np.concatenate([xf0, np.zeros(nextra)])
    X1, Y1 = run(*mats[0], xi0, np.arange(0, k0 + 1))
    xi_sw = np.concatenate([T @ X1[-1, :nfr], X1[-1, nfr:]])
    X2, Y2 = run(*mats[1], xi_sw, np.arange(k0, N + 1))
    Y = np.vstack([Y1[:-1], Y2])
    xc = np.vstack([X1[:-1, nfr:nfr + nk], X2[:, ndk:ndk + nk]])
    return DockingSimulation(
        t=t, y=Y[:, :p], u=Y[:, p:], x_free=X1[:, :nfr], x_docked=X2[:, :ndk],
        x_controller=xc, k_switch=k0, t_switch=k0 * dt,
        closed_loop_free=cls[0], closed_loop_docked=cls[1],
        stable_free=bool(stab[0]), stable_docked=bool(stab[1]))
