"""Structure connection from identified models: prediction, assessment, improvement (thesis 4.4, 5.2-5.7).

One reader's question: *given identified models of two structures and their
modal weights, what does the joined structure do, and how good is the
prediction?*  The procedure of 5.3 and 5.5, with only measured data and
*known geometry* as inputs (this module never imports the truth
simulators):

1. full identification of each substructure
   (:mod:`cfs_support.identification`, :mod:`cfs_support.sampled_modal`)
   and the partial identification of the modal weights
   (:mod:`cfs_support.modal_weights`) come first;
2. the attachment model ``b_attach = alpha c_attach``
   (:func:`attachment_model`, :func:`directional_attachment_model`,
   :func:`port_model`, :func:`append_models`) and the LFT connection of
   Fig. 4.13 (:func:`predict_connection`, :func:`predict_directional_connection`,
   checked wrappers of :func:`cfs_support.assembly.connect`);
3. assessment: predicted FRFs and modes (:func:`prediction_frf`,
   :func:`predicted_mode_errors`, :func:`modified_frequencies`,
   :func:`frequencies_in_band`), the RMS log-magnitude error against
   "experimental" combined FRFs (:func:`log_magnitude_rms_error`), mode
   matching (:func:`match_modes`), the origin of each predicted mode from
   the eigenvectors (:func:`mode_origins`, :func:`prediction_mode_origins`,
   :func:`modal_state_weights`, Table 5.6);
4. the a posteriori improvement of 5.6.3 (:func:`a_posteriori_improvement`,
   :func:`metric_along`, :func:`improvement_start`, :func:`improvement_variant`).
"""
from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import control
import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import least_squares, linear_sum_assignment
from tqdm import tqdm

from . import assembly as asm
from .experiment import exact_frf
from .modal import ModalModel
from .modal_weights import AttachmentWeights, check_inertance_base, residual_port_weights, static_port_inertance
from .validation import as_finite_matrix, as_frd_array, as_frequency_band, as_frequency_grid

__all__ = [
    "attachment_model",
    "port_model",
    "append_models",
    "directional_attachment_model",
    "ConnectionPrediction",
    "predict_connection",
    "predict_directional_connection",
    "prediction_frf",
    "modified_frequencies",
    "frequencies_in_band",
    "predicted_mode_errors",
    "modal_state_weights",
    "mode_origins",
    "prediction_mode_origins",
    "log_magnitude_rms_error",
    "match_modes",
    "ImprovementResult",
    "a_posteriori_improvement",
    "metric_along",
    "improvement_start",
    "improvement_variant",
]


# ----------------------------------------------------------------------------
# attachment models and the connection (Fig. 4.13)
# ----------------------------------------------------------------------------
def attachment_model(base: ModalModel, weights: AttachmentWeights, sensor_map: ArrayLike, *,
                     inputs: Sequence[int] | None = None, outputs: Sequence[int] | None = None,
                     keep_residual: bool = True, n_ground: int = 0) -> tuple[control.StateSpace, asm.Port]:
    """State-space model of a structure with synthesised attachment forces (5.3.3).

    Outputs: the selected measured outputs, then the port accelerations
    ``c_attach = S c`` (one row per direction of ``sensor_map``); inputs:
    the selected measured inputs, then the port forces with
    ``b_attach = alpha c_attach`` (the modal assumption of 5.3.3: no
    physical actuator at the port is needed).  The residual: the measured
    channels keep theirs (``keep_residual``); the port rows get ``S R``, and
    with ``weights.alpha_res`` (single-input base) the port columns get the
    rank-one ``alpha_res c^r c_x^r`` terms of 5.7.

    ``n_ground`` extra port channels with zero dynamics are appended: a
    direction in which this structure is rigid and does not move (e.g. the
    tilt of a platform that the model has no sensor for, assumed fixed);
    connecting to them constrains the other structure's motion to zero.

    Returns
    -------
    sys : control.StateSpace
    port : assembly.Port
        The port channels (attachment directions, then the ground channels).
    """
    check_inertance_base(base)
    if not isinstance(weights, AttachmentWeights):
        raise TypeError("weights must be an AttachmentWeights (identify_attachment_weights)")
    alpha = np.asarray(weights.alpha, float)
    if alpha.shape != (base.n_modes,):
        raise ValueError(f"weights hold {alpha.size} modal weights but the model has {base.n_modes} modes")
    S = as_finite_matrix(np.atleast_2d(sensor_map), name="sensor_map", shape=(None, base.ny))
    nd = S.shape[0]
    ins = list(range(base.nu)) if inputs is None else [int(i) for i in inputs]
    outs = list(range(base.ny)) if outputs is None else [int(i) for i in outputs]
    if any(i < 0 or i >= base.nu for i in ins) or any(o < 0 or o >= base.ny for o in outs):
        raise ValueError(f"inputs/outputs out of range for a {base.ny}x{base.nu} model")
    cx = S @ base.c
    c = np.vstack([base.c[outs], cx])
    b = np.hstack([base.b[:, ins], alpha[:, None] * cx.T])
    R = np.zeros((len(outs) + nd, len(ins) + nd))
    if keep_residual:
        R[:len(outs), :len(ins)] = base.residual[np.ix_(outs, ins)]
        R[len(outs):, :len(ins)] = (S @ base.residual)[:, ins]
    if weights.alpha_res != 0:
        r, rx = residual_port_weights(base, S)
        R[:len(outs), len(ins):] = weights.alpha_res * np.outer(r[outs], rx)
        R[len(outs):, len(ins):] = weights.alpha_res * np.outer(rx, rx)
    act = [k for k, j in enumerate(base.actuator_inputs) if j in ins]
    mm = ModalModel(f=base.f, zeta=base.zeta, c=c, b=b, residual=R, form="inertance",
                    actuator_inputs=tuple(ins.index(base.actuator_inputs[k]) for k in act),
                    actuator_gain=np.array([base.actuator_gain[k] for k in act]) if act else None,
                    actuator_poles=np.array([base.actuator_poles[k] for k in act]) if act else None)
    sys = mm.to_statespace()
    p_in = list(range(len(ins), len(ins) + nd))
    p_out = list(range(len(outs), len(outs) + nd))
    if n_ground:
        n_ground = int(n_ground)
        A, B, C, D = sys.A, sys.B, sys.C, sys.D
        B = np.hstack([B, np.zeros((A.shape[0], n_ground))])
        C = np.vstack([C, np.zeros((n_ground, A.shape[0]))])
        D = np.block([[D, np.zeros((D.shape[0], n_ground))], [np.zeros((n_ground, D.shape[1] + n_ground))]])
        sys = control.ss(A, B, C, D)
        p_in += list(range(len(ins) + nd, len(ins) + nd + n_ground))
        p_out += list(range(len(outs) + nd, len(outs) + nd + n_ground))
    return sys, asm.Port(inputs=tuple(p_in), outputs=tuple(p_out))


