"""D-scale fitting and D-K iteration (mu-synthesis), thesis Sections 6.3.3-6.3.4.

The D-K iteration of the thesis (and of the MUSYN toolbox it used):

1. K-step: H-infinity synthesis on the D-scaled plant
   ``diag(D_L, I) P diag(D_R^-1, I)`` (first iteration: ``D = I``, eq. 6.6),
   with :func:`cfs_support.synthesis.hinfsyn_checked`.
2. mu-analysis of the (unscaled) closed loop ``M = F_l(P, K)`` on a frequency
   grid: upper and lower bounds of eq. 6.5 from :func:`cfs_support.mu.mu_bounds`,
   which also returns the optimal D-scales per frequency and block.
3. D-step: fit each block's D-scale magnitude with a stable, minimum-phase
   rational function of chosen order (0-4) -- :func:`fit_dscale` -- and collapse
   ``D`` and ``D^-1`` into the plant (6.3.4).
4. Repeat; keep the controller with the smallest mu peak, since "the D-K
   iteration procedure is not guaranteed to converge ... the K from the
   iteration with the smallest value of mu should be used" (6.3.4).

D-scale fit: choice and why
---------------------------
``mu_bounds`` returns only the *magnitude* ``|d(jw)|`` (a positive number per
frequency).  :func:`fit_dscale` fits ``log|D(jw)|`` to ``log d`` by nonlinear
least squares (:func:`scipy.optimize.least_squares`, analytic Jacobian) over a
parametrisation that is stable and minimum phase *by construction*::

    D(s) = exp(k) * prod_i q_i^N(s) / prod_i q_i^D(s),
    q(s) = s^2 + e^a s + e^b   (second-order factor)   or   s + e^c   (first order)

(both roots of ``s^2 + a s + b`` are in the open left half plane iff
``a, b > 0``, so every stable min-phase biproper D of the given order is
reachable, and no spectral factorisation or pole reflection is needed).
Several deterministic starts are tried and the best kept.  A fit whose
poles or zeros nevertheless come out on/too close to the imaginary axis
(numerical degeneracy of the exponentials) raises ``ValueError``.

SLICOT SB10YD (present in slycot 0.7.1 and used by dkpy's
``DScaleFitSlicot``) fits *complex* frequency data; fed a magnitude with zero
phase (as dkpy does) it fits a function no stable min-phase rational can
match, and the magnitude fit suffers.  The log-magnitude fit matches what the
D-scale means (only ``|d|`` matters in ``sigma_max(D M D^-1)``) and is
weighted by the mu upper bound so the fit is best where mu is large.

dkpy 0.1.9: evaluated, not used
-------------------------------
dkpy implements the same loop on python-control.  It was evaluated as a
dependency (benchmarks/bench_dk.py runs both) and not built upon because:

* its loop returns the *last* controller, not the best one (6.3.4 asks for
  the best -- mu may rise again);
* its K-step is plain :func:`control.hinfsyn` (SB10AD at gamma = optimal):
  no assumption checks (a rank-deficient D12/D21 makes SB10AD spin), no
  sub-optimal gamma, no ``rho(X_inf Y_inf)`` (6.5.3);
* its mu upper bound is an LMI bisection through cvxpy per frequency, one to
  two orders of magnitude slower than :mod:`cfs_support.mu` (vectorised over
  the grid), and it has no lower bound;
* its D-fit feeds magnitude data as zero-phase complex data to SB10YD (above);
* no progress bar, no interruption handling, no per-iteration record of gamma
  and rho.

The loop itself is ~150 lines; owning it lets us plug in our mu, our checked
synthesis, and keep the per-iteration records notebook 06 plots.

On dkpy's shipped Mackenroth airframe examples (same plant, 100-frequency
grid and order-4 fits, both with SB10AD-based K-steps; measured in one run of
``benchmarks/bench_dk.py``, ``results_dk.json`` ``dkpy_examples``) this loop
reaches a lower or equal mu peak in a fraction of dkpy's time: see the
stored numbers (airframe, 3 K-steps: 0.9848 in 51 s against dkpy's 0.9850
in 983 s; non-square example, 4 K-steps: 0.9768 in 35 s against 0.9776 in
1727 s; a loaded 2-core machine).  dkpy's shipped airframe example
itself fails in dkpy 0.1.9 (its 8 x 7 performance block does not match the
plant's 7 w / 8 z channels); it is run with the orientation of its
non-square example.

Recovery: a K-step that fails on the D-scaled plant does not stop the
iteration; see :func:`dk_iteration` (Notes).

Repeated-scalar and real blocks (the docking block of Chapter 7): mu is
computed for the true structure (mixed mu with D-G scales for real blocks,
in :mod:`cfs_support.mu`), but the D-step fits only the *diagonal* of the
block's D matrix, one scalar fit per channel (a diagonal D commutes with
``delta I``, so it is a valid -- if not optimal -- scaling), and G-scales are
not fitted: the K-step treats the block as complex.  This is the usual
complex D-K approximation and is conservative.

Interruption: :func:`dk_iteration` catches ``KeyboardInterrupt`` between or
inside iterations and returns the best result so far with
``result.interrupted = True`` (re-raised if not even the first iteration
finished).
"""
from __future__ import annotations

