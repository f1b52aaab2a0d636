"""Initial estimates of a modal model from measured FRFs (thesis 3.2.4, 3.5.2).

One reader's question: *where does a modal fit start?*  The thesis chose
its starting estimates by hand from "plots of magnitude" (3.5.2); here they
are automatic:

* peak picking on the RMS sum over channels with half-power dampings
  (:func:`peak_pick`), and the stepped-sine zoom that resolves lightly
  damped peaks (:func:`refine_resonance_grid`);
* a least-squares complex-frequency (LSCF) common-denominator fit with a
  stabilisation check (:func:`lscf_poles`), and its poly-reference form
  with a matrix denominator (:func:`plscf_poles`) that separates close modes
  the inputs excite differently; the stabilisation diagram of either
  (:func:`stabilisation`);
* a check of the stated response form against the data (:func:`check_form`);
* linear least squares for the residues at fixed poles (:func:`fit_residues`)
  and their rank-one split into output and input weights
  (:func:`rank_one_split`);
* all of it combined in :func:`initial_estimates`.

The fitters that start from these estimates are in
:mod:`cfs_support.identification`.
"""
from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike
from tqdm import tqdm

from .frf_model import hold_period, hold_terms, modal_basis, rms_response
from .modal import FORMS, FormMismatchWarning, ModalModel, canonical_form
from .validation import as_frd_array, as_frd_data, as_frequency_grid, check_mode_count

__all__ = [
    "peak_pick",
    "refine_resonance_grid",
    "lscf_poles",
    "plscf_poles",
    "stabilisation",
    "check_form",
    "fit_residues",
    "rank_one_split",
    "initial_estimates",
]


# ============================================================ peak picking
def peak_pick(omega: ArrayLike, H: ArrayLike, n_peaks: int, zeta_max: float = 0.2, prominence: float = 0.35
              ) -> tuple[np.ndarray, np.ndarray]:
    """Peak picking on the RMS sum over channels (3.5.2 'plots of magnitude').

    Local maxima of :func:`rms_response` that stand out by at least
    ``prominence`` in natural-log amplitude (0.35 ~ 3 dB, the half-power
    level; :func:`scipy.signal.find_peaks`), ranked by height; the damping
    of each is estimated from the half-power bandwidth
    ``zeta = (w2 - w1) / (2 f)`` (clipped to ``[1e-4, zeta_max]``).

    Parameters
    ----------
    omega : (nf,) array_like
        Frequencies, rad/s.
    H : (nf, ny, nu) array_like
        Measured FRF.
    n_peaks : int
        Largest number of peaks returned (the highest).
    zeta_max : float
        Upper clip of the damping estimates.
    prominence : float
        Peak prominence in natural-log amplitude.

    Returns
    -------
    f, zeta : arrays of length <= n_peaks (sorted by frequency)
    """
    from scipy.signal import find_peaks

    w, A = as_frd_data(omega, H)
    r = rms_response(A)
    if w.size < 3 or not np.any(r > 0):
        return np.zeros(0), np.zeros(0)
    lr = np.log(np.maximum(r, np.max(r) * 1e-300))
    idx, _ = find_peaks(lr, prominence=prominence)
    idx = sorted(idx, key=lambda k: -r[k])[: int(n_peaks)]
    f, z = [], []
    for k in idx:
        lo, hi = _half_power_band(w, r, k)
        zeta = (w[hi] - w[lo]) / (2 * w[k])
        f.append(w[k])
        z.append(float(np.clip(zeta, 1e-4, zeta_max)))
    o = np.argsort(f)
    return np.asarray(f)[o], np.asarray(z)[o]


def _half_power_band(w, r, k):
    """Indices ``lo < k < hi`` of the first samples at or below half power around peak ``k``."""
    half = r[k] / np.sqrt(2)
    lo = k
    while lo > 0 and r[lo] > half:
        lo -= 1
    hi = k
    while hi < w.size - 1 and r[hi] > half:
        hi += 1
    return lo, hi