def port_model(base: ModalModel, port_inputs: Sequence[int], port_outputs: Sequence[int]
               ) -> tuple[control.StateSpace, asm.Port]:
    """A structure whose port is measured directly (colocated calibrated force and sensor, 5.2).

    5.2: such a port is "immediately compatible": no modal weights are needed.

    Parameters
    ----------
    base : ModalModel
        Inertance model.
    port_inputs, port_outputs : sequence of int
        The port's force inputs and sensors, one of each per direction.

    Returns
    -------
    sys : control.StateSpace
    port : assembly.Port

    Raises
    ------
    ValueError
        The port is not square or empty.
    """
    check_inertance_base(base)
    pi, po = [int(i) for i in port_inputs], [int(o) for o in port_outputs]
    if len(pi) != len(po) or not pi:
        raise ValueError(f"port has {len(pi)} force inputs but {len(po)} sensors: each direction needs one "
                         "of each")
    return base.to_statespace(), asm.Port(inputs=tuple(pi), outputs=tuple(po))


@dataclass
class ConnectionPrediction:
    """Outcome of :func:`predict_connection`.

    Attributes
    ----------
    full : control.StateSpace
        Fig. 4.13 realisation, states ``(x_P, x_K)``, channels in
        ``channel_order="original"`` (all of P's, then all of K's).
    joined : control.StateSpace
        ``full`` with the dropped modes removed (``n_drop`` pairs).
    n_states_P : int
    unstable_poles : ndarray
        Poles of ``full`` with positive real part (5.7: non-physical).
    flagged : bool
        True if an input weight fit did not converge (``allow_unconverged``)
        or the prediction is unstable.
    messages : list of str
    """

    full: control.StateSpace
    joined: control.StateSpace
    n_states_P: int
    unstable_poles: np.ndarray
    flagged: bool
    messages: list


