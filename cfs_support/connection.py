"""Estimation-side structure connection from identified models (thesis 5.2-5.7).

The procedure of 5.3 and 5.5, with only measured data and *known geometry*
as inputs (this module never imports the truth simulators
:mod:`cfs_support.truth` / :mod:`cfs_support.str2`):

1. *full identification* of each substructure (done with
   :func:`cfs_support.identification.fit_modal`, eq. 5.1 with the actuator
   factor 5.2 where needed);
2. *partial identification* of the modal weights ``alpha^(m)`` with a known
   mass at a location that has a port (:func:`identify_attachment_weights`,
   Fig. 5.1, 5.3.3), optionally with the residual modal weight
   ``alpha^(res)`` of 5.7, and the mass-ratio normalisation of 5.3.3
   (:func:`mass_ratio_normalisation`);
3. the attachment model ``b_attach = alpha c_attach`` (:func:`attachment_model`)
   and the LFT connection of Fig. 4.13 (:func:`predict_connection`, a
   checked wrapper of :func:`cfs_support.assembly.connect`);
4. assessment: the RMS log-magnitude error of predicted against
   "experimental" combined FRFs (:func:`log_magnitude_rms_error`), mode
   matching (:func:`match_modes`), the origin of each predicted mode from
   the eigenvectors (:func:`mode_origins`, Table 5.6), and the a posteriori
   improvement of 5.6.3 (:func:`a_posteriori_improvement`).

Geometry (5.2: "the transfer functions to be constrained can be obtained
from straightforward manipulation of the realizations using the known
geometries of the sensors") enters through :func:`sensor_map_at_point`,
which combines in-plane accelerometers on a rigid platform into artificial
sensors at the attachment point.
"""
from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass, field

import numpy as np
import control
from scipy.optimize import least_squares, linear_sum_assignment
from tqdm import tqdm

from . import assembly as asm
from . import identification as idf
from .validation import as_finite_matrix, as_frd_array, as_frequency_grid
from .experiment import exact_frf
from .modal import ModalModel, modal_factor

__all__ = [
    "sensor_map_at_point",
    "AttachmentWeights",
    "identify_attachment_weights",
    "mass_ratio_normalisation",
    "attachment_model",
    "port_model",
    "ConnectionPrediction",
    "predict_connection",
    "modal_state_weights",
    "mode_origins",
    "log_magnitude_rms_error",
    "match_modes",
    "ImprovementResult",
    "a_posteriori_improvement",
    "append_models",
    "colocated_alpha",
    "modified_frequency_start",
    "sampled_inertance_basis",
    "fit_sampled_modal",
    "fit_sampled_modal_auto",
    "fit_sampled_modal_groups",
    "frequencies_in_band",
    "modified_frequencies",
    "directional_attachment_model",
    "predict_directional_connection",
    "prediction_frf",
    "prediction_mode_origins",
    "predicted_mode_errors",
    "static_port_inertance",
    "metric_along",
    "weighed_mass_residual",
    "improvement_start",
    "improvement_variant",
]

_DIRS = ("x", "y", "theta")


# ----------------------------------------------------------------------------
# geometry
# ----------------------------------------------------------------------------
def sensor_map_at_point(sensors, platform, point=(0.0, 0.0), directions=_DIRS):
    """Artificial sensors at a point of a rigid in-plane platform (5.2, 5.3.3).

    A uniaxial accelerometer at position ``r`` with unit axis ``d`` on a
    rigid platform whose point ``p`` accelerates by ``(a_x, a_y)`` and whose
    angular acceleration is ``theta''`` reads
    ``d_x (a_x - theta'' (r_y - p_y)) + d_y (a_y + theta'' (r_x - p_x))``.
    With at least three independent sensors on the platform the motion of
    the point is the least-squares inverse of these rows (``numpy.linalg.pinv``).

    Parameters
    ----------
    sensors : sequence of dict
        Known sensor geometry, in output order: ``platform`` (int),
        ``position`` (x, y) and ``direction`` (unit vector x, y).
    platform : int
        The rigid platform holding the attachment point.
    point : (2,) array
        Attachment point in the platform's coordinates (m).
    directions : sequence of {"x", "y", "theta"}
        Motions of the point to return (rows).

    Returns
    -------
    (nd, ny) ndarray
        ``S`` with ``S @ y`` = accelerations of the point; zero columns for
        sensors on other platforms.
    """
    try:
        sensors = list(sensors)
    except TypeError:
        raise TypeError("sensors must be a sequence of dicts with platform, position, direction") from None
    if not sensors:
        raise ValueError("sensors is empty: the known sensor geometry is needed")
    directions = [directions] if isinstance(directions, str) else list(directions)
    bad = [d for d in directions if d not in _DIRS]
    if bad or not directions:
        raise ValueError(f"directions must be taken from {_DIRS}, got {directions!r}")
    p = np.asarray(point, float)
    if p.shape != (2,) or not np.all(np.isfinite(p)):
        raise ValueError(f"point must be a finite (x, y) pair, got {point!r}")
    rows, cols = [], []
    for i, s in enumerate(sensors):
        try:
            plat, r, d = s["platform"], np.asarray(s["position"], float), np.asarray(s["direction"], float)
        except (KeyError, TypeError):
            raise ValueError(f"sensor {i} needs 'platform', 'position' and 'direction'") from None
        if r.shape != (2,) or d.shape != (2,) or not (np.all(np.isfinite(r)) and np.all(np.isfinite(d))):
            raise ValueError(f"sensor {i}: position and direction must be finite (x, y) pairs")
        if plat != platform:
            continue
        d = d / np.linalg.norm(d)
        rr = r - p
        rows.append([d[0], d[1], -d[0] * rr[1] + d[1] * rr[0]])
        cols.append(i)
    if len(rows) < 3:
        raise ValueError(f"platform {platform} carries {len(rows)} sensors: at least three independent "
                         "in-plane sensors are needed to resolve x, y and theta at the point")
    G = np.array(rows)
    if np.linalg.matrix_rank(G, tol=1e-9 * np.max(np.abs(G))) < 3:
        raise ValueError(f"the sensors on platform {platform} are not independent (rank < 3): "
                         "x, y and theta of the point cannot be resolved")
    Gi = np.linalg.pinv(G)
    S = np.zeros((len(directions), len(sensors)))
    for k, dname in enumerate(directions):
        S[k, cols] = Gi[_DIRS.index(dname)]
    return S