def refine_resonance_grid(measure: Callable[[np.ndarray], ArrayLike], omega: ArrayLike, n_peaks: int, *,
                          points_per_bandwidth: int = 8, bandwidths: float = 4.0, max_rounds: int = 8,
                          prominence: float = 0.35, progress: bool = False) -> tuple[np.ndarray, np.ndarray, dict]:
    """Stepped-sine zoom measurement: refine the grid around resonances until they are resolved.

    For lightly damped modes (``zeta ~ 1e-4``, Table 5.1) the half-power
    bandwidth ``2 zeta f`` is far below any affordable uniform spacing, yet
    the damping is only determined by data inside it.  An experimenter
    measuring frequency by frequency (stepped sine) therefore *zooms*: a
    survey on ``omega`` locates the peaks of the RMS sum over channels
    (:func:`peak_pick`), then frequencies are added around each peak,
    uniformly over ``bandwidths`` times the current half-power bandwidth
    estimate with ``points_per_bandwidth`` points per bandwidth, and measured;
    this repeats until every peak has at least ``points_per_bandwidth``
    samples strictly inside its half-power band.  The bandwidth estimate
    (distance between the first samples at or below half power) is an upper
    bound on a coarse grid, so each round shrinks it by about
    ``points_per_bandwidth / 2`` until it is resolved.  Only ``measure`` is
    called: no knowledge of the structure is used.  Written here because
    scipy/python-control have no adaptive frequency-response sampler.

    Parameters
    ----------
    measure : callable
        ``measure(w) -> H`` with ``w`` a strictly increasing array of new
        frequencies (rad/s) and ``H`` of shape ``(w.size, ny, nu)``: the
        experiment (e.g. an exact FRF with measurement noise).
    omega : (nf,) array
        Survey grid, strictly increasing, rad/s.
    n_peaks : int
        Number of resonances to resolve (the strongest peaks).
    points_per_bandwidth : int
        Required samples inside each half-power band (>= 2).
    bandwidths : float
        Width of each added band in units of the current bandwidth
        estimate (>= 1).
    max_rounds : int
        Refinement rounds at most; a ``RuntimeWarning`` says if some peak
        is still unresolved after them.
    prominence : float
        Peak prominence in natural-log amplitude (:func:`peak_pick`).
    progress : bool
        tqdm progress bar over the rounds.

    Returns
    -------
    omega : (nf2,) array
        The refined grid (survey plus zoom frequencies), strictly increasing.
    H : (nf2, ny, nu) complex array
        Measurements on it (each frequency measured once).
    info : dict
        ``rounds`` (number of refinement rounds), ``peaks`` (peak
        frequencies on the final grid), ``samples_in_band`` (per peak) and
        ``resolved`` (bool).

    Raises
    ------
    ValueError
        Bad parameters, ``measure`` returning the wrong shape, or no
        resonance peak in the survey.
    """
    from scipy.signal import find_peaks

    if not callable(measure):
        raise TypeError("measure must be a callable measure(w) -> H of shape (w.size, ny, nu)")
    w = as_frequency_grid(omega)
    if isinstance(n_peaks, bool) or not isinstance(n_peaks, (int, np.integer)) or n_peaks < 1:
        raise ValueError(f"n_peaks must be a positive integer, got {n_peaks!r}")
    if not points_per_bandwidth >= 2:
        raise ValueError(f"points_per_bandwidth must be >= 2, got {points_per_bandwidth!r}")
    if not bandwidths >= 1:
        raise ValueError(f"bandwidths must be >= 1, got {bandwidths!r}")
    ppb = int(points_per_bandwidth)

    def take(wn):
        Hn = np.asarray(measure(wn))
        if Hn.ndim != 3 or Hn.shape[0] != wn.size:
            raise ValueError(f"measure(w) must return shape ({wn.size}, ny, nu), got {Hn.shape}")
        return as_frd_array(Hn, nf=wn.size, name="measure(w)")

    H = take(w)
    rounds, resolved, peaks, counts = 0, False, np.zeros(0), []
    density = 2.0  # added points per band: bandwidths * density * points_per_bandwidth
    bar = tqdm(total=int(max_rounds), desc="zoom rounds", disable=not progress, leave=False)
    try:
        while True:
            r = rms_response(H)
            lr = np.log(np.maximum(r, np.max(r) * 1e-300))
            idx, _ = find_peaks(lr, prominence=prominence)
            if idx.size == 0:
                raise ValueError("no resonance peak found in the survey measurement")
            idx = sorted(idx, key=lambda k: -r[k])[: int(n_peaks)]
            new, counts, peaks = [], [], []
            for k in idx:
                lo, hi = _half_power_band(w, r, k)
                peaks.append(w[k])
                counts.append(hi - lo - 1)
                if hi - lo - 1 < ppb:
                    bw = w[hi] - w[lo]
                    n = int(np.ceil(bandwidths * density * ppb))
                    new.append(w[k] + bw * bandwidths / 2 * np.linspace(-1, 1, n + 1))
            resolved = not new
            if resolved or rounds >= max_rounds:
                break
            cand = np.unique(np.concatenate(new))
            cand = cand[(cand > 0)]
            # keep only frequencies not already measured (relative separation 1e-12)
            pos = np.searchsorted(w, cand)
            near = np.zeros(cand.size, bool)
            for off in (-1, 0):
                j = np.clip(pos + off, 0, w.size - 1)
                near |= np.abs(w[j] - cand) <= 1e-12 * cand
            cand = cand[~near]
            rounds += 1
            bar.update(1)
            if cand.size == 0:  # the band estimate did not shrink: sample it more densely
                density *= 2.0
                continue
            Hc = take(cand)
            wall = np.concatenate([w, cand])
            o = np.argsort(wall, kind="stable")
            w, H = wall[o], np.concatenate([H, Hc])[o]
    finally:
        bar.close()
    if not resolved:
        warnings.warn(f"refine_resonance_grid: some peaks are not resolved after {rounds} rounds "
                      f"(samples inside the half-power bands: {counts})", RuntimeWarning, stacklevel=2)
    o = np.argsort(peaks)
    return w, H, {"rounds": rounds, "peaks": np.asarray(peaks)[o],
                  "samples_in_band": np.asarray(counts)[o], "resolved": bool(resolved)}