def predict_connection(P: control.StateSpace, K: control.StateSpace, p_port: asm.Port, k_port: asm.Port, *,
                       weights: Sequence[AttachmentWeights] = (), n_drop: int | None = None,
                       drop_method: str = "nearest_zero", allow_unconverged: bool = False,
                       stability_tol: float = 1e-8) -> ConnectionPrediction:
    """LFT connection of two identified structures (Fig. 4.13), with checks.

    Parameters
    ----------
    P, K : control.StateSpace
        Attachment models (:func:`attachment_model`, :func:`port_model`).
    p_port, k_port : assembly.Port
        Ports of the same dimension, directions in corresponding order.
    weights : sequence of AttachmentWeights
        The partial identifications the models rest on; an unconverged one
        raises ``ValueError`` (or flags the result with ``allow_unconverged``).
    n_drop : int, optional
        Pairs removed from the joined model
        (:func:`cfs_support.assembly.remove_dropped_modes`); default: the
        number of port directions.  0 keeps ``full``.
    drop_method : str
        ``"nearest_zero"`` (default; models with residuals) or ``"minreal"``.

    Returns
    -------
    ConnectionPrediction
    """
    for nm, S in (("P", P), ("K", K)):
        if not isinstance(S, control.StateSpace):
            raise TypeError(f"{nm} must be a control.StateSpace, got {type(S).__name__}")
    pp, kp = asm.Port(*p_port), asm.Port(*k_port)
    if len(pp.inputs) != len(kp.inputs) or len(pp.outputs) != len(kp.outputs):
        raise ValueError(f"attachment ports do not match: P's port has {len(pp.inputs)} directions, "
                         f"K's port has {len(kp.inputs)}; the same motions must be constrained on both")
    msgs, flagged = [], False
    for wt in weights:
        if not isinstance(wt, AttachmentWeights):
            raise TypeError("weights must be AttachmentWeights")
        if not wt.converged:
            txt = f"the modal-weight fit at {wt.location!r} did not converge ({wt.message})"
            if not allow_unconverged:
                raise ValueError(txt + ": no prediction from unconverged modal weights "
                                       "(allow_unconverged=True gives a flagged result)")
            msgs.append(txt)
            flagged = True
        if wt.alpha_res < 0:
            msgs.append(f"negative alpha_res at {wt.location!r} (5.7)")
        if not wt.alpha_res_identifiable:
            msgs.append(f"alpha_res at {wt.location!r} not identifiable from its modification test: the "
                        "quasi-static inertance at the port is unknown")
            flagged = True
    full = asm.connect(P, K, pp, kp, channel_order="original")
    lam = np.linalg.eigvals(full.A)
    scale = max(1.0, float(np.max(np.abs(lam)))) if lam.size else 1.0
    unstable = np.sort_complex(lam[lam.real > stability_tol * scale])
    nd = len(pp.inputs) if n_drop is None else int(n_drop)
    joined = asm.remove_dropped_modes(full, nd, method=drop_method) if nd > 0 else full
    lam_j = np.linalg.eigvals(joined.A)
    unstable_j = lam_j[lam_j.real > stability_tol * scale]
    if unstable_j.size:
        txt = (f"the predicted joined system has {unstable_j.size} unstable poles "
               f"(max real part {np.max(unstable_j.real):.4g}): non-physical for passive structures (5.7)")
        warnings.warn(txt, RuntimeWarning, stacklevel=2)
        msgs.append(txt)
        flagged = True
    return ConnectionPrediction(full=full, joined=joined, n_states_P=P.nstates, unstable_poles=unstable,
                                flagged=flagged, messages=msgs)


# ----------------------------------------------------------------------------
# assessment
# ----------------------------------------------------------------------------
def modal_state_weights(alpha: ArrayLike, n_extra: int = 0) -> np.ndarray:
    """Energy weights of the states of ``ModalModel.to_statespace`` (Table 5.6).

    The states of mode ``m`` are ``(f_m q_m, q_m')``; with ``alpha`` the
    inverse modal mass, the mode's energy is ``(f^2 q^2 + q'^2) / (2
    alpha)``, so each state gets weight ``1/alpha_m`` (``alpha = inf``:
    weight 0, e.g. for a mode whose weight was not identified); ``n_extra``
    actuator states get weight 0.

    Parameters
    ----------
    alpha : (M,) array_like
        Positive modal weights (``inf`` allowed).
    n_extra : int
        Non-modal states after the modal ones.

    Returns
    -------
    (2 M + n_extra,) array
    """
    a = np.atleast_1d(np.asarray(alpha, float))
    if a.ndim != 1 or np.any(np.isnan(a)) or np.any(a <= 0):
        raise ValueError("alpha must be positive modal weights (energy weights 1/alpha; inf gives weight 0)")
    return np.concatenate([np.repeat(1.0 / a, 2), np.zeros(int(n_extra))])


def mode_origins(sys: control.StateSpace, n_first: int, state_weights: ArrayLike,
                 band: tuple[float, float] | None = None, labels: tuple[str, str] = ("LSS", "Second")) -> list[dict]:
    """Which substructure each mode of a connected model comes from (Table 5.6).

    For each complex eigenvector ``v`` of ``sys.A`` (states ``(x_P, x_K)``
    of :func:`predict_connection`'s ``full``) the energy fraction in the
    first structure is ``sum_{s < n_first} w_s |v_s|^2 / sum_s w_s |v_s|^2``.

    Parameters
    ----------
    sys : control.StateSpace
    n_first : int
        States of the first structure (they come first).
    state_weights : (n_states,) array_like
        Energy weight per state (:func:`modal_state_weights`).
    band : (lo, hi), optional
        Only modes with ``lo <= |lambda| <= hi``.
    labels : (str, str)

    Returns
    -------
    list of dict
        ``omega``, ``zeta``, ``fraction_first`` and ``origin`` (label of
        the larger share), sorted by frequency.
    """
    if not isinstance(sys, control.StateSpace):
        raise TypeError("sys must be a control.StateSpace")
    w = np.asarray(state_weights, float)
    if w.shape != (sys.nstates,):
        raise ValueError(f"state_weights must have {sys.nstates} entries (one per state), got {w.shape}")
    lam, V = np.linalg.eig(sys.A)
    out = []
    for k in np.flatnonzero(lam.imag > 0):
        om = abs(lam[k])
        if band is not None and not (band[0] <= om <= band[1]):
            continue
        e = w * np.abs(V[:, k]) ** 2
        tot = e.sum()
        fr = float(e[:n_first].sum() / tot) if tot > 0 else np.nan
        out.append({"omega": float(om), "zeta": float(-lam[k].real / om), "fraction_first": fr,
                    "origin": labels[0] if fr >= 0.5 else labels[1]})
    return sorted(out, key=lambda d: d["omega"])


