"""Modal weights from a mass-modification test (thesis 5.2, 5.3.3, 5.7; Fig. 5.1, Tables 5.3, 5.5).

One reader's question: *how are the modal weights ``alpha^(m)`` (and the
residual weight ``alpha^(res)``) that a connection needs identified from a
test with a known mass attached?*  With ``b_attach = alpha c_attach`` (the
modal assumption of 5.3.3) a structure identified without a force at its
connection point gets synthesised input weights there:

* the attachment-point output weights from the sensor geometry
  (:func:`sensor_map_at_point`, :func:`attachment_weights`);
* the mass-modified FRF of Fig. 5.1 (:func:`attach_mass_frd`, with the
  residual terms of 5.7 :func:`attach_mass_frd_with_residual`);
* the partial identification itself: :func:`identify_modal_weights` (the
  LFT fit of ``alpha`` with the base model held) and
  :func:`identify_attachment_weights` (at a named port, with the residual
  weight ``alpha^(res)`` and its standard error, and sampled-data
  measurements);
* the normalisations and scale facts of 5.3.3 / 5.7: the mass-ratio
  normalisation (:func:`mass_ratio_normalisation`), the static port
  inertance (:func:`static_port_inertance`), the residual weight from the
  weighed mass (:func:`weighed_mass_residual`), the weights of a calibrated
  colocated port (:func:`colocated_alpha`), the starting frequencies of the
  modified structure (:func:`modified_frequency_start`).

The connection that uses the weights is :mod:`cfs_support.connection`.
"""
from __future__ import annotations

import dataclasses
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike
from scipy.optimize import least_squares, linear_sum_assignment
from tqdm import tqdm

from .frf_model import hold_terms
from .identification import fit_modal
from .modal import ModalModel, modal_factor
from .validation import as_finite_matrix, as_frd_data, as_frequency_grid

__all__ = [
    "sensor_map_at_point",
    "attachment_weights",
    "attach_mass_frd",
    "attach_mass_frd_with_residual",
    "ModalWeightResult",
    "identify_modal_weights",
    "NON_POSITIVE_WEIGHTS",
    "AttachmentWeights",
    "identify_attachment_weights",
    "mass_ratio_normalisation",
    "static_port_inertance",
    "weighed_mass_residual",
    "colocated_alpha",
    "modified_frequency_start",
    "check_inertance_base",
    "residual_port_weights",
    "exact_modal_weights",
    "inverse_modal_masses",
]

_DIRS = ("x", "y", "theta")


# ----------------------------------------------------------------------------
# geometry
# ----------------------------------------------------------------------------
def sensor_map_at_point(sensors: Sequence[dict], platform: int, point: ArrayLike = (0.0, 0.0),
                        directions: str | Sequence[str] = _DIRS) -> np.ndarray:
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
# the mass-attachment LFT and the fit of alpha (5.3.3, Fig. 5.1)
# ----------------------------------------------------------------------------
def _attach_terms(base, w, c_attach, alpha):
    Q = modal_factor(w, base.f, base.zeta, base.form)  # (nf, M)
    cx = c_attach
    T = base.frd(w)
    Af = base.actuator_factors(w)
    ca = base.c * alpha[None, :]  # (ny, M)
    Tix = np.einsum("km,im,xm->kix", Q, ca, cx, optimize=True)
    Txj = np.einsum("km,xm,mj->kxj", Q, cx, base.b, optimize=True) * Af[:, None, :]
    Txx = np.einsum("km,xm,ym,m->kxy", Q, cx, cx, alpha, optimize=True)
    return Q, T, Tix, Txj, Txx


def _check_attach(base, c_attach, m_hat):
    if not isinstance(base, ModalModel):
        raise TypeError("base must be a ModalModel")
    cx = np.atleast_2d(np.asarray(c_attach, float))
    cx = as_finite_matrix(cx, name="c_attach", shape=(None, base.n_modes))
    nd = cx.shape[0]
    mh = np.asarray(m_hat, float)
    if mh.ndim == 0:
        mh = mh * np.eye(nd)
    mh = as_finite_matrix(mh, name="m_hat", shape=(nd, nd))
    return cx, mh


