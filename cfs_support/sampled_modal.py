"""Sampled-data modal fits with the exact hold model and relative errors (thesis 5.1, 5.5).

One reader's question: *how is a modal model (eq. 5.1, inertance) fitted
to the sampled-data FRFs of the Chapter 5 substructure tests?*  The fitters
of :mod:`cfs_support.identification` model the zero-order hold to first
order (:func:`cfs_support.frf_model.sampled_frd`) and weigh absolute
errors; the substructures of 5.5 have modes below the band (soft
suspensions), above it (stiff local modes, up to the Nyquist frequency) and
rotational channels whose small values matter, so this family fits on the
exact-hold basis :func:`cfs_support.frf_model.sampled_inertance_basis` with
each point's error relative to the data:

* :func:`fit_sampled_modal` -- variable projection on the poles with free
  residues per channel, then the rank-one model by alternating least
  squares;
* :func:`fit_sampled_modal_auto` -- starting poles from the data by mode
  class (below / in / above the band), adding modes where the fit misses;
* :func:`fit_sampled_modal_groups` -- one model from fits of decoupled input
  groups.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import least_squares

from .frf_model import hold_period, sampled_inertance_basis
from .initial_estimation import peak_pick
from .modal import ModalModel
from .validation import (
    as_damping_bounds,
    as_frd_array,
    as_frequency_band,
    as_frequency_bounds,
    as_frequency_grid,
)

__all__ = ["fit_sampled_modal", "fit_sampled_modal_auto", "fit_sampled_modal_groups"]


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


def fit_sampled_modal(omega: ArrayLike, H: ArrayLike, f0: ArrayLike, zeta0: ArrayLike, *,
                      hold_fs: float | None = None, freq_bounds: float | ArrayLike | None = None,
                      zeta_bounds: tuple[float, float] = (1e-4, 0.9), residual: bool = False, max_nfev: int = 100,
                      als_iterations: int = 50, rel_floor: float = 1e-3, empty_tol: float = 1e-6) -> ModalModel:
    """Modal model (eq. 5.1, inertance) of MIMO data with the exact hold model
    and the error relative to the data.

    Two stages, both on the basis of :func:`cfs_support.frf_model.sampled_inertance_basis` (exact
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
    zlo, zhi = as_damping_bounds(zeta_bounds)
    if freq_bounds is None:
        flo, fhi = f0 / 100.0, f0 * 100.0
    else:
        flo, fhi = as_frequency_bounds(freq_bounds, f0)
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
    T = hold_period(hold_fs, w)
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
    scaled to unit RMS (:func:`cfs_support.initial_estimation.peak_pick`)."""
    if n == 0:
        return np.zeros(0), np.zeros(0)
    rms = np.sqrt(np.mean(np.abs(A) ** 2, axis=0))
    fp, zp = peak_pick(w, A / np.where(rms > 0, rms, 1.0)[None], n)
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


def fit_sampled_modal_auto(omega: ArrayLike, H: ArrayLike, n_in_band: int, *, n_below: int = 1, n_above: int = 0,
                           band: tuple[float, float] | None = None, hold_fs: float | None = None, zeta0: float = 0.1,
                           **kwargs) -> ModalModel:
    """:func:`fit_sampled_modal` with starting poles from the data, by mode class.

    Three classes of modes, each kept in its frequency range by bounds (so
    that the pole search cannot trade one class for another):

    * ``n_below`` modes below the band (a soft suspension, seen in band as
      the mass line with ``1/s`` and ``1/s^2`` terms), started at a quarter,
      a sixteenth, ... of the band's lower edge and bounded to
      ``(lo / 100, lo)``;
    * ``n_in_band`` modes in the band: first the peaks of the RMS sum of
      the channels, each scaled to unit RMS
      (:func:`cfs_support.initial_estimation.peak_pick`); then, while modes are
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
    lo, hi = (float(w[0]), float(w[-1])) if band is None else as_frequency_band(band)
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


def fit_sampled_modal_groups(omega: ArrayLike, H: ArrayLike, groups: Sequence[tuple], *, hold_fs: float | None = None,
                             **kwargs) -> ModalModel:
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