def log_magnitude_rms_error(omega: ArrayLike, H_pred: ArrayLike, H_exp: ArrayLike,
                            band: tuple[float, float] = (3.0, 40.0)) -> float:
    """RMS of ``log10|H_pred| - log10|H_exp|`` over all channels and the band.

    The prediction-quality metric of this project's 5.6 analysis: one
    number per prediction, in decades (0.1 = a typical 26 % magnitude
    error).

    Parameters
    ----------
    omega : (nf,) array
    H_pred, H_exp : (nf, ny, nu) complex arrays
    band : (lo, hi) rad/s

    Returns
    -------
    float
    """
    w = as_frequency_grid(omega)
    Hp = as_frd_array(H_pred, nf=w.size, name="H_pred")
    He = as_frd_array(H_exp, nf=w.size, name="H_exp")
    if Hp.shape != He.shape:
        raise ValueError(f"H_pred has shape {Hp.shape} but H_exp has {He.shape}: the channels must match")
    lo, hi = band
    sel = (w >= lo) & (w <= hi)
    if not np.any(sel):
        raise ValueError(f"no frequency of omega ({w[0]:.3g}-{w[-1]:.3g} rad/s) in band {band}")
    a, b = np.abs(Hp[sel]), np.abs(He[sel])
    if np.any(a == 0) or np.any(b == 0):
        raise ValueError("zero magnitude in H_pred or H_exp: the log-magnitude error is undefined")
    d = np.log10(a) - np.log10(b)
    return float(np.sqrt(np.mean(d ** 2)))


def match_modes(predicted: ArrayLike, reference: ArrayLike) -> tuple[list[tuple[int, int]], np.ndarray]:
    """Pair predicted with reference frequencies (min total |log ratio|, Table 5.6).

    Parameters
    ----------
    predicted, reference : array_like
        Positive frequencies.

    Returns
    -------
    pairs : list of (i_pred, i_ref)
    rel_err : ndarray
        ``f_pred / f_ref - 1`` per pair, in reference order.
    """
    p = np.atleast_1d(np.asarray(predicted, float))
    r = np.atleast_1d(np.asarray(reference, float))
    if p.size == 0 or r.size == 0 or np.any(p <= 0) or np.any(r <= 0):
        raise ValueError("predicted and reference must be non-empty positive frequencies")
    C = np.abs(np.log(p[:, None] / r[None, :]))
    ip, ir = linear_sum_assignment(C)
    o = np.argsort(ir)
    pairs = [(int(ip[k]), int(ir[k])) for k in o]
    return pairs, np.array([p[i] / r[j] - 1 for i, j in pairs])


@dataclass
class ImprovementResult:
    """Outcome of :func:`a_posteriori_improvement`.

    ``frozen``: indices of the parameters left at ``x0`` because the combined
    data do not determine them (``freeze_below``).
    """

    x: np.ndarray
    x0: np.ndarray
    cost0: float
    cost: float
    success: bool
    message: str
    nfev: int
    frozen: tuple = ()