def attachment_weights(base: ModalModel, sensor_map: ArrayLike) -> np.ndarray:
    """Output weights at the attachment point from the sensor geometry (5.3.3).

    ``c_attach = sensor_map @ base.c``: row ``x`` of ``sensor_map`` (nd x ny)
    combines the sensors into an artificial sensor along direction ``x`` at
    the attachment point (as in the plate-at-the-end-of-the-beam example of
    Chapter 4).

    Parameters
    ----------
    base : ModalModel
    sensor_map : (nd, ny) array_like

    Returns
    -------
    (nd, M) array
    """
    if not isinstance(base, ModalModel):
        raise TypeError("base must be a ModalModel")
    S = as_finite_matrix(sensor_map, name="sensor_map", shape=(None, base.ny))
    return S @ base.c


def attach_mass_frd(base: ModalModel, omega: ArrayLike, c_attach: ArrayLike, alpha: ArrayLike,
                    m_hat: float | ArrayLike) -> np.ndarray:
    """FRF of the base structure with a known mass attached (Fig. 5.1, 5.3.3).

    ``T_mod = T + T_ix K (I - T_xx K)^-1 T_xj`` with ``K = -m_hat`` and, per
    attachment direction ``x``, ``T_ix = sum_m c_i c_x alpha Q``,
    ``T_xj = sum_m c_x b_j Q`` (times the actuator factor of input ``j``),
    ``T_xx = sum_m c_x c_x alpha Q`` (``b_attach = alpha c_attach``).
    Written with vectorised numpy (batched solve per frequency).

    Parameters
    ----------
    base : ModalModel
        Identified model of the unmodified structure.
    omega : (nf,) array
    c_attach : (nd, M) array
        Output weights of (artificial) sensors at the attachment point, one
        row per direction of motion.
    alpha : (M,) array
        Modal weights.
    m_hat : float or (nd, nd) array
        Attached mass (scalar: the same in every direction).

    Returns
    -------
    (nf, ny, nu) complex array
    """
    w = as_frequency_grid(omega)
    cx, mh = _check_attach(base, c_attach, m_hat)
    a = np.atleast_1d(np.asarray(alpha, float))
    if a.shape != (base.n_modes,) or not np.all(np.isfinite(a)):
        raise ValueError(f"alpha must hold {base.n_modes} finite modal weights, got shape {a.shape}")
    _, T, Tix, Txj, Txx = _attach_terms(base, w, cx, a)
    K = -mh
    nd = cx.shape[0]
    S = np.eye(nd)[None] - Txx @ K[None]
    _check_nonsingular(S)
    return T + Tix @ K[None] @ np.linalg.solve(S, Txj)


def _check_nonsingular(S):
    c = np.linalg.cond(S)
    if not np.all(np.isfinite(c)) or np.max(c) > 1e14:
        k = int(np.argmax(np.where(np.isfinite(c), c, np.inf)))
        raise ValueError(f"singular term I - T_xx(-m_hat) at frequency index {k} in the mass-attachment LFT")


def _alpha_from_frequencies(base, cx, mh, f_mod, free):
    """Modal weights whose mass-loaded undamped frequencies equal ``f_mod`` (5.3.3).

    Modes not in ``free`` keep ``alpha = 1``.
    """
    M = base.n_modes
    G = cx.T @ mh @ cx  # (M, M): C_x^T m_hat C_x
    Om2 = np.diag(base.f**2)
    o = np.argsort(base.f)
    # first-order start, mode by mode: f_mod^2 = f^2 / (1 + alpha G_mm)
    g = np.maximum(np.diag(G), 1e-300)
    fm = np.empty(M)
    fm[o] = f_mod
    a_start = np.clip((base.f**2 / fm**2 - 1) / g, 1e-8 / g, None)
    a_start[~free] = 1.0
    if not np.any(free):
        return a_start

    def alpha_of(la):
        a = np.ones(M)
        a[free] = np.exp(la)
        return a

    def resid(la):
        Ma = np.eye(M) + alpha_of(la)[:, None] * G
        ev = np.sort(np.real(sla.eigvals(Om2, Ma)))
        return np.sqrt(np.clip(ev, 0, None)) / f_mod - 1

    sol = least_squares(resid, np.log(a_start[free]), method="trf", xtol=1e-14, ftol=1e-14, gtol=1e-14,
                        max_nfev=200)
    return alpha_of(sol.x)


#: What :func:`identify_modal_weights` says of a converged fit with a fitted weight ``<= 0``.
NON_POSITIVE_WEIGHTS = "non-positive modal weights for modes"