# ====================================================== residue estimation
def fit_residues(omega: ArrayLike, H: ArrayLike, f: ArrayLike, zeta: ArrayLike, *, form: str = "inertance",
                 residual: bool = True, actuator: ModalModel | None = None, hold_fs: float | None = None,
                 return_fit: bool = False) -> tuple[np.ndarray, np.ndarray] | tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Linear least squares for the residue matrices at fixed poles.

    For fixed ``f`` and ``zeta`` eq. 3.1 is linear in the residues
    ``R^(m) = c^(m) b^(m)`` (and the residual), so each input column is one
    real least-squares problem shared by all outputs.

    Parameters
    ----------
    omega, H : frequency grid and FRF (nf, ny, nu)
    f, zeta : (M,) arrays
    form : str
    residual : bool
        Include a constant residual (inertance only).
    actuator : ModalModel, optional
        Model whose actuator factors (eq. 5.2) multiply the columns.
    hold_fs : float, optional
        Data measured through a zero-order hold at this rate (Hz):
        the basis is that of :func:`sampled_frd`.
    return_fit : bool
        Also return the fitted FRF (nf, ny, nu).

    Returns
    -------
    R : (M, ny, nu) array
        Residue matrices.
    D : (ny, nu) array
        Residual (zeros if not fitted).
    fit : (nf, ny, nu) array, only if ``return_fit``
    """
    w, A = as_frd_data(omega, H)
    f = np.atleast_1d(np.asarray(f, float))
    z = np.atleast_1d(np.asarray(zeta, float))
    ny, nu = A.shape[1:]
    res = residual and form == "inertance"
    Af = np.ones((w.size, nu), complex) if actuator is None else actuator.actuator_factors(w)
    Th = hold_period(hold_fs, w)
    if Th is not None:
        if actuator is None:
            Zh = -np.expm1(-1j * w * Th) / (1j * w * Th)
            Kh = np.repeat((1.0 - Zh)[:, None], nu, axis=1)
        else:
            Zh, Kh = hold_terms(actuator, w, hold_fs)
    M = f.size
    R = np.zeros((M, ny, nu))
    D = np.zeros((ny, nu))
    fit = np.zeros(A.shape, complex) if return_fit else None
    for j in range(nu):
        Phi = modal_basis(w, f, z, form, Af[:, j], res, None if Th is None else (Zh, Kh[:, j]))
        Pr = np.vstack([Phi.real, Phi.imag])
        Y = np.vstack([A[:, :, j].real, A[:, :, j].imag])
        X = np.linalg.lstsq(Pr, Y, rcond=None)[0]
        R[:, :, j] = X[:M]
        if res:
            D[:, j] = X[M]
        if return_fit:
            fit[:, :, j] = Phi @ X
    if return_fit:
        return R, D, fit
    return R, D


def rank_one_split(R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split residues ``R^(m) = c^(m) b^(m)`` into balanced weights by their dominant singular pair (eq. 3.1).

    Parameters
    ----------
    R : (M, ny, nu) array
        Residue matrices.

    Returns
    -------
    c : (ny, M) array
        Output weights, ``sqrt(s_1) u_1`` per mode.
    b : (M, nu) array
        Input weights, ``sqrt(s_1) v_1`` per mode.
    """
    M, ny, nu = R.shape
    c = np.zeros((ny, M))
    b = np.zeros((M, nu))
    for m in range(M):
        U, s, Vt = np.linalg.svd(R[m])
        c[:, m] = np.sqrt(s[0]) * U[:, 0]
        b[m, :] = np.sqrt(s[0]) * Vt[0]
    return c, b


# ===================================================== LSCF initial poles
def _physical_poles(z, Ts, w, zeta_max):
    """Discrete denominator roots ``z`` -> (frequencies, dampings) of the physical poles, by frequency.

    ``s = log(z) / Ts``; kept: upper half plane, ``0 < zeta < zeta_max`` and
    frequency inside the data band ``[w[0], w[-1]]`` (shared by the scalar
    and the poly-reference LSCF).
    """
    z = z[np.abs(z) > 0]
    s = np.log(z) / Ts
    s = s[s.imag > 0]
    fm = np.abs(s)
    zm = -s.real / fm
    keep = (zm > 0) & (zm < zeta_max) & (fm >= w[0]) & (fm <= w[-1])
    o = np.argsort(fm[keep])
    return fm[keep][o], zm[keep][o]