import itertools
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import control
import numpy as np
import scipy.linalg
import scipy.optimize
from numpy.typing import ArrayLike
from tqdm import tqdm

from .mu import BlockStructure, MuResult, mu_bounds
from .synthesis import DeltaBlock, HinfResult, SynthesisSetup, hinfsyn_checked
from .validation import as_frequency_grid

__all__ = [
    "DScaleFit",
    "fit_dscale",
    "dscale_system",
    "DKIteration",
    "DKResult",
    "dk_iteration",
    "to_mu_structure",
    "closed_loop_frd",
    "kstep_problem",
]

MAX_DSCALE_ORDER = 4


# ---------------------------------------------------------------------------
# D-scale fit
# ---------------------------------------------------------------------------
@dataclass
class DScaleFit:
    """Stable, minimum-phase rational fit of a D-scale magnitude (6.3.3).

    Attributes
    ----------
    sys : control.StateSpace
        SISO fit ``D(s)`` (biproper).
    order : int
    gain : float
        ``exp(k)``.
    num, den : ndarray
        Polynomial coefficients (descending powers of s).
    poles, zeros : ndarray
    omega : ndarray
        Frequencies of the fitted data.
    data : ndarray
        Fitted magnitudes ``|d(jw)|``.
    log_rms : float
        Weighted RMS error of ``log|D(jw)| - log d`` (natural log).
    """

    sys: control.StateSpace
    order: int
    gain: float
    num: np.ndarray
    den: np.ndarray
    poles: np.ndarray
    zeros: np.ndarray
    omega: np.ndarray
    data: np.ndarray
    log_rms: float

    def magnitude(self, omega: ArrayLike | None = None) -> np.ndarray:
        """``|D(jw)|`` on ``omega`` [rad/s] (default: the fitted grid)."""
        w = self.omega if omega is None else as_frequency_grid(omega)
        s = 1j * w
        return np.abs(np.polyval(self.num, s) / np.polyval(self.den, s))

    @property
    def inverse(self) -> control.StateSpace:
        """``D(s)^-1`` as a StateSpace (stable because D is minimum phase)."""
        return _ss_tf(self.den, self.num)


def _ss_tf(num, den):
    s = control.tf2ss(control.tf(np.atleast_1d(num), np.atleast_1d(den)))
    return control.StateSpace(s.A, s.B, s.C, s.D)


def _factor_layout(order):
    nq, nl = divmod(order, 2)
    return nq, nl


def _logmag_and_jac(theta, w2, order):
    """log|D(jw)| and its Jacobian for the parametrisation of :func:`fit_dscale`."""
    nq, nl = _factor_layout(order)
    val = np.full(w2.shape, theta[0])
    jac = np.zeros((w2.size, theta.size))
    jac[:, 0] = 1.0
    i = 1
    for sgn in (1.0, -1.0):  # numerator, denominator
        for _ in range(nq):
            a, b = np.exp(theta[i]), np.exp(theta[i + 1])
            q = (b - w2) ** 2 + a * a * w2
            val += sgn * 0.5 * np.log(q)
            jac[:, i] = sgn * a * a * w2 / q
            jac[:, i + 1] = sgn * (b - w2) * b / q
            i += 2
        for _ in range(nl):
            c = np.exp(theta[i])
            q = w2 + c * c
            val += sgn * 0.5 * np.log(q)
            jac[:, i] = sgn * c * c / q
            i += 1
    return val, jac


def _theta_to_tf(theta, order):
    nq, nl = _factor_layout(order)
    polys = []
    i = 1
    for _ in range(2):
        p = np.array([1.0])
        for _ in range(nq):
            p = np.polymul(p, [1.0, np.exp(theta[i]), np.exp(theta[i + 1])])
            i += 2
        for _ in range(nl):
            p = np.polymul(p, [1.0, np.exp(theta[i])])
            i += 1
        polys.append(p)
    return np.exp(theta[0]) * polys[0], polys[1]