@dataclass
class ModalWeightResult:
    """Outcome of :func:`identify_modal_weights`.

    Attributes
    ----------
    alpha : (M,) array
        Modal weights ``alpha^(m)`` (5.3.3).
    converged : bool
    message : str
    error : float
        ``sum |T_mod - H_mod|^2`` of the fit.
    error_unmodified : float
        Same error for the base model without the mass (what the mass
        explains is the difference).
    n_iter : int
    wall_time : float
    identifiable : (M,) bool array
        Modes whose ``alpha`` was fitted (the others were held, see
        ``shift_tol``).
    """

    alpha: np.ndarray
    converged: bool
    message: str
    error: float
    error_unmodified: float
    n_iter: int
    wall_time: float
    identifiable: np.ndarray = None

    @property
    def relative_error(self) -> float:
        """``error / error_unmodified``."""
        return self.error / self.error_unmodified if self.error_unmodified > 0 else np.inf


def identify_modal_weights(
    base: ModalModel,
    omega: ArrayLike,
    H_modified: ArrayLike,
    c_attach: ArrayLike,
    m_hat: float | ArrayLike,
    *,
    alpha0: ArrayLike | None = None,
    f_modified: ArrayLike | None = None,
    shift_tol: float = 1e-4,
    fixed_modes: Sequence[int] | None = None,
    max_nfev: int = 200,
    max_relative_error: float = 0.1,
    strict: bool = False,
    progress: bool = True,
) -> ModalWeightResult:
    """Partial identification of the modal weights ``alpha^(m)`` (5.3.3, Fig. 5.1).

    The base model is held fixed; ``alpha`` (one per mode, with
    ``b_attach = alpha c_attach``) is fitted by trust-region least squares
    (analytic Jacobian) so that :func:`attach_mass_frd` matches the measured
    FRF of the structure with the known mass ``m_hat`` attached.

    Starting values (without ``alpha0``): the natural frequencies of the
    modified structure are identified from ``H_modified`` (:func:`cfs_support.identification.fit_modal`,
    or given as ``f_modified``), and ``alpha`` is chosen so that the
    undamped modal equations with the attached mass,
    ``(I + diag(alpha) C_x^T m_hat C_x) q'' + diag(f^2) q = 0``, have those
    frequencies (modes paired in frequency order; the attached mass only
    lowers frequencies).  This start is needed: for lightly damped modes the
    frequency shifts are many half-power bandwidths, and the FRF error is
    far from convex in ``alpha`` (a first-order small-mass start fails on
    Table 5.1's Structure I).  Physically ``alpha = 1/s^2 > 0`` when
    ``c = s phi`` for mass-normalised modes ``phi``, so ``alpha`` is
    searched as ``log alpha`` in that step.

    The fit is *converged* if the optimiser met a tolerance and the fitted
    error is below ``max_relative_error`` times the error of the unmodified
    base model (i.e. the mass effect is explained).  Otherwise a
    ``RuntimeWarning`` is issued, or a ``RuntimeError`` raised if ``strict``.
    A converged fit with a non-positive fitted weight also warns (and says
    so in ``message``): a modal weight is an inverse modal mass, so the
    fit explained the data with a model of the modification that is not a
    mass -- e.g. a test mass whose weight also stiffens a hanging structure
    (05b), which a loaded mode can absorb as a negative weight.

    Parameters
    ----------
    base : ModalModel
        Identified model of the unmodified structure.
    omega : (nf,) array
    H_modified : (nf, ny, nu) array
        Measured FRF with the mass attached.
    c_attach : (nd, M) array
        Attachment-point output weights per direction (from the sensor
        geometry, or rows of ``base.c`` if a sensor sits there).
    m_hat : float or (nd, nd) array
        The known attached mass.
    alpha0 : (M,) array, optional
        Starting modal weights.
    f_modified : (M,) array, optional
        Natural frequencies of the modified structure (else identified).
    shift_tol : float
        Modes whose natural frequency moved by less than this fraction (or
        with ``c_attach`` zero) are not identifiable from the experiment
        (e.g. torsional modes under a mass at the centre, 5.3.3); their
        ``alpha`` is held at 1 (or ``alpha0``) and flagged in
        ``result.identifiable``.
    fixed_modes : sequence of int, optional
        Further modes whose ``alpha`` is held.
    max_relative_error : float
        Convergence requires ``error <= max_relative_error * error_unmodified``.
    strict : bool
        Raise ``RuntimeError`` instead of warning when not converged.

    Returns
    -------
    ModalWeightResult
    """
    t0 = time.perf_counter()
    cx, mh = _check_attach(base, c_attach, m_hat)
    w, Hm = as_frd_data(omega, H_modified, shape=(base.ny, base.nu), name="H_modified")
    M = base.n_modes
    if 2 * w.size * base.ny * base.nu < M:
        raise ValueError(f"more modal weights ({M}) than real data points")
    K = -mh
    nd = cx.shape[0]
    T = base.frd(w)
    err_unmod = float(np.sum(np.abs(T - Hm) ** 2))
    Q = modal_factor(w, base.f, base.zeta, base.form)
    Af = base.actuator_factors(w)
    Txj = np.einsum("km,xm,mj->kxj", Q, cx, base.b, optimize=True) * Af[:, None, :]
    # dT_ix/dalpha_m = Q_m c_im c_xm ; dT_xx/dalpha_m = Q_m c_xm c_ym
    Pix = np.einsum("km,im,xm->mkix", Q, base.c, cx, optimize=True)
    Pxx = np.einsum("km,xm,ym->mkxy", Q, cx, cx, optimize=True)
    g = np.einsum("xm,xy,ym->m", cx, mh, cx)
    free = np.abs(g) > 1e-12 * np.max(np.abs(g)) if np.any(g != 0) else np.zeros(M, bool)
    if alpha0 is None:
        if f_modified is None:
            fm = fit_modal(w, Hm, M, form=base.form, residual="full" if base.form == "inertance" else "none",
                           actuator_inputs=base.actuator_inputs, actuator_poles=base.actuator_poles,
                           actuator_gain=base.actuator_gain, allow_unstable=True, progress=False).model.f
        else:
            fm = np.atleast_1d(np.asarray(f_modified, float))
            if fm.shape != (M,) or not np.all(np.isfinite(fm)) or np.any(fm <= 0):
                raise ValueError(f"f_modified must hold {M} positive finite frequencies")
        fm = np.sort(fm)
        shift = np.empty(M)
        shift[np.argsort(base.f)] = np.abs(1 - fm / np.sort(base.f))
        free &= shift >= shift_tol
        a0 = _alpha_from_frequencies(base, cx, mh, fm, free)
    else:
        a0 = np.atleast_1d(np.asarray(alpha0, float))
        if a0.shape != (M,) or not np.all(np.isfinite(a0)):
            raise ValueError(f"alpha0 must hold {M} finite modal weights")
    if fixed_modes is not None:
        free[np.asarray(fixed_modes, int)] = False
    if not np.any(free):
        raise ValueError("no modal weight is identifiable: the attached mass does not load any mode "
                         "(c_attach is zero or no natural frequency moved)")
    bar = tqdm(total=max_nfev, desc="modal weights", disable=not progress, leave=False)
    hist = []

    idx = np.flatnonzero(free)

    def full_alpha(af):
        a = a0.copy()
        a[idx] = af
        return a

    def parts(a):
        a = full_alpha(a)
        Tix = np.einsum("mkix,m->kix", Pix, a)
        Txx = np.einsum("mkxy,m->kxy", Pxx, a)
        S = np.eye(nd)[None] - Txx @ K[None]
        Sinv_Txj = np.linalg.solve(S, Txj)
        return Tix, Txx, S, Sinv_Txj

    def fun(a):
        Tix, _, S, SiT = parts(a)
        E = T + Tix @ K[None] @ SiT - Hm
        return np.concatenate([E.real.ravel(), E.imag.ravel()])

    def jac(a):
        Tix, _, S, SiT = parts(a)
        L = Tix @ K[None]  # (nf, ny, nd)
        LSi = np.linalg.solve(np.swapaxes(S, 1, 2), np.swapaxes(L, 1, 2))
        LSi = np.swapaxes(LSi, 1, 2)  # L S^-1
        J = np.empty((w.size, base.ny, base.nu, idx.size), complex)
        for n, m in enumerate(idx):
            J[..., n] = Pix[m] @ K[None] @ SiT + LSi @ (Pxx[m] @ K[None]) @ SiT
        bar.update(1)
        r = fun(a)
        hist.append(float(r @ r))
        bar.set_postfix(error=f"{hist[-1]:.4g}")
        return np.vstack([J.real.reshape(-1, idx.size), J.imag.reshape(-1, idx.size)])

    try:
        sol = least_squares(fun, a0[idx], jac=jac, method="trf", x_scale="jac", ftol=1e-14, xtol=1e-14,
                            gtol=1e-14, max_nfev=max_nfev)
        alpha, status, msg = sol.x, sol.status, sol.message
    except KeyboardInterrupt:
        alpha, status, msg = a0[idx], -2, "interrupted by user (KeyboardInterrupt)"
    except np.linalg.LinAlgError as exc:
        alpha, status, msg = a0[idx], -3, f"singular term I - T_xx(-m_hat) during the fit ({exc})"
    finally:
        bar.close()
    r = fun(alpha)
    alpha = full_alpha(alpha)
    err = float(r @ r)
    ok = status > 0 and np.all(np.isfinite(alpha)) and err <= max_relative_error * err_unmod
    message = f"least_squares: {msg}; error {err:.4g} vs {err_unmod:.4g} without the mass model"
    if not ok:
        message = "modal-weight fit did NOT converge: " + message
        if strict:
            raise RuntimeError(message)
        warnings.warn(message, RuntimeWarning, stacklevel=2)
    elif np.any(alpha[free] <= 0):
        message += (f"; {NON_POSITIVE_WEIGHTS} {np.flatnonzero(free & (alpha <= 0)).tolist()}: a modal weight is "
                    "an inverse modal mass (> 0), so the data are not those of a pure mass added (Fig. 5.1)")
        warnings.warn(message, RuntimeWarning, stacklevel=2)
    return ModalWeightResult(alpha=alpha, converged=bool(ok), message=message, error=err,
                             error_unmodified=err_unmod, n_iter=len(hist), wall_time=time.perf_counter() - t0,
                             identifiable=free.copy())


