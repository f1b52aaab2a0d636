"""MIMO modal identification of the Caltech Flexible Structure: the fitters (thesis Chapter 3, 5.3).

One reader's question: *how is a modal model fitted to measured FRFs?*
Two fitting engines share one API and one result object
(:class:`IdentificationResult`):

* :func:`fit_thesis` -- the thesis's algorithm of 3.2, implemented as
  written: the channel errors ``f_ij`` (eq. 3.5) are driven to zero together
  by a vector Newton step with the Moore-Penrose pseudo-inverse
  (eqs. 3.8-3.9) and a vector steepest-descent step (eq. 3.12), each followed
  by a line minimisation of ``||F||_1``, alternating two Newton steps with one
  steepest-descent step; frequencies outside their bounds are reset to the
  initial estimate and dampings are clipped to their limits (3.2.4).
  :func:`fit_staged` runs the staged procedure of 3.5.2 (SIMO, restricted
  MIMO, full MIMO) with either engine.  Its 150-iteration result on
  Table 3.2 is chaotic in the last bits (it depends on the CPU's BLAS
  kernels); :func:`fit_thesis_ensemble` runs it from an ensemble of starts
  perturbed at the 1e-12 level and reports robust statistics
  (:class:`FitEnsemble`, :func:`ensemble_statistics`).
* :func:`fit_modal` -- our recommended method: variable projection on the
  poles (frequencies and dampings; weights and residual eliminated by linear
  least squares), then a Levenberg-Marquardt polish of all parameters of
  the rank-one modal model on the stacked real and imaginary errors of all
  channels, with analytic Jacobians.  Its cost, ``sum_ij f_ij``, is the
  thesis's own scalar error ``||F||_1``.

Where the rest lives: the forward model the fitters compare with the data
(continuous and sampled-data, errors, parameter vector and Jacobian) in
:mod:`cfs_support.frf_model`; the automatic starting estimates in
:mod:`cfs_support.initial_estimation`; the sampled-data fitter with the
exact hold and relative errors of Chapter 5 in
:mod:`cfs_support.sampled_modal`; the modal weights of 5.3.3 in
:mod:`cfs_support.modal_weights`; the benchmark problems of 3.3 in
:mod:`cfs_support.benchmark_problems`.

Why this module is over 1,200 lines: it is one idea, fitting a modal model
to FRFs, with two engines that share the result object, the convergence
verdict and the staged procedure of 3.5.2 (which calls either engine), plus
the ensemble runner of the thesis engine; splitting the engines apart would
make :func:`fit_staged` and :class:`IdentificationResult` import each
other.  Everything that is not a fitter (forward model, starting estimates,
modal weights, benchmarks) already lives elsewhere.
"""
from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike
from scipy.optimize import least_squares
from tqdm import tqdm

from .frf_model import (
    ModalParameterLayout,
    actuator_coefficients,
    actuator_terms,
    free_parameter_mask,
    high_frequency_fraction,
    hold_period,
    poles_from_coefficients,
    sampled_frd,
    zoh_actuator_terms,
)
from .initial_estimation import fit_residues, initial_estimates, rank_one_split
from .modal import ModalModel, canonical_form, modal_factor
from .validation import (
    as_damping_bounds,
    as_finite_matrix,
    as_frd_array,
    as_frd_data,
    as_frequency_bounds,
    check_mode_count,
)

__all__ = [
    "IdentificationResult",
    "assemble_simo",
    "fit_thesis",
    "FitEnsemble",
    "ensemble_statistics",
    "fit_thesis_ensemble",
    "fit_modal",
    "fit_staged",
    "residual_noise_floor",
]


# ============================================================ data (3.1)
def assemble_simo(simo_frfs: Sequence[ArrayLike], nf: int | None = None) -> np.ndarray:
    """Assemble single-input experiments into one MIMO data set (3.1).

    Parameters
    ----------
    simo_frfs : sequence of arrays
        One FRF per input, each ``(nf, ny)`` or ``(nf, ny, 1)``.
    nf : int, optional
        Expected number of frequencies.

    Returns
    -------
    H : (nf, ny, nu) complex array
    """
    cols = []
    for j, Hj in enumerate(simo_frfs):
        A = np.asarray(Hj)
        if A.ndim == 2:
            A = A[:, :, None]
        A = as_frd_array(A, nf=nf, name=f"SIMO FRF {j}")
        if A.shape[2] != 1:
            raise ValueError(f"SIMO FRF {j} must have a single input column, got shape {A.shape}")
        if cols and A.shape[:2] != cols[0].shape[:2]:
            raise ValueError(
                f"SIMO FRF {j} has shape {A.shape[:2]} (nf, ny), the first has {cols[0].shape[:2]}"
            )
        cols.append(A)
    if not cols:
        raise ValueError("simo_frfs is empty")
    return np.concatenate(cols, axis=2)


def _check_channel_weight(weight, ny, nu):
    if weight is None:
        return np.ones((ny, nu))
    W = as_finite_matrix(weight, name="weight", shape=(ny, nu)).astype(float)
    if np.any(W < 0) or not np.any(W > 0):
        raise ValueError("channel weights must be non-negative and not all zero")
    return W


# ============================================================ result object
@dataclass
class IdentificationResult:
    """Outcome of a modal fit.

    Attributes
    ----------
    model : ModalModel
        The fitted model.
    history : ndarray
        Scalar error ``||F||_1 = sum_ij f_ij`` (eq. 3.5) after each iteration;
        ``history[0]`` is the error of the starting model.  For
        :func:`fit_modal` the variable-projection entries are the errors
        with the residues at their least-squares values for the current
        poles.
    n_iter : int
        Number of iterations (thesis: Newton/steepest-descent steps; LM:
        Jacobian evaluations, i.e. accepted trust-region steps).
    wall_time : float
        Seconds.
    converged : bool
        Whether a convergence criterion (not an iteration limit, divergence
        or an interrupt) stopped the fit.
    message : str
        Why it stopped.
    method : str
    info : dict
        Engine-specific details (step types, resets, stages, ...).
    """

    model: ModalModel
    history: np.ndarray
    n_iter: int
    wall_time: float
    converged: bool
    message: str
    method: str
    info: dict = field(default_factory=dict, repr=False)

    @property
    def initial_error(self) -> float:
        """Error of the starting model."""
        return float(self.history[0])

    @property
    def final_error(self) -> float:
        """Error of the returned model."""
        return float(self.info.get("final_error", self.history[-1]))

    def report(self) -> str:
        """One-paragraph convergence report."""
        return (
            f"{self.method}: {'converged' if self.converged else 'NOT converged'} after {self.n_iter} "
            f"iterations in {self.wall_time:.2f} s; error {self.initial_error:.6g} -> {self.final_error:.6g}. "
            f"{self.message}"
        )


