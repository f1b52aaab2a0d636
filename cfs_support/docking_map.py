"""The docking map: an implemented controller on a family of docked plants (7.3.2, Fig. 7.11).

Thesis 7.3.2 (Fig. 7.11(b)) ran the best nominal controller on the CFS with
Str2 bolted on and found the closed loop unstable: "the additional mode due
to bending of Str2 in direction 1 at 11 rad/sec is excited by the
compensator ... A descriptive analogy is motions of the tail wagging the
dog"; 8.1.4 makes it the thesis's argument for modelling the docking.  One
docked plant gives one yes/no answer.  This module asks the question over a
whole family of docked plants -- the uncertain parameters of the secondary
structure (its orientation, stiffness, damping, mass) and the controllers'
performance level -- and says *why* a point is stable or not.

It never builds a plant itself: a **factory**, a callable
``factory(**point) -> DockedPoint`` supplied by the caller (the Chapter 7
notebook builds it from the truth simulators, evaluation only), returns the
continuous docked plant and the frequency of the mode looked at.  So the
estimation side of the hard wall never sees the truth.

* :func:`docking_map` -- every controller on every point of a grid, through
  the one parallel map :func:`cfs_support.sweep.sweep` (tqdm progress,
  interruptible, results in grid order whatever the engine): stability of
  the implemented discrete loop (the 200 Hz loop with the one-sample delay
  of 7.2.2, :func:`cfs_support.implementation.closed_loop_discrete`, judged
  by :mod:`cfs_support.stability`), the loop's spectral abscissa, and the
  least-damped closed-loop pole near the mode (its damping and real part);
  the result is a :class:`DockingMap`.
* :func:`evaluate_point` -- one point of the map (the function the sweep runs).
* :func:`gain_locus` -- the mechanism: the root locus of the loop over a
  scale ``k`` of the controller's output, ``u = k K y``, following the pole
  that starts (``k = 0``) at the plant's mode.  Its departure at ``k = 0`` is
  the **modal loop gain** ``ds/dk`` (exact, from the left and right
  eigenvectors; the closed-loop matrix of the delayed loop is affine in
  ``k``): its magnitude is how strongly the loop acts on the mode, its
  phase where it pushes it -- 180 deg is pure damping, 0 deg straight
  towards instability, +-90 deg only a frequency shift.  To first order
  the mode's real part at ``k = 1`` is ``Re s_0 + Re(ds/dk)``: the loop
  destabilises a mode whose open-loop decay rate ``zeta omega`` is smaller
  than the push ``Re(ds/dk) > 0`` -- the gain *and* phase of the loop at
  the Str2 mode.  The first gain at which the followed pole leaves the unit
  circle is that mode's gain margin.
"""
from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import partial
from typing import Any, NamedTuple

import control
import numpy as np
import numpy.typing as npt

from .evaluation import least_damped_near
from .implementation import closed_loop_discrete
from .sweep import sweep

__all__ = ["DockedPoint", "PointResult", "DockingMap", "evaluate_point", "docking_map", "GainLocus",
           "scaled_controller", "gain_locus"]


class DockedPoint(NamedTuple):
    """What a plant factory returns for one parameter point.

    Attributes
    ----------
    plant : control.StateSpace
        Continuous docked plant (all actuator inputs, all sensor outputs).
    mode_frequency : float
        Frequency [rad/s] of the mode looked at (the Str2 mode).
    """

    plant: control.StateSpace
    mode_frequency: float


class PointResult(NamedTuple):
    """One point of a :class:`DockingMap` (what :func:`evaluate_point` returns).

    Attributes
    ----------
    open_frequency, open_damping : float
        The plant's own (open-loop) pole nearest the mode: frequency [rad/s]
        and damping ratio.
    stable : tuple of bool
        Per controller: the discrete closed loop is asymptotically stable.
    kind : tuple of str
        Per controller: ``"stable"``, ``"marginal"`` or ``"unstable"``.
    max_real : tuple of float
        Per controller: largest real part [1/s] of the equivalent poles
        ``s = fs ln z`` of the whole loop.
    mode_frequency, mode_damping, mode_real : tuple of float
        Per controller: the least-damped closed-loop pole within the window
        around the mode (frequency [rad/s], damping ratio, real part [1/s]).
    """

    open_frequency: float
    open_damping: float
    stable: tuple
    kind: tuple
    max_real: tuple
    mode_frequency: tuple
    mode_damping: tuple
    mode_real: tuple