def a_posteriori_improvement(predict: Callable[[np.ndarray], ArrayLike], x0: ArrayLike, omega: ArrayLike,
                             H_exp: ArrayLike, *, bounds: tuple = (-np.inf, np.inf),
                             band: tuple[float, float] = (3.0, 40.0), max_nfev: int = 60,
                             freeze_below: float | None = None, progress: bool = True) -> ImprovementResult:
    """Adjust a few model parameters against the combined data (5.6.3).

    Minimises the log-magnitude error of :func:`log_magnitude_rms_error`
    (as a least-squares residual vector) over ``x`` with
    :func:`scipy.optimize.least_squares` (numerical Jacobian).
    Interruptible: a KeyboardInterrupt returns the best point so far.

    Parameters
    ----------
    predict : callable
        ``predict(x) -> (nf, ny, nu)`` predicted combined FRF on ``omega``.
    x0 : (p,) array
        Starting parameters (the identified model).
    omega, H_exp
        The "experimental" combined FRF.
    bounds : pair
        Passed to ``least_squares``.
    freeze_below : float, optional
        Screening (decades): a parameter whose move to either bound changes
        the metric by less than this, the others at ``x0``, is not
        determined by the combined data and is left at its identified value
        (a least-squares search would otherwise move it wherever round-off
        in the numerical Jacobian sends it).  Needs finite bounds for the
        screened parameters; costs two evaluations per parameter.

    Returns
    -------
    ImprovementResult
    """
    w = as_frequency_grid(omega)
    He = as_frd_array(H_exp, nf=w.size, name="H_exp")
    sel = (w >= band[0]) & (w <= band[1])
    if not np.any(sel):
        raise ValueError(f"no frequency in band {band}")
    x0 = np.atleast_1d(np.asarray(x0, float))
    if not np.all(np.isfinite(x0)):
        raise ValueError("x0 must be finite")
    lo, hi = (np.broadcast_to(np.asarray(b, float), x0.shape).copy() for b in bounds)
    if np.any(lo > x0) or np.any(hi < x0):
        raise ValueError("x0 must lie within the bounds")
    le = np.log10(np.abs(He[sel]))
    best = {"x": x0.copy(), "c": np.inf}
    bar = tqdm(total=max_nfev, desc="a posteriori improvement", disable=not progress, leave=False)

    def resid_full(x):
        Hp = as_frd_array(predict(x), nf=w.size, name="predict(x)")
        if Hp.shape != He.shape:
            raise ValueError(f"predict(x) returned shape {Hp.shape}, the data have {He.shape}")
        d = (np.log10(np.maximum(np.abs(Hp[sel]), 1e-300)) - le).ravel()
        c = float(np.sqrt(np.mean(d ** 2)))
        if c < best["c"]:
            best.update(x=np.array(x, float), c=c)
        bar.update(1)
        return d / np.sqrt(d.size)

    c0 = float(np.sqrt(np.sum(resid_full(x0) ** 2)))
    free = np.ones(x0.size, bool)
    if freeze_below is not None:
        if not (np.isfinite(freeze_below) and freeze_below >= 0):
            raise ValueError(f"freeze_below must be a non-negative number of decades, got {freeze_below!r}")
        for k in range(x0.size):
            if not (np.isfinite(lo[k]) and np.isfinite(hi[k])):
                raise ValueError(f"freeze_below needs finite bounds; parameter {k} has ({lo[k]}, {hi[k]})")
            change = 0.0
            for v in (lo[k], hi[k]):
                xv = x0.copy()
                xv[k] = v
                change = max(change, abs(float(np.sqrt(np.sum(resid_full(xv) ** 2))) - c0))
            free[k] = change >= freeze_below
    frozen = tuple(int(k) for k in np.flatnonzero(~free))

    def resid(xf):
        x = x0.copy()
        x[free] = xf
        return resid_full(x)

    ok, msg, nfev = True, "every parameter frozen: nothing to adjust", 0
    try:
        if np.any(free):
            sol = least_squares(resid, x0[free], bounds=(lo[free], hi[free]), max_nfev=max_nfev, x_scale="jac")
            ok, msg, nfev = bool(sol.status > 0), sol.message, int(sol.nfev)
    except KeyboardInterrupt:
        ok, msg, nfev = False, "interrupted by user (KeyboardInterrupt): best point so far", -1
    finally:
        bar.close()
    return ImprovementResult(x=best["x"], x0=x0, cost0=c0, cost=best["c"], success=ok, message=msg, nfev=nfev,
                             frozen=frozen)


def metric_along(predict: Callable[[np.ndarray], ArrayLike], x: ArrayLike, index: int, values: ArrayLike,
                 omega: ArrayLike, H_exp: ArrayLike, *, band: tuple[float, float] = (3.0, 40.0)) -> np.ndarray:
    """The prediction-quality metric along one parameter, the others fixed.

    How well the combined data determine parameter ``index`` of an a
    posteriori improvement (5.6.3): a flat curve means the data cannot say
    where it belongs.

    Parameters
    ----------
    predict : callable
        As in :func:`a_posteriori_improvement`.
    x : (p,) array
        The point (e.g. the improved parameters).
    index : int
        The parameter varied.
    values : sequence of float
        Its values.
    omega, H_exp, band
        As in :func:`log_magnitude_rms_error`.

    Returns
    -------
    ndarray
        :func:`log_magnitude_rms_error` at each value.
    """
    x = np.atleast_1d(np.asarray(x, float))
    if not 0 <= int(index) < x.size:
        raise ValueError(f"index must name one of the {x.size} parameters, got {index}")
    out = []
    for v in np.atleast_1d(np.asarray(values, float)):
        xv = x.copy()
        xv[int(index)] = v
        out.append(log_magnitude_rms_error(omega, predict(xv), H_exp, band=band))
    return np.array(out)


def append_models(models: Sequence[tuple[control.StateSpace, asm.Port]]
                  ) -> tuple[control.StateSpace, asm.Port, list[tuple[int, int, int]]]:
    """Block-diagonal union of ``(sys, port)`` pairs (e.g. the two directions
    of Str2, identified in separate experiments, 5.5.2).

    Parameters
    ----------
    models : sequence of (control.StateSpace, assembly.Port)

    Returns
    -------
    sys : control.StateSpace
    port : assembly.Port
        The ports concatenated (in the given order).
    offsets : list of (state, input, output) offsets of each model
    """
    models = list(models)
    if not models:
        raise ValueError("models is empty")
    ins, outs, offs = [], [], []
    n = m = p = 0
    for k, item in enumerate(models):
        try:
            sys, port = item
        except (TypeError, ValueError):
            raise TypeError(f"models[{k}] must be a (StateSpace, Port) pair") from None
        if not isinstance(sys, control.StateSpace):
            raise TypeError(f"models[{k}][0] must be a control.StateSpace")
        port = asm.Port(*port)
        offs.append((n, m, p))
        ins += [m + int(i) for i in port.inputs]
        outs += [p + int(o) for o in port.outputs]
        n, m, p = n + sys.nstates, m + sys.ninputs, p + sys.noutputs
    sys = models[0][0]
    for s, _ in models[1:]:
        sys = control.append(sys, s)
    return sys, asm.Port(inputs=tuple(ins), outputs=tuple(outs)), offs