# ========================================================= thesis algorithm
def fit_thesis(
    omega: ArrayLike,
    H: ArrayLike,
    initial: ModalModel,
    *,
    max_iter: int = 150,
    residual: str = "rank1",
    free: dict | ArrayLike | None = None,
    freq_bounds: float | ArrayLike | None = 0.2,
    zeta_bounds: tuple[float, float] = (1e-6, 0.5),
    pattern: str = "NNS",
    xtol: float = 1e-10,
    max_diverge: int = 50,
    rcond: float | None = None,
    line_search_steps: int = 30,
    damping_in_percent: bool = True,
    hold_fs: float | None = None,
    progress: bool = True,
) -> IdentificationResult:
    """The thesis's MIMO curve-fit algorithm (3.2), as written.

    Each iteration takes either a vector Newton step on the channel errors
    ``F = [f_ij]`` (eqs. 3.8-3.9, ``dx = -pinv(grad F) F``) or a vector
    steepest-descent step (eq. 3.12, ``dx = -(grad F)^T F``), then minimises
    ``||F(x + a dx)||_1`` over the step length ``a >= 0`` by bracketing and
    bisection (3.2.2).  The steps alternate as ``pattern`` (default
    ``'NNS'``: two Newton steps, one steepest-descent step, 3.2.3).  After each
    trial point a frequency outside its bounds is reset to its initial
    estimate and a damping beyond a limit is set to that limit (3.2.4).

    Decisions where 3.2 is not specific (documented here):

    * pseudo-inverse threshold: numpy's default ``rcond = max(IJ, N) * eps``
      (the LINPACK/MATLAB convention) unless ``rcond`` is given;
    * line search: ``a = 1`` is tried first, then doubled while the error
      decreases, or halved until it decreases (no step if it never does);
      the bracket is then refined by ``line_search_steps`` bisections.  The
      bound resets are applied to every trial point, so the accepted point is
      one that was evaluated;
    * stopping rule ("the scalar error diverges for a large number of steps,
      or the parameters stop changing"): stop when the relative parameter
      change stays below ``xtol`` for ``len(pattern)`` consecutive steps
      (converged), or the error has stayed above its best value for
      ``max_diverge`` consecutive steps, or after ``max_iter`` iterations;
      the best iterate (lowest ``||F||_1``) is returned;
    * units of the iterated parameters: frequencies in rad/s and dampings in
      percent (``damping_in_percent=True``), the units of Tables 3.1-3.3.
      Newton's minimum-norm step and steepest descent both depend on the
      parameter units; with dampings as fractions the steps are very badly
      scaled (Table 3.1 stalls near error 319 after 150 iterations instead
      of reaching ~6 with percent);
    * the residual of eq. 3.1 is the rank-one product ``b^r c^r``
      (``residual='rank1'``, eq. 3.4); ``'none'`` drops it.  A zero initial
      residual is started as ``b^r = 1, c^r = 0`` (same model; ``0, 0`` is a
      saddle from which neither factor can move);
    * ``converged`` means the stopping rule "parameters stop changing"
      fired; check ``final_error`` for the quality of the fit.  Actuator gains
      ``m_j`` are iterated (3.4.2); the actuator poles are held at the values
      in ``initial`` (chosen by the user in the thesis).

    Parameters
    ----------
    omega : (nf,) array
        Frequency grid, rad/s.
    H : (nf, ny, nu) array
        Measured FRF.
    initial : ModalModel
        Starting estimates (3.2.4); also fixes form and actuator inputs.
    max_iter : int
        Iteration limit (Tables 3.1/3.2 used 150).
    residual : {'rank1', 'none'}
    free : array of bool or dict, optional
        Which parameters may change (default: all except actuator poles).
        A dict maps parameter-block names (``'b'``, ``'c'``, ``'f'``,
        ``'zeta'``, ``'br'``, ``'cr'``, ``'gain'``) to boolean arrays of the
        block's shape (e.g. ``{'b': mask_of_shape_(M, nu)}``); unnamed blocks
        are free.
    freq_bounds : float or (M, 2) array or None
        Relative tolerance around the initial frequencies (default 20 %) or
        explicit ``(low, high)`` per mode; ``None`` means no bound.
    zeta_bounds : (float, float)
        Damping limits inside (0, 1).
    pattern : str
        Step sequence of ``'N'`` (Newton) and ``'S'`` (steepest descent).
    hold_fs : float, optional
        The data were measured through a zero-order hold at this sampling
        rate (Hz): the model is compared as :func:`cfs_support.frf_model.sampled_frd` (an
        addition, not in the thesis).
    progress : bool
        Show a tqdm progress bar.

    Returns
    -------
    IdentificationResult
        ``info`` holds ``'steps'`` (step type per iteration), ``'step_length'``,
        ``'resets'`` (number of frequency resets / damping clips per
        iteration) and ``'F'`` (final channel errors).
    """
    if not isinstance(initial, ModalModel):
        raise TypeError("initial must be a ModalModel")
    w, A = as_frd_data(omega, H, shape=(initial.ny, initial.nu))
    zlo, zhi = as_damping_bounds(zeta_bounds)
    if residual not in ("rank1", "none"):
        raise ValueError("fit_thesis supports residual='rank1' (eq. 3.1) or 'none'")
    if not pattern or set(pattern) - {"N", "S"}:
        raise ValueError(f"pattern must be a non-empty string of 'N' and 'S', got {pattern!r}")
    lay = ModalParameterLayout(initial.n_modes, initial.ny, initial.nu, initial.form, residual,
                               initial.actuator_inputs, hold_T=hold_period(hold_fs, w))
    x0 = lay.pack(initial)
    if residual == "rank1" and not np.any(x0[lay.sl["br"]]) and not np.any(x0[lay.sl["cr"]]):
        # b^r = c^r = 0 is a saddle of the bilinear term (zero gradient for both); start from
        # b^r = 1, c^r = 0 instead: the same model, but c^r can move.
        x0[lay.sl["br"]] = 1.0
    mask = free_parameter_mask(lay, free, default_fixed=("a1", "a0"))
    check_mode_count(initial.n_modes, w.size, initial.ny * initial.nu)
    fmin, fmax = as_frequency_bounds(freq_bounds, initial.f)
    f_init = initial.f.copy()
    fs, zs = lay.sl["f"], lay.sl["zeta"]
    unit = np.ones(lay.N)
    if damping_in_percent:
        unit[zs] = 100.0
    unit_free = unit[mask]

    def project(x):
        # called for every trial point of the line searches: only what changes is written
        x = x.copy()
        f = x[fs]
        out = (f < fmin) | (f > fmax)
        nf = int(np.count_nonzero(out))
        if nf:
            f[out] = f_init[out]
        z = x[zs]
        nz = int(np.count_nonzero((z < zlo) | (z > zhi)))
        if nz:
            x[zs] = np.clip(z, zlo, zhi)
        return x, nf, nz

    T_of = lay.on_grid(w)  # = lay.evaluate(x, w, jac) with the grid's terms computed once

    def F_of(x, jac=False):
        T, d = T_of(x, jac)
        E = T - A
        F = np.add.reduce(E.real**2 + E.imag**2, axis=0)  # np.sum(..., axis=0) without its wrapper
        if not jac:
            return F, None
        JF = 2 * np.real(np.einsum("kij,kijn->ijn", np.conj(E), d, optimize=True))
        return F, JF.reshape(-1, lay.N)[:, mask]

    def phi(x):
        return float(F_of(x)[0].sum())

    t0 = time.perf_counter()
    x, _, _ = project(x0)
    err = phi(x)
    history = [err]
    best_x, best_err = x.copy(), err
    steps, lengths, resets = [], [], []
    stall = diverge = 0
    message = f"iteration limit max_iter={max_iter} reached"
    converged = False
    n_iter = 0
    bar = tqdm(total=max_iter, desc="thesis fit", disable=not progress, leave=False)
    try:
        for it in range(max_iter):
            kind = pattern[it % len(pattern)]
            F, J = F_of(x, jac=True)
            J = J / unit_free[None, :]  # Jacobian w.r.t. the parameters in their units
            Fv = F.ravel()
            if kind == "N":
                rc = rcond if rcond is not None else max(J.shape) * np.finfo(float).eps
                dfree = -np.linalg.pinv(J, rcond=rc) @ Fv
            else:
                dfree = -J.T @ Fv
            dx = np.zeros(lay.N)
            dx[mask] = dfree / unit_free
            a, x_new, e_new = _line_minimise(lambda t, x=x, dx=dx: project(x + t * dx)[0], phi, err, line_search_steps)
            x_new, nfr, nzc = project(x + a * dx) if a > 0 else (x, 0, 0)
            rel = np.linalg.norm(x_new - x) / max(np.linalg.norm(x), 1e-300)
            x, err = x_new, (e_new if a > 0 else err)
            n_iter += 1
            history.append(err)
            steps.append(kind)
            lengths.append(a)
            resets.append((nfr, nzc))
            if err < best_err:
                best_x, best_err, diverge = x.copy(), err, 0
            else:
                diverge += 1
            stall = stall + 1 if rel < xtol else 0
            bar.update(1)
            bar.set_postfix(error=f"{err:.4g}")
            if stall >= len(pattern):
                converged = True
                message = f"parameters stopped changing (relative change < {xtol:g} for {stall} consecutive steps)"
                break
            if diverge >= max_diverge:
                message = f"error stayed above its best value for {diverge} consecutive steps (divergence)"
                break
    except KeyboardInterrupt:
        message = "interrupted by user (KeyboardInterrupt); best-so-far model returned"
        converged = False
    finally:
        bar.close()
    F_final = F_of(best_x)[0]
    return IdentificationResult(
        model=lay.model(best_x, info={"method": "thesis"}),
        history=np.asarray(history),
        n_iter=n_iter,
        wall_time=time.perf_counter() - t0,
        converged=converged,
        message=message,
        method="thesis (Newton/pinv + steepest descent, 3.2)",
        info={"steps": "".join(steps), "step_length": np.asarray(lengths), "resets": resets,
              "F": F_final, "final_error": float(F_final.sum()), "parameter_names": lay.names()},
    )