def lscf_poles(omega: ArrayLike, H: ArrayLike, order: int | Sequence[int], zeta_max: float = 0.2,
               weight: ArrayLike | None = None) -> list[tuple[np.ndarray, np.ndarray]]:
    """Physical poles of a least-squares complex-frequency (LSCF) fit.

    Common-denominator rational fit ``H_o(w) = N_o(z) / A(z)`` of all
    channels ``o`` with the discrete-time basis ``z = exp(j w Ts)``,
    ``Ts = pi / max(w)``, denominator monic in its highest power; the
    numerators are eliminated in the normal equations (reduced normal
    equations of the LSCF / PolyMAX method), so the cost is small for many
    channels.  Written out because neither scipy nor python-control offers a
    multichannel frequency-domain rational fit.

    Parameters
    ----------
    omega : (nf,) array
    H : (nf, ny, nu) array
    order : int or sequence of int
        Denominator order(s); each yields up to ``order/2`` modes.
    zeta_max : float
        Poles with damping outside ``(0, zeta_max)`` or frequency outside the
        grid's range are discarded.
    weight : (ny, nu) array, optional
        Channel weights (default: each channel scaled to unit RMS).

    Returns
    -------
    list of (f, zeta) array pairs, one per order (sorted by frequency).
    """
    w, A = as_frd_data(omega, H)
    orders = [int(order)] if np.ndim(order) == 0 else [int(n) for n in order]
    nmax = max(orders)
    if min(orders) < 1 or nmax >= w.size:
        raise ValueError(f"LSCF orders must be between 1 and nf-1={w.size - 1}, got {orders}")
    Hc = A.reshape(w.size, -1)
    if weight is None:
        s = np.sqrt(np.mean(np.abs(Hc) ** 2, axis=0))
        wt = np.where(s > 0, 1 / np.where(s > 0, s, 1), 0.0)
    else:
        wt = np.asarray(weight, float).ravel()
    Hc = Hc * wt[None, :]
    Ts = np.pi / w[-1]
    Om = np.exp(1j * w[:, None] * Ts * np.arange(nmax + 1)[None, :])
    Rfull = np.real(Om.conj().T @ Om)
    Sfull = -np.real(np.einsum("kr,ko,ks->ors", Om.conj(), Hc, Om, optimize=True))
    Tfull = np.real(np.einsum("kr,k,ks->rs", Om.conj(), np.sum(np.abs(Hc) ** 2, axis=1), Om, optimize=True))
    out = []
    for n in orders:
        Rn = Rfull[: n + 1, : n + 1]
        Sn = Sfull[:, : n + 1, : n + 1]
        X = np.linalg.solve(Rn, Sn)  # R^-1 S_o, batched (o, n+1, n+1)
        Mred = Tfull[: n + 1, : n + 1] - np.einsum("ors,ort->st", Sn, X, optimize=True)
        try:
            a = np.linalg.solve(Mred[:n, :n], -Mred[:n, n])
        except np.linalg.LinAlgError:
            a = np.linalg.lstsq(Mred[:n, :n], -Mred[:n, n], rcond=None)[0]
        coeffs = np.concatenate([a, [1.0]])
        z = np.roots(coeffs[::-1])
        out.append(_physical_poles(z, Ts, w, zeta_max))
    return out