# ----------------------------------------------------------------------------
# partial identification (5.3.3, 5.7)
# ----------------------------------------------------------------------------
@dataclass
class AttachmentWeights:
    """Modal weights of one structure from its mass-modification test (5.3.3).

    Attributes
    ----------
    alpha : (M,) array
        Modal weights (inverse modal masses in the units of ``mass_unit``).
    alpha_res : float
        Residual modal weight (5.7), 0 if not fitted.
    converged : bool
    message : str
    location : str
        Port name the mass was attached at.
    mass : float
        Attached mass in the units used for the fit.
    mass_unit : float
        Physical size (kg) of one unit of ``mass`` (see
        :func:`mass_ratio_normalisation`).
    identifiable : (M,) bool array
    relative_error : float
        Fit error / error of the unmodified base model.
    warnings : list of str
    alpha_res_std : float
        Standard error of ``alpha_res`` from the fit's Jacobian (``nan``
        if it was not fitted).
    alpha_res_identifiable : bool
        False when the fitted ``alpha_res`` is not two standard errors
        above zero: the modification test does not see the quasi-static
        inertance (a structure with mass has ``alpha_res > 0``), e.g. a
        fixture that holds the port kinematically.  A prediction from
        these weights is flagged.
    """

    alpha: np.ndarray
    alpha_res: float
    converged: bool
    message: str
    location: str
    mass: float
    mass_unit: float = 1.0
    identifiable: np.ndarray = None
    relative_error: float = np.nan
    warnings: list = field(default_factory=list)
    alpha_res_std: float = np.nan
    alpha_res_identifiable: bool = True


def _check_mass(mass, name="mass"):
    try:
        m = float(mass)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a number (kg), got {mass!r}") from None
    if not np.isfinite(m) or m <= 0:
        raise ValueError(f"{name} must be a positive finite mass, got {mass!r}: a zero or negative "
                         "modification mass gives no information on the modal weights")
    return m


def _check_masses(mass, nd):
    """Scalar mass (every direction) or one positive generalised mass per port direction
    (e.g. ``(m, m, J)`` for x, y and the polar inertia about the vertical)."""
    if np.ndim(mass) == 0:
        return _check_mass(mass)
    v = np.asarray(mass, float).ravel()
    if v.size != nd:
        raise ValueError(f"mass has {v.size} entries but the port has {nd} directions")
    return np.array([_check_mass(x, f"mass[{k}]") for k, x in enumerate(v)])


def _mass_matrix(m_hat, nd):
    return np.diag(m_hat) if np.ndim(m_hat) else m_hat * np.eye(nd)


def _check_base(base):
    if not isinstance(base, ModalModel):
        raise TypeError(f"base must be a ModalModel, got {type(base).__name__}")
    if base.form != "inertance":
        raise ValueError("the mass attachment needs acceleration outputs (form='inertance'), "
                         f"got form={base.form!r}")


def _resid_attach(base, S):
    """Residual output weights (c^r of sensors and of the attachment point) of a SIMO base."""
    if base.nu != 1:
        raise ValueError("a residual modal weight alpha_res needs a single-input base model "
                         f"(rank-one residual b^r c^r with b^r = 1), got {base.nu} inputs")
    r = base.residual[:, 0]
    return r, S @ r


def _hold_terms(base, w, hold_fs):
    """``Z`` and ``A^ZOH - Z A`` per input of :func:`identification.sampled_frd`."""
    T = idf._check_hold_fs(hold_fs, w)
    Z = idf.zoh_factor(w, hold_fs)
    A = base.actuator_factors(w)
    K = 1.0 - Z[:, None] * A
    g, a1, a0 = idf._act_params(base)
    for k, j in enumerate(base.actuator_inputs):
        K[:, j] = idf._act_factor_zoh(w, g[k], a1[k], a0[k], T)[0] - Z * A[:, j]
    return Z, K


def _static_limit(base, cx, alpha, m_hat, modal=True):
    """High-frequency limit (no actuator factor) of the Fig. 5.1 LFT."""
    Tinf = base.c @ base.b + base.residual
    if not modal:
        return Tinf
    Tix = (base.c * alpha[None]) @ cx.T
    Txx = (cx * alpha[None]) @ cx.T
    Txj = cx @ base.b
    K = -_mass_matrix(m_hat, cx.shape[0])
    return Tinf + Tix @ K @ np.linalg.solve(np.eye(cx.shape[0]) - Txx @ K, Txj)


def _mod_frd_res(base, w, S, alpha, alpha_res, m_hat):
    """Fig. 5.1 with the residual terms T_ix^r = a_r c_i^r c_x^r, T_xx^r = a_r c_x^r c_x^r."""
    cx = S @ base.c
    Q = modal_factor(w, base.f, base.zeta, base.form)
    T = base.frd(w)
    Af = base.actuator_factors(w)
    r, rx = _resid_attach(base, S) if base.nu == 1 else (None, None)
    Tix = np.einsum("km,im,xm->kix", Q, base.c * alpha[None], cx)
    Txj = np.einsum("km,xm,mj->kxj", Q, cx, base.b) * Af[:, None, :]
    Txx = np.einsum("km,xm,ym,m->kxy", Q, cx, cx, alpha)
    if r is not None:
        Tix = Tix + alpha_res * np.outer(r, rx)[None]
        Txj = Txj + (rx[:, None] * np.ones((1, base.nu)))[None] * Af[:, None, :]
        Txx = Txx + alpha_res * np.outer(rx, rx)[None]
    K = -_mass_matrix(m_hat, cx.shape[0])
    Sm = np.eye(cx.shape[0])[None] - Txx @ K[None]
    return T + Tix @ K[None] @ np.linalg.solve(Sm, Txj)