# ----------------------------------------------------------------------------
# at a port: alpha and alpha_res (5.3.3, 5.7)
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


def check_inertance_base(base: ModalModel) -> None:
    """Check that ``base`` is a :class:`ModalModel` with acceleration outputs, as a mass attachment needs.

    Raises
    ------
    TypeError
        Not a ModalModel.
    ValueError
        Not of form ``'inertance'``.
    """
    if not isinstance(base, ModalModel):
        raise TypeError(f"base must be a ModalModel, got {type(base).__name__}")
    if base.form != "inertance":
        raise ValueError("the mass attachment needs acceleration outputs (form='inertance'), "
                         f"got form={base.form!r}")


def residual_port_weights(base: ModalModel, S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Residual output weights of a single-input base at its sensors and at a port (5.7).

    For a single-input model the residual is the rank-one ``c^r b^r`` with
    ``b^r = 1``, so its column is ``c^r``.

    Parameters
    ----------
    base : ModalModel
        Single-input model.
    S : (nd, ny) array
        Port sensor map.

    Returns
    -------
    c_r : (ny,) array
        Residual output weights of the sensors.
    c_xr : (nd,) array
        ``S c^r``: those of the port directions.

    Raises
    ------
    ValueError
        ``base`` has more than one input.
    """
    if base.nu != 1:
        raise ValueError("a residual modal weight alpha_res needs a single-input base model "
                         f"(rank-one residual b^r c^r with b^r = 1), got {base.nu} inputs")
    r = base.residual[:, 0]
    return r, S @ r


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


def attach_mass_frd_with_residual(base: ModalModel, omega: ArrayLike, S: ArrayLike, alpha: ArrayLike,
                                  alpha_res: float, m_hat: float | ArrayLike) -> np.ndarray:
    """FRF of the base with a known mass attached at a port, with the residual weight of 5.7 (Fig. 5.1).

    As :func:`attach_mass_frd` with ``c_attach = S base.c``, plus, for a
    single-input base, the residual terms ``T_ix^r = alpha_res c_i^r c_x^r``,
    ``T_xj^r = c_x^r`` and ``T_xx^r = alpha_res c_x^r c_x^r``
    (:func:`residual_port_weights`).

    Parameters
    ----------
    base : ModalModel
        Inertance model of the unmodified structure.
    omega : (nf,) array_like
        Frequencies, rad/s.
    S : (nd, ny) array_like
        Port sensor map.
    alpha : (M,) array_like
        Modal weights.
    alpha_res : float
        Residual modal weight (ignored for a multi-input base).
    m_hat : float or (nd,) array_like
        Attached mass (scalar) or one generalised mass per direction.

    Returns
    -------
    (nf, ny, nu) complex array
    """
    check_inertance_base(base)
    w = as_frequency_grid(omega)
    S = as_finite_matrix(np.atleast_2d(S), name="S", shape=(None, base.ny))
    alpha = np.asarray(alpha, float)
    if alpha.shape != (base.n_modes,) or not np.all(np.isfinite(alpha)):
        raise ValueError(f"alpha must hold {base.n_modes} finite modal weights, got shape {alpha.shape}")
    cx = S @ base.c
    Q = modal_factor(w, base.f, base.zeta, base.form)
    T = base.frd(w)
    Af = base.actuator_factors(w)
    r, rx = residual_port_weights(base, S) if base.nu == 1 else (None, None)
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


def identify_attachment_weights(base: ModalModel, omega: ArrayLike, H_modified: ArrayLike, ports: dict,
                                location: str, mass: float | ArrayLike, *, mass_unit: float = 1.0,
                                fit_residual: bool = False, max_relative_error: float = 0.1,
                                hold_fs: float | None = None, hold_iterations: int = 3, progress: bool = False,
                                **kwargs) -> AttachmentWeights:
    """Partial identification of ``alpha^(m)`` (and ``alpha^(res)``) at a port (5.3.3, 5.7).

    Calls :func:`identify_modal_weights` for the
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
        :func:`cfs_support.frf_model.sampled_frd`, ``T^ZOH = Z T + (A^ZOH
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
    check_inertance_base(base)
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
    w, Hm = as_frd_data(omega, H_modified, shape=(base.ny, base.nu), name="H_modified")
    cx = S @ base.c
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        if hold_fs is None:
            r = identify_modal_weights(base, w, Hm, cx, _mass_matrix(m, cx.shape[0]),
                                       max_relative_error=max_relative_error, progress=progress, **kwargs)
        else:
            Z, Kh = hold_terms(base, w, hold_fs)
            a_prev, kw = None, dict(kwargs)
            for _ in range(max(1, int(hold_iterations))):
                Sinf = _static_limit(base, cx, np.ones(base.n_modes) if a_prev is None else a_prev, m,
                                     modal=a_prev is not None)
                Hc = (Hm - Kh[:, None, :] * Sinf[None]) / Z[:, None, None]
                r = identify_modal_weights(base, w, Hc, cx, _mass_matrix(m, cx.shape[0]),
                                           max_relative_error=max_relative_error, progress=progress, alpha0=a_prev,
                                           **kw)
                a_prev = r.alpha
                kw.pop("f_modified", None)
    # the non-positive weights are reported below, with the location, for the final weights only
    msgs = [str(c.message) for c in caught if ("did NOT converge" not in str(c.message) or hold_fs is None)
            and NON_POSITIVE_WEIGHTS not in str(c.message)]
    res_std = np.nan
    if hold_fs is not None and not r.converged:
        msgs.append(r.message)
    alpha, alpha_res, converged, message = r.alpha, 0.0, r.converged, r.message
    rel = r.relative_error
    if fit_residual:
        residual_port_weights(base, S)
        free = np.asarray(r.identifiable, bool)
        err0 = float(np.sum(np.abs(base.frd(w) - Hm) ** 2))

        def resid(x):
            a = alpha.copy()
            a[free] = x[:-1]
            E = attach_mass_frd_with_residual(base, w, S, a, x[-1], m) - Hm
            return np.concatenate([E.real.ravel(), E.imag.ravel()])

        x0 = np.concatenate([alpha[free], [0.0]])
        r_, rx_ = residual_port_weights(base, S)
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
        r_, rx_ = residual_port_weights(base, S)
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


def mass_ratio_normalisation(weights: AttachmentWeights, reference_mass_unit: float) -> AttachmentWeights:
    """Re-express modal weights in the mass unit of the other structure (5.3.3).

    The thesis: "different masses may be used on the different systems, but
    ... the relationships between the mass sizes must be known. The relation
    is used for a normalization which involves multiplying all the modal
    weight parameters on one structure by the ratio of the two masses used."
    A fit with the test mass as the unit gives ``alpha' = alpha_phys
    mass_unit``; in the unit ``reference_mass_unit`` the weights are
    ``alpha' reference_mass_unit / mass_unit`` (the same for ``alpha_res``).

    Parameters
    ----------
    weights : AttachmentWeights
    reference_mass_unit : float
        The mass unit (kg) to re-express the weights in.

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
# scale facts and starting values (5.2, 5.3.3, 5.7)
# ----------------------------------------------------------------------------
def static_port_inertance(model: ModalModel, weights: AttachmentWeights, sensor: int = 0) -> float:
    """Static port inertance of the residual term, ``alpha_res (c_x^r)^2`` (5.6.3, 5.7).

    ``c_x^r`` is the residual of ``model`` at output ``sensor`` (the port
    sensor) for its first input; the product is what the connection sees
    of the residual weight, independent of the gauge of ``c^r``.

    Parameters
    ----------
    model : ModalModel
        Single-input inertance model with a residual.
    weights : AttachmentWeights
    sensor : int
        The port sensor (residual row).

    Returns
    -------
    float
    """
    check_inertance_base(model)
    if not isinstance(weights, AttachmentWeights):
        raise TypeError("weights must be an AttachmentWeights")
    if not 0 <= int(sensor) < model.residual.shape[0]:
        raise ValueError(f"sensor must index the {model.residual.shape[0]} outputs, got {sensor}")
    return float(weights.alpha_res * float(model.residual[int(sensor), 0]) ** 2)


def weighed_mass_residual(model: ModalModel, weights: AttachmentWeights, total_mass: float,
                          sensor: int = 0) -> AttachmentWeights:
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
    check_inertance_base(model)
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


def colocated_alpha(base: ModalModel, port_inputs: Sequence[int], port_outputs: Sequence[int]) -> np.ndarray:
    """Modal weights of a model with a calibrated colocated port (5.2).

    With ``c = s phi``, ``b = phi / s`` (mass-normalised ``phi``) the inverse
    modal mass is ``alpha = 1/s^2 = b_j / c_i`` for a colocated pair
    ``(j, i)``; per mode the pair with the largest ``|b_j c_i|`` is used.

    Parameters
    ----------
    base : ModalModel
        Inertance model with the port's forces and sensors.
    port_inputs, port_outputs : sequence of int
        Colocated input/output pairs, in corresponding order.

    Returns
    -------
    (M,) array
    """
    check_inertance_base(base)
    pi, po = [int(i) for i in port_inputs], [int(o) for o in port_outputs]
    if len(pi) != len(po) or not pi:
        raise ValueError("port_inputs and port_outputs must be non-empty and of equal length")
    prod = np.array([[base.b[m, j] * base.c[i, m] for j, i in zip(pi, po)] for m in range(base.n_modes)])
    k = np.argmax(np.abs(prod), axis=1)
    a = np.array([base.b[m, pi[k[m]]] / base.c[po[k[m]], m] for m in range(base.n_modes)])
    return a


def modified_frequency_start(f_base: ArrayLike, f_estimates: ArrayLike, max_shift: float = 0.2,
                             max_rise: float = 0.02) -> np.ndarray:
    """Starting natural frequencies of the mass-modified structure (5.3.3).

    An attached mass lowers natural frequencies; on a hanging structure its
    weight also raises the bays' tension, which can lift a mode slightly
    (Table 5.5's torsion modes).  Each base mode ``f`` may take an automatic
    estimate (e.g. LSCF, :func:`cfs_support.initial_estimation.initial_estimates`)
    in ``[f (1 - max_shift), f (1 + max_rise)]``.  Base modes and estimates
    are paired one to one, minimising the total ``log(f_est / f)**2`` (a
    convex cost, so the pairing keeps the frequency order)
    (:func:`scipy.optimize.linear_sum_assignment`): with each mode taking
    its own nearest estimate, both modes of a close pair would take the
    same (upper) estimate when the lower one is farther than the gap.  A
    mode left without an estimate takes the nearest one in its window - a
    close pair that the estimates of the modified data do not resolve gets
    the same start for both modes, and the LFT fit separates them - else
    its base frequency.

    Parameters
    ----------
    f_base : (M,) array_like
        Natural frequencies of the base (unmodified) model.
    f_estimates : array_like
        Frequencies estimated from the modified data (any number).
    max_shift : float
        Largest relative drop accepted, in (0, 1).
    max_rise : float
        Largest relative rise accepted, in [0, 1).

    Returns
    -------
    (M,) array
        A start for each base mode, in the order of ``f_base``.
    """
    fb = np.atleast_1d(np.asarray(f_base, float))
    fe = np.sort(np.atleast_1d(np.asarray(f_estimates, float)))
    if fb.size == 0 or not np.all(np.isfinite(fb)) or np.any(fb <= 0):
        raise ValueError("f_base must be positive finite frequencies")
    if fe.size and (not np.all(np.isfinite(fe)) or np.any(fe <= 0)):
        raise ValueError("f_estimates must be positive finite frequencies")
    if not 0 < max_shift < 1:
        raise ValueError(f"max_shift must be in (0, 1), got {max_shift}")
    if not 0 <= max_rise < 1:
        raise ValueError(f"max_rise must be in [0, 1), got {max_rise}")
    out = fb.copy()
    if fe.size == 0:
        return out
    inside = (fe[None, :] <= (1 + max_rise) * fb[:, None]) & (fe[None, :] >= (1 - max_shift) * fb[:, None])
    dist = np.abs(np.log(fe[None, :] / fb[:, None]))
    big = 1e6
    rows, cols = linear_sum_assignment(np.where(inside, dist ** 2, big))   # convex cost: keeps the order
    taken = np.zeros(fb.size, bool)
    for r, c in zip(rows, cols):
        if inside[r, c]:
            out[r] = fe[c]
            taken[r] = True
    for r in np.flatnonzero(~taken):
        c = np.flatnonzero(inside[r])
        if c.size:
            out[r] = fe[c[np.argmin(dist[r, c])]]
    return out


# ----------------------------------------------------------------------------
# modal weights as inverse modal masses (5.4, 5.7)
# ----------------------------------------------------------------------------
def exact_modal_weights(M: ArrayLike, K: ArrayLike, gauge_dof: int = 0) -> np.ndarray:
    """The modal weights ``alpha^(m) = 1 / (phi_x^(m))^2`` of a known structure, in the gauge ``b_x = 1`` (5.4).

    With mass-normalised mode shapes ``phi^(m)`` (``phi^T M phi = 1``) a fit
    normalised to unit input weight at ``gauge_dof`` has ``c^(m) =
    phi^(m) / phi_x^(m)``, so ``alpha^(m) = 1 / (c^(m)T M c^(m)) = 1 /
    (phi_x^(m))^2``: the modal mass of the shape scaled to 1 at
    ``gauge_dof``.  From the true ``M``, ``K`` this is a truth reference for
    the identified weights of Table 5.3 (the thesis's values imply the gauge
    ``b_1 = 1``).

    Parameters
    ----------
    M, K : (n, n) array_like
        Symmetric mass (positive definite) and stiffness matrices.
    gauge_dof : int
        The degree of freedom whose input weight is 1.

    Returns
    -------
    (n,) array
        One weight per mode, modes in increasing frequency
        (:func:`scipy.linalg.eigh`).

    Raises
    ------
    ValueError
        Bad matrices, an out-of-range ``gauge_dof``, or a mode with no
        motion at ``gauge_dof`` (no finite weight in that gauge).
    """
    M = as_finite_matrix(M, "M")
    n = M.shape[0]
    if M.shape != (n, n):
        raise ValueError(f"M must be square, got shape {M.shape}")
    K = as_finite_matrix(K, "K", shape=(n, n))
    if not 0 <= int(gauge_dof) < n:
        raise ValueError(f"gauge_dof must be in 0..{n - 1}, got {gauge_dof}")
    try:
        phi = sla.eigh(K, M)[1]                # mass-normalised, columns by frequency
    except np.linalg.LinAlgError:
        raise ValueError("M must be positive definite (the generalised eigenproblem failed)") from None
    if np.any(phi[int(gauge_dof)] == 0):
        raise ValueError(f"a mode has no motion at gauge_dof={gauge_dof}: its weight is undefined in that gauge")
    return 1 / phi[int(gauge_dof)] ** 2


def inverse_modal_masses(c: ArrayLike, M: ArrayLike) -> np.ndarray:
    """``1 / (c^(m)T M c^(m))`` for each column of output weights ``c`` (5.7).

    The thesis's observation of 5.7 that the modal weights "are really like
    inverses of the modal masses": for an identified model whose output
    weights carry the mode shapes, ``alpha^(m) = 1 / (c^(m)T M c^(m))``.

    Parameters
    ----------
    c : (n, m) array_like
        Output weights at the ``n`` degrees of freedom, one column per mode.
    M : (n, n) array_like
        Mass matrix.

    Returns
    -------
    (m,) array

    Raises
    ------
    ValueError
        Mismatched or non-finite arrays, or a zero modal mass.
    """
    c = as_finite_matrix(c, "c")
    M = as_finite_matrix(M, "M", shape=(c.shape[0], c.shape[0]))
    mm = np.einsum("im,ij,jm->m", c, M, c)
    if np.any(mm == 0):
        raise ValueError("a mode has zero modal mass c^T M c")
    return 1 / mm