def _as_point(out: Any) -> DockedPoint:
    if isinstance(out, DockedPoint):
        return out
    if isinstance(out, tuple) and len(out) == 2:
        return DockedPoint(*out)
    raise TypeError(f"the plant factory must return a DockedPoint (plant, mode_frequency), got {type(out).__name__}")


def _check_controllers(controllers: Mapping[str, control.StateSpace]) -> dict[str, control.StateSpace]:
    if not isinstance(controllers, Mapping) or not controllers:
        raise ValueError("controllers must be a non-empty mapping {label: discrete controller}")
    for name, Kd in controllers.items():
        if not isinstance(Kd, control.StateSpace) or not Kd.dt or Kd.dt is True:
            raise TypeError(f"controller {name!r} must be a discrete control.StateSpace with a numeric dt")
    dts = {float(K.dt) for K in controllers.values()}
    if len(dts) != 1:
        raise ValueError(f"all controllers must run at one rate, got sample times {sorted(dts)}")
    return dict(controllers)


def evaluate_point(point: Mapping[str, Any], factory: Callable[..., DockedPoint],
                   controllers: Mapping[str, control.StateSpace], *, halfwidth: float = 1.5,
                   **loop_kw: Any) -> PointResult:
    """Every controller on the docked plant of one parameter point.

    Parameters
    ----------
    point : mapping
        The point's parameters, passed as keywords to ``factory``.
    factory : callable
        ``factory(**point) -> DockedPoint`` (or a ``(plant, mode_frequency)`` pair).
    controllers : mapping of str to control.StateSpace
        Implemented discrete controllers (one rate).
    halfwidth : float
        Half-width [rad/s] of the window around the mode
        (:func:`cfs_support.evaluation.least_damped_near`).
    **loop_kw
        Channels etc. for :func:`cfs_support.implementation.closed_loop_discrete`
        (no ``omega``: only the poles are needed).

    Returns
    -------
    PointResult
    """
    controllers = _check_controllers(controllers)
    if "omega" in loop_kw and loop_kw["omega"] is not None:
        raise ValueError("evaluate_point needs the poles only: do not pass omega")
    loop_kw.pop("omega", None)
    plant, w_mode = _as_point(factory(**dict(point)))
    w_mode = float(w_mode)
    if not (np.isfinite(w_mode) and w_mode > 0):
        raise ValueError(f"the factory's mode frequency must be positive (rad/s), got {w_mode!r}")
    fo, zo = least_damped_near(np.linalg.eigvals(np.asarray(plant.A, float)), w_mode, halfwidth=halfwidth)
    stable, kind, max_real, mf, md, mr = [], [], [], [], [], []
    for Kd in controllers.values():
        dt = float(Kd.dt)
        loop = closed_loop_discrete(plant, Kd, **loop_kw)
        with np.errstate(divide="ignore"):
            s_all = np.log(loop.poles.astype(complex)) / dt
        f_j, z_j = least_damped_near(loop.poles, w_mode, dt=dt, halfwidth=halfwidth)
        stable.append(bool(loop.stable))
        kind.append(loop.stability.kind.value)
        max_real.append(float(np.max(s_all.real)) if s_all.size else -np.inf)
        mf.append(f_j)
        md.append(z_j)
        mr.append(-z_j * f_j)
    return PointResult(float(fo), float(zo), tuple(stable), tuple(kind), tuple(max_real), tuple(mf), tuple(md),
                       tuple(mr))