def identify_attachment_weights(base, omega, H_modified, ports, location, mass, *, mass_unit=1.0,
                                fit_residual=False, max_relative_error=0.1, hold_fs=None, hold_iterations=3,
                                progress=False, **kwargs):
    """Partial identification of ``alpha^(m)`` (and ``alpha^(res)``) at a port (5.3.3, 5.7).

    Calls :func:`cfs_support.identification.identify_modal_weights` for the
    modal weights with the base model held (``b_attach = alpha c_attach``,
    ``c_attach = S base.c`` from the port's sensor map ``S``).  With
    ``fit_residual`` the residual modal weight of 5.7 is then fitted together
    with ``alpha`` (trust-region least squares, numerical Jacobian: one extra
    parameter on a small problem), for a single-input base whose residual is
    the rank-one ``c^r b^r`` with ``b^r = 1``: ``T_ix^r = alpha_res c_i^r
    c_x^r``, ``T_xx^r = alpha_res (c_x^r)^2``.  A negative ``alpha_res`` is
    non-physical (it predicts unstable poles of a passive system, 5.7):
    a ``RuntimeWarning`` is issued and recorded.

    Parameters
    ----------
    base : ModalModel
        Identified model of the unmodified structure (inertance form).
    omega, H_modified
        Measured FRF of the structure with the mass attached.
    ports : dict
        Port name -> sensor map ``S`` (nd x ny) giving the accelerations of
        the port from the model's outputs (a unit row for a sensor at the
        port, :func:`sensor_map_at_point` for a rigid platform).
    location : str
        Port where the mass was attached (must be a key of ``ports``).
    mass : float or (nd,) array
        Attached mass, > 0, in units of ``mass_unit`` kg; or one generalised
        mass per port direction (e.g. ``(m, m, J)`` for a body with polar
        inertia ``J`` on an ``(x, y, theta)`` port, ``J`` in
        ``mass_unit`` kg m^2).
    mass_unit : float
        Physical size (kg) of the mass unit (recorded for the normalisation).
    fit_residual : bool
        Also fit ``alpha_res`` (not with ``hold_fs``).
    hold_fs : float, optional
        The data are sampled-data FRFs through a zero-order hold at
        ``hold_fs`` Hz (as the base fit with ``fit_modal(hold_fs=...)``).
        The measurement model of
        :func:`cfs_support.identification.sampled_frd`, ``T^ZOH = Z T + (A^ZOH
        - Z A) T^inf``, is inverted for the data of the modified structure,
        ``T = (H - (A^ZOH - Z A) T_mod^inf) / Z``, with the high-frequency
        limit ``T_mod^inf`` of the mass-modified model at the current
        ``alpha`` (a static LFT of the feed-throughs); this and the fit of
        ``alpha`` alternate ``hold_iterations`` times.  (Without it the
        half-sample delay of the hold, up to a quarter of a channel's peak
        at 40 rad/s on the CFS, swamps the effect of the mass.)
    max_relative_error : float
        Convergence requires the fit error below this fraction of the
        unmodified model's error.
    **kwargs
        Passed to ``identify_modal_weights`` (``shift_tol``, ``f_modified``, ...).

    Returns
    -------
    AttachmentWeights
    """
    _check_base(base)
    if not isinstance(ports, dict) or not ports:
        raise TypeError("ports must be a non-empty dict: port name -> sensor map (nd x ny)")
    if location not in ports:
        raise ValueError(f"no port for modification location {location!r}: the model has ports "
                         f"{sorted(ports)}; a mass there cannot be modelled")
    if fit_residual and hold_fs is not None:
        raise ValueError("fit_residual and hold_fs cannot be combined: the residual weight is fitted on "
                         "continuous-time data only")
    S = as_finite_matrix(np.atleast_2d(ports[location]), name=f"ports[{location!r}]", shape=(None, base.ny))
    m = _check_masses(mass, S.shape[0])
    mass_unit = _check_mass(mass_unit, "mass_unit")
    w, Hm = idf._check_data(omega, H_modified, shape=(base.ny, base.nu), name="H_modified")
    cx = S @ base.c
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if hold_fs is None:
            r = idf.identify_modal_weights(base, w, Hm, cx, _mass_matrix(m, cx.shape[0]), max_relative_error=max_relative_error,
                                           progress=progress, **kwargs)
        else:
            Z, Kh = _hold_terms(base, w, hold_fs)
            a_prev, kw = None, dict(kwargs)
            for _ in range(max(1, int(hold_iterations))):
                Sinf = _static_limit(base, cx, np.ones(base.n_modes) if a_prev is None else a_prev, m,
                                     modal=a_prev is not None)
                Hc = (Hm - Kh[:, None, :] * Sinf[None]) / Z[:, None, None]
                r = idf.identify_modal_weights(base, w, Hc, cx, _mass_matrix(m, cx.shape[0]), max_relative_error=max_relative_error,
                                               progress=progress, alpha0=a_prev, **kw)
                a_prev = r.alpha
                kw.pop("f_modified", None)
    msgs = [str(c.message) for c in caught if "did NOT converge" not in str(c.message) or hold_fs is None]
    res_std = np.nan
    if hold_fs is not None and not r.converged:
        msgs.append(r.message)
    alpha, alpha_res, converged, message = r.alpha, 0.0, r.converged, r.message
    rel = r.relative_error
    if fit_residual:
        _resid_attach(base, S)
        free = np.asarray(r.identifiable, bool)
        err0 = float(np.sum(np.abs(base.frd(w) - Hm) ** 2))

        def resid(x):
            a = alpha.copy()
            a[free] = x[:-1]
            E = _mod_frd_res(base, w, S, a, x[-1], m) - Hm
            return np.concatenate([E.real.ravel(), E.imag.ravel()])

        x0 = np.concatenate([alpha[free], [0.0]])
        r_, rx_ = _resid_attach(base, S)
        res_scale = float(np.max(np.abs((cx * alpha[None]) @ cx.T))) / max(float(np.max(rx_ ** 2)), 1e-300)
        try:
            sol = least_squares(resid, x0, x_scale=np.concatenate([np.abs(alpha[free]) + 1e-12,
                                                                   [max(res_scale, 1e-300)]]),
                                max_nfev=100 * x0.size)
            x, ok, smsg = sol.x, sol.status > 0, sol.message
        except KeyboardInterrupt:
            x, ok, smsg = x0, False, "interrupted by user (KeyboardInterrupt)"
        rr = resid(x)
        alpha = alpha.copy()
        alpha[free] = x[:-1]
        alpha_res = float(x[-1])
        res_std = _last_parameter_std(sol.jac, rr) if ok else np.nan
        rel = float(rr @ rr) / err0 if err0 > 0 else np.inf
        converged = bool(ok and rel <= max_relative_error and np.all(np.isfinite(alpha)))
        message = (f"alpha + alpha_res: {smsg}; relative error {rel:.4g}" +
                   ("" if converged else " -- modal-weight fit did NOT converge"))
    if not converged:
        msgs.append(f"modal-weight fit at {location!r} did not converge: {message}")
    res_ok = True
    if fit_residual and not (alpha_res > 2.0 * res_std):        # (also when res_std is nan or inf)
        res_ok = False
        txt = (f"alpha_res = {alpha_res:.4g} +- {res_std:.2g} at {location!r} is not identifiable from this "
               "modification test (not 2 standard errors above zero; a structure with mass has a positive "
               "one): the test does not see the quasi-static inertance at the port")
        warnings.warn(txt, RuntimeWarning, stacklevel=2)
        msgs.append(txt)
    if fit_residual and alpha_res < 0 and res_ok:
        r_, rx_ = _resid_attach(base, S)
        modal_part = float(np.max(np.abs((cx * alpha[None]) @ cx.T)))
        if abs(alpha_res) * float(np.max(rx_ ** 2)) <= 1e-4 * max(modal_part, 1e-300):
            msgs.append(f"alpha_res = {alpha_res:.3g} at {location!r} is negligible (its port term is below "
                        "1e-4 of the modal part) and was set to 0")
            alpha_res = 0.0
    if alpha_res < 0:
        txt = (f"negative residual modal weight alpha_res = {alpha_res:.4g} at {location!r}: non-physical "
               "(5.7); the connection will predict unstable poles of a passive system")
        warnings.warn(txt, RuntimeWarning, stacklevel=2)
        msgs.append(txt)
    if np.any(alpha <= 0):
        txt = f"non-positive modal weights at {location!r} (modes {np.flatnonzero(alpha <= 0).tolist()})"
        warnings.warn(txt, RuntimeWarning, stacklevel=2)
        msgs.append(txt)
    return AttachmentWeights(alpha=np.asarray(alpha, float), alpha_res=alpha_res, converged=bool(converged),
                             message=message, location=location, mass=m, mass_unit=mass_unit,
                             identifiable=np.asarray(r.identifiable), relative_error=float(rel),
                             warnings=msgs, alpha_res_std=float(res_std), alpha_res_identifiable=res_ok)