def _initial_thetas(w, logd, order):
    """Deterministic multi-start: corner frequencies log-spaced over the grid,
    numerator corners shifted up/down against the denominator's, damping 0.7
    or 0.2, and (odd orders >= 3) the first-order factor placed below or above
    the second-order ones, independently for numerator and denominator."""

    nq, nl = _factor_layout(order)
    nfac = nq + nl
    lw0, lw1 = np.log(w[0]), np.log(w[-1])
    k0 = float(np.mean(logd))
    pos = lw0 + (np.arange(nfac) + 0.5) / nfac * (lw1 - lw0)
    perms = [tuple(range(nfac))]
    if nq and nl:
        perms.append(tuple(range(nfac))[::-1])
    zetas = (0.7, 0.2) if nq else (0.7,)
    starts = []
    for r, zeta, pn, pd in itertools.product((1.0, 3.0, 1.0 / 3.0), zetas, perms, perms):
        th = [k0]
        for rr, perm in ((r, pn), (1.0 / r, pd)):
            p = pos[list(perm)]
            for j in range(nq):
                wc = np.exp(p[j]) * rr
                th += [np.log(2 * zeta * wc), 2 * np.log(wc)]
            for j in range(nl):
                th += [np.log(np.exp(p[nq + j]) * rr)]
        starts.append(np.array(th))
    return starts


def fit_dscale(omega: ArrayLike, d: ArrayLike, order: int, *, weights: ArrayLike | None = None,
               axis_margin: float = 1e-9, corner_range: float | None = None) -> DScaleFit:
    """Fit a stable, minimum-phase ``D(s)`` of given order to ``|d(jw)|`` (6.3.3).

    Parameters
    ----------
    omega : array_like, shape (nf,)
        Frequencies [rad/s], strictly increasing and positive.
    d : array_like, shape (nf,)
        D-scale magnitudes (positive; complex input is replaced by its modulus).
    order : int
        0 (constant) to 4.
    weights : array_like, shape (nf,), optional
        Nonnegative weights of the log-magnitude residuals (e.g. the mu upper
        bound, to fit best where mu is large).
    axis_margin : float
        A pole or zero with ``Re >= -axis_margin * |.|`` is rejected.
    corner_range : float, optional
        Keep every corner frequency (pole and zero magnitude) within
        ``[omega[0] / corner_range, omega[-1] * corner_range]`` (> 1).  The
        default (None) allows a factor ``e^6 ~ 400``.  A D-scale whose data
        rise at the top of the grid (where the uncertainty channel carries
        almost no signal) otherwise tends to put a pole hundreds of times
        above the grid; that pole is meaningless for mu but makes the scaled
        plant stiff enough that the H-infinity Riccati solutions of the next
        K-step are numerically lost (seen on the CFS voice-coil setup of
        notebook 06).  A second-order factor ``s^2 + a s + b`` is bounded
        through its natural frequency ``sqrt(b)`` and ``a <= e * corner_range
        * omega[-1]`` (so one root of an overdamped factor may reach that).

    Returns
    -------
    DScaleFit

    Raises
    ------
    ValueError
        Negative/too-large/non-integer order, bad data, or a fit whose poles or
        zeros are not strictly in the left half plane.
    """
    w = as_frequency_grid(omega)
    if w[0] <= 0:
        raise ValueError("omega must be positive for a D-scale fit (log-frequency data)")
    if isinstance(order, bool) or int(order) != order:
        raise ValueError(f"D-scale fit order must be an integer, got {order!r}")
    order = int(order)
    if order < 0:
        raise ValueError(f"D-scale fit order must be >= 0, got {order}")
    if order > MAX_DSCALE_ORDER:
        raise ValueError(f"D-scale fit order must be <= {MAX_DSCALE_ORDER}, got {order}")
    d = np.asarray(d)
    dm = (np.abs(d) if np.iscomplexobj(d) else d).astype(float).ravel()
    if dm.shape != w.shape:
        raise ValueError(f"d has {dm.size} values but omega has {w.size} frequencies")
    if not np.all(np.isfinite(dm)) or np.any(dm <= 0):
        raise ValueError("d must be finite and positive (D-scale magnitudes)")
    if 2 * order + 1 > w.size:
        raise ValueError(f"order {order} needs at least {2 * order + 1} frequencies, got {w.size}")
    if weights is None:
        wt = np.ones_like(w)
    else:
        wt = np.asarray(weights, float).ravel()
        if wt.shape != w.shape or not np.all(np.isfinite(wt)) or np.any(wt < 0) or wt.sum() <= 0:
            raise ValueError("weights must be finite, nonnegative, not all zero, one per frequency")
    if corner_range is not None and (isinstance(corner_range, bool) or not np.isfinite(corner_range)
                                     or corner_range <= 1.0):
        raise ValueError(f"corner_range must be a finite factor > 1, got {corner_range!r}")
    sw = np.sqrt(wt / wt.sum())
    logd = np.log(dm)
    w2 = w * w
    if order == 0:
        k0 = float(np.sum(wt * logd) / wt.sum())
        theta = np.array([k0])
    else:
        last = {}  # the Jacobian computed with the last residual: least_squares asks for it at that point

        def fun(th):
            v, J = _logmag_and_jac(th, w2, order)
            last["theta"], last["J"] = np.array(th, copy=True), J
            return sw * (v - logd)

        def jac(th):
            if "theta" in last and np.array_equal(th, last["theta"]):
                J = last["J"]
            else:
                _, J = _logmag_and_jac(th, w2, order)
            return sw[:, None] * J

        margin = 6.0 if corner_range is None else float(np.log(corner_range))
        lo_c, hi_c = np.log(w[0]) - margin, np.log(w[-1]) + margin
        nq, nl = _factor_layout(order)
        lb, ub = [-np.inf], [np.inf]
        for _ in range(2):
            lb += [lo_c, 2 * lo_c] * nq + [lo_c] * nl
            ub += [hi_c + 1.0, 2 * hi_c] * nq + [hi_c] * nl
        lb, ub = np.array(lb), np.array(ub)
        best = None
        for th0 in _initial_thetas(w, logd, order):
            th0 = np.clip(th0, lb + 1e-9, ub - 1e-9)
            sol = scipy.optimize.least_squares(fun, th0, jac=jac, bounds=(lb, ub), method="trf",
                                               x_scale="jac", xtol=1e-12, ftol=1e-12, gtol=1e-12,
                                               max_nfev=400)
            if best is None or sol.cost < best.cost:
                best = sol
        theta = best.x
    num, den = _theta_to_tf(theta, order)
    poles, zeros = np.roots(den), np.roots(num)
    for r, what in ((poles, "poles (unstable/marginal fit)"), (zeros, "zeros (non-minimum-phase fit)")):
        if r.size and np.any(r.real >= -axis_margin * np.maximum(np.abs(r), 1e-300)):
            raise ValueError(f"D-scale fit of order {order} has right-half-plane or imaginary-axis {what}: {r}")
    sys = _ss_tf(num, den)
    v, _ = _logmag_and_jac(theta, w2, order) if order else (np.full(w.shape, theta[0]), None)
    rms = float(np.sqrt(np.sum((sw * (v - logd)) ** 2)))
    return DScaleFit(sys=sys, order=order, gain=float(np.exp(theta[0])), num=num, den=den,
                     poles=poles, zeros=zeros, omega=w, data=dm, log_rms=rms)