@dataclass
class DockingMap:
    """Result of :func:`docking_map`: every controller on every grid point.

    Attributes
    ----------
    axes : dict of str to ndarray
        The grid's axes, in order (the grid is their Cartesian product, last
        axis fastest).
    controllers : list of str
        Controller labels, in order.
    points : list of dict
        The parameter point of every case, in grid order.
    open_frequency, open_damping : ndarray (n_points,)
        The plant's own mode (nearest open-loop pole).
    stable : ndarray of bool (n_points, n_controllers)
    kind : ndarray of str (n_points, n_controllers)
    max_real, mode_frequency, mode_damping, mode_real : ndarray (n_points, n_controllers)
        As in :class:`PointResult`.
    """

    axes: dict[str, np.ndarray]
    controllers: list[str]
    points: list[dict]
    open_frequency: np.ndarray
    open_damping: np.ndarray
    stable: np.ndarray
    kind: np.ndarray
    max_real: np.ndarray
    mode_frequency: np.ndarray
    mode_damping: np.ndarray
    mode_real: np.ndarray
    shape: tuple = field(init=False)

    def __post_init__(self) -> None:
        self.shape = tuple(len(v) for v in self.axes.values())

    def _col(self, controller: str) -> int:
        if controller not in self.controllers:
            raise KeyError(f"unknown controller {controller!r}; the map has {self.controllers}")
        return self.controllers.index(controller)

    def fraction_unstable(self, controller: str, mask: npt.ArrayLike | None = None) -> float:
        """Fraction of the (masked) grid points where the controller's loop is not stable.

        Parameters
        ----------
        controller : str
        mask : array_like of bool (n_points,), optional
            Restrict to these points (e.g. the physically plausible ones).

        Returns
        -------
        float
            In [0, 1]; NaN for an empty mask.
        """
        col = ~self.stable[:, self._col(controller)]
        m = np.ones(col.size, bool) if mask is None else np.asarray(mask, bool)
        if m.shape != col.shape:
            raise ValueError(f"mask has shape {m.shape}, expected ({col.size},)")
        return float(np.mean(col[m])) if np.any(m) else float("nan")

    def grid(self, controller: str, quantity: str = "stable") -> np.ndarray:
        """A per-point quantity of one controller reshaped to the grid's shape.

        Parameters
        ----------
        controller : str
        quantity : {"stable", "kind", "max_real", "mode_frequency", "mode_damping", "mode_real"}

        Returns
        -------
        ndarray of shape :attr:`shape`
        """
        if quantity not in ("stable", "kind", "max_real", "mode_frequency", "mode_damping", "mode_real"):
            raise ValueError(f"unknown quantity {quantity!r}")
        return getattr(self, quantity)[:, self._col(controller)].reshape(self.shape)

    def values(self, name: str) -> np.ndarray:
        """The value of parameter ``name`` at every point (n_points,)."""
        if name not in self.axes:
            raise KeyError(f"unknown axis {name!r}; the map has {list(self.axes)}")
        return np.array([p[name] for p in self.points])


def _grid_points(axes: Mapping[str, npt.ArrayLike]) -> tuple[dict[str, np.ndarray], list[dict]]:
    if not isinstance(axes, Mapping) or not axes:
        raise ValueError("axes must be a non-empty mapping {parameter name: values}")
    ax = {}
    for name, vals in axes.items():
        v = np.atleast_1d(np.asarray(vals, dtype=float))
        if v.ndim != 1 or v.size == 0 or not np.all(np.isfinite(v)):
            raise ValueError(f"axis {name!r} must be a non-empty 1-D array of finite numbers")
        ax[str(name)] = v
    pts = [dict(zip(ax, (float(x) for x in combo))) for combo in itertools.product(*ax.values())]
    return ax, pts