def _last_parameter_std(jac, resid):
    """Standard error of the last parameter of a least-squares fit.

    Heteroscedasticity-robust ("sandwich", HC0) form: the data's errors are
    relative (sensor noise in per cent), so the large values near the
    resonances are the noisy ones, and the homoscedastic ``s^2 (J^T J)^-1``
    would understate the error of a parameter those values determine.  With
    ``q`` the part of the last Jacobian column orthogonal to the others, the
    estimate's error is ``q^T e / |q|^2``, so
    ``std = sqrt(sum q_i^2 r_i^2) / |q|^2`` (``r`` the residuals).
    """
    J = np.asarray(jac.toarray() if hasattr(jac, "toarray") else jac, float)
    m, p = J.shape
    if m <= p:
        return np.nan
    jl, Jo = J[:, -1], J[:, :-1]
    q = jl - Jo @ np.linalg.lstsq(Jo, jl, rcond=None)[0] if p > 1 else jl
    nq = float(q @ q)
    if nq <= 1e-24 * max(float(jl @ jl), 1e-300):
        return np.inf                      # the data do not depend on the last parameter at all
    r = np.asarray(resid, float)
    return float(np.sqrt(np.sum(q ** 2 * r ** 2) * m / (m - p)) / nq)


def mass_ratio_normalisation(weights, reference_mass_unit):
    """Re-express modal weights in the mass unit of the other structure (5.3.3).

    The thesis: "different masses may be used on the different systems, but
    ... the relationships between the mass sizes must be known. The relation
    is used for a normalization which involves multiplying all the modal
    weight parameters on one structure by the ratio of the two masses used."
    A fit with the test mass as the unit gives ``alpha' = alpha_phys
    mass_unit``; in the unit ``reference_mass_unit`` the weights are
    ``alpha' reference_mass_unit / mass_unit`` (the same for ``alpha_res``).

    Returns
    -------
    AttachmentWeights
        A copy with scaled ``alpha``, ``alpha_res`` and ``mass_unit`` /
        ``mass`` re-expressed.
    """
    if not isinstance(weights, AttachmentWeights):
        raise TypeError("weights must be an AttachmentWeights")
    ref = _check_mass(reference_mass_unit, "reference_mass_unit")
    ratio = ref / weights.mass_unit
    return AttachmentWeights(alpha=weights.alpha * ratio, alpha_res=weights.alpha_res * ratio,
                             converged=weights.converged, message=weights.message, location=weights.location,
                             mass=weights.mass / ratio, mass_unit=ref, identifiable=weights.identifiable,
                             relative_error=weights.relative_error, warnings=list(weights.warnings),
                             alpha_res_std=weights.alpha_res_std * ratio,
                             alpha_res_identifiable=weights.alpha_res_identifiable)


# ----------------------------------------------------------------------------
# attachment models and the connection (Fig. 4.13)
# ----------------------------------------------------------------------------
def attachment_model(base, weights, sensor_map, *, inputs=None, outputs=None, keep_residual=True,
                     n_ground=0):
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
    _check_base(base)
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
        r, rx = _resid_attach(base, S)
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


def port_model(base, port_inputs, port_outputs):
    """A structure whose port is measured directly (colocated calibrated
    force and sensor, 5.2: "immediately compatible"): its state-space model
    and the Port.  Validates that the port is square."""
    _check_base(base)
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


def predict_connection(P, K, p_port, k_port, *, weights=(), n_drop=None, drop_method="nearest_zero",
                       allow_unconverged=False, stability_tol=1e-8):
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
def modal_state_weights(alpha, n_extra=0):
    """Energy weights of the states of ``ModalModel.to_statespace`` (Table 5.6).

    The states of mode ``m`` are ``(f_m q_m, q_m')``; with ``alpha`` the
    inverse modal mass, the mode's energy is ``(f^2 q^2 + q'^2) / (2
    alpha)``, so each state gets weight ``1/alpha_m`` (``alpha = inf``:
    weight 0, e.g. for a mode whose weight was not identified); ``n_extra``
    actuator states get weight 0.
    """
    a = np.atleast_1d(np.asarray(alpha, float))
    if a.ndim != 1 or np.any(np.isnan(a)) or np.any(a <= 0):
        raise ValueError("alpha must be positive modal weights (energy weights 1/alpha; inf gives weight 0)")
    return np.concatenate([np.repeat(1.0 / a, 2), np.zeros(int(n_extra))])


def mode_origins(sys, n_first, state_weights, band=None, labels=("LSS", "Second")):
    """Which substructure each mode of a connected model comes from (Table 5.6).

    For each complex eigenvector ``v`` of ``sys.A`` (states ``(x_P, x_K)``
    of :func:`predict_connection`'s ``full``) the energy fraction in the
    first structure is ``sum_{s < n_first} w_s |v_s|^2 / sum_s w_s |v_s|^2``.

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


def log_magnitude_rms_error(omega, H_pred, H_exp, band=(3.0, 40.0)):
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


def match_modes(predicted, reference):
    """Pair predicted with reference frequencies (min total |log ratio|).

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


def a_posteriori_improvement(predict, x0, omega, H_exp, *, bounds=(-np.inf, np.inf), band=(3.0, 40.0),
                             max_nfev=60, freeze_below=None, progress=True):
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


def metric_along(predict, x, index, values, omega, H_exp, *, band=(3.0, 40.0)):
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


def sampled_inertance_basis(omega, f, zeta, hold_fs=None):
    """Inertance modal fractions of eq. 5.1 as a sampled-data experiment measures them.

    Column ``m`` is the FRF of the unit-residue mode
    ``s^2 / (s^2 + 2 zeta_m f_m s + f_m^2)``.  With ``hold_fs`` it is the
    *exact* zero-order-hold discretisation of that mode evaluated at
    ``z = exp(j w / hold_fs)`` (what :func:`cfs_support.experiment.exact_frf`
    gives for a held input), so a modal model ``sum_m R^(m) Q_m + D``
    built on it reproduces sampled data also where
    :func:`cfs_support.identification.sampled_frd` (first order in the hold)
    does not: modes near or above the Nyquist frequency, whose aliased
    response is felt in band, and channels whose low-frequency value is a
    small difference of large residues (a rotational port below a stiff
    local mode).  Without ``hold_fs`` it is the continuous
    :func:`cfs_support.modal.modal_factor`.

    Parameters
    ----------
    omega : (nf,) array
        Frequencies in rad/s (below the Nyquist frequency with ``hold_fs``).
    f, zeta : (M,) arrays
        Natural frequencies (rad/s, > 0) and damping ratios (0 <= zeta < 1
        with ``hold_fs``).
    hold_fs : float, optional
        Sampling rate of the hold (Hz).

    Returns
    -------
    Q : (nf, M) complex array
    """
    w = as_frequency_grid(omega)
    f = np.atleast_1d(np.asarray(f, float))
    z = np.atleast_1d(np.asarray(zeta, float))
    if f.ndim != 1 or f.shape != z.shape or not (np.all(np.isfinite(f)) and np.all(np.isfinite(z))):
        raise ValueError(f"f and zeta must be finite 1-D arrays of one length, got shapes {f.shape} and {z.shape}")
    if np.any(f <= 0) or np.any(z < 0):
        raise ValueError("natural frequencies f must be positive and damping ratios zeta non-negative")
    T = idf._check_hold_fs(hold_fs, w)
    if T is None:
        return modal_factor(w, f, z, "inertance")
    if np.any(z >= 1):
        raise ValueError("damping ratios must be below 1 (oscillatory modes) for the sampled basis")
    return np.stack([idf._act_factor_zoh1(w, 2 * zm * fm, fm ** 2, T) for fm, zm in zip(f, z)], axis=1)