def _line_minimise(point, phi, phi0, n_bisect):
    """Minimise ``phi(point(a))`` over ``a >= 0`` by bracketing and bisection (3.2.2).

    Returns ``(a, x, phi)``; ``a = 0`` if no decrease was found.
    """
    cache = {}

    def val(a):
        if a not in cache:
            xa = point(a)
            v = phi(xa)
            cache[a] = (v if np.isfinite(v) else np.inf, xa)
        return cache[a][0]

    t = 1.0
    if val(t) < phi0:
        lo, mid = 0.0, t
        for _ in range(60):
            if val(2 * mid) < val(mid):
                lo, mid = mid, 2 * mid
            else:
                break
        hi = 2 * mid
    else:
        found = False
        for _ in range(60):
            t /= 2
            if val(t) < phi0:
                found = True
                break
        if not found:
            return 0.0, None, phi0
        lo, mid, hi = 0.0, t, 2 * t
    cache[0.0] = (phi0, None)
    for _ in range(n_bisect):
        if hi - mid > mid - lo:
            p = 0.5 * (mid + hi)
            if val(p) < val(mid):
                lo, mid = mid, p
            else:
                hi = p
        else:
            p = 0.5 * (lo + mid)
            if val(p) < val(mid):
                hi, mid = mid, p
            else:
                lo = p
    return mid, cache[mid][1], cache[mid][0]


# ================================================ ensembles of perturbed starts
def ensemble_statistics(samples: ArrayLike) -> dict[str, np.ndarray]:
    """Robust statistics over the first axis of an ensemble of results.

    Parameters
    ----------
    samples : (n, ...) array_like
        One result per ensemble member (finite values; NaN members are
        ignored).

    Returns
    -------
    dict
        ``median``, ``q25``, ``q75`` (quartiles, linear interpolation),
        ``iqr`` (``q75 - q25``), ``min``, ``max`` and ``range``
        (``max - min``), each of the shape of one sample, and ``n`` (members
        counted).

    Raises
    ------
    ValueError
        An empty ensemble.
    """
    a = np.asarray(samples, dtype=float)
    if a.ndim == 0 or a.shape[0] == 0:
        raise ValueError("ensemble_statistics needs at least one sample (an array of shape (n, ...))")
    q25, med, q75 = np.nanpercentile(a, [25.0, 50.0, 75.0], axis=0)
    lo, hi = np.nanmin(a, axis=0), np.nanmax(a, axis=0)
    return {"median": med, "q25": q25, "q75": q75, "iqr": q75 - q25, "min": lo, "max": hi, "range": hi - lo,
            "n": int(np.sum(np.all(np.isfinite(a.reshape(a.shape[0], -1)), axis=1)))}


@dataclass
class FitEnsemble:
    """Outcome of :func:`fit_thesis_ensemble`: one fit per perturbed start and their robust statistics.

    Attributes
    ----------
    results : list of IdentificationResult
        One per member, in start order (member 0 is the unperturbed start
        when ``include_unperturbed``).
    models : list of ModalModel
        The members' models (normalised to unit weights of input
        ``normalize_input`` if it was given, as in Table 3.2).
    samples : dict
        Quantity name -> ``(n_members, ...)`` array: ``f``, ``zeta``, ``c``,
        ``b``, ``final_error``, ``n_iter``.
    statistics : dict
        Quantity name -> :func:`ensemble_statistics` of its samples.
    perturbation : float
        Relative size of the perturbation of the starts.
    seed : int
    interrupted : bool
        A KeyboardInterrupt stopped the ensemble; ``results`` holds the
        members finished so far.
    """

    results: list
    models: list
    samples: dict
    statistics: dict
    perturbation: float
    seed: int
    interrupted: bool = False

    @property
    def n_members(self) -> int:
        """Number of finished members."""
        return len(self.results)

    def spread_rows(self, entries: Sequence[tuple[str, str, tuple]]) -> list[list]:
        """Rows ``[label, median, q25, q75, min, max, member 0]`` for a table of the spread.

        Parameters
        ----------
        entries : sequence of (label, quantity, index)
            ``quantity`` a key of :attr:`samples`, ``index`` the entry of one
            sample (``()`` for a scalar), e.g. ``("c11", "c", (0, 0))``.

        Returns
        -------
        list of list
        """
        rows = []
        for label, name, idx in entries:
            if name not in self.samples:
                raise ValueError(f"unknown quantity {name!r}; the ensemble has {sorted(self.samples)}")
            st = self.statistics[name]
            rows.append([label] + [st[k][tuple(idx)] for k in ("median", "q25", "q75", "min", "max")]
                        + [self.samples[name][0][tuple(idx)]])
        return rows

    def relative_spread(self, name: str) -> np.ndarray:
        """``range / |median|`` of quantity ``name`` (the spread the chaos leaves, per entry)."""
        st = self.statistics[name]
        return st["range"] / np.maximum(np.abs(st["median"]), np.finfo(float).tiny)