def docking_map(factory: Callable[..., DockedPoint], axes: Mapping[str, npt.ArrayLike],
                controllers: Mapping[str, control.StateSpace], *, halfwidth: float = 1.5,
                n_jobs: int | None = None, progress: bool = True, desc: str = "docking map",
                **loop_kw: Any) -> DockingMap:
    """Implemented controllers on the docked plants of a parameter grid (7.3.2, Fig. 7.11).

    Parameters
    ----------
    factory : callable
        ``factory(**point) -> DockedPoint``: the continuous docked plant and
        its mode frequency at one point (keywords: the axes' names).  Must
        be picklable for parallel engines (a module-level function or a
        ``functools.partial`` of one; cloudpickle handles notebook functions).
    axes : mapping of str to array_like
        Parameter name -> values; the grid is their Cartesian product.
    controllers : mapping of str to control.StateSpace
        Implemented discrete controllers, e.g. ``Implemented.Kd``.
    halfwidth : float
        Window half-width [rad/s] around the mode.
    n_jobs : int, optional
        Workers of :func:`cfs_support.sweep.sweep` (default: its default).
    progress : bool
        Show a tqdm bar.
    desc : str
        Its label.
    **loop_kw
        Passed to :func:`cfs_support.implementation.closed_loop_discrete`.

    Returns
    -------
    DockingMap

    Raises
    ------
    ValueError
        Empty or non-finite axes, no controllers, controllers at different rates.
    TypeError
        A non-callable factory or a continuous controller.
    cfs_support.sweep.SweepError
        If a point fails (names the point).
    """
    if not callable(factory):
        raise TypeError(f"factory must be callable, got {type(factory).__name__}")
    controllers = _check_controllers(controllers)
    ax, pts = _grid_points(axes)
    func = partial(evaluate_point, factory=factory, controllers=controllers, halfwidth=halfwidth, **loop_kw)
    names = [", ".join(f"{k}={v:.4g}" for k, v in p.items()) for p in pts]
    res = sweep(func, pts, n_jobs=n_jobs, names=names, desc=desc, progress=progress)
    arr = lambda attr, dtype=float: np.array([getattr(r, attr) for r in res], dtype=dtype)  # noqa: E731
    return DockingMap(axes=ax, controllers=list(controllers), points=pts,
                      open_frequency=arr("open_frequency"), open_damping=arr("open_damping"),
                      stable=arr("stable", bool), kind=arr("kind", object).astype(str), max_real=arr("max_real"),
                      mode_frequency=arr("mode_frequency"), mode_damping=arr("mode_damping"),
                      mode_real=arr("mode_real"))


# ---------------------------------------------------------------------------
# the mechanism: root locus over the controller's gain
# ---------------------------------------------------------------------------
def scaled_controller(Kd: control.StateSpace, k: float) -> control.StateSpace:
    """The controller with its output scaled: ``k K`` (same states, ``C`` and ``D`` times ``k``).

    Parameters
    ----------
    Kd : control.StateSpace
    k : float

    Returns
    -------
    control.StateSpace
    """
    if not isinstance(Kd, control.StateSpace):
        raise TypeError(f"Kd must be a control.StateSpace, got {type(Kd).__name__}")
    if not np.isfinite(k):
        raise ValueError(f"k must be finite, got {k!r}")
    return control.ss(Kd.A, Kd.B, float(k) * np.asarray(Kd.C), float(k) * np.asarray(Kd.D), Kd.dt)


@dataclass
class GainLocus:
    """Result of :func:`gain_locus`: the mode's closed-loop pole as the loop gain grows.

    Attributes
    ----------
    gains : ndarray
        The scales ``k`` of the controller output (starting at 0).
    z : ndarray (complex)
        The followed closed-loop pole (z-plane) at each gain.
    s : ndarray (complex)
        Its equivalent ``s = fs ln z``.
    slope : complex
        The modal loop gain ``ds/dk`` at ``k = 0`` [1/s], exact.
    gain : float
        ``|ds/dk|`` [1/s].
    phase_deg : float
        ``arg(ds/dk)`` [deg]: 180 pure damping, 0 straight towards
        instability, +-90 a frequency shift only.
    predicted_real : float
        First-order real part at ``k = 1``: ``Re s_0 + Re(ds/dk)`` [1/s].
    margin : float
        The first gain (interpolated on ``gains``) at which the followed pole
        reaches ``|z| = 1``; ``inf`` if it stays inside over the gains.
    """

    gains: np.ndarray
    z: np.ndarray
    s: np.ndarray
    slope: complex
    gain: float
    phase_deg: float
    predicted_real: float
    margin: float


def _closed_matrix(plant, Kd, k, loop_kw):
    return np.asarray(closed_loop_discrete(plant, scaled_controller(Kd, k), **loop_kw).sys.A, float)


