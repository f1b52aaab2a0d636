"""Complex modes: the modal model with a full (non-proportional) damping matrix (5.4, 2.2.3, 2.2.5).

The real-mode model of eq. 5.1 gives every mode its own damping ratio: in
mass-normalised modal coordinates ``q`` its damping matrix is diagonal.  A
structure whose physical damping is not proportional (``Phi^T D Phi`` not
diagonal, e.g. the chains of Table 5.1 with ``d_1/k_1 != d_2/k_2``) has
instead

.. math::

    \\ddot q + C\\,\\dot q + \\Omega^2 q = B u, \\qquad y = \\Phi\\, \\ddot q,

with ``Omega = diag(omega_m)``, ``C = Phi^T D Phi`` symmetric and full,
``Phi`` the output shapes (accelerations) and ``B`` the generalised modal
forces of the inputs (``B[:, j] = Phi[j]^T`` for a force at sensor ``j``).
Its first-order (state-space) form has complex eigenvectors -- complex
modes -- and complex residues.  The thesis's review names the two ways this
enters a modification method: the localized-modification methods "extended
... to systems with damping, both proportional and non-proportional"
(2.2.3), and the receptance/state-space connection that "can easily handle
non-proportional damping" (2.2.5).  This module is that state-space model
(:class:`ComplexModeModel`) and a way to identify its damping matrix from
the modal tests the thesis already runs (:func:`fit_modal_damping`).

Why the mass-modification test identifies the off-diagonal damping
-----------------------------------------------------------------
In one structure's own FRFs the off-diagonal terms ``C_mn`` only rotate the
residues, by parts of order ``C_mn omega / (omega_n^2 - omega_m^2)``
(``1e-5`` for Table 5.1): far below any realistic measurement noise.  Once a
mass ``m_hat`` is added at a point with shape row ``phi_x`` (the test of
5.3.3, Fig. 5.1), the modes of

.. math::

    (I + \\hat m\\, \\phi_x^T \\phi_x)\\, \\ddot q + C\\, \\dot q + \\Omega^2 q = 0

mix the original ones, and the decay rate of a mixed mode ``psi`` is
``psi^T C psi / (2 psi^T (I + m_hat phi_x^T phi_x) psi)``: the off-diagonal
``C_mn`` enter *at first order*, with the weight ``2 psi_m psi_n``, exactly
as they enter the modes of a connected structure (Table 5.4).  The decay
rates of the modified structure's poles (identified by an ordinary modal
fit of the modified-structure data) therefore measure ``C``;
:func:`fit_modal_damping` fits ``Omega`` and the whole symmetric ``C`` to
the poles of the original and of the modified structures, with ``Phi``
from the real-mode identification and the modal weights
(``Phi = c diag(sqrt(alpha))``, 5.3.3, 5.7).

The connection itself needs nothing new: :meth:`ComplexModeModel.to_statespace`
is an ordinary ``StateSpace`` with acceleration outputs and force inputs,
connected by :func:`cfs_support.assembly.connect` (Fig. 4.13).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import control
import numpy as np
import scipy.linalg as sla
import scipy.optimize as so
from numpy.typing import ArrayLike

from .assembly import mdk_statespace
from .modal import ModalModel
from .validation import as_finite_matrix, as_frequency_grid

__all__ = [
    "ComplexModeModel",
    "MassTestPoles",
    "DampingFit",
    "nonproportionality_index",
    "upper_poles",
    "modified_poles",
    "fit_modal_damping",
]


def _symmetric(C: ArrayLike, n: int, name: str = "damping") -> np.ndarray:
    C = as_finite_matrix(C, name=name, shape=(n, n)).astype(float)
    scale = max(float(np.max(np.abs(C))), 1e-300)
    if np.max(np.abs(C - C.T)) > 1e-12 * scale:
        raise ValueError(f"{name} must be a symmetric matrix (the modal damping matrix Phi^T D Phi)")
    return 0.5 * (C + C.T)


def nonproportionality_index(C: ArrayLike) -> float:
    """How far a modal damping matrix is from proportional: ``max |C_mn| / sqrt(C_mm C_nn)`` over ``m != n``.

    Zero for the real-mode model of eq. 5.1 (diagonal ``C``); at most 1
    for a positive semidefinite ``C``.  The ratio does not depend on the
    scaling of the modal coordinates (``C -> S C S`` for diagonal ``S``), so
    it is a property of the structure, not of the modal-weight gauge of
    5.3.1.

    Parameters
    ----------
    C : (N, N) array_like
        Symmetric modal damping matrix with positive diagonal.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        ``C`` not square, not symmetric, not finite, or with a non-positive
        diagonal entry.
    """
    C = as_finite_matrix(C, name="C")
    n = C.shape[0]
    C = _symmetric(C, n, "C")
    d = np.diag(C)
    if np.any(d <= 0):
        raise ValueError(f"the diagonal of C must be positive (modal dampings), got {d}")
    if n < 2:
        return 0.0
    R = np.abs(C) / np.sqrt(np.outer(d, d))
    return float(np.max(R[~np.eye(n, dtype=bool)]))


def upper_poles(A: ArrayLike) -> np.ndarray:
    """Eigenvalues of ``A`` with positive imaginary part, by increasing imaginary part.

    One pole per lightly damped mode (the other of each pair is its
    conjugate).

    Parameters
    ----------
    A : (n, n) array_like
        Real square matrix.

    Returns
    -------
    (m,) complex array
    """
    A = as_finite_matrix(A, name="A")
    if A.shape[0] != A.shape[1]:
        raise ValueError(f"A must be square, got shape {A.shape}")
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag > 0]
    return lam[np.argsort(lam.imag, kind="stable")]


@dataclass
class ComplexModeModel:
    """Modal model with a full modal damping matrix (complex modes), inertance form (5.4, 2.2.5).

    ``q'' + C q' + diag(omega^2) q = b u`` and ``y = phi q''`` in
    mass-normalised modal coordinates ``q``.  With a diagonal ``C`` it is
    the real-mode model of eq. 5.1 (:meth:`real_mode_part`).

    Parameters
    ----------
    omega : (N,) array
        Undamped modal frequencies, rad/s (positive).
    damping : (N, N) array
        Symmetric modal damping matrix ``C`` (``Phi^T D Phi`` of the
        structure).
    phi : (ny, N) array
        Output shapes: acceleration sensor ``i`` reads ``phi[i] q''``.
    b : (N, nu) array
        Generalised modal force of each input (``phi[j]^T`` for a force
        colocated with sensor ``j``).
    """

    omega: np.ndarray
    damping: np.ndarray
    phi: np.ndarray
    b: np.ndarray

    def __post_init__(self) -> None:
        om = np.atleast_1d(np.asarray(self.omega, dtype=float))
        if om.ndim != 1 or om.size == 0 or not np.all(np.isfinite(om)) or np.any(om <= 0):
            raise ValueError(f"omega must be a 1-D array of positive finite frequencies, got {self.omega!r}")
        n = om.size
        self.omega = om
        self.damping = _symmetric(self.damping, n)
        self.phi = as_finite_matrix(np.asarray(self.phi, dtype=float), name="phi", shape=(None, n)).astype(float)
        self.b = as_finite_matrix(np.asarray(self.b, dtype=float), name="b", shape=(n, None)).astype(float)

    # ----------------------------------------------------------- constructors
    @classmethod
    def from_modal_model(cls, model: ModalModel, alpha: ArrayLike,
                         damping: ArrayLike | None = None) -> ComplexModeModel:
        """The model of an identified real-mode model and its modal weights (5.3.3, 5.7).

        With ``alpha^(m) = 1 / (c^(m)T M c^(m))`` (the inverse modal mass of
        the shape the output weights carry), the mass-normalised shapes are
        ``phi = c diag(sqrt(alpha))`` and the modal forces ``b / sqrt(alpha)``
        (so ``phi b_q`` = ``c b``: the same FRF).  The damping matrix is
        ``diag(2 zeta f)`` unless given.

        Parameters
        ----------
        model : ModalModel
            Inertance model without residual or actuator dynamics.
        alpha : (N,) array_like
            Positive modal weights, one per mode (from a mass test).
        damping : (N, N) array_like, optional
            Full modal damping matrix in the mass-normalised coordinates.

        Returns
        -------
        ComplexModeModel
        """
        if not isinstance(model, ModalModel):
            raise TypeError(f"model must be a ModalModel, got {type(model).__name__}")
        if model.form != "inertance":
            raise ValueError(f"model must be in inertance form, got {model.form!r}")
        if np.any(model.residual != 0) or model.actuator_inputs:
            raise ValueError("model must have no quasi-static residual and no actuator dynamics "
                             "(a modal damping matrix describes the modes only)")
        a = np.asarray(alpha, dtype=float)
        if a.shape != model.f.shape or not np.all(np.isfinite(a)) or np.any(a <= 0):
            raise ValueError(f"alpha must hold {model.f.size} positive finite modal weights, got {alpha!r}")
        s = np.sqrt(a)
        C = np.diag(2.0 * model.zeta * model.f) if damping is None else damping
        return cls(omega=model.f, damping=C, phi=model.c * s, b=model.b / s[:, None])

    @classmethod
    def from_mdk(cls, M: ArrayLike, D: ArrayLike, K: ArrayLike) -> ComplexModeModel:
        """Exact model of ``M x'' + D x' + K x = f``: forces in and accelerations out at every DOF.

        ``Phi`` are the mass-normalised real modes of ``K phi = lambda M phi``
        (:func:`scipy.linalg.eigh`), ``omega = sqrt(lambda)``,
        ``C = Phi^T D Phi`` with its off-diagonal terms kept (compare
        :func:`cfs_support.modal.real_mode_model`, which drops them).  The
        transfer function is that of the ``M, D, K`` system exactly.

        Parameters
        ----------
        M, D, K : (n, n) array_like
            Symmetric mass (positive definite), damping and stiffness
            (positive definite) matrices.

        Returns
        -------
        ComplexModeModel
        """
        M = as_finite_matrix(M, name="M").astype(float)
        n = M.shape[0]
        if M.shape != (n, n):
            raise ValueError(f"M must be square, got shape {M.shape}")
        D = _symmetric(D, n, "D")
        K = _symmetric(K, n, "K")
        M = _symmetric(M, n, "M")
        try:
            lam, phi = sla.eigh(K, M)
        except np.linalg.LinAlgError:
            raise ValueError("M must be positive definite (the eigenproblem K phi = lambda M phi failed)") from None
        if np.any(lam <= 0):
            raise ValueError(f"K must be positive definite (no rigid-body modes), eigenvalues {lam}")
        return cls(omega=np.sqrt(lam), damping=phi.T @ D @ phi, phi=phi, b=phi.T)

    # ------------------------------------------------------------------ sizes
    @property
    def n_modes(self) -> int:
        """Number of modes ``N``."""
        return self.omega.size

    @property
    def ny(self) -> int:
        """Number of outputs."""
        return self.phi.shape[0]

    @property
    def nu(self) -> int:
        """Number of inputs."""
        return self.b.shape[1]

    # ------------------------------------------------------------- derived
    def with_damping(self, damping: ArrayLike) -> ComplexModeModel:
        """The same model with another modal damping matrix."""
        return ComplexModeModel(omega=self.omega.copy(), damping=damping, phi=self.phi.copy(), b=self.b.copy())

    def real_mode_part(self) -> ModalModel:
        """The real-mode model of eq. 5.1 this model reduces to when ``C``'s off-diagonal terms are dropped.

        ``f = omega``, ``zeta = C_mm / (2 omega_m)``, ``c = phi``, ``b = b``.

        Returns
        -------
        ModalModel
        """
        return ModalModel(f=self.omega, zeta=np.diag(self.damping) / (2.0 * self.omega), c=self.phi, b=self.b)

    def nonproportionality(self) -> float:
        """:func:`nonproportionality_index` of the damping matrix."""
        return nonproportionality_index(self.damping)

    def state_matrix(self, mass: ArrayLike | None = None) -> np.ndarray:
        """First-order ``A`` of ``(I + mass) q'' + C q' + Omega^2 q = 0`` (state ``(q, q')``).

        Parameters
        ----------
        mass : (N, N) array_like, optional
            Added modal mass matrix (default zero).

        Returns
        -------
        (2N, 2N) array
        """
        n = self.n_modes
        Mt = np.eye(n) if mass is None else np.eye(n) + as_finite_matrix(mass, name="mass", shape=(n, n))
        MiK = np.linalg.solve(Mt, np.diag(self.omega**2))
        MiC = np.linalg.solve(Mt, self.damping)
        return np.block([[np.zeros((n, n)), np.eye(n)], [-MiK, -MiC]])

    def poles(self) -> np.ndarray:
        """Poles with positive imaginary part, by increasing frequency (N,) (:func:`upper_poles`)."""
        return upper_poles(self.state_matrix())

    def to_statespace(self) -> control.StateSpace:
        """First-order realisation with acceleration outputs (:func:`cfs_support.assembly.mdk_statespace`).

        State ``(q, q')``; ``A = [[0, I], [-Omega^2, -C]]``, ``B = [[0], [b]]``,
        ``C_out = phi [-Omega^2, -C]``, ``D = phi b``.

        Returns
        -------
        control.StateSpace
        """
        return mdk_statespace(np.eye(self.n_modes), self.damping, np.diag(self.omega**2), force_map=self.b,
                              sensor_map=self.phi, outputs=("acceleration",))

    def frd(self, omega: ArrayLike) -> np.ndarray:
        """Frequency response ``-w^2 phi (Omega^2 - w^2 I + j w C)^-1 b`` (nf, ny, nu).

        Parameters
        ----------
        omega : (nf,) array_like
            Frequencies, rad/s.

        Returns
        -------
        (nf, ny, nu) complex array
        """
        w = as_frequency_grid(omega)
        K = np.diag(self.omega**2).astype(complex)
        Z = K[None] - (w**2)[:, None, None] * np.eye(self.n_modes)[None] + 1j * w[:, None, None] * self.damping[None]
        X = np.linalg.solve(Z, np.broadcast_to(self.b.astype(complex), (w.size,) + self.b.shape))
        return -(w**2)[:, None, None] * (self.phi[None] @ X)

    def complex_modes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Poles, complex output shapes and complex residues (the partial fractions of the model).

        With ``psi_r`` the modal-coordinate part of the eigenvector of pole
        ``lambda_r`` and ``a_r = psi_r^T (2 lambda_r I + C) psi_r``, the
        receptance is ``sum_r [R_r/(s - lambda_r) + conj(R_r)/(s - conj(lambda_r))]``
        with the complex residues ``R_r = (phi psi_r)(psi_r^T b) / a_r``; the
        inertance is ``s^2`` times it.  For a diagonal ``C`` the residues
        are purely imaginary multiples of real matrices (real modes).

        Returns
        -------
        poles : (N,) complex array
            Positive imaginary parts, increasing.
        shapes : (ny, N) complex array
            ``phi psi_r``, each scaled to 1 at its entry of largest modulus.
        residues : (N, ny, nu) complex array
            ``R_r`` of the receptance (displacement over force).
        """
        n = self.n_modes
        lam, V = np.linalg.eig(self.state_matrix())
        keep = np.flatnonzero(lam.imag > 0)
        keep = keep[np.argsort(lam[keep].imag, kind="stable")]
        lam, psi = lam[keep], V[:n, keep]
        res = np.empty((lam.size, self.ny, self.nu), complex)
        shapes = self.phi @ psi
        for r in range(lam.size):
            a = psi[:, r] @ (2 * lam[r] * np.eye(n) + self.damping) @ psi[:, r]
            res[r] = np.outer(shapes[:, r], psi[:, r] @ self.b) / a
        big = np.argmax(np.abs(shapes), axis=0)
        shapes = shapes / shapes[big, np.arange(shapes.shape[1])]
        return lam, shapes, res


class MassTestPoles(NamedTuple):
    """Poles identified on a mass-modified structure (the test of 5.3.3, Fig. 5.1).

    Attributes
    ----------
    shape : (N,) array_like
        Modal shape row ``phi_x`` of the point carrying the mass (the row of
        ``ComplexModeModel.phi`` of the sensor there).
    mass : float
        The added mass ``m_hat`` (positive).
    poles : (N,) array_like
        The modified structure's identified poles with positive imaginary
        part (e.g. ``ModalModel.poles()[:N]`` of a fit of its data).
    """

    shape: ArrayLike
    mass: float
    poles: ArrayLike


def _check_shape_mass(shape: ArrayLike, mass: float, n: int, where: str) -> tuple[np.ndarray, float]:
    phi_x = np.asarray(shape, dtype=float).ravel()
    if phi_x.shape != (n,) or not np.all(np.isfinite(phi_x)):
        raise ValueError(f"{where}shape must hold {n} finite values (one per mode), got shape {np.shape(shape)}")
    try:
        m_hat = float(mass)
    except (TypeError, ValueError):
        raise TypeError(f"{where}the added mass must be a number, got {mass!r}") from None
    if not np.isfinite(m_hat) or m_hat <= 0:
        raise ValueError(f"{where}the added mass must be positive and finite, got {mass!r}")
    return phi_x, m_hat


def _check_mass_test(t: MassTestPoles, n: int, k: int) -> tuple[np.ndarray, float, np.ndarray]:
    if not isinstance(t, tuple) or len(t) != 3:
        raise TypeError(f"test {k} must be a MassTestPoles(shape, mass, poles), got {type(t).__name__}")
    phi_x, m_hat = _check_shape_mass(t[0], t[1], n, f"test {k}: ")
    return phi_x, m_hat, _measured_poles(t[2], n, f"test {k}: poles")


def _measured_poles(p: ArrayLike, n: int, name: str) -> np.ndarray:
    p = np.asarray(p, dtype=complex).ravel()
    if p.shape != (n,) or not np.all(np.isfinite(p)):
        raise ValueError(f"{name} must hold {n} finite poles (one per mode), got shape {p.shape}")
    if np.any(p.imag <= 0) or np.any(p.real >= 0):
        raise ValueError(f"{name} must be stable poles with positive imaginary part (one of each pair), got {p}")
    return p[np.argsort(p.imag, kind="stable")]


def modified_poles(model: ComplexModeModel, shape: ArrayLike, mass: float) -> np.ndarray:
    """Poles of the model with a point mass added where the shape row is ``shape`` (eqs. 4.4-4.5, 5.3.3).

    The mass ``m_hat`` at a point whose acceleration is ``phi_x q''`` adds
    ``m_hat phi_x^T phi_x`` to the (identity) modal mass matrix:
    ``(I + m_hat phi_x^T phi_x) q'' + C q' + Omega^2 q = 0``; this is the
    LFT of Fig. 4.7 (``assembly.add_mass`` on :meth:`ComplexModeModel.to_statespace`)
    written in modal coordinates.

    Parameters
    ----------
    model : ComplexModeModel
    shape : (N,) array_like
        ``phi_x``.
    mass : float
        ``m_hat`` (positive).

    Returns
    -------
    (N,) complex array
        Poles with positive imaginary part, increasing.
    """
    if not isinstance(model, ComplexModeModel):
        raise TypeError(f"model must be a ComplexModeModel, got {type(model).__name__}")
    phi_x, m_hat = _check_shape_mass(shape, mass, model.n_modes, "")
    return upper_poles(model.state_matrix(m_hat * np.outer(phi_x, phi_x)))


@dataclass
class DampingFit:
    """Result of :func:`fit_modal_damping`.

    Attributes
    ----------
    model : ComplexModeModel
        The model with the fitted ``omega`` and damping matrix.
    converged : bool
        The least-squares solver met its tolerance *and* the damping matrix
        is identifiable from the tests (full-rank Jacobian).
    message : str
    residuals : (n_eq,) array
        Final pole misfits in units of each measured pole's decay rate
        ``-Re(lambda)`` (half the half-power bandwidth): original poles
        (real, imaginary parts), then the decay rates of each test.
    rank : int
        Numerical rank of the Jacobian at the solution, at the relative
        tolerance ``sqrt(eps)`` of its forward differences.
    n_unknowns : int
        ``N + N (N + 1) / 2``.
    jacobian_condition : float
        Condition number of the (scaled) Jacobian: how much the pole misfit
        is amplified in the fitted parameters.
    """

    model: ComplexModeModel
    converged: bool
    message: str
    residuals: np.ndarray
    rank: int
    n_unknowns: int
    jacobian_condition: float


def fit_modal_damping(model: ComplexModeModel, poles: ArrayLike, tests: Sequence[MassTestPoles], *,
                      tol: float = 1e-14, max_nfev: int = 200) -> DampingFit:
    """Fit ``Omega`` and the full symmetric damping matrix ``C`` to measured poles (5.3.3, 5.4).

    The shapes ``phi`` and forces ``b`` of ``model`` are held (from the
    real-mode identification and the modal weights,
    :meth:`ComplexModeModel.from_modal_model`).  The unknowns are
    ``omega`` and the upper triangle of ``C``; the equations are

    * the poles of the original structure, ``lambda_m(Omega, C) - lambda_m^meas``
      (real and imaginary parts), and
    * the decay rates of the poles of each mass-modified structure,
      ``Re lambda_m(Omega, C; m_hat phi_x^T phi_x) - Re lambda_m^meas``
      (:func:`modified_poles`),

    each divided by the measured decay rate ``-Re lambda^meas``: a pole
    estimated from noisy FRF data has an error of about the same size in its
    real and imaginary parts, in proportion to the half-power bandwidth.
    The modified *frequencies* are not used: they are what the modal
    weights were identified from (:func:`cfs_support.modal_weights.identify_modal_weights`),
    and they depend on ``C`` only at second order.  Solved by
    :func:`scipy.optimize.least_squares` from ``model``'s own ``omega`` and
    ``C`` (the real-mode ``diag(2 zeta f)`` is a good start: the
    off-diagonal terms are of the size of the diagonal ones).

    Parameters
    ----------
    model : ComplexModeModel
        Starting model: its ``phi`` and ``b`` are held, its ``omega`` and
        damping matrix are the starting values (the shape row of each test
        is normally a row of its ``phi``).
    poles : (N,) array_like
        The original structure's identified poles, positive imaginary parts.
    tests : sequence of MassTestPoles
        At least one mass-modification test.  The number of equations
        ``2N + N len(tests)`` must be at least ``N + N (N + 1)/2``.
    tol : float
        ``xtol``, ``ftol`` and ``gtol`` of the solver.
    max_nfev : int
        Function-evaluation limit.

    Returns
    -------
    DampingFit

    Raises
    ------
    TypeError
        ``model`` is not a :class:`ComplexModeModel`, or a test is not a
        :class:`MassTestPoles`.
    ValueError
        Wrong numbers of poles, unstable or non-finite poles, a
        non-positive mass, too few equations.
    """
    if not isinstance(model, ComplexModeModel):
        raise TypeError(f"model must be a ComplexModeModel, got {type(model).__name__}")
    n = model.n_modes
    p0 = _measured_poles(poles, n, "poles")
    if isinstance(tests, MassTestPoles):
        tests = [tests]
    tests = list(tests)
    if not tests:
        raise ValueError("at least one mass-modification test is needed to identify the off-diagonal damping")
    checked = [_check_mass_test(t, n, k) for k, t in enumerate(tests)]
    iu = np.triu_indices(n)
    n_unk = n + iu[0].size
    n_eq = 2 * n + n * len(checked)
    if n_eq < n_unk:
        raise ValueError(f"{n_eq} equations for {n_unk} unknowns: add mass-modification tests")
    added = [m * np.outer(s, s) for s, m, _ in checked]
    sig0 = -p0.real
    sig_t = [-p.real for _, _, p in checked]
    om0 = model.omega.copy()
    c_scale = float(np.max(np.abs(np.diag(model.damping)))) or float(np.max(sig0))

    def unpack(x):
        C = np.zeros((n, n))
        C[iu] = x[n:] * c_scale
        C = C + C.T - np.diag(np.diag(C))
        return om0 * x[:n], C

    def fun(x):
        om, C = unpack(x)
        trial = ComplexModeModel(omega=np.abs(om), damping=C, phi=model.phi, b=model.b)
        lp = upper_poles(trial.state_matrix())
        if lp.size != n:
            return np.full(n_eq, 1e6)
        d = (lp - p0) / sig0
        r = [d.real, d.imag]
        for Madd, p, s in zip(added, (c[2] for c in checked), sig_t):
            lm = upper_poles(trial.state_matrix(Madd))
            if lm.size != n:
                return np.full(n_eq, 1e6)
            r.append((lm.real - p.real) / s)
        return np.concatenate(r)

    x0 = np.concatenate([np.ones(n), model.damping[iu] / c_scale])
    sol = so.least_squares(fun, x0, xtol=tol, ftol=tol, gtol=tol, max_nfev=max_nfev)
    om, C = unpack(sol.x)
    # numerical rank at the accuracy of the forward-difference Jacobian (relative step sqrt(eps)): a smaller
    # singular value is indistinguishable from the Jacobian's own error, the parameter from the data
    sv = np.linalg.svd(sol.jac, compute_uv=False)
    rank = int(np.sum(sv > sv[0] * np.sqrt(np.finfo(float).eps))) if sv.size and sv[0] > 0 else 0
    cond = float(sv[0] / sv[-1]) if sv.size and sv[-1] > 0 else float("inf")
    ok = bool(sol.success) and rank == n_unk
    if rank < n_unk:
        msg = (f"the damping matrix is not identifiable from these tests: Jacobian rank {rank} < {n_unk} "
               "unknowns (a test's mass point must move more than one mode)")
    else:
        msg = sol.message
    fitted = ComplexModeModel(omega=om, damping=C, phi=model.phi, b=model.b)
    return DampingFit(model=fitted, converged=ok, message=msg, residuals=np.asarray(sol.fun, float), rank=rank,
                      n_unknowns=n_unk, jacobian_condition=cond)