def _relative_scale(A, rel_floor):
    """Per-point weights ``1 / max(|H|, rel_floor * peak)`` of each channel (the
    error relative to the data: a relative sensor noise counts alike everywhere)."""
    peak = np.max(np.abs(A), axis=0)
    return 1.0 / np.maximum(np.abs(A), rel_floor * np.where(peak > 0, peak, 1.0)[None])


def _wls_real(P, y, sc):
    """Real ``x`` minimising ``||(P x - y) sc||`` for complex ``P`` (n, p), ``y`` (n,)."""
    Ps, ys = P * sc[:, None], y * sc
    Pr, yr = np.vstack([Ps.real, Ps.imag]), np.concatenate([ys.real, ys.imag])
    nrm = np.linalg.norm(Pr, axis=0)
    nrm[nrm == 0] = 1.0
    return np.linalg.lstsq(Pr / nrm, yr, rcond=None)[0] / nrm


def _free_residue_fit(Q, h, sc, residual):
    """Free real residues (and residual) of every channel at fixed poles, all channels
    at once (batched QR): ``h``, ``sc`` (C, nf); returns the weighted residuals
    (C, 2 nf) and coefficients (C, M [+1])."""
    Phi = np.hstack([Q, np.ones((Q.shape[0], 1))]) if residual else Q
    P = Phi[None] * sc[:, :, None]
    y = h * sc
    Pr = np.concatenate([P.real, P.imag], axis=1)
    yr = np.concatenate([y.real, y.imag], axis=1)
    nrm = np.linalg.norm(Pr, axis=1, keepdims=True)
    nrm[nrm == 0] = 1.0
    Qm, Rm = np.linalg.qr(Pr / nrm)
    x = np.linalg.solve(Rm, np.einsum("cnp,cn->cp", Qm, yr)[..., None])[..., 0] / nrm[:, 0]
    return np.einsum("cnp,cp->cn", Pr, x) - yr, x


def _rank1_als(Q, A, sc, mask, c, b, residual, n_iter, tol=1e-10):
    """Alternating least squares for the rank-one modal model ``c_im b_mj`` (plus a
    residual ``D``) at fixed modal fractions ``Q`` (nf, M): the rows of ``c`` (with
    ``D``'s row) given ``b``, then the columns of ``b`` given ``c``, each a real
    weighted linear problem.  Returns ``c, b, D`` and the weighted cost per sweep."""
    nf, M = Q.shape
    ny, nu = A.shape[1:]
    D = np.zeros((ny, nu))
    hist = []
    for _ in range(int(n_iter)):
        for i in range(ny):
            js = np.flatnonzero(mask[i])
            if js.size == 0:
                c[i] = 0.0
                continue
            P = np.zeros((js.size * nf, M + (js.size if residual else 0)), complex)
            for k, j in enumerate(js):
                P[k * nf:(k + 1) * nf, :M] = Q * b[:, j][None]
                if residual:
                    P[k * nf:(k + 1) * nf, M + k] = 1.0
            x = _wls_real(P, A[:, i, js].T.ravel(), sc[:, i, js].T.ravel())
            c[i] = x[:M]
            if residual:
                D[i, js] = x[M:]
        for j in range(nu):
            is_ = np.flatnonzero(mask[:, j])
            if is_.size == 0:
                b[:, j] = 0.0
                continue
            P = np.zeros((is_.size * nf, M + (is_.size if residual else 0)), complex)
            for k, i in enumerate(is_):
                P[k * nf:(k + 1) * nf, :M] = Q * c[i][None]
                if residual:
                    P[k * nf:(k + 1) * nf, M + k] = 1.0
            x = _wls_real(P, A[:, is_, j].T.ravel(), sc[:, is_, j].T.ravel())
            b[:, j] = x[:M]
            if residual:
                D[is_, j] = x[M:]
        T = np.einsum("fm,im,mj->fij", Q, c, b) + D[None]
        hist.append(float(np.sum(np.abs((T - A) * sc)[:, mask] ** 2)))
        if len(hist) > 1 and hist[-2] - hist[-1] <= tol * hist[-2]:
            break
    return c, b, D, hist