def gain_locus(plant: control.StateSpace, Kd: control.StateSpace, mode_frequency: float,
               gains: npt.ArrayLike | None = None, **loop_kw: Any) -> GainLocus:
    """Root locus of one mode over the controller's gain, ``u = k K y`` (the mechanism of Fig. 7.11).

    The closed-loop matrix ``A(k)`` of the delayed discrete loop
    (:func:`cfs_support.implementation.closed_loop_discrete`) is affine in
    ``k`` (the controller's output row is scaled), ``A(k) = A_0 + k A_1``.
    The followed pole starts at ``k = 0`` at the plant's own pole nearest
    ``mode_frequency`` and is continued to the next gain by nearest
    neighbour.  Its exact departure (first-order eigenvalue perturbation)
    is ``dz/dk = y^H A_1 x / y^H x`` (left/right eigenvectors ``y``, ``x``),
    ``ds/dk = fs (dz/dk) / z``.

    Parameters
    ----------
    plant : control.StateSpace
        Continuous plant (one docked point).
    Kd : control.StateSpace
        Discrete controller.
    mode_frequency : float
        Frequency [rad/s] of the mode to follow.
    gains : array_like, optional
        Increasing gains starting at 0 (default ``linspace(0, 2, 201)``).
    **loop_kw
        Channels for :func:`cfs_support.implementation.closed_loop_discrete`
        (``computation_delay`` must stay True: ``A(k)`` is affine only then).

    Returns
    -------
    GainLocus
    """
    if not loop_kw.get("computation_delay", True):
        raise ValueError("gain_locus needs the delayed loop (computation_delay=True): only then is A(k) affine in k")
    loop_kw = {k: v for k, v in loop_kw.items() if k != "omega"}
    w = float(mode_frequency)
    if not (np.isfinite(w) and w > 0):
        raise ValueError(f"mode_frequency must be positive (rad/s), got {mode_frequency!r}")
    g = np.linspace(0.0, 2.0, 201) if gains is None else np.asarray(gains, dtype=float)
    if g.ndim != 1 or g.size < 2 or g[0] != 0 or np.any(np.diff(g) <= 0) or not np.all(np.isfinite(g)):
        raise ValueError("gains must be a finite, strictly increasing 1-D grid starting at 0")
    dt = float(Kd.dt)
    A0 = _closed_matrix(plant, Kd, 0.0, loop_kw)
    A1 = _closed_matrix(plant, Kd, 1.0, loop_kw) - A0
    # start: the plant's own discrete pole nearest the mode (upper half plane)
    zp = np.exp(np.linalg.eigvals(np.asarray(plant.A, float)) * dt)
    sp = np.log(zp) / dt
    cand = np.flatnonzero(sp.imag > 0)
    if cand.size == 0:
        cand = np.arange(sp.size)
    z_cur = zp[cand[np.argmin(np.abs(np.abs(sp[cand]) - w))]]
    lam, Y, X = _eig_lr(A0)
    i0 = int(np.argmin(np.abs(lam - z_cur)))
    x, y = X[:, i0], Y[:, i0]
    dz = complex(np.conj(y) @ A1 @ x / (np.conj(y) @ x))
    z0 = lam[i0]
    slope = dz / (z0 * dt)
    zs = [z0]
    for k in g[1:]:
        ev = np.linalg.eigvals(A0 + k * A1)
        zs.append(ev[int(np.argmin(np.abs(ev - zs[-1])))])
    zs = np.array(zs)
    s = np.log(zs) / dt
    r = np.abs(zs)
    out = np.flatnonzero(r >= 1.0)
    if out.size == 0:
        margin = float("inf")
    else:
        j = int(out[0])
        margin = float(g[0]) if j == 0 else float(np.interp(1.0, [r[j - 1], r[j]], [g[j - 1], g[j]]))
    s0 = np.log(z0) / dt
    return GainLocus(gains=g, z=zs, s=s, slope=complex(slope), gain=float(abs(slope)),
                     phase_deg=float(np.degrees(np.angle(slope))), predicted_real=float(s0.real + slope.real),
                     margin=margin)


def _eig_lr(A: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    import scipy.linalg as sla

    lam, Y, X = sla.eig(A, left=True, right=True)
    return lam, Y, X