def plscf_poles(omega: ArrayLike, H: ArrayLike, order: int | Sequence[int], zeta_max: float = 0.2
                ) -> list[tuple[np.ndarray, np.ndarray]]:
    """Physical poles of a poly-reference least-squares complex-frequency (pLSCF, PolyMAX) fit.

    Right matrix-fraction model ``H(w) = N(z) D(z)^{-1}`` with an
    ``nu x nu`` matrix denominator ``D(z) = sum_r alpha_r z^r``,
    ``alpha_p = I``, ``z = exp(j w Ts)``, ``Ts = pi / max(w)``; the numerator
    rows of every output are eliminated in the reduced normal equations, as
    in :func:`lscf_poles`, and the poles are the eigenvalues of the block
    companion matrix of ``D``.  An order ``p`` gives ``p nu`` poles, each
    with its own participation (input) direction, so two modes closer than
    their bandwidth but excited differently by the inputs are two poles -
    where the scalar common denominator of :func:`lscf_poles` sees one
    (Guillaume, Verboven, Vanlanduit, Van der Auweraer, Peeters, "A
    poly-reference implementation of the least-squares complex
    frequency-domain estimator", IMAC XXI, 2003).

    Parameters
    ----------
    omega : (nf,) array
    H : (nf, ny, nu) array
        Each output row and input column is scaled to unit RMS first (the
        poles do not depend on the scaling of exact data).
    order : int or sequence of int
        Matrix-polynomial order(s) ``p`` (``p nu`` poles each).
    zeta_max : float
        Poles with damping outside ``(0, zeta_max)`` or frequency outside the
        grid's range are discarded.

    Returns
    -------
    list of (f, zeta) array pairs, one per order (sorted by frequency).
    """
    w, A = as_frd_data(omega, H)
    nf, ny, nu = A.shape
    orders = [int(order)] if np.ndim(order) == 0 else [int(n) for n in order]
    pmax = max(orders)
    if min(orders) < 1 or (pmax + 1) * nu >= nf:
        raise ValueError(f"pLSCF orders must be between 1 and {nf // nu - 2} for {nf} frequencies and {nu} inputs, "
                         f"got {orders}")
    so = np.sqrt(np.mean(np.abs(A) ** 2, axis=(0, 2)))
    Hs = A / np.where(so > 0, so, 1.0)[None, :, None]
    si = np.sqrt(np.mean(np.abs(Hs) ** 2, axis=(0, 1)))
    Hs = Hs / np.where(si > 0, si, 1.0)[None, None, :]
    Ts = np.pi / w[-1]
    Om = np.exp(1j * w[:, None] * Ts * np.arange(pmax + 1)[None, :])
    R = np.real(Om.conj().T @ Om)
    S = -np.real(np.einsum("kr,ks,kol->orsl", Om.conj(), Om, Hs, optimize=True))
    G = np.einsum("koj,kol->kjl", Hs.conj(), Hs, optimize=True)
    T = np.real(np.einsum("kr,ks,kjl->rjsl", Om.conj(), Om, G, optimize=True))
    out = []
    for p in orders:
        n = (p + 1) * nu
        Sp = S[:, : p + 1, : p + 1, :].reshape(ny, p + 1, n)
        X = np.linalg.solve(R[: p + 1, : p + 1], Sp)          # R^-1 S_o, batched over outputs
        Mr = T[: p + 1, :, : p + 1, :].reshape(n, n) - np.einsum("ora,orb->ab", Sp, X, optimize=True)
        m = p * nu
        try:
            alpha = np.linalg.solve(Mr[:m, :m], -Mr[:m, m:])
        except np.linalg.LinAlgError:
            alpha = np.linalg.lstsq(Mr[:m, :m], -Mr[:m, m:], rcond=None)[0]
        C = np.zeros((m, m))
        C[: m - nu, nu:] = np.eye(m - nu)
        C[m - nu:, :] = -np.hstack([alpha[r * nu:(r + 1) * nu] for r in range(p)])   # D(z) u = 0
        z = np.linalg.eigvals(C).astype(complex)
        out.append(_physical_poles(z, Ts, w, zeta_max))
    return out


def _stabilisation_flags(pole_sets, tol_f, tol_z):
    """Per order: which poles agree (frequency within tol_f, damping within tol_z, relative) with one of the
    order before (the marks of a stabilisation diagram)."""
    flags = [np.zeros(pole_sets[0][0].size, bool)]
    for (fp, zp), (fc, zc) in zip(pole_sets[:-1], pole_sets[1:]):
        fl = np.zeros(fc.size, bool)
        if fp.size:
            for k in range(fc.size):
                i = np.argmin(np.abs(fp - fc[k]))
                fl[k] = abs(fp[i] - fc[k]) <= tol_f * fc[k] and abs(zp[i] - zc[k]) <= tol_z * zc[k]
        flags.append(fl)
    return flags