def _perturbed(model: ModalModel, rng: np.random.Generator, eps: float) -> ModalModel:
    """``model`` with ``f, zeta, c, b, residual`` (and actuator gains) multiplied by ``1 + eps N(0, 1)``."""
    def p(a):
        a = np.asarray(a, float)
        return a * (1.0 + eps * rng.standard_normal(a.shape))

    kw = {}
    if model.actuator_inputs:
        kw = dict(actuator_inputs=model.actuator_inputs, actuator_gain=p(model.actuator_gain),
                  actuator_poles=model.actuator_poles)
    return ModalModel(f=p(model.f), zeta=p(model.zeta), c=p(model.c), b=p(model.b), residual=p(model.residual),
                      form=model.form, info=dict(model.info), **kw)


def fit_thesis_ensemble(
    omega: ArrayLike,
    H: ArrayLike,
    initial: ModalModel,
    *,
    n_starts: int = 8,
    perturbation: float = 1e-12,
    seed: int = 0,
    include_unperturbed: bool = True,
    normalize_input: int | None = None,
    n_jobs: int = 1,
    progress: bool = True,
    **kwargs,
) -> FitEnsemble:
    """The thesis's algorithm (:func:`fit_thesis`) from an ensemble of starts perturbed at round-off level.

    A long run of :func:`fit_thesis` on a flat valley (Table 3.2 after 150
    iterations) is chaotic: a change of the starting values, or of the BLAS
    kernels' summation order, in the last bits ends at visibly different
    parameters (Table 3.2's ``f_1`` = 18.8035 / 18.8487 / 18.8453 under
    OpenBLAS Haswell / Sandybridge / Nehalem kernels).  A single run is then
    a draw from a distribution, not a result.  This runs the algorithm from
    ``n_starts`` starts, each ``initial`` with every parameter multiplied
    by ``1 + perturbation * N(0, 1)`` (seeded), and reports the distribution
    by robust statistics (median, quartiles, range, :func:`ensemble_statistics`),
    which do not depend on the machine beyond their own sampling spread.

    Parameters
    ----------
    omega, H, initial
        As :func:`fit_thesis`.
    n_starts : int
        Ensemble members (including the unperturbed start if
        ``include_unperturbed``).  Odd sizes make the median a member's value.
    perturbation : float
        Relative size of the perturbations (default 1e-12: far below any
        physical meaning, far above the 1e-16 of round-off).
    seed : int
        Seed of the perturbations (the same seed gives the same starts for any
        ``n_jobs``).
    include_unperturbed : bool
        Member 0 is ``initial`` itself.
    normalize_input : int, optional
        Normalise each member's model to unit weights of this input
        (:meth:`ModalModel.normalized`, Table 3.2 uses input 0) before the
        statistics.
    n_jobs : int
        Parallel members (:class:`joblib.Parallel`); 1 runs them in turn.
    progress : bool
        tqdm progress bar over the members.
    **kwargs
        Passed to :func:`fit_thesis` (e.g. ``max_iter``, ``residual``).

    Returns
    -------
    FitEnsemble

    Raises
    ------
    ValueError
        Bad ``n_starts``, ``perturbation`` or ``n_jobs``.
    """
    if not isinstance(initial, ModalModel):
        raise TypeError("initial must be a ModalModel")
    if isinstance(n_starts, bool) or not isinstance(n_starts, (int, np.integer)) or n_starts < 1:
        raise ValueError(f"n_starts must be a positive integer, got {n_starts!r}")
    if not (np.isscalar(perturbation) and np.isfinite(perturbation) and 0 <= perturbation < 1e-3):
        raise ValueError(f"perturbation must be a small non-negative relative size (< 1e-3), got {perturbation!r}")
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, (int, np.integer)) or n_jobs == 0:
        raise ValueError(f"n_jobs must be a non-zero integer (joblib convention), got {n_jobs!r}")
    w, A = as_frd_data(omega, H, shape=(initial.ny, initial.nu))
    rng = np.random.default_rng(seed)
    starts = [initial.copy() if (k == 0 and include_unperturbed) else _perturbed(initial, rng, float(perturbation))
              for k in range(int(n_starts))]
    results, interrupted = [], False
    bar = tqdm(total=len(starts), desc="thesis-fit ensemble", disable=not progress, leave=False)
    try:
        if n_jobs == 1:
            for m0 in starts:
                r = fit_thesis(w, A, m0, progress=False, **kwargs)
                results.append(r)
                bar.update(1)
                if r.message.startswith("interrupted"):
                    interrupted = True
                    break
        else:
            from joblib import Parallel, delayed

            gen = Parallel(n_jobs=int(n_jobs), return_as="generator")(
                delayed(fit_thesis)(w, A, m0, progress=False, **kwargs) for m0 in starts)
            for r in gen:
                results.append(r)
                bar.update(1)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        bar.close()
    if not results:
        raise KeyboardInterrupt("fit_thesis_ensemble interrupted before its first member finished")
    models = [r.model if normalize_input is None else r.model.normalized(input=int(normalize_input))[0]
              for r in results]
    samples = {"f": np.array([m.f for m in models]), "zeta": np.array([m.zeta for m in models]),
               "c": np.array([m.c for m in models]), "b": np.array([m.b for m in models]),
               "final_error": np.array([r.final_error for r in results]),
               "n_iter": np.array([r.n_iter for r in results], float)}
    return FitEnsemble(results=results, models=models, samples=samples,
                       statistics={k: ensemble_statistics(v) for k, v in samples.items()},
                       perturbation=float(perturbation), seed=int(seed), interrupted=interrupted)