# ----------------------------------------------------------------------------
# chapter-5 workflow helpers (Table 5.5, 5.5.4, Table 5.6, 5.6.3)
# ----------------------------------------------------------------------------
def frequencies_in_band(f: ArrayLike, band: tuple[float, float] = (0.5, 150.0)) -> np.ndarray:
    """Sorted frequencies inside the closed interval ``band``.

    Parameters
    ----------
    f : array_like
        Frequencies in rad/s (any order).
    band : (lo, hi)
        Closed interval in rad/s, ``lo <= hi``.

    Returns
    -------
    ndarray
        ``sort(f)`` restricted to ``lo <= f <= hi``.
    """
    fa = np.sort(np.atleast_1d(np.asarray(f, float)))
    if fa.ndim != 1 or np.any(np.isnan(fa)):
        raise ValueError("f must be a 1-D array of frequencies without NaN")
    lo, hi = as_frequency_band(band)
    return fa[(fa >= lo) & (fa <= hi)]


def modified_frequencies(base: ModalModel, weights: AttachmentWeights, sensor_map: ArrayLike) -> np.ndarray:
    """Natural frequencies of an identified model with its test mass attached (Table 5.5).

    The attachment model ``b_attach = alpha c_attach`` of ``base`` at the
    port ``sensor_map`` (:func:`attachment_model`, with the residual weight
    of 5.7) is closed with the mass ``weights.mass`` by the LFT of Fig. 5.1
    (:func:`cfs_support.assembly.add_mass`): the "modified" column of
    Table 5.5, which the thesis obtained the same way ("these values
    resulted from the alpha^(m) partial identification").

    Parameters
    ----------
    base : ModalModel
        Identified model (eq. 5.1).
    weights : AttachmentWeights
        Its modal weights; ``weights.mass`` is the attached mass in the
        fit's mass unit.
    sensor_map : (nd, ny) array
        Port map of the attachment point (as for :func:`attachment_model`).

    Returns
    -------
    ndarray
        Natural frequencies (rad/s) of the modified model, sorted.
    """
    sys, port = attachment_model(base, weights, sensor_map)
    return np.sort(asm.modal_properties(asm.add_mass(sys, weights.mass, port))[0])


def directional_attachment_model(models: Sequence[ModalModel], weights: Sequence[AttachmentWeights],
                                 sensor_map: ArrayLike, *, inputs: Sequence[int] = ()
                                 ) -> tuple[control.StateSpace, asm.Port, list[tuple[int, int, int]]]:
    """One attachment model of several separately identified directions (5.5.2).

    Str2 was identified one direction at a time (two accelerometers,
    re-oriented per experiment), giving one modal model and one set of
    weights per direction.  Each gets its attachment model at the same
    port (``sensor_map``, e.g. the accelerometer at the bolt) without its
    measured inputs, and the models are appended block-diagonally
    (:func:`append_models`): port directions in the order of ``models``.

    Parameters
    ----------
    models : sequence of ModalModel
    weights : sequence of AttachmentWeights
        Same length as ``models``.
    sensor_map : (nd, ny) array
        Port map, the same for every direction's model.
    inputs : sequence of int
        Measured inputs kept in each model (default none: the measured
        input of a Str2 fixture is not an input of the joined structure).

    Returns
    -------
    sys, port, offsets
        As :func:`append_models`.
    """
    models, weights = list(models), list(weights)
    if not models or len(models) != len(weights):
        raise ValueError(f"models and weights must be non-empty and of equal length, "
                         f"got {len(models)} and {len(weights)}")
    return append_models([attachment_model(m, w, sensor_map, inputs=list(inputs))
                          for m, w in zip(models, weights)])


def predict_directional_connection(P: control.StateSpace, p_port: asm.Port, models: Sequence[ModalModel],
                                   weights: Sequence[AttachmentWeights], sensor_map: ArrayLike, *,
                                   p_weights: AttachmentWeights | None = None, check_weights: bool = True,
                                   allow_unconverged: bool = False, n_drop: int | None = None) -> ConnectionPrediction:
    """Connect a primary attachment model to a direction-wise identified secondary (5.5.4).

    :func:`directional_attachment_model` of the secondary, then
    :func:`predict_connection` (Fig. 4.13) with the default nearest-zero
    removal of the dropped pairs.

    Parameters
    ----------
    P : control.StateSpace
        Primary attachment model (:func:`attachment_model`).
    p_port : assembly.Port
        Its port, directions in the order of ``models``.
    models, weights, sensor_map
        As :func:`directional_attachment_model`.
    p_weights : AttachmentWeights or None
        The primary's weights, checked with the secondary's.
    check_weights : bool
        Pass the weights to :func:`predict_connection` for its convergence
        and sign checks (``False``: no weight checks, e.g. inside an
        optimisation where the weights are modified on purpose).
    allow_unconverged : bool
        As :func:`predict_connection`.
    n_drop : int or None
        As :func:`predict_connection` (default: one pair per port direction).

    Returns
    -------
    ConnectionPrediction
    """
    K, k_port, _ = directional_attachment_model(models, weights, sensor_map)
    wts = ([] if p_weights is None else [p_weights]) + list(weights) if check_weights else ()
    return predict_connection(P, K, p_port, k_port, weights=wts, allow_unconverged=allow_unconverged,
                              n_drop=n_drop)