def fit_sampled_modal(omega, H, f0, zeta0, *, hold_fs=None, freq_bounds=None, zeta_bounds=(1e-4, 0.9),
                      residual=False, max_nfev=100, als_iterations=50, rel_floor=1e-3, empty_tol=1e-6):
    """Modal model (eq. 5.1, inertance) of MIMO data with the exact hold model
    and the error relative to the data.

    Two stages, both on the basis of :func:`sampled_inertance_basis` (exact
    for a zero-order hold, so modes above the band or the Nyquist frequency
    and rotational channels with large cancelling residues are represented
    as the experiment sees them):

    1. variable projection on the poles: for given ``f, zeta`` every channel
       gets free real residues (and a residual with ``residual=True``) by
       linear least squares; the poles minimise the summed error, each
       point weighted by ``1 / max(|H|, rel_floor * peak)`` of its channel
       (a multiplicative sensor noise then counts alike in every channel and
       at every frequency; the small low-frequency values of a rotational
       inertance count as much as the peaks);
    2. the rank-one modal model of eq. 5.1 at those poles: each residue
       matrix is split by its dominant singular pair, and ``c``, ``b`` (and
       the residual) are refined by alternating linear least squares on the
       same weighted error.

    Modes below the band (a soft suspension) are fitted as modes, not as a
    constant: in band they add a ``1/s`` (damping) and ``1/s^2`` term to
    the mass line.  Without a residual (the default) every residue belongs
    to a mode: the mass line of a suspended structure is carried by the
    suspension modes' residues instead of being split between them and a
    constant, a split the in-band data hardly determine (it can leave the
    port model with a negative, non-passive part).

    Parameters
    ----------
    omega : (nf,) array
    H : (nf, ny, nu) array
        Measured inertances.  Channels whose peak is below ``empty_tol``
        times the largest are not fitted (no coupling).
    f0, zeta0 : (M,) arrays
        Starting poles.
    hold_fs : float, optional
        Sampling rate (Hz) of the hold the data were measured through.
    freq_bounds : float or (M, 2) array, optional
        Frequency limits (as in :func:`cfs_support.identification.fit_modal`):
        a relative tolerance around ``f0`` or ``(low, high)`` per mode;
        default: ``f0 / 100`` to ``100 f0``.
    zeta_bounds : (float, float)
        Damping limits inside (0, 1).
    residual : bool
        Fit a constant residual as well.
    max_nfev : int
        Evaluations of the pole search (stage 1).
    als_iterations : int
        Maximum sweeps of stage 2.
    rel_floor : float
        Floor of the relative weighting (fraction of each channel's peak).
    empty_tol : float

    Returns
    -------
    ModalModel
        ``info`` holds ``cost_free`` (stage 1) and ``cost`` (stage 2): the
        weighted error per real data point of the fitted channels (about
        ``noise**2 / 2`` for a complex relative noise ``noise``), ``nfev``,
        ``channels`` (mask of the fitted channels).
    """
    w = as_frequency_grid(omega)
    A = as_frd_array(H, nf=w.size)
    nf, ny, nu = A.shape
    f0 = np.atleast_1d(np.asarray(f0, float))
    z0 = np.atleast_1d(np.asarray(zeta0, float))
    if f0.ndim != 1 or f0.size == 0 or f0.shape != z0.shape or np.any(f0 <= 0) or np.any(z0 <= 0):
        raise ValueError("f0 and zeta0 must be equal-length positive arrays (one starting pole per mode)")
    zlo, zhi = idf._check_zeta_bounds(zeta_bounds)
    if freq_bounds is None:
        flo, fhi = f0 / 100.0, f0 * 100.0
    else:
        flo, fhi = idf._resolve_freq_bounds(freq_bounds, f0)
        flo = np.maximum(flo, 1e-6 * f0)                  # a relative tolerance >= 1 would allow f <= 0
    if np.any(f0 < flo) or np.any(f0 > fhi):
        raise ValueError(f"starting frequencies {f0} lie outside their bounds")
    if not (0 < rel_floor < 1) or not (0 <= empty_tol < 1):
        raise ValueError(f"rel_floor must be in (0, 1) and empty_tol in [0, 1), got {rel_floor}, {empty_tol}")
    for name, v in (("max_nfev", max_nfev), ("als_iterations", als_iterations)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"{name} must be a positive integer, got {v!r}")
    M = f0.size
    top = float(np.max(np.abs(A)))
    mask = np.max(np.abs(A), axis=0) > empty_tol * top
    if top == 0 or not np.any(mask):
        raise ValueError("H has no non-zero channel to fit")
    n_unknowns = 2 * M + M + int(residual)
    if n_unknowns >= 2 * nf:
        raise ValueError(f"{M} modes need more than the {2 * nf} real values per channel of {nf} frequencies")
    sc_all = _relative_scale(A, rel_floor)
    ii, jj = np.nonzero(mask)
    h, sc = A[:, ii, jj].T, sc_all[:, ii, jj].T
    T = idf._check_hold_fs(hold_fs, w)
    hf = None if T is None else float(hold_fs)

    def fun(x):
        return _free_residue_fit(sampled_inertance_basis(w, np.exp(x[:M]), np.exp(x[M:]), hf), h, sc,
                                 residual)[0].ravel()

    lo = np.concatenate([np.log(flo), np.full(M, np.log(zlo))])
    hi = np.concatenate([np.log(fhi), np.full(M, np.log(zhi))])
    x0 = np.clip(np.concatenate([np.log(f0), np.log(z0)]), lo, hi)
    sol = least_squares(fun, x0, bounds=(lo, hi), max_nfev=int(max_nfev))
    f, z = np.exp(sol.x[:M]), np.exp(sol.x[M:])
    Q = sampled_inertance_basis(w, f, z, hf)
    r, X = _free_residue_fit(Q, h, sc, residual)
    npts = r.size
    R = np.zeros((M, ny, nu))
    R[:, ii, jj] = X[:, :M].T
    c, b = np.zeros((ny, M)), np.zeros((M, nu))
    for m in range(M):
        U, s, Vt = np.linalg.svd(R[m])
        c[:, m], b[m] = U[:, 0] * np.sqrt(s[0]), Vt[0] * np.sqrt(s[0])
    c, b, D, hist = _rank1_als(Q, A, sc_all, mask, c, b, residual, als_iterations)
    # balanced gauge c = s phi, b = phi / s with |c_m| = |b_m|
    g = np.sqrt(np.linalg.norm(b, axis=1) / np.where(np.linalg.norm(c, axis=0) > 0, np.linalg.norm(c, axis=0), 1))
    g = np.where(g > 0, g, 1.0)
    c, b = c * g[None], b / g[:, None]
    o = np.argsort(f)
    return ModalModel(f=f[o], zeta=z[o], c=c[:, o], b=b[o], residual=D,
                      info={"method": "fit_sampled_modal", "cost_free": float(np.sum(r ** 2)) / npts,
                            "cost": hist[-1] / npts, "nfev": int(sol.nfev), "channels": mask})


def _in_band_peaks(w, A, n, lo, hi):
    """Up to ``n`` peaks inside ``(lo, hi)`` of the RMS sum of the channels each
    scaled to unit RMS (:func:`cfs_support.identification.peak_pick`)."""
    if n == 0:
        return np.zeros(0), np.zeros(0)
    rms = np.sqrt(np.mean(np.abs(A) ** 2, axis=0))
    fp, zp = idf.peak_pick(w, A / np.where(rms > 0, rms, 1.0)[None], n)
    keep = (fp > lo) & (fp < hi)
    return fp[keep], zp[keep]


def _class_bounds(n_below, n_in, n_above, lo, hi):
    return np.array([(lo / 100, lo)] * n_below + [(lo, hi)] * n_in + [(hi, 100 * hi)] * n_above, float).reshape(-1, 2)


def _largest_error_frequency(w, A, model, hold_fs, rel_floor, lo, hi, avoid, width=5):
    """In-band frequency (away from the poles ``avoid``) of the largest weighted
    error of ``model``, the error summed over the fitted channels and averaged
    over ``width`` neighbouring points."""
    Q = sampled_inertance_basis(w, model.f, model.zeta, hold_fs)
    T = np.einsum("fm,im,mj->fij", Q, model.c, model.b) + model.residual[None]
    mask = model.info["channels"]
    e = np.sum(np.abs((T - A) * _relative_scale(A, rel_floor))[:, mask] ** 2, axis=1)
    e = np.convolve(e, np.ones(width) / width, mode="same")
    ok = (w > lo) & (w < hi)
    for fa in np.atleast_1d(avoid):
        ok &= np.abs(np.log(w / fa)) > 0.1
    if not np.any(ok):
        ok = (w > lo) & (w < hi)
    return float(w[np.flatnonzero(ok)[np.argmax(e[ok])]])