# ============================================================ best method
def _varpro(w, A, Wc, f0, z0, form, residual, act_model, fit_act, zeta_bounds, max_nfev, bar, hist, hold_T=None,
            f_bounds=None):
    """Variable projection on (f, zeta[, actuator a1, a0]); residues by linear LS.

    Returns optimised ``f, zeta``, actuator coefficients and the least-squares result.
    """
    nf, ny, nu = A.shape
    M = f0.size
    res = residual and form == "inertance"
    g, a1_0, a0_0 = actuator_coefficients(act_model)
    act = act_model.actuator_inputs
    na = len(act) if fit_act else 0
    theta0 = np.concatenate([f0, z0, a1_0 if na else [], a0_0 if na else []])
    Y = [np.vstack([A[:, :, j].real, A[:, :, j].imag]) for j in range(nu)]
    W = np.asarray(w)[:, None]
    if hold_T is not None:
        Zh = -np.expm1(-1j * w * hold_T) / (1j * w * hold_T)
    state = {}

    def compute(theta):
        key = theta.tobytes()
        if state.get("key") == key:
            return state["r"], state["J"]
        f, z = theta[:M], theta[M:2 * M]
        den = (f[None, :] ** 2 - W**2) + 2j * f[None, :] * z[None, :] * W
        Q = modal_factor(w, f, z, form)
        dQf = -Q * (2 * f[None, :] + 2j * z[None, :] * W) / den
        dQz = -Q * (2j * f[None, :] * W) / den
        r_all, J_all = [], []
        for j in range(nu):
            if j in act:
                k = act.index(j)
                a1k, a0k = (theta[2 * M + k], theta[2 * M + na + k]) if na else (a1_0[k], a0_0[k])
                Aj, _, dA1, dA0 = actuator_terms(w, g[k], a1k, a0k)
                if hold_T is not None:
                    Adj, _, dAd1, dAd0 = zoh_actuator_terms(w, g[k], a1k, a0k, hold_T)
            else:
                Aj, dA1, dA0 = np.ones(nf, complex), None, None
                Adj = np.ones(nf, complex)
            base = np.hstack([Q, np.ones((nf, 1))]) if res else Q
            if hold_T is None:
                Phi = base * Aj[:, None]
                Zm = np.ones(nf)
            else:
                Zm = Zh
                Qi = np.full(base.shape[1], high_frequency_fraction(form))
                if res:
                    Qi[-1] = 1.0
                Phi = Zh[:, None] * base * Aj[:, None] + (Adj - Zh * Aj)[:, None] * Qi[None, :]
            Pr = np.vstack([Phi.real, Phi.imag])
            Qo, Ro = np.linalg.qr(Pr)
            try:
                X = sla.solve_triangular(Ro, Qo.T @ Y[j])
                if not np.all(np.isfinite(X)):
                    raise np.linalg.LinAlgError
            except (np.linalg.LinAlgError, ValueError):
                X = np.linalg.lstsq(Pr, Y[j], rcond=None)[0]
            r = (Y[j] - Pr @ X) * Wc[None, :, j]
            Jj = np.zeros((2 * nf, ny, theta0.size))

            def perp(G, Qo=Qo):
                return G - Qo @ (Qo.T @ G)

            for m in range(M):
                for dQ, col in ((dQf, m), (dQz, M + m)):
                    d = dQ[:, m] * Aj * Zm
                    dr = np.concatenate([d.real, d.imag])
                    Jj[:, :, col] = -perp(np.outer(dr, X[m])) * Wc[None, :, j]
            if na and j in act:
                k = act.index(j)
                zoh_d = {} if hold_T is None else {2 * M + k: dAd1, 2 * M + na + k: dAd0}
                for dA, col in ((dA1, 2 * M + k), (dA0, 2 * M + na + k)):
                    dP = base * dA[:, None]
                    if hold_T is not None:
                        dP = Zh[:, None] * dP + (zoh_d[col] - Zh * dA)[:, None] * Qi[None, :]
                    G = np.vstack([dP.real, dP.imag]) @ X
                    Jj[:, :, col] = -perp(G) * Wc[None, :, j]
            r_all.append(r.ravel())
            J_all.append(Jj.reshape(-1, theta0.size))
        rv = np.concatenate(r_all)
        Jv = np.vstack(J_all)
        state.update(key=key, r=rv, J=Jv)
        return rv, Jv

    def fun(theta):
        r, _ = compute(theta)
        return r

    def jac(theta):
        r, J = compute(theta)
        hist.append(float(r @ r))
        bar.update(1)
        bar.set_postfix(stage="poles", error=f"{hist[-1]:.4g}")
        return J

    zlo, zhi = zeta_bounds
    flo, fhi = (np.full(M, 1e-12), np.full(M, np.inf)) if f_bounds is None else f_bounds
    lb = np.concatenate([np.maximum(flo, 1e-12), np.full(M, zlo), np.full(2 * na, 1e-12)])
    ub = np.concatenate([fhi, np.full(M, zhi), np.full(2 * na, np.inf)])
    theta0 = np.clip(theta0, lb, ub)
    sol = least_squares(fun, theta0, jac=jac, bounds=(lb, ub), method="trf", x_scale="jac",
                        ftol=1e-12, xtol=1e-12, gtol=1e-12, max_nfev=max_nfev)
    return sol