def _diag_ss(sislist):
    """Block-diagonal StateSpace of SISO systems."""
    return control.StateSpace(*_unpack(control.append(*sislist))) if len(sislist) > 1 else sislist[0]


def _unpack(s):
    return s.A, s.B, s.C, s.D


def dscale_system(fits: Sequence, structure: BlockStructure, left: bool = True) -> control.StateSpace:
    """Assemble ``D_L(s)`` (left) or ``D_R(s)^-1`` (right) from per-block fits.

    Parameters
    ----------
    fits : list
        One entry per block: a :class:`DScaleFit` (full block: ``d(s) I``),
        a list of fits (repeated-scalar block: diagonal ``diag(d_i(s))``), or
        ``None`` (identity, e.g. the performance block).
    structure : cfs_support.mu.BlockStructure
    left : bool
        ``D_L`` on the z-side (``q_k`` channels per block) if True, else the
        inverse ``D_R^-1`` on the w-side (``p_k`` channels).

    Returns
    -------
    control.StateSpace
    """
    parts = []
    for k, f in enumerate(fits):
        sl = structure.rows[k] if left else structure.cols[k]
        size = sl.stop - sl.start
        if f is None:
            parts += [control.StateSpace([], [], [], [[1.0]])] * size
        elif isinstance(f, DScaleFit):
            s = f.sys if left else f.inverse
            parts += [s] * size
        else:
            if len(f) != size:
                raise ValueError(f"block {k}: {len(f)} diagonal fits for {size} channels")
            parts += [fi.sys if left else fi.inverse for fi in f]
    return _diag_ss(parts)


# ---------------------------------------------------------------------------
# D-K iteration
# ---------------------------------------------------------------------------
def to_mu_structure(blocks: Sequence | BlockStructure) -> BlockStructure:
    """Convert a list of :class:`~cfs_support.synthesis.DeltaBlock` to a mu BlockStructure.

    A :class:`cfs_support.mu.BlockStructure` or any specification it accepts
    is passed through.
    """
    if isinstance(blocks, BlockStructure):
        return blocks
    blocks = list(blocks)
    if blocks and all(isinstance(b, DeltaBlock) for b in blocks):
        spec = []
        for b in blocks:
            if b.kind == "full":
                spec.append((b.n_out, b.n_in))
            elif b.kind == "repeated_real":
                spec.append((b.n_in, b.n_in, "real"))
            else:
                spec.append((b.n_in, b.n_in, "scalar"))
        return BlockStructure(spec)
    return BlockStructure(blocks)