def fit_sampled_modal_auto(omega, H, n_in_band, *, n_below=1, n_above=0, band=None, hold_fs=None, zeta0=0.1,
                           **kwargs):
    """:func:`fit_sampled_modal` with starting poles from the data, by mode class.

    Three classes of modes, each kept in its frequency range by bounds (so
    that the pole search cannot trade one class for another):

    * ``n_below`` modes below the band (a soft suspension, seen in band as
      the mass line with ``1/s`` and ``1/s^2`` terms), started at a quarter,
      a sixteenth, ... of the band's lower edge and bounded to
      ``(lo / 100, lo)``;
    * ``n_in_band`` modes in the band: first the peaks of the RMS sum of
      the channels, each scaled to unit RMS
      (:func:`cfs_support.identification.peak_pick`); then, while modes are
      missing (heavily damped modes make no peak), one more mode at the
      frequency where the fit misses most (the weighted error of the
      fitted channels, away from the poles already in band) and a refit
      from the previous poles;
    * ``n_above`` modes above the band (stiff local modes, up to and beyond
      the Nyquist frequency of a hold: their aliased response is felt in
      band), started at 2.5, 7.5, 22.5, ... times the band's upper edge and
      bounded to ``(hi, 100 hi)``.

    Parameters
    ----------
    omega : (nf,) array
    H : (nf, ny, nu) array
    n_in_band, n_below, n_above : int
        Modes of each class.
    band : (lo, hi), optional
        Default: the range of ``omega``.
    hold_fs : float, optional
    zeta0 : float
        Starting damping of the modes not started at a peak.
    **kwargs
        Passed to :func:`fit_sampled_modal` (not ``freq_bounds``).

    Returns
    -------
    ModalModel
        As :func:`fit_sampled_modal`; ``info["n_refits"]`` counts the added
        modes.
    """
    w = as_frequency_grid(omega)
    A = as_frd_array(H, nf=w.size)
    for k, v in (("n_in_band", n_in_band), ("n_below", n_below), ("n_above", n_above)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
            raise ValueError(f"{k} must be a non-negative integer, got {v!r}")
    if n_in_band + n_below + n_above == 0:
        raise ValueError("no modes requested (n_in_band + n_below + n_above = 0)")
    if "freq_bounds" in kwargs:
        raise ValueError("fit_sampled_modal_auto sets the frequency bounds itself (by mode class)")
    if not (0 < zeta0 < 1):
        raise ValueError(f"zeta0 must be in (0, 1), got {zeta0}")
    lo, hi = (float(w[0]), float(w[-1])) if band is None else _check_band(band)
    if not (0 < lo < hi):
        raise ValueError(f"band must satisfy 0 < lo < hi, got ({lo}, {hi})")
    rel_floor = kwargs.get("rel_floor", 1e-3)
    fp, zp = _in_band_peaks(w, A, n_in_band, lo, hi)
    if n_below + fp.size + n_above == 0:          # only in-band modes asked for and no peak: start mid-band
        fp, zp = np.array([np.sqrt(lo * hi)]), np.array([zeta0])
    f0 = np.concatenate([lo / 4.0 ** np.arange(n_below, 0, -1), fp, hi * 2.5 * 3.0 ** np.arange(n_above)])
    z0 = np.concatenate([np.full(n_below, zeta0), zp, np.full(n_above, zeta0)])
    n_in, n_refits = fp.size, 0
    while True:
        model = fit_sampled_modal(w, A, f0, z0, hold_fs=hold_fs,
                                  freq_bounds=_class_bounds(n_below, n_in, n_above, lo, hi), **kwargs)
        if n_in >= n_in_band:
            break
        f_new = _largest_error_frequency(w, A, model, hold_fs, rel_floor, lo, hi,
                                         model.f[n_below:n_below + n_in])
        f0 = np.concatenate([model.f[:n_below + n_in], [f_new], model.f[n_below + n_in:]])
        z0 = np.concatenate([model.zeta[:n_below + n_in], [zeta0], model.zeta[n_below + n_in:]])
        o = np.concatenate([np.arange(n_below), n_below + np.argsort(f0[n_below:n_below + n_in + 1]),
                            np.arange(n_below + n_in + 1, f0.size)])
        f0, z0 = f0[o], z0[o]
        n_in += 1
        n_refits += 1
    model.info["n_refits"] = n_refits
    return model


def fit_sampled_modal_groups(omega, H, groups, *, hold_fs=None, **kwargs):
    """One modal model of all channels from fits of decoupled input groups.

    A structure whose test directions are dynamically decoupled (Str2's two
    horizontal directions and its twist in the Case-3 fixture) has modes
    that each excite from one group of inputs only; the sensors (cross-axis
    sensitivity, an offset accelerometer) may see several groups.  Each
    group's columns of ``H`` (all outputs) are fitted with
    :func:`fit_sampled_modal_auto` and the models are joined: the input
    weights ``b`` of a group's modes are zero on the other groups' inputs.

    Parameters
    ----------
    omega : (nf,) array
    H : (nf, ny, nu) array
    groups : sequence of (inputs, n_in_band, n_below, n_above)
        Input indices of each group (every input in at most one group) and
        its numbers of modes in, below and above the band.
    hold_fs : float, optional
    **kwargs
        Passed to :func:`fit_sampled_modal_auto` (e.g. ``band``).

    Returns
    -------
    ModalModel
        Modes ordered by group; ``info["groups"]`` lists each group's
        inputs, mode indices, ``cost`` and ``cost_free``.
    """
    w = as_frequency_grid(omega)
    A = as_frd_array(H, nf=w.size)
    nu = A.shape[2]
    groups = list(groups)
    if not groups:
        raise ValueError("groups is empty")
    seen, n = set(), 0
    cs, bs, fs, zs, info = [], [], [], [], []
    D = np.zeros(A.shape[1:])
    for k, grp in enumerate(groups):
        if not isinstance(grp, (tuple, list)) or len(grp) != 4:
            raise ValueError(f"groups[{k}] must be (inputs, n_in_band, n_below, n_above), got {grp!r}")
        ins = [int(j) for j in np.atleast_1d(grp[0])]
        if not ins or min(ins) < 0 or max(ins) >= nu or len(set(ins)) != len(ins) or seen & set(ins):
            raise ValueError(f"groups[{k}] inputs {ins} must be distinct indices of the {nu} inputs, "
                             "each in one group only")
        seen |= set(ins)
        m = fit_sampled_modal_auto(w, A[:, :, ins], grp[1], n_below=grp[2], n_above=grp[3], hold_fs=hold_fs,
                                   **kwargs)
        b = np.zeros((m.n_modes, nu))
        b[:, ins] = m.b
        cs.append(m.c)
        bs.append(b)
        fs.append(m.f)
        zs.append(m.zeta)
        D[:, ins] = m.residual
        info.append({"inputs": ins, "modes": list(range(n, n + m.n_modes)), "cost": m.info["cost"],
                     "cost_free": m.info["cost_free"], "nfev": m.info["nfev"]})
        n += m.n_modes
    return ModalModel(f=np.concatenate(fs), zeta=np.concatenate(zs), c=np.hstack(cs), b=np.vstack(bs),
                      residual=D, info={"method": "fit_sampled_modal_groups", "groups": info})

def append_models(models):
    """Block-diagonal union of ``(sys, port)`` pairs (e.g. the two directions
    of Str2, identified in separate experiments, 5.5.2).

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


def colocated_alpha(base, port_inputs, port_outputs):
    """Modal weights of a model with a calibrated colocated port (5.2).

    With ``c = s phi``, ``b = phi / s`` (mass-normalised ``phi``) the inverse
    modal mass is ``alpha = 1/s^2 = b_j / c_i`` for a colocated pair
    ``(j, i)``; per mode the pair with the largest ``|b_j c_i|`` is used.
    """
    _check_base(base)
    pi, po = [int(i) for i in port_inputs], [int(o) for o in port_outputs]
    if len(pi) != len(po) or not pi:
        raise ValueError("port_inputs and port_outputs must be non-empty and of equal length")
    prod = np.array([[base.b[m, j] * base.c[i, m] for j, i in zip(pi, po)] for m in range(base.n_modes)])
    k = np.argmax(np.abs(prod), axis=1)
    a = np.array([base.b[m, pi[k[m]]] / base.c[po[k[m]], m] for m in range(base.n_modes)])
    return a


def modified_frequency_start(f_base, f_estimates, max_shift=0.2):
    """Starting natural frequencies of the mass-modified structure (5.3.3).

    An attached mass only lowers natural frequencies; for each base mode
    the nearest automatic estimate (e.g. LSCF,
    :func:`cfs_support.identification.initial_estimates`) in
    ``[f (1 - max_shift), 1.001 f]`` is taken, else the base frequency.  A
    close pair that the estimates of the modified data do not resolve gets
    the same start for both modes; the LFT fit separates them.
    """
    fb = np.atleast_1d(np.asarray(f_base, float))
    fe = np.sort(np.atleast_1d(np.asarray(f_estimates, float)))
    if fb.size == 0 or not np.all(np.isfinite(fb)) or np.any(fb <= 0):
        raise ValueError("f_base must be positive finite frequencies")
    if not 0 < max_shift < 1:
        raise ValueError(f"max_shift must be in (0, 1), got {max_shift}")
    out = []
    for f in fb:
        c = fe[(fe <= 1.001 * f) & (fe >= (1 - max_shift) * f)]
        out.append(c[np.argmin(np.abs(c - f))] if c.size else f)
    return np.array(out)



# ----------------------------------------------------------------------------
# chapter-5 workflow helpers (Table 5.5, 5.5.4, Table 5.6, 5.6.3)
# ----------------------------------------------------------------------------
def frequencies_in_band(f, band=(0.5, 150.0)):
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
    lo, hi = _check_band(band)
    return fa[(fa >= lo) & (fa <= hi)]


def _check_band(band):
    try:
        lo, hi = (float(v) for v in band)
    except (TypeError, ValueError):
        raise ValueError(f"band must be a pair (lo, hi) of frequencies, got {band!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi)) or lo > hi:
        raise ValueError(f"band must be finite with lo <= hi, got {band!r}")
    return lo, hi


def modified_frequencies(base, weights, sensor_map):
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


def directional_attachment_model(models, weights, sensor_map, *, inputs=()):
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


def predict_directional_connection(P, p_port, models, weights, sensor_map, *, p_weights=None,
                                   check_weights=True, allow_unconverged=False, n_drop=None):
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


def prediction_frf(prediction, omega, inputs, outputs, hold_fs=None):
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


def prediction_mode_origins(prediction, weights_first, weights_second, *, n_extra_first=0, n_extra_second=0,
                            band=None, labels=("LSS", "Second")):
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


def predicted_mode_errors(prediction, reference, band=(0.3, 150.0)):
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


def static_port_inertance(model, weights, sensor=0):
    """Static port inertance of the residual term, ``alpha_res (c_x^r)^2`` (5.6.3, 5.7).

    ``c_x^r`` is the residual of ``model`` at output ``sensor`` (the port
    sensor) for its first input; the product is what the connection sees
    of the residual weight, independent of the gauge of ``c^r``.

    Returns
    -------
    float
    """
    _check_base(model)
    if not isinstance(weights, AttachmentWeights):
        raise TypeError("weights must be an AttachmentWeights")
    if not 0 <= int(sensor) < model.residual.shape[0]:
        raise ValueError(f"sensor must index the {model.residual.shape[0]} outputs, got {sensor}")
    return float(weights.alpha_res * float(model.residual[int(sensor), 0]) ** 2)


def weighed_mass_residual(model, weights, total_mass, sensor=0):
    """Residual weight from the structure's weighed mass, where the test cannot give it (5.7).

    A mass-modification test identifies ``alpha_res`` only if the added
    mass changes the quasi-static response; a fixture that holds the port
    kinematically (Case 2's threaded rod at mass #1, 5.5.2) hides it, and
    the fitted value is noise - of either sign, and a negative one predicts
    unstable poles of a passive system (5.7).  The one quasi-static fact an
    experimenter always has is the structure's total mass: below its modes
    a free body's translational inertance is ``1/M``.  This sets
    ``alpha_res`` so that the static port inertance ``alpha_res (c_x^r)^2``
    (:func:`static_port_inertance`) equals ``mass_unit / total_mass``
    (rotations at the port are ignored: the rigid-body line of a point
    force at the centre of mass).

    Parameters
    ----------
    model : ModalModel
        The identified model (single-input, with a residual at ``sensor``).
    weights : AttachmentWeights
    total_mass : float
        Weighed mass of the structure (kg).
    sensor : int
        The port sensor (residual row).

    Returns
    -------
    AttachmentWeights
        A copy with the new ``alpha_res`` (flagged identifiable: its value
        now comes from the scale) and a note in ``warnings``.
    """
    _check_base(model)
    if not isinstance(weights, AttachmentWeights):
        raise TypeError("weights must be an AttachmentWeights")
    M = _check_mass(total_mass, "total_mass")
    if not 0 <= int(sensor) < model.residual.shape[0]:
        raise ValueError(f"sensor must index the {model.residual.shape[0]} outputs, got {sensor}")
    rx = float(model.residual[int(sensor), 0])
    if rx == 0:
        raise ValueError(f"the model has no residual at sensor {sensor}: alpha_res has no port term to set")
    ar = weights.mass_unit / M / rx ** 2
    note = (f"alpha_res = {ar:.4g} at {weights.location!r} from the weighed mass {M:g} kg (static port inertance "
            f"1/M), replacing the fitted {weights.alpha_res:.4g}")
    return dataclasses.replace(weights, alpha_res=float(ar), alpha_res_std=np.nan, alpha_res_identifiable=True,
                               warnings=list(weights.warnings) + [note])


def improvement_start(models, weights, *, direction=0, mode=0, sensor=0, passive=True):
    """Start vector of the a posteriori improvement of 5.6.3 (see :func:`improvement_variant`).

    ``x0 = (alpha_res (c_x^r)^2 of each direction, f_mode of direction
    ``direction``, 1)``; with ``passive`` the inertances are clipped to
    ``>= 0`` (the nearest passive point: a negative residual weight
    predicts unstable poles, 5.7).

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


def improvement_variant(models, weights, x, *, direction=0, mode=0, sensor=0):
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