def fit_modal(
    omega: ArrayLike,
    H: ArrayLike,
    n_modes: int | None = None,
    *,
    initial: ModalModel | None = None,
    form: str = "inertance",
    residual: str = "full",
    weight: ArrayLike | None = None,
    actuator_inputs: Sequence[int] = (),
    actuator_poles: ArrayLike | None = None,
    actuator_gain: ArrayLike | None = None,
    fit_actuator_poles: bool = False,
    zeta_bounds: tuple[float, float] = (1e-6, 0.5),
    freq_bounds: float | ArrayLike | None = None,
    free: dict | ArrayLike | None = None,
    varpro: bool = True,
    max_nfev: int = 200,
    tol: float = 1e-12,
    allow_unstable: bool = False,
    hold_fs: float | None = None,
    progress: bool = True,
    layout: str | None = None,
    noise_ratio_limit: float = 5.0,
) -> IdentificationResult:
    """Best-practice modal fit: variable projection + Levenberg-Marquardt polish.

    Stage 1 (``varpro=True``): variable projection on the poles.  For fixed
    ``f, zeta`` (and actuator poles) eq. 3.1 is linear in the residue
    matrices ``R^(m)`` and the residual, which are eliminated by linear least
    squares; a trust-region least-squares solver iterates on the poles only
    (Kaufman's analytic Jacobian).  The starting weights do not matter here,
    so wrong-sign or tiny initial weights are harmless.
    Stage 2: every residue is split into ``c^(m) b^(m)`` by its dominant
    singular pair, and all parameters of the rank-one model (eq. 3.1) are
    polished by trust-region reflective least squares
    (:func:`scipy.optimize.least_squares`) on the stacked real and imaginary
    errors of all channels and frequencies, with an analytic Jacobian.  The
    modal-weight gauge (5.3.1) is removed by holding, per mode, the largest
    input weight fixed.  The cost ``sum |E|^2`` is the thesis's
    ``||F||_1`` (eq. 3.5 summed).

    Parameters
    ----------
    omega : (nf,) array
        Strictly increasing frequency grid, rad/s.
    H : (nf, ny, nu) array
        Measured FRF.
    n_modes : int, optional
        Number of modes (needed without ``initial``).
    initial : ModalModel, optional
        Starting model; default :func:`cfs_support.initial_estimation.initial_estimates`.
    form : str
        Used only when ``initial`` is not given.
    residual : {'full', 'rank1', 'none'}
        Quasi-static residual: a full ``ny x nu`` matrix (default), the
        thesis's rank-one ``b^r c^r``, or none.
    weight : (ny, nu) array, optional
        Channel weights on the errors.
    actuator_inputs, actuator_poles, actuator_gain :
        Actuator dynamics (eq. 5.2), used when ``initial`` is not given.
    fit_actuator_poles : bool
        Also fit ``p1 + p2`` and ``p1 p2`` of each actuator.  The gains
        ``m_j`` are held (they only rescale a column, which ``b`` and the
        residual absorb).
    zeta_bounds : (float, float)
        Damping bounds inside (0, 1).
    freq_bounds : float or (M, 2) array, optional
        Limits on the frequencies (3.2.4): a relative tolerance around the
        initial frequencies (e.g. 0.2) or explicit ``(low, high)`` per mode.
        Default ``None``: only ``f > 0``.  Bounds keep the pole search from
        trading a mode for the quasi-static residual (a frequency running to
        0 or far above the band) when two modes start nearly coincident.
    free : dict or bool array, optional
        Restrict the free parameters (as in :func:`fit_thesis`); disables
        stage 1.
    varpro : bool
        Run stage 1.
    max_nfev : int
        Function-evaluation limit per stage.
    tol : float
        Relative cost / step / gradient tolerance of the polish.
    allow_unstable : bool
        Passed to :func:`cfs_support.initial_estimation.initial_estimates`.
    hold_fs : float, optional
        The data were measured through a zero-order hold (the D/A converter
        of 3.4.4) at this sampling rate in Hz: the model is fitted as
        :func:`cfs_support.frf_model.sampled_frd` sees it, so the returned ``model`` describes the
        continuous-time structure.  Without it the half-sample delay of the
        hold biases the frequencies and dampings of an FFT-division
        experiment (on the CFS data: dampings of the 14 rad/s pair by
        25-45 %).
    progress : bool
        tqdm progress bar.
    layout : str, optional
        Axis order of ``H`` (:func:`cfs_support.validation.frd_layout`), e.g.
        ``'ny,nf,nu'`` for ``(n_out, n_freq, n_in)`` data.
    noise_ratio_limit : float
        The fit is reported converged only if its final error is at most this
        many times the noise floor estimated from the residual's roughness
        (:func:`residual_noise_floor`); a model that leaves a smooth misfit
        (a mode missing, a wrong form or pole) is many times above it.

    Returns
    -------
    IdentificationResult
        ``converged`` only if every stage met its own criterion (none stopped
        at its evaluation limit) and the error is near the noise floor;
        ``message`` says which stage stopped and why, with the remedy;
        ``info['stages']`` holds per stage ``nfev``, ``status``,
        ``converged`` and ``stopped``; ``info['noise_floor']`` and
        ``info['noise_ratio']`` the noise-floor check.
    """
    w, A = as_frd_data(omega, H, layout=layout)
    form = canonical_form(form)
    nf, ny, nu = A.shape
    zlo, zhi = as_damping_bounds(zeta_bounds)
    Wc = _check_channel_weight(weight, ny, nu)
    if initial is None:
        if n_modes is None:
            raise ValueError("give n_modes or an initial ModalModel")
        initial = initial_estimates(w, A, n_modes, form=form, residual=residual != "none",
                                    actuator_inputs=actuator_inputs, actuator_poles=actuator_poles,
                                    actuator_gain=actuator_gain, allow_unstable=allow_unstable,
                                    hold_fs=hold_fs)
    elif not isinstance(initial, ModalModel):
        raise TypeError("initial must be a ModalModel")
    if (initial.ny, initial.nu) != (ny, nu):
        raise ValueError(f"H has {ny} outputs x {nu} inputs but the initial model has {initial.ny} x {initial.nu}")
    M = initial.n_modes
    hold_T = hold_period(hold_fs, w)
    f_bounds = None if freq_bounds is None else as_frequency_bounds(freq_bounds, initial.f)
    lay = ModalParameterLayout(M, ny, nu, initial.form, residual, initial.actuator_inputs, hold_T=hold_T)
    n_unknowns = M * (ny + nu + 1) + (ny * nu if lay.residual == "full" else 0)
    check_mode_count(M, nf, ny * nu, n_unknowns=n_unknowns)
    t0 = time.perf_counter()
    hist = []
    stages = []
    _INTERRUPT_BEST.clear()
    bar = tqdm(total=2 * max_nfev, desc="modal fit", disable=not progress, leave=False)
    model = initial
    interrupted = False
    message = ""
    floor = ratio = None
    try:
        hist.append(_weighted_cost(initial, w, A, Wc, hold_fs))
        if varpro and free is None:
            sol = _varpro(w, A, Wc, initial.f.copy(), np.clip(initial.zeta, zlo, zhi), initial.form,
                          lay.residual != "none", initial, fit_actuator_poles, (zlo, zhi), max_nfev, bar, hist,
                          hold_T=hold_T, f_bounds=f_bounds)
            th = sol.x
            na = len(initial.actuator_inputs) if fit_actuator_poles else 0
            g, a1, a0 = actuator_coefficients(initial)
            if na:
                a1, a0 = th[2 * M:2 * M + na], th[2 * M + na:]
            kw = {}
            if initial.actuator_inputs:
                kw = dict(actuator_inputs=initial.actuator_inputs, actuator_gain=g,
                          actuator_poles=np.array([poles_from_coefficients(u, v) for u, v in zip(a1, a0)]))
            tmp = ModalModel(f=th[:M], zeta=th[M:2 * M], c=np.zeros((ny, M)), b=np.zeros((M, nu)),
                             form=initial.form, **kw)
            R, D = fit_residues(w, A, tmp.f, tmp.zeta, form=initial.form, residual=lay.residual != "none",
                                actuator=tmp, hold_fs=hold_fs)
            c, b = rank_one_split(R)
            if lay.residual == "rank1":
                U, s, Vt = np.linalg.svd(D)
                D = s[0] * np.outer(U[:, 0], Vt[0])
            model = ModalModel(f=tmp.f, zeta=tmp.zeta, c=c, b=b, residual=D if initial.form == "inertance" else None,
                               form=initial.form, **kw)
            stages.append({"stage": "variable projection (poles)", "nfev": sol.nfev, "status": sol.status,
                           "message": sol.message, "cost": float(2 * sol.cost)})
        sol2, x_best = _lm_polish(lay, model, w, A, Wc, free, (zlo, zhi), fit_actuator_poles, max_nfev, tol, bar, hist,
                                  f_bounds=f_bounds)
        stages.append({"stage": "Levenberg-Marquardt (all parameters)", "nfev": sol2.nfev, "status": sol2.status,
                       "message": sol2.message, "cost": float(sol2.cost)})
        model = lay.model(x_best, info={"method": "fit_modal"})
        message = f"Levenberg-Marquardt: {sol2.message}"
        E = (sampled_frd(model, w, hold_fs) - A) * Wc[None]
        floor = residual_noise_floor(E)
        converged, problems, ratio = _verdict(stages, float(np.sum(E.real**2 + E.imag**2)), floor,
                                              float(np.sum(np.abs(A * Wc[None]) ** 2)), noise_ratio_limit,
                                              max_nfev, M)
        if problems:
            message = "; ".join(problems)
    except KeyboardInterrupt:
        interrupted = True
        converged = False
        message = "interrupted by user (KeyboardInterrupt); best-so-far model returned"
        best = _INTERRUPT_BEST.pop("model", None)
        if best is not None:
            model = best
    finally:
        bar.close()
    final = _weighted_cost(model, w, A, Wc, hold_fs)
    return IdentificationResult(
        model=model.sorted() if not interrupted else model,
        history=np.asarray(hist),
        n_iter=len(hist) - 1,
        wall_time=time.perf_counter() - t0,
        converged=converged,
        message=message,
        method="variable projection + Levenberg-Marquardt" if (varpro and free is None) else "Levenberg-Marquardt",
        info={"stages": stages, "final_error": final, "noise_floor": floor, "noise_ratio": ratio},
    )