def closed_loop_frd(M: control.StateSpace, omega: ArrayLike) -> np.ndarray:
    """Frequency response of a continuous StateSpace, shape ``(nf, ny, nu)``.

    Hessenberg reduction once, then one triangular-ish solve per frequency
    (:func:`scipy.linalg.solve` on the Hessenberg form): cheaper than
    repeated dense solves for the 50-100 state closed loops of D-K.

    Parameters
    ----------
    M : control.StateSpace
        Continuous-time system (e.g. the closed loop ``F_l(P, K)``).
    omega : array_like
        Frequencies [rad/s], strictly increasing.

    Returns
    -------
    ndarray, shape (nf, ny, nu)
        ``C (jw I - A)^-1 B + D`` at every frequency.
    """
    w = as_frequency_grid(omega)
    A, B, C, D = (np.asarray(X, float) for X in (M.A, M.B, M.C, M.D))
    n = A.shape[0]
    if n == 0:
        return np.broadcast_to(D, (w.size,) + D.shape).astype(complex)
    H, Q = scipy.linalg.hessenberg(A, calc_q=True)
    Bh = Q.T @ B
    Ch = C @ Q
    out = np.empty((w.size, C.shape[0], B.shape[1]), complex)
    I = np.eye(n)
    for k, wk in enumerate(w):
        X = scipy.linalg.solve(1j * wk * I - H, Bh, check_finite=False)
        out[k] = Ch @ X + D
    return out


@dataclass
class DKIteration:
    """Record of one D-K iteration (what notebook 06 plots).

    Attributes
    ----------
    iteration : int
        0-based; iteration 0 uses ``D = I``.
    K : control.StateSpace
        Controller of this iteration.
    gamma, gamma_opt, rho : float
        H-infinity level used, optimal level, ``rho(X_inf Y_inf)/gamma^2`` (6.5.3).
    mu_upper, mu_lower : ndarray, shape (nf,)
        mu bounds of ``F_l(P, K)`` on the grid (``mu_lower`` is computed when
        first read: the D-K iteration itself needs only the upper bound).
    mu : cfs_support.mu.MuResult
        The mu analysis of ``F_l(P, K)`` on the grid (both bounds, the
        D-scales, the lower bound's perturbation).
    mu_peak : float
        ``max(mu_upper)``.
    mu_peak_omega : float
        Frequency of the peak.
    d_data : list
        Per block: D-scale magnitudes from mu (``(nf,)`` full block, ``(nf, n)``
        diagonal of a scalar block; ``None`` for the last block).
    d_fits_used : list
        The D fits that scaled the plant *for this* K-step (None at iteration 0).
    n_states_plant, n_states_K : int
        States of the scaled plant and of the controller (6.5.5).
    seconds : float
        Wall time of the iteration.
    recovery : str
        Empty if the K-step ran on the D-scaled plant as fitted; otherwise
        what failed (the D fit, or the K-step: infeasible, unstable or
        ill-conditioned, see :func:`kstep_problem`) and which recovery was
        used (bounded corners, lower order, or the previous D).
    """

    iteration: int
    K: control.StateSpace
    gamma: float
    gamma_opt: float | None
    rho: float
    mu_upper: np.ndarray
    mu: MuResult = field(repr=False)
    mu_peak: float
    mu_peak_omega: float
    d_data: list
    d_fits_used: list | None
    n_states_plant: int
    n_states_K: int
    seconds: float
    recovery: str = ""

    @property
    def mu_lower(self) -> np.ndarray:
        """The mu lower bound of ``F_l(P, K)`` on the grid (computed on first read)."""
        return np.asarray(self.mu.lower, float)

    def d_magnitude(self, block: int) -> float | None:
        """Average magnitude over the grid of a block's D-scale data (6.5.5)."""
        d = self.d_data[block]
        return None if d is None else float(np.exp(np.mean(np.log(np.abs(d)))))


@dataclass
class DKResult:
    """Result of :func:`dk_iteration`.

    Attributes
    ----------
    K : control.StateSpace
        Best controller (smallest mu peak).
    best : int
        Index of the best iteration.
    mu_peak : float
        Its mu upper-bound peak.
    iterations : list of DKIteration
    omega : ndarray
    structure : cfs_support.mu.BlockStructure
    interrupted : bool
        True if stopped by KeyboardInterrupt (results are best-so-far).
    seconds : float
        Wall time.
    stopped_reason : str
        Non-empty if the iteration stopped before ``n_iter`` K-steps because a
        K-step failed and no recovery worked (the best controller so far is
        returned).  Recovered K-steps do not stop the iteration; they are
        recorded in ``iterations[i].recovery``.
    """

    K: control.StateSpace
    best: int
    mu_peak: float
    iterations: list[DKIteration]
    omega: np.ndarray
    structure: BlockStructure
    interrupted: bool = False
    seconds: float = 0.0
    stopped_reason: str = ""

    @property
    def recovered(self) -> list[int]:
        """Indices of the iterations whose K-step needed a recovery (see :class:`DKIteration`)."""
        return [i for i, it in enumerate(self.iterations) if it.recovery]

    def fits_from(self, i: int) -> list | None:
        """D-scale fits made from iteration ``i``'s mu data (used by the K-step
        of iteration ``i+1``); None for the last iteration."""
        return self.iterations[i + 1].d_fits_used if i + 1 < len(self.iterations) else None

    def table(self) -> list[dict]:
        """Per-iteration summary rows (dicts) for printing/JSON."""
        rows = []
        for it in self.iterations:
            rows.append({
                "iteration": it.iteration, "gamma": it.gamma, "rho": it.rho,
                "mu_peak": it.mu_peak, "mu_peak_omega": it.mu_peak_omega,
                "mu_lower_peak": float(np.max(it.mu_lower)),
                "n_states_plant": it.n_states_plant, "n_states_K": it.n_states_K,
                "d_avg": [it.d_magnitude(k) for k in range(len(it.d_data))],
                "seconds": it.seconds,
            })
        return rows