def prediction_frf(prediction: ConnectionPrediction | control.StateSpace, omega: ArrayLike, inputs: Sequence[int],
                   outputs: Sequence[int], hold_fs: float | None = None) -> np.ndarray:
    """FRF of a predicted joined system on the channels of an experiment (5.5.4).

    Parameters
    ----------
    prediction : ConnectionPrediction or control.StateSpace
        The ``joined`` model of a prediction is used.
    omega : (nf,) array
        Frequencies in rad/s.
    inputs, outputs : sequence of int
        Input and output indices of the joined model, in the order of the
        experiment's channels.
    hold_fs : float or None
        Sampling rate (Hz) of the zero-order hold: the FRF a sampled-data
        experiment measures (:func:`cfs_support.experiment.exact_frf`);
        ``None`` for the continuous FRF.

    Returns
    -------
    (nf, len(outputs), len(inputs)) complex array
    """
    sys = prediction.joined if isinstance(prediction, ConnectionPrediction) else prediction
    if not isinstance(sys, control.StateSpace):
        raise TypeError("prediction must be a ConnectionPrediction or a control.StateSpace")
    outs = [int(o) for o in outputs]
    if not outs or min(outs) < -sys.noutputs or max(outs) >= sys.noutputs:
        raise ValueError(f"outputs must be non-empty indices of the {sys.noutputs} outputs, got {outs}")
    H = exact_frf(sys, omega, fs=hold_fs, inputs=[int(i) for i in inputs])
    return H[:, outs, :]


def _alpha_of(w):
    a = w.alpha if isinstance(w, AttachmentWeights) else w
    a = np.atleast_1d(np.asarray(a, float))
    return np.where(a > 0, a, np.inf)


def _n_extra_list(n_extra, n):
    ne = [int(n_extra)] * n if np.ndim(n_extra) == 0 else [int(v) for v in n_extra]
    if len(ne) != n or any(v < 0 for v in ne):
        raise ValueError(f"n_extra must be a non-negative int or {n} of them, got {n_extra!r}")
    return ne


def prediction_mode_origins(prediction: ConnectionPrediction, weights_first: Sequence, weights_second: Sequence, *,
                            n_extra_first: int | Sequence[int] = 0, n_extra_second: int | Sequence[int] = 0,
                            band: tuple[float, float] | None = None, labels: tuple[str, str] = ("LSS", "Second")
                            ) -> list[dict]:
    """Origin of each mode of a connected prediction from its eigenvectors (Table 5.6).

    The state energy weights are :func:`modal_state_weights` of each
    substructure model's ``alpha`` (the inverse modal masses, 5.7, in the
    common normalised unit), in the state order of
    :func:`predict_connection`'s ``full`` model: the primary's models, then
    the secondary's (e.g. the two Str2 directions of
    :func:`directional_attachment_model`).  A non-positive (or NaN) weight
    gets no energy weight (``alpha = inf``), since it is no modal mass.
    Then :func:`mode_origins`.

    Parameters
    ----------
    prediction : ConnectionPrediction
    weights_first, weights_second : sequence of AttachmentWeights or arrays
        ``alpha`` of each model of the primary / secondary, in state order.
    n_extra_first, n_extra_second : int or sequence of int
        Non-modal states (actuator states of eq. 5.2, two per actuator
        input) after each model's modal states, weight 0.
    band : (lo, hi) or None
        Only modes with ``lo <= omega <= hi``.
    labels : (str, str)

    Returns
    -------
    list of dict
        As :func:`mode_origins`.
    """
    if not isinstance(prediction, ConnectionPrediction):
        raise TypeError("prediction must be a ConnectionPrediction (predict_connection)")
    parts = []
    for ws, ne in ((weights_first, n_extra_first), (weights_second, n_extra_second)):
        ws = list(ws)
        for w, n in zip(ws, _n_extra_list(ne, len(ws))):
            parts.append(modal_state_weights(_alpha_of(w), n_extra=n))
    w_all = np.concatenate(parts) if parts else np.zeros(0)
    if w_all.size != prediction.full.nstates:
        raise ValueError(f"state count mismatch: the weights give {w_all.size} states, the connected model "
                         f"has {prediction.full.nstates} (check n_extra and the order of the models)")
    return mode_origins(prediction.full, prediction.n_states_P, w_all, band=band, labels=labels)