_INTERRUPT_BEST = {}


def residual_noise_floor(E: ArrayLike) -> float:
    """Noise floor of a fit: the cost the true model would have, estimated from the residual's roughness.

    ``E = model - data`` of shape ``(nf, ny, nu)``.  Measurement noise is
    independent from one frequency line to the next while a model error
    (a missing or wrong mode, a wrong form) is smooth on the line spacing, so
    the second difference ``E_{k-1} - 2 E_k + E_{k+1}`` keeps the noise
    (variance ``6 sigma_k^2``) and removes the error:
    ``floor = nf / (nf - 2) * sum |E_{k-1} - 2 E_k + E_{k+1}|^2 / 6``.
    For noise whose variance changes slowly with frequency this is the
    expected ``sum |noise|^2``; a fit whose cost ``sum |E|^2`` is many times
    the floor does not explain the data.
    """
    A = np.asarray(E)
    if A.ndim == 1:
        A = A[:, None, None]
    nf = A.shape[0]
    if nf < 3:
        return float("nan")
    d2 = A[:-2] - 2 * A[1:-1] + A[2:]
    return float(np.sum(d2.real**2 + d2.imag**2) / 6 * nf / (nf - 2))


def _verdict(stages, final, floor, scale, noise_ratio_limit, max_nfev, n_modes):
    """Converged or not, and why: every stage met its own criterion and the cost is near the noise floor."""
    problems = []
    for st in stages:
        st["converged"] = bool(st["status"] > 0)
        if st["status"] == 0:
            st["stopped"] = f"evaluation limit (max_nfev={max_nfev})"
            problems.append(f"{st['stage']} stopped at its evaluation limit ({st['nfev']} evaluations, "
                            f"max_nfev={max_nfev}); pass max_nfev={4 * max_nfev} to let it finish")
        elif st["status"] < 0:
            st["stopped"] = st["message"]
            problems.append(f"{st['stage']} stopped without converging: {st['message']}")
        else:
            st["stopped"] = f"converged: {st['message']}"
    ratio = final / floor if floor > 0 else (1.0 if final <= 0 else float("inf"))
    noise_limited = not (final > 1e-16 * scale and ratio > noise_ratio_limit)
    if not noise_limited:
        problems.append(
            f"the final error {final:.4g} is {ratio:.3g} times the noise floor {floor:.4g} estimated from the "
            f"residual's roughness (limit noise_ratio_limit={noise_ratio_limit:g}): the model does not explain "
            f"the data - a mode missing or spurious, a wrong response form or a wrong pole; try "
            f"n_modes={n_modes + 1}, another band or the form the data have")
    return not problems, problems, ratio


def _weighted_cost(model, w, A, Wc, hold_fs=None):
    E = (sampled_frd(model, w, hold_fs) - A) * Wc[None]
    return float(np.sum(E.real**2 + E.imag**2))


class _LMResult:
    def __init__(self, x, cost, nfev, njev, status, message):
        self.x, self.cost, self.nfev, self.njev, self.status, self.message = x, cost, nfev, njev, status, message


def _levenberg_marquardt(fun, fun_jac, x0, lb, ub, max_nfev, tol, on_iter):
    """Levenberg-Marquardt with Marquardt's diagonal scaling, on the normal equations.

    ``fun(x) -> cost``; ``fun_jac(x) -> (cost, JTJ, JTr)`` with ``J`` the
    Jacobian of the real residual vector.  Written out (instead of
    :func:`scipy.optimize.least_squares`) because the modal Jacobian is tall
    (``2 nf ny nu`` rows) and only its small Gram matrix ``Re(d^H d)`` is
    needed, which is ~10x cheaper than scipy's dense SVD/QR per iteration.
    Bounds are handled by projection.  ``status``: 1 gradient, 2 cost, 3 step
    tolerance met; 0 evaluation limit; -1 damping blew up (no decrease).
    """
    x = np.clip(np.asarray(x0, float), lb, ub)
    cost, A, g = fun_jac(x)
    nfev, njev = 1, 1
    on_iter(cost)
    lam = 1e-3
    status, message = 0, f"evaluation limit max_nfev={max_nfev} reached"
    while nfev < max_nfev:
        dA = np.maximum(np.diag(A), 1e-300)
        if np.max(np.abs(g) / np.sqrt(dA)) <= tol * max(np.sqrt(cost), 1e-300):
            status, message = 1, "gradient tolerance satisfied"
            break
        accepted = False
        while nfev < max_nfev:
            try:
                L = np.linalg.cholesky(A + lam * np.diag(dA))
                dx = -sla.cho_solve((L, True), g)
            except np.linalg.LinAlgError:
                lam *= 10
                continue
            x_new = np.clip(x + dx, lb, ub)
            c_new = fun(x_new)
            nfev += 1
            if np.isfinite(c_new) and c_new < cost:
                accepted = True
                break
            lam *= 4
            if lam > 1e16:
                break
        if not accepted:
            if lam > 1e16:
                status, message = -1, "no decrease along the damped Gauss-Newton step (damping exceeded 1e16)"
            break
        step = np.linalg.norm(x_new - x)
        drop = (cost - c_new) / max(cost, 1e-300)
        x, cost = x_new, c_new
        lam = max(lam / 5, 1e-15)
        cost, A, g = fun_jac(x)
        njev += 1
        on_iter(cost)
        if drop <= tol:
            status, message = 2, f"relative cost reduction below tol={tol:g}"
            break
        if step <= tol * (np.linalg.norm(x) + tol):
            status, message = 3, f"relative step below tol={tol:g}"
            break
    return _LMResult(x, cost, nfev, njev, status, message)