def _orders(order, nblocks):
    if isinstance(order, (int, np.integer)) and not isinstance(order, bool):
        out = [int(order)] * (nblocks - 1)
    else:
        out = list(order)
        if len(out) != nblocks - 1:
            raise ValueError(
                f"order must be an int or one order per fitted block ({nblocks - 1}: all but "
                f"the last, performance block), got {len(out)}"
            )
    for o in out:
        if isinstance(o, bool) or int(o) != o or o < 0:
            raise ValueError(f"D-scale fit order must be a nonnegative integer, got {o!r}")
        if o > MAX_DSCALE_ORDER:
            raise ValueError(f"D-scale fit order must be <= {MAX_DSCALE_ORDER}, got {o}")
    return [int(o) for o in out]


def _scaled_plant(P, DL, DRi, nmeas, ncon):
    Lz = control.append(DL, control.StateSpace([], [], [], np.eye(nmeas)))
    Rw = control.append(DRi, control.StateSpace([], [], [], np.eye(ncon)))
    S = control.series(Rw, P, Lz)  # Lz * P * Rw
    return control.StateSpace(S.A, S.B, S.C, S.D)


def kstep_problem(res: HinfResult, *, norm_rtol: float = 1e-2) -> str | None:
    """Why a K-step result cannot be used (None if it can).

    Checks what :func:`~cfs_support.synthesis.hinfsyn_checked` returned: a
    finite controller, an internally stable closed loop (the K-step's
    guarantee, 6.3.4) and an achieved closed-loop norm not above the reported
    gamma by more than ``norm_rtol`` (relative).  A D-scaled plant whose
    Riccati solutions are numerically lost fails one of these.

    Parameters
    ----------
    res : HinfResult
    norm_rtol : float
        Relative tolerance on ``clnorm <= gamma``.

    Returns
    -------
    str or None
    """
    mats = [np.asarray(X, float) for X in (res.K.A, res.K.B, res.K.C, res.K.D)]
    if not (np.isfinite(res.gamma) and all(np.all(np.isfinite(X)) for X in mats)):
        return "non-finite controller or gamma"
    A = np.asarray(res.CL.A, float)
    if A.size:
        ev = np.linalg.eigvals(A)
        scale = max(1.0, float(np.abs(ev).max()))
        if not np.all(np.isfinite(ev)) or ev.real.max() >= -1e-12 * scale:
            return f"closed loop not stable (largest real part of a pole {ev.real.max():.3g})"
    if not np.isfinite(res.clnorm) or res.clnorm > res.gamma * (1 + norm_rtol):
        return (f"achieved closed-loop norm {res.clnorm:.6g} exceeds gamma {res.gamma:.6g} "
                f"(ill-conditioned scaled plant)")
    return None


def _fit_blocks(w, d_data, wts, orders, fopt, structure):
    """D fits for every block but the last (per block: a fit or a list of diagonal fits)."""
    nblocks = len(structure.kinds)
    new = []
    for k in range(nblocks):
        if k == nblocks - 1:
            new.append(None)
        elif structure.kinds[k] == "full":
            new.append(fit_dscale(w, d_data[k], orders[k], weights=wts, **fopt))
        else:
            new.append([fit_dscale(w, d_data[k][:, i], orders[k], weights=wts, **fopt)
                        for i in range(d_data[k].shape[1])])
    return new