def predicted_mode_errors(prediction: ConnectionPrediction | control.StateSpace, reference: ArrayLike,
                          band: tuple[float, float] = (0.3, 150.0)
                          ) -> tuple[np.ndarray, list[tuple[int, int]], np.ndarray]:
    """Predicted joined modes matched to reference modes (Table 5.6, 5.6).

    Parameters
    ----------
    prediction : ConnectionPrediction or control.StateSpace
        Its ``joined`` model's natural frequencies inside ``band`` are the
        predicted modes.
    reference : array_like
        Reference natural frequencies (e.g. of the measured joined system).
    band : (lo, hi)

    Returns
    -------
    omega : ndarray
        Predicted natural frequencies in the band, sorted.
    pairs : list of (i_pred, i_ref)
    rel_err : ndarray
        ``f_pred / f_ref - 1`` per reference mode (:func:`match_modes`).
    """
    sys = prediction.joined if isinstance(prediction, ConnectionPrediction) else prediction
    if not isinstance(sys, control.StateSpace):
        raise TypeError("prediction must be a ConnectionPrediction or a control.StateSpace")
    om = frequencies_in_band(asm.modal_properties(sys)[0], band)
    pairs, err = match_modes(om, reference)
    return om, pairs, err


def improvement_start(models: Sequence[ModalModel], weights: Sequence[AttachmentWeights], *, direction: int = 0,
                      mode: int = 0, sensor: int = 0, passive: bool = True) -> np.ndarray:
    """Start vector of the a posteriori improvement of 5.6.3 (see :func:`improvement_variant`).

    ``x0 = (alpha_res (c_x^r)^2 of each direction, f_mode of direction
    ``direction``, 1)``; with ``passive`` the inertances are clipped to
    ``>= 0`` (the nearest passive point: a negative residual weight
    predicts unstable poles, 5.7).

    Parameters
    ----------
    models : sequence of ModalModel
        One single-input model per port direction.
    weights : sequence of AttachmentWeights
    direction, mode, sensor : int
        As :func:`improvement_variant`.
    passive : bool
        Clip the static inertances to ``>= 0``.

    Returns
    -------
    ndarray, shape (len(models) + 2,)
    """
    models, weights = list(models), list(weights)
    if not models or len(models) != len(weights):
        raise ValueError("models and weights must be non-empty and of equal length")
    x0 = np.array([static_port_inertance(m, w, sensor) for m, w in zip(models, weights)]
                  + [models[direction].f[mode], 1.0])
    if passive:
        x0[:len(models)] = np.maximum(x0[:len(models)], 0.0)
    return x0


def improvement_variant(models: Sequence[ModalModel], weights: Sequence[AttachmentWeights], x: ArrayLike, *,
                        direction: int = 0, mode: int = 0, sensor: int = 0
                        ) -> tuple[list[ModalModel], list[AttachmentWeights]]:
    """Models and weights adjusted as in the a posteriori improvement of 5.6.3.

    The thesis adjusted Case 2 by hand against the combined data: the
    residual participation was reduced, Str2's mode 1 moved from 10.63 to
    11.0 rad/s and its participation increased.  The parameters here are
    ``x = (s_1, ..., s_D, f, g)``: the static port inertance ``s_d =
    alpha_res (c_x^r)^2`` of each direction (so ``alpha_res = s_d /
    (c_x^r)^2``), the frequency ``f`` of mode ``mode`` of direction
    ``direction`` and a factor ``g`` on that mode's output participation
    factors ``c^(mode)``.  The inputs are not modified.

    Parameters
    ----------
    models : sequence of ModalModel
    weights : sequence of AttachmentWeights
    x : array_like, shape (len(models) + 2,)
    direction, mode, sensor : int
        The adjusted direction and mode; the port sensor (residual row).

    Returns
    -------
    models, weights : lists
        Copies; the weights are flagged converged, message "a posteriori".
    """
    models, weights = list(models), list(weights)
    nd = len(models)
    if nd == 0 or len(weights) != nd:
        raise ValueError("models and weights must be non-empty and of equal length")
    x = np.asarray(x, float)
    if x.shape != (nd + 2,) or not np.all(np.isfinite(x)):
        raise ValueError(f"x must be {nd + 2} finite numbers (inertance per direction, frequency, factor), "
                         f"got shape {x.shape}")
    m = models[direction].copy()
    m.f[mode] = x[nd]
    m.c[:, mode] *= x[nd + 1]
    models[direction] = m
    out_w = []
    for k, (mk, wk) in enumerate(zip(models, weights)):
        rx = float(mk.residual[sensor, 0])
        if rx == 0:
            raise ValueError(f"direction {k}: zero residual at the port sensor, the static inertance "
                             "cannot be set through alpha_res")
        out_w.append(AttachmentWeights(alpha=wk.alpha, alpha_res=x[k] / rx ** 2, converged=True,
                                       message="a posteriori", location=wk.location, mass=wk.mass,
                                       mass_unit=wk.mass_unit, identifiable=wk.identifiable))
    return models, out_w