def stabilisation(omega: ArrayLike, H: ArrayLike, n_modes: int | None = None, *, method: str = "auto",
                  orders: Sequence[int] | None = None, zeta_max: float = 0.2, tol_f: float = 2e-3,
                  tol_zeta: float = 0.15, min_stable: int = 3) -> dict:
    """Stabilisation diagram: poles over a range of model orders and the ones that persist.

    Parameters
    ----------
    omega, H : frequency grid (rad/s) and FRF data (nf, ny, nu)
    n_modes : int, optional
        Modes wanted (sets the default orders, and ``method='auto'``).
    method : {'auto', 'lscf', 'plscf'}
        ``'lscf'``: the scalar common denominator (:func:`lscf_poles`),
        orders ``2 .. max(4M, 2M + 24)`` (capped by the data; ``M = 12``
        without ``n_modes``).  ``'plscf'``: the poly-reference matrix
        denominator (:func:`plscf_poles`, several inputs), orders
        ``1 .. ceil(that / nu)`` (the same numbers of poles).  ``'auto'``:
        LSCF, and with two or more inputs pLSCF as well when LSCF finds fewer
        than ``n_modes`` stable poles (or, without ``n_modes``, whenever it
        finds more stable poles): close modes that the inputs excite
        differently are two poles of the matrix denominator but one of the
        scalar one.
    orders : sequence of int, optional
        Orders for the chosen method.
    zeta_max, tol_f, tol_zeta, min_stable :
        Poles with damping outside ``(0, zeta_max)`` are discarded; a pole of
        the highest order is *stable* when it persists through at least
        ``min_stable`` lower orders (frequency within ``tol_f``, damping
        within ``tol_zeta``, relative).

    Returns
    -------
    dict
        ``method`` (used), ``orders``, ``pole_sets`` (``(f, zeta)`` per
        order), ``stable_flags`` (per order, poles that agree with the order
        before), ``f``, ``zeta``, ``counts`` (candidates: the poles of the
        highest order, with the number of lower orders they persist through),
        ``stable`` (``counts >= min_stable``), ``n_stable``, and
        ``n_stable_lscf`` when ``'auto'`` tried both.
    """
    w, A = as_frd_data(omega, H)
    nf, ny, nu = A.shape
    if method not in ("auto", "lscf", "plscf"):
        raise ValueError(f"method must be 'auto', 'lscf' or 'plscf', got {method!r}")
    if method == "plscf" and nu < 2:
        raise ValueError("the poly-reference LSCF (method='plscf') needs at least 2 inputs")
    M = 12 if n_modes is None else int(n_modes)
    nmax = min(max(4 * M, 2 * M + 24), nf - 1)

    def run(kind, ords):
        if kind == "lscf":
            ords = list(range(2, nmax + 1, 2)) if ords is None else [int(o) for o in ords]
            sets = lscf_poles(w, A, ords, zeta_max=zeta_max)
        else:
            pmax = min(int(np.ceil(nmax / nu)), nf // nu - 2)
            ords = list(range(1, pmax + 1)) if ords is None else [int(o) for o in ords]
            sets = plscf_poles(w, A, ords, zeta_max=zeta_max)
        f_c, z_c, counts = _stable_candidates(sets, tol_f, tol_zeta)
        stable = counts >= min_stable
        return {"method": kind, "orders": ords, "pole_sets": sets,
                "stable_flags": _stabilisation_flags(sets, tol_f, tol_zeta), "f": f_c, "zeta": z_c,
                "counts": counts, "stable": stable, "n_stable": int(stable.sum())}

    if method != "auto":
        return run(method, orders)
    out = run("lscf", orders)
    if nu >= 2 and (n_modes is None or out["n_stable"] < M):
        alt = run("plscf", None)
        if alt["n_stable"] > out["n_stable"]:
            alt["n_stable_lscf"] = out["n_stable"]
            return alt
    return out


def check_form(omega: ArrayLike, H: ArrayLike, f: ArrayLike, zeta: ArrayLike, form: str, *,
               residual: bool = True, actuator: ModalModel | None = None, hold_fs: float | None = None,
               ratio: float = 4.0, below: float = 0.7) -> dict:
    """Does the stated response form agree with the data's low-frequency slope?  Warns if not.

    The forms differ by the numerator of eq. 3.1, ``1``, ``j w`` or
    ``-w^2``, so below the first mode of a structure without rigid-body modes
    a receptance is flat, a mobility rises one decade per decade and an
    accelerance two.  With the poles fixed, the residues of each form are
    fitted to all the data by linear least squares (:func:`fit_residues`)
    and compared with the data below ``below`` times the lowest natural
    frequency (residues only: a quasi-static residual would let an
    accelerance model mimic a receptance, since ``-w^2 / (f^2 - w^2) = 1 - f^2 / (f^2 - w^2)``);
    if the stated form's relative error there exceeds ``ratio``
    times the best form's (and 1 %), a :class:`~cfs_support.modal.FormMismatchWarning`
    names the form the data fit.  Not checked (no warning) when fewer than 5
    frequencies spanning 20 % lie below the first mode, or when the data
    there are mostly noise (their roughness, as in
    :func:`cfs_support.identification.residual_noise_floor`, above 1 % of their energy).

    Returns
    -------
    dict
        ``checked`` (bool), ``slope`` (of the RMS over channels, log-log,
        below the first mode), the relative low-frequency error of each form,
        ``best``; or ``reason`` when not checked.
    """
    w, A = as_frd_data(omega, H)
    form = canonical_form(form)
    f = np.atleast_1d(np.asarray(f, float))
    z = np.atleast_1d(np.asarray(zeta, float))
    low = w < below * np.min(f)
    out = {"checked": False, "form": form}
    if low.sum() < 5 or w[low][-1] < 1.2 * w[low][0]:
        out["reason"] = "fewer than 5 frequencies spanning 20 % below the first mode"
        return out
    Al = A[low]
    d2 = Al[:-2] - 2 * Al[1:-1] + Al[2:]
    energy = float(np.sum(np.abs(Al) ** 2))
    rough = float(np.sum(np.abs(d2) ** 2)) / 6 * Al.shape[0] / (Al.shape[0] - 2)
    if not energy > 0 or rough > 1e-2 * energy:
        out["reason"] = "the data below the first mode are mostly noise"
        return out
    errs = {}
    for fm in FORMS:
        tmpl = None
        if actuator is not None and actuator.actuator_inputs:
            tmpl = ModalModel(f=np.ones(1), zeta=np.full(1, 0.01), c=np.zeros((A.shape[1], 1)),
                              b=np.zeros((1, A.shape[2])), form=fm, actuator_inputs=actuator.actuator_inputs,
                              actuator_gain=actuator.actuator_gain, actuator_poles=actuator.actuator_poles)
        *_, fit = fit_residues(w, A, f, z, form=fm, residual=False, actuator=tmpl, hold_fs=hold_fs,
                               return_fit=True)
        errs[fm] = float(np.sum(np.abs(fit[low] - Al) ** 2)) / energy
    rms = np.sqrt(np.mean(np.abs(Al) ** 2, axis=(1, 2)))
    slope = float(np.polyfit(np.log(w[low]), np.log(rms), 1)[0])
    best = min(errs, key=errs.get)
    out.update(checked=True, slope=slope, best=best, **{f"error_{k}": v for k, v in errs.items()})
    if best != form and errs[form] > ratio * errs[best] and errs[form] > 1e-2:
        warnings.warn(FormMismatchWarning(
            f"form={form!r} disagrees with the data's low-frequency slope ({slope:.2f} decades per decade below "
            f"the first mode at {np.min(f):.4g} rad/s; receptance 0, mobility 1, accelerance 2): there the "
            f"{form} fit misses the data by {np.sqrt(errs[form]):.1%} RMS, the {best} fit by "
            f"{np.sqrt(errs[best]):.1%}; if the data are {_RESPONSE_OF_FORM[best]} per force, pass form={best!r}"),
            stacklevel=3)
    return out


_RESPONSE_OF_FORM = {"receptance": "displacement", "mobility": "velocity", "inertance": "acceleration"}


def _stable_candidates(pole_sets, tol_f, tol_z):
    """Poles of the highest order with the number of lower orders that agree (stabilisation)."""
    f_top, z_top = pole_sets[-1]
    counts = np.zeros(f_top.size, int)
    for k in range(f_top.size):
        fr, zr = f_top[k], z_top[k]
        for fs, zs in reversed(pole_sets[:-1]):
            if fs.size == 0:
                break
            i = np.argmin(np.abs(fs - fr))
            if abs(fs[i] - fr) <= tol_f * fr and abs(zs[i] - zr) <= tol_z * zr:
                counts[k] += 1
                fr, zr = fs[i], zs[i]
            else:
                break
    return f_top, z_top, counts


def initial_estimates(
    omega: ArrayLike,
    H: ArrayLike,
    n_modes: int,
    *,
    form: str = "inertance",
    residual: bool = True,
    actuator_inputs: Sequence[int] = (),
    actuator_poles: ArrayLike | None = None,
    actuator_gain: ArrayLike | None = None,
    orders: Sequence[int] | None = None,
    zeta_max: float = 0.2,
    tol_f: float = 2e-3,
    tol_zeta: float = 0.15,
    min_stable: int = 3,
    allow_unstable: bool = False,
    return_info: bool = False,
    hold_fs: float | None = None,
    pole_method: str | None = None,
    form_check: bool = True,
    layout: str | None = None,
) -> ModalModel | tuple[ModalModel, dict]:
    """Fully automatic initial estimates of a modal model (no hand tuning).

    1. LSCF pole estimates (:func:`lscf_poles`) for a range of even model
       orders (default ``2 .. max(4M, 2M + 24)`` capped by the data); the
       poles of the highest order that persist through at least
       ``min_stable`` lower orders (frequency within ``tol_f``, damping within
       ``tol_zeta``, relative) are the stable candidates (a stabilisation
       diagram, :func:`stabilisation`).  With two or more inputs and fewer
       than ``n_modes`` stable LSCF poles, the poly-reference LSCF
       (:func:`plscf_poles`) is used instead when it finds more: it resolves
       modes closer than their bandwidth that the inputs excite differently
       (not with ``allow_unstable=True``, see ``pole_method``).
    2. Residues of all candidates by linear least squares
       (:func:`fit_residues`); the ``n_modes`` candidates with the largest
       peak contribution ``||R^(m)||_F / (2 zeta_m)`` are kept (stable ones
       first).  Peaks of the RMS sum (:func:`peak_pick`) that no stable
       pole explains are added as candidates.  If fewer than ``n_modes``
       stable poles / peaks exist, a ``ValueError`` says the data do not
       support that many modes (``allow_unstable=True`` fills up with the
       strongest unstable poles instead).
    3. The stated ``form`` is checked against the data's frequency
       dependence (:func:`check_form`, a :class:`~cfs_support.modal.FormMismatchWarning`
       if another form fits much better).
    4. Residues for the chosen poles by linear least squares, each split into
       ``c^(m)`` and ``b^(m)`` by its dominant singular pair (rank one).

    Parameters
    ----------
    omega : (nf,) array
    H : (nf, ny, nu) array
    n_modes : int
        Number of modes ``M`` to fit.
    form : {'inertance', 'mobility', 'receptance'}
    residual : bool
        Fit a quasi-static residual (inertance only).
    actuator_inputs, actuator_poles, actuator_gain :
        Actuator dynamics (eq. 5.2) of displacement-commanded inputs; the
        poles are taken as given (initial values).  Without poles, the
        thesis's first guess is used: above the band, ``(2, 4) * max(omega)``.
    return_info : bool
        Also return a dict with the stabilisation data.
    hold_fs : float, optional
        Data measured through a zero-order hold at this rate (Hz); the
        residues are fitted with the basis of :func:`sampled_frd`.
    pole_method : {'auto', 'lscf', 'plscf'}, optional
        Stabilisation diagram of :func:`stabilisation`; default ``'auto'``,
        or ``'lscf'`` with ``allow_unstable=True`` (the scalar diagram whose
        unstable poles fill up the modes, as callers that force a number of
        modes have relied on).
    form_check : bool
        Run :func:`check_form` on the chosen poles.
    layout : str, optional
        Axis order of ``H`` (:func:`cfs_support.validation.frd_layout`), e.g.
        ``'ny,nf,nu'`` for ``(n_out, n_freq, n_in)``.

    Returns
    -------
    ModalModel (and dict if ``return_info``)
    """
    w, A = as_frd_data(omega, H, layout=layout)
    ny, nu = A.shape[1:]
    form = canonical_form(form)
    check_mode_count(n_modes, w.size, ny * nu, n_unknowns=n_modes * (ny + nu + 2))
    M = int(n_modes)
    if len(tuple(np.atleast_1d(actuator_inputs))) and actuator_poles is None:
        # 3.5.2: "The first estimate was that the poles were above the frequency range of interest"
        actuator_poles = np.tile([2.0 * w[-1], 4.0 * w[-1]], (len(tuple(np.atleast_1d(actuator_inputs))), 1))
    template = ModalModel(f=np.ones(1), zeta=np.full(1, 0.01), c=np.zeros((ny, 1)), b=np.zeros((1, nu)),
                          form=form, actuator_inputs=actuator_inputs, actuator_gain=actuator_gain,
                          actuator_poles=actuator_poles)
    if pole_method is None:
        pole_method = "lscf" if allow_unstable else "auto"
    stab = stabilisation(w, A, M, method=pole_method, orders=orders, zeta_max=zeta_max, tol_f=tol_f,
                         tol_zeta=tol_zeta, min_stable=min_stable)
    pole_sets, orders = stab["pole_sets"], stab["orders"]
    f_c, z_c, counts = stab["f"], stab["zeta"], stab["counts"]
    source = [stab["method"]] * f_c.size
    stable = counts >= min_stable
    fp, zp = peak_pick(w, A, M, zeta_max=zeta_max)
    for fk, zk in zip(fp, zp):
        near = np.abs(f_c - fk) <= 0.01 * fk
        if not np.any(near & stable):
            f_c = np.append(f_c, fk)
            z_c = np.append(z_c, zk)
            counts = np.append(counts, 0)
            stable = np.append(stable, True)  # a resonance peak supports a mode
            source.append("peak")
    if f_c.size == 0:
        raise ValueError("no modes could be found in the data (no resonance peaks)")
    n_supported = int(stable.sum())
    if n_supported < M and not allow_unstable:
        raise ValueError(
            f"more modes than the data can support: n_modes={M} but only {n_supported} stable poles / "
            f"resonance peaks were found (pass allow_unstable=True or an initial model to force {M})"
        )
    Rc, _ = fit_residues(w, A, f_c, z_c, form=form, residual=residual, actuator=template, hold_fs=hold_fs)
    score = np.linalg.norm(Rc.reshape(f_c.size, -1), axis=1) / (2 * z_c)
    # stable LSCF poles first, then resonance peaks no stable pole explains, then the rest
    tier = np.where(stable, np.where(np.asarray(source) != "peak", 0, 1), 2)
    rank = np.lexsort((-score, tier))
    chosen = np.sort(rank[:M])
    f0, z0 = f_c[chosen], z_c[chosen]
    if f0.size < M:
        raise ValueError(
            f"more modes than the data can support: only {f0.size} distinct modes were found for n_modes={M}"
        )
    if form_check:
        check_form(w, A, f0, z0, form, residual=residual, actuator=template, hold_fs=hold_fs)
    R, D = fit_residues(w, A, f0, z0, form=form, residual=residual, actuator=template, hold_fs=hold_fs)
    c, b = rank_one_split(R)
    model = ModalModel(f=f0, zeta=z0, c=c, b=b, residual=D if form == "inertance" else None, form=form,
                       actuator_inputs=template.actuator_inputs, actuator_gain=template.actuator_gain,
                       actuator_poles=template.actuator_poles, info={"method": "initial_estimates"})
    if return_info:
        return model, {"pole_sets": pole_sets, "orders": list(orders), "pole_method": stab["method"],
                       "candidates_f": f_c,
                       "candidates_zeta": z_c, "stability_count": counts, "score": score,
                       "chosen": chosen, "source": [source[k] for k in chosen]}
    return model