def _dstep_attempts(w, d_data, wts, orders, fopt, structure, previous):
    """D-scalings to try for a K-step, in order (lazily): ``(label, fits, error)``.

    1. the fits as requested (``orders``, ``fopt``);
    2. the same orders with the corners bounded to ``corner_range`` 10, then 3
       (a bounded high-frequency gain of ``D`` and ``D^-1``);
    3. lower orders, down to 0 (a constant D);
    4. the D of the previous successful K-step (``None``: ``D = I``).
    """
    def attempt(label, ords, opts):
        try:
            return label, _fit_blocks(w, d_data, wts, ords, opts, structure), None
        except ValueError as exc:
            return label, None, str(exc)

    yield attempt(f"D fits of order {orders}", orders, fopt)
    cr0 = fopt.get("corner_range")
    if max(orders, default=0) > 0:
        for cr in (10.0, 3.0):
            if cr0 is None or cr0 > cr:
                yield attempt(f"D refit of order {orders} with corner_range={cr:g}", orders,
                              {**fopt, "corner_range": cr})
    for o in range(max(orders, default=0) - 1, -1, -1):
        lower = [min(x, o) for x in orders]
        yield attempt(f"D refit with lower order {lower}", lower, fopt)
    yield ("the previous iteration's D" + (" (D = I)" if previous is None else ""), previous, None)