def _lm_polish(lay, model, w, A, Wc, free, zeta_bounds, fit_act, max_nfev, tol, bar, hist, f_bounds=None):
    x0 = lay.pack(model)
    fixed = () if fit_act else ("a1", "a0")
    mask = free_parameter_mask(lay, free, default_fixed=("gain",) + fixed)
    if free is None:
        # Remove the modal-weight gauge (5.3.1): per mode hold the largest |b| fixed.
        b = model.b
        for m in range(lay.M):
            j = int(np.argmax(np.abs(b[m])))
            mask[lay.sl["b"].start + m * lay.nu + j] = False
    zs, fs = lay.sl["zeta"], lay.sl["f"]
    lb = np.full(lay.N, -np.inf)
    ub = np.full(lay.N, np.inf)
    lb[zs], ub[zs] = zeta_bounds
    lb[fs] = 1e-12
    if f_bounds is not None:
        lb[fs] = np.maximum(f_bounds[0], 1e-12)
        ub[fs] = f_bounds[1]
    for key in ("a1", "a0"):
        lb[lay.sl[key]] = 1e-12
    x0 = np.clip(x0, lb, ub)
    Wf = Wc[None]
    T_of = lay.on_grid(w)  # = lay.evaluate(x, w, jac) with the grid's terms computed once

    def full(xf):
        x = x0.copy()
        x[mask] = xf
        return x

    def fun(xf):
        T, _ = T_of(full(xf))
        E = (T - A) * Wf
        return float(np.sum(E.real**2 + E.imag**2))

    def fun_jac(xf):
        x = full(xf)
        T, d = T_of(x, jac=True)
        d = d[..., mask]
        # real stacking J = [Re d; Im d] * weight (much faster BLAS than complex d^H d), written in place
        # (the weights are real: (d * weight).real and .imag without the complex product's copy), column-major
        # as the stacking of d[..., mask] gives it (BLAS then sums J^T J and J^T r in the same order)
        Jt = np.empty((d.shape[-1], 2) + d.shape[:-1])
        np.multiply(d.real, Wf[..., None], out=np.moveaxis(Jt[:, 0], 0, -1))
        np.multiply(d.imag, Wf[..., None], out=np.moveaxis(Jt[:, 1], 0, -1))
        J = Jt.reshape(d.shape[-1], -1).T
        E = ((T - A) * Wf).ravel()
        r = np.concatenate([E.real, E.imag])
        JTJ = J.T @ J
        JTr = J.T @ r
        _INTERRUPT_BEST["model"] = lay.model(x, info={"method": "fit_modal (interrupted)"})
        return float(np.sum(E.real**2 + E.imag**2)), JTJ, JTr

    def on_iter(cost):
        hist.append(cost)
        bar.update(1)
        bar.set_postfix(stage="all", error=f"{cost:.4g}")

    sol = _levenberg_marquardt(fun, fun_jac, x0[mask], lb[mask], ub[mask], max_nfev, tol, on_iter)
    _INTERRUPT_BEST.pop("model", None)
    return sol, full(sol.x)


# ============================================================ staged (3.5.2)
def fit_staged(
    omega: ArrayLike,
    H: ArrayLike,
    initial: ModalModel,
    *,
    simo_input: int = 0,
    method: str = "thesis",
    max_iter: int | tuple[int, int, int] = (150, 150, 150),
    progress: bool = True,
    **kwargs,
) -> IdentificationResult:
    """Staged identification procedure of 3.5.2: SIMO, restricted MIMO, full MIMO.

    1. SIMO: fit the column ``simo_input`` alone -- frequencies, dampings,
       all output weights, that input's weights and residual terms.
    2. Restricted MIMO: all columns; the SIMO parameters are held and only
       the input weights (and residual input terms, actuator gains) of the
       other inputs change.
    3. Full MIMO: all parameters free.

    Parameters
    ----------
    omega, H : data (nf, ny, nu)
    initial : ModalModel
        Starting estimates for all inputs (the other inputs' weights can be
        rough, e.g. ones).
    simo_input : int
        The input used for the SIMO stage.
    method : {'thesis', 'lm'}
        Engine: :func:`fit_thesis`, or :func:`fit_modal` (variable projection
        + Levenberg-Marquardt for the SIMO stage, Levenberg-Marquardt alone
        for the restricted and full MIMO stages, which start from the
        previous stage).
    max_iter : int or 3-tuple
        Iterations (thesis) or function evaluations (lm) per stage.
    **kwargs
        Passed to the engine (e.g. ``zeta_bounds``, ``freq_bounds``).

    Returns
    -------
    IdentificationResult
        Of the final stage; ``info['stages']`` holds all three results.
    """
    if not isinstance(initial, ModalModel):
        raise TypeError("initial must be a ModalModel")
    w, A = as_frd_data(omega, H, shape=(initial.ny, initial.nu))
    nu = initial.nu
    j0 = int(simo_input)
    if not 0 <= j0 < nu:
        raise ValueError(f"simo_input={simo_input} is not an input index in 0..{nu - 1}")
    if method not in ("thesis", "lm"):
        raise ValueError(f"method must be 'thesis' or 'lm', got {method!r}")
    iters = (max_iter,) * 3 if np.ndim(max_iter) == 0 else tuple(max_iter)
    if len(iters) != 3:
        raise ValueError("max_iter must be an int or a 3-tuple")
    residual = kwargs.pop("residual", "rank1")
    if method == "thesis" and residual == "full":
        residual = "rank1"
    t0 = time.perf_counter()

    def run(data, model, free, n, varpro=False):
        if method == "thesis":
            return fit_thesis(w, data, model, max_iter=n, residual=residual, free=free, progress=progress, **kwargs)
        return fit_modal(w, data, initial=model, residual=residual, free=free, varpro=varpro, max_nfev=n,
                         progress=progress, **kwargs)

    # Stage 1: SIMO (column j0)
    simo0 = initial.select(inputs=[j0])
    r1 = run(A[:, :, [j0]], simo0, None, iters[0], varpro=True)
    m1 = r1.model
    # Stage 2: restricted MIMO
    b = initial.b.copy()
    b[:, j0] = m1.b[:, 0]
    R = initial.residual.copy()
    R[:, j0] = m1.residual[:, 0]
    gain = None if initial.actuator_gain is None else initial.actuator_gain.copy()
    if gain is not None and j0 in initial.actuator_inputs and m1.actuator_inputs:
        gain[initial.actuator_inputs.index(j0)] = m1.actuator_gain[0]
    m2_0 = ModalModel(f=m1.f, zeta=m1.zeta, c=m1.c, b=b, residual=R, form=initial.form,
                      actuator_inputs=initial.actuator_inputs, actuator_gain=gain,
                      actuator_poles=initial.actuator_poles)
    M = initial.n_modes
    bmask = np.ones((M, nu), bool)
    bmask[:, j0] = False
    others = np.ones(nu, bool)
    others[j0] = False
    free2 = {"b": bmask, "c": np.zeros((initial.ny, M), bool), "f": np.zeros(M, bool), "zeta": np.zeros(M, bool)}
    if residual == "rank1":
        free2["br"] = others
        free2["cr"] = np.zeros(initial.ny, bool)
    elif residual == "full":
        rm = np.zeros((initial.ny, nu), bool)
        rm[:, others] = True
        free2["R"] = rm
    if initial.actuator_inputs:
        free2["gain"] = np.array([j != j0 for j in initial.actuator_inputs])
    r2 = run(A, m2_0, free2, iters[1])
    # Stage 3: full MIMO
    r3 = run(A, r2.model, None, iters[2])
    return IdentificationResult(
        model=r3.model,
        history=np.concatenate([r2.history, r3.history[1:]]),
        n_iter=r1.n_iter + r2.n_iter + r3.n_iter,
        wall_time=time.perf_counter() - t0,
        converged=r3.converged,
        message=f"stage 3 (full MIMO): {r3.message}",
        method=f"staged 3.5.2 ({method})",
        info={"stages": {"simo": r1, "restricted_mimo": r2, "full_mimo": r3}, "final_error": r3.final_error},
    )