def dk_iteration(setup: SynthesisSetup | control.StateSpace, omega: ArrayLike, *, n_iter: int = 4,
                 order: int | Sequence[int] = 1, nmeas: int | None = None, ncon: int | None = None,
                 blocks: Sequence | BlockStructure | None = None, hinf_options: dict | None = None,
                 mu_options: dict | None = None, fit_weighting: str = "mu", fit_options: dict | None = None,
                 progress: bool = True) -> DKResult:
    """mu-synthesis by D-K iteration (6.3.4).

    Parameters
    ----------
    setup : SynthesisSetup or control.StateSpace
        Synthesis setup (from :func:`cfs_support.synthesis.synthesis_setup`);
        or a generalized plant, then ``nmeas``, ``ncon`` and ``blocks`` are needed.
    omega : array_like
        Frequency grid [rad/s] for mu and the D-scale fits (positive).
    n_iter : int
        Number of K-steps (iteration 0 has ``D = I``).
    order : int or sequence of int
        D-scale fit order (0-4), one for all blocks or one per block except
        the last (performance) block, whose scale is 1.
    nmeas, ncon, blocks
        Only when ``setup`` is a plain plant; ``blocks`` is a list of
        :class:`~cfs_support.synthesis.DeltaBlock` or a mu block specification.
    hinf_options : dict, optional
        Passed to :func:`~cfs_support.synthesis.hinfsyn_checked`
        (e.g. ``{"rho_max": 0.45}`` or ``{"gamma_factor": 1.05}``).
    mu_options : dict, optional
        Passed to :func:`cfs_support.mu.mu_bounds`.
    fit_weighting : {"mu", "uniform"}
        Weight the D-fit residuals by the mu upper bound (default) or uniformly.
    fit_options : dict, optional
        Passed to :func:`fit_dscale` (e.g. ``{"corner_range": 3.0}`` to keep
        the D-scale poles and zeros near the grid).
    progress : bool
        tqdm progress bar over the iterations.

    Returns
    -------
    DKResult
        Best controller and per-iteration records.  On ``KeyboardInterrupt``
        the best-so-far is returned with ``interrupted=True``.

    Notes
    -----
    Recovery (the iteration does not stop while K-steps remain): when the
    D fit fails, or the K-step on the D-scaled plant raises (e.g. no
    admissible gamma because the fitted D's high-frequency gains blow up
    ``D11``) or returns an unusable controller (:func:`kstep_problem`:
    unstable closed loop, achieved norm above gamma), the D is refitted with
    the corners bounded (``corner_range`` 10, then 3), then with lower orders
    down to 0, and finally the previous iteration's D is reused.  What failed
    and what was used is written to that iteration's ``recovery``.  Only if
    all of these fail does the iteration stop (``stopped_reason``).  D-K
    iteration has no convergence guarantee (6.3.4): the result reports the
    best iteration, not convergence.

    Raises
    ------
    ValueError
        Bad arguments, or the first K-step (``D = I``) is infeasible.
    """
    if isinstance(setup, SynthesisSetup):
        P, nmeas, ncon = setup.P, setup.nmeas, setup.ncon
        blocks = setup.blocks if blocks is None else blocks
    else:
        P = setup
        if nmeas is None or ncon is None or blocks is None:
            raise ValueError("with a plain plant, nmeas, ncon and blocks are required")
    if not isinstance(P, control.StateSpace):
        raise TypeError(f"setup must be a SynthesisSetup or control.StateSpace, got {type(P).__name__}")
    w = as_frequency_grid(omega)
    if w[0] <= 0:
        raise ValueError("omega must be positive (D-scales are fitted on a log-frequency grid)")
    if isinstance(n_iter, bool) or int(n_iter) != n_iter or n_iter < 1:
        raise ValueError(f"n_iter must be a positive integer, got {n_iter!r}")
    if fit_weighting not in ("mu", "uniform"):
        raise ValueError(f"fit_weighting must be 'mu' or 'uniform', got {fit_weighting!r}")
    structure = to_mu_structure(blocks)
    nz, nw = P.noutputs - nmeas, P.ninputs - ncon
    if structure.n_rows != nz or structure.n_cols != nw:
        raise ValueError(
            f"block structure covers {structure.n_rows} z / {structure.n_cols} w channels but the "
            f"plant has {nz} error outputs / {nw} exogenous inputs"
        )
    nblocks = len(structure.kinds)
    orders = _orders(order, nblocks)
    hopt = dict(hinf_options or {})
    fopt = dict(fit_options or {})
    unknown = sorted(set(fopt) - {"corner_range", "axis_margin"})
    if unknown:
        raise ValueError(f"fit_options: unknown key(s) {unknown}; allowed: 'corner_range', 'axis_margin'")
    mopt = dict(mu_options or {})
    mopt.setdefault("progress", False)
    mopt.setdefault("defer_lower", True)   # the D-step needs only the upper bound; mu_lower is read on demand

    t_start = time.perf_counter()
    records: list[DKIteration] = []
    best = None
    interrupted = False
    stopped = ""
    fits = None            # D fits of the last successful K-step (None: D = I)
    data = None            # (d_data, weights) of the last mu analysis
    bar = tqdm(range(int(n_iter)), desc="D-K iteration", disable=not progress)
    try:
        for it in bar:
            t0 = time.perf_counter()
            if data is None:
                attempts = iter([("D = I", None, None)])
            else:
                attempts = _dstep_attempts(w, data[0], data[1], orders, fopt, structure, fits)
            res, Ps, used, notes = None, P, None, []
            unchecked = None       # first K-step that only failed kstep_problem (iteration 0)
            for label, cand, err in attempts:
                if err is not None:                       # the D fit itself failed
                    notes.append(f"{label}: D fit failed: {err}")
                    continue
                Pc = P if cand is None else _scaled_plant(
                    P, dscale_system(cand, structure, left=True),
                    dscale_system(cand, structure, left=False), nmeas, ncon)
                try:
                    rc = hinfsyn_checked(Pc, nmeas, ncon, **hopt)
                    problem = kstep_problem(rc)
                except ValueError as exc:
                    rc, problem = None, str(exc)
                if problem is None:
                    res, Ps, used = rc, Pc, cand
                    if notes:
                        notes.append(f"used {label}")
                    break
                notes.append(f"{label}: K-step failed: {problem}")
                if rc is not None and unchecked is None:
                    unchecked = (rc, Pc, cand)
            if res is None and data is None and unchecked is not None:
                # nothing to fall back to at D = I: keep the K-step, say what is wrong with it
                res, Ps, used = unchecked
                notes.append("no alternative at D = I: this K-step is used as it is")
                warnings.warn(f"D-K iteration {it}: {'; '.join(notes)}", RuntimeWarning, stacklevel=2)
            if res is None:
                if best is None:
                    raise ValueError(f"iteration {it}: H-infinity synthesis failed: {'; '.join(notes)}")
                stopped = (f"iteration {it}: H-infinity synthesis on the D-scaled plant failed and no "
                           f"recovery worked: {'; '.join(notes)}")
                break
            fits = used
            K = res.K
            M = P.lft(K, ny=nmeas, nu=ncon)
            Mf = closed_loop_frd(M, w)
            mres = mu_bounds(Mf, structure, **mopt)
            up = np.asarray(mres.upper, float)
            kpk = int(np.argmax(up))
            d_data = []
            for k in range(nblocks):
                if k == nblocks - 1:
                    d_data.append(None)
                elif structure.kinds[k] == "full":
                    d_data.append(np.abs(np.asarray(mres.d_scales[k])).astype(float))
                else:
                    Dk = np.asarray(mres.d_scales[k])
                    d_data.append(np.abs(np.diagonal(Dk, axis1=1, axis2=2)).astype(float))
            rec = DKIteration(iteration=it, K=K, gamma=res.gamma, gamma_opt=res.gamma_opt,
                              rho=res.rho, mu_upper=up, mu=mres, mu_peak=float(up[kpk]),
                              mu_peak_omega=float(w[kpk]), d_data=d_data, d_fits_used=used,
                              n_states_plant=Ps.nstates, n_states_K=K.nstates,
                              seconds=time.perf_counter() - t0, recovery="; ".join(notes))
            records.append(rec)
            if best is None or rec.mu_peak < records[best].mu_peak:
                best = len(records) - 1
            bar.set_postfix(gamma=f"{res.gamma:.3g}", mu=f"{rec.mu_peak:.3g}", rho=f"{res.rho:.2f}")
            data = (d_data, up / up.max() if fit_weighting == "mu" else None)
    except KeyboardInterrupt:
        if best is None:
            raise
        interrupted = True
    finally:
        bar.close()
    return DKResult(K=records[best].K, best=best, mu_peak=records[best].mu_peak,
                    iterations=records, omega=w, structure=structure, interrupted=interrupted,
                    seconds=time.perf_counter() - t_start, stopped_reason=stopped)
