"""Hamiltonian -> algebraic Riccati solution: the one kernel of Chapter 6 and Appendix i.

Every Riccati solution of the package -- the H-infinity ``X_inf`` and
``Y_inf`` of :mod:`cfs_support.hinf` (Section 6.5.3: "solutions of Riccati
equations related to the full information (FI ...) problem and the output
estimation (OE ...) problem") and the appendix's Fig. i.1 / Fig. i.3
solutions of :mod:`cfs_support.fullinfo` -- is read off an invariant
subspace of a Hamiltonian matrix here, with one set of thresholds:

* :func:`invariant_subspace` -- orthonormal basis ``[U1; U2]`` of the stable
  (or anti-stable) invariant subspace by the ordered real Schur form
  (:func:`scipy.linalg.schur`); refused if ``H`` has eigenvalues within
  ``AXIS_TOL * max|lambda|`` of the imaginary axis (the appendix's
  condition after eq. i.11: "if the bracketed (Hamiltonian) matrix ... does
  not have any eigenvalues on the imaginary axis");
* :func:`subspace_graph` -- the graph form ``X = U2 U1^-1`` (Fig. i.1:
  ``[I; X_inf]``; Fig. i.2: ``[Y; I]`` with the halves swapped), refused if
  ``cond(U1) > GRAPH_COND`` (the "stable subspace is not a graph" failure the
  appendix leaves implicit);
* :func:`riccati_from_hamiltonian` -- the two together (the stabilising
  solution by default, the anti-stabilising "other" solution after eq. i.11
  with ``part="antistable"``);
* :func:`psd_test` -- the ``X >= 0`` test ("for stability, the positive
  definite solution is used", after eq. i.11).
"""
from __future__ import annotations

import numbers

import numpy as np
import numpy.typing as npt
import scipy.linalg as sla

from .validation import as_finite_matrix

__all__ = [
    "AXIS_TOL",
    "GRAPH_COND",
    "invariant_subspace",
    "schur_eigenvalues",
    "subspace_graph",
    "riccati_from_hamiltonian",
    "psd_test",
]

#: An eigenvalue ``lambda`` of a Hamiltonian counts as on the imaginary axis if
#: ``|Re lambda| <= AXIS_TOL * max |lambda|`` (relative: the test does not depend
#: on the time unit).
AXIS_TOL = 1e-9
#: A subspace basis ``[U1; U2]`` is not a graph if ``cond(U1) > GRAPH_COND``.
GRAPH_COND = 1e12


def _check_part(part: str) -> str:
    if part not in ("stable", "antistable"):
        raise ValueError(f"part must be 'stable' or 'antistable', got {part!r}")
    return part


def invariant_subspace(H: npt.ArrayLike, part: str = "stable",
                       what: str = "Hamiltonian") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Basis ``[U1; U2]`` of the stable or anti-stable invariant subspace of ``H``.

    Ordered real Schur form (:func:`scipy.linalg.schur` with
    ``sort="lhp"``/``"rhp"``); the eigenvalues (returned, and tested for the
    imaginary axis) are read from that Schur form (:func:`schur_eigenvalues`).
    It does not form ``U2 U1^-1``, so callers can look at the conditioning of
    ``U1`` (the "stable subspace is not a graph" failure) and use either
    graph form ``[I; X]`` or ``[Y; I]`` (Figs. i.1, i.2; see
    :func:`subspace_graph`).

    Parameters
    ----------
    H : array_like, shape (2n, 2n)
        Hamiltonian matrix (e.g. Fig. i.1, Fig. i.3, or ``H_X``/``J_Y`` of
        :func:`cfs_support.hinf.hinf_hamiltonians`).
    part : {"stable", "antistable"}
        Which invariant subspace.
    what : str
        Name of ``H`` used in error messages.

    Returns
    -------
    U1, U2 : ndarray, shape (n, n)
        Orthonormal basis split in halves.
    eigvals : ndarray
        All eigenvalues of ``H``.

    Raises
    ------
    ValueError
        ``H`` not square of even size, unknown ``part``, or the subspace
        does not have dimension ``n`` (eigenvalues on the imaginary axis,
        tolerance :data:`AXIS_TOL`).
    """
    H = as_finite_matrix(H, "H")
    if H.shape[0] != H.shape[1] or H.shape[0] % 2:
        raise ValueError(f"H must be square of even size, got {H.shape}")
    _check_part(part)
    n = H.shape[0] // 2
    failure = None
    try:
        T, Z, sdim = sla.schur(H, output="real", sort="lhp" if part == "stable" else "rhp")
        ev = schur_eigenvalues(T)   # from the Schur form itself: no second eigenvalue solve
    except np.linalg.LinAlgError as exc:    # could not reorder: say why below, after the axis test
        failure, ev = exc, np.linalg.eigvals(H)
    if np.min(np.abs(ev.real)) <= AXIS_TOL * float(np.abs(ev).max()):
        raise ValueError(f"{what} has eigenvalues on the imaginary axis: no stable/anti-stable "
                         f"subspace of dimension n")
    if failure is not None:
        raise failure
    if sdim != n:
        raise ValueError(f"{what} has {sdim} {part} eigenvalues, expected {n}")
    return Z[:n, :n], Z[n:, :n], ev


def schur_eigenvalues(T: npt.ArrayLike) -> np.ndarray:
    """Eigenvalues of a real Schur form, read from its diagonal blocks.

    A real Schur form (:func:`scipy.linalg.schur` with ``output="real"``) is
    quasi upper triangular: a 1x1 diagonal block is a real eigenvalue, a 2x2
    block ``[[a, b], [c, d]]`` (non-zero ``c`` below the diagonal) a complex
    pair ``(a + d)/2 +- i sqrt(-((a - d)/2)^2 - b c)``.  Reading them costs
    O(n) instead of the O(n^3) of a second eigenvalue solve of the original
    matrix (measured: about a third of a 120x120 Hamiltonian's
    :func:`invariant_subspace`).

    Parameters
    ----------
    T : array_like, shape (n, n)
        Real quasi upper triangular matrix.

    Returns
    -------
    ndarray of complex, shape (n,)
        Its eigenvalues, in the order of the diagonal.

    Raises
    ------
    ValueError
        ``T`` not square, or two consecutive non-zero subdiagonal entries
        (not a quasi-triangular form).
    """
    T = as_finite_matrix(T, "T")
    if T.shape[0] != T.shape[1]:
        raise ValueError(f"T must be square, got {T.shape}")
    ev = np.diag(T).astype(complex)
    k = np.flatnonzero(np.diag(T, -1) != 0.0)        # a 2x2 block in rows/columns k, k+1
    if np.any(np.diff(k) == 1):
        raise ValueError("T is not quasi upper triangular (two consecutive non-zero subdiagonal entries)")
    a, d, b, c = T[k, k], T[k + 1, k + 1], T[k, k + 1], T[k + 1, k]
    mean, disc = 0.5 * (a + d), (0.5 * (a - d)) ** 2 + b * c
    root = np.sqrt(np.abs(disc))
    ev[k] = np.where(disc < 0.0, mean + 1j * root, mean + root)
    ev[k + 1] = np.where(disc < 0.0, mean - 1j * root, mean - root)
    return ev


def subspace_graph(U_top: npt.ArrayLike, U_bot: npt.ArrayLike, what: str = "Riccati solution") -> np.ndarray:
    """Graph form ``X = U_bot U_top^-1`` of a subspace basis, symmetrised.

    ``[U_top; U_bot]`` spans ``[I; X]`` (Fig. i.1).  Pass the halves swapped
    for the ``[Y; I]`` form of Fig. i.2.

    Parameters
    ----------
    U_top, U_bot : array_like, shape (n, n)
        The two halves of a basis (e.g. from :func:`invariant_subspace`).
    what : str
        Name of the solution used in error messages.

    Returns
    -------
    ndarray, shape (n, n)
        ``0.5 (X + X^T)``.

    Raises
    ------
    ValueError
        ``cond(U_top) > GRAPH_COND``: the subspace is not a graph.
    """
    U_top = as_finite_matrix(U_top, "U_top")
    U_bot = as_finite_matrix(U_bot, "U_bot", shape=U_top.shape)
    if np.linalg.cond(U_top) > GRAPH_COND:
        raise ValueError(f"{what}: the invariant subspace is not a graph (singular basis block)")
    X = np.linalg.solve(U_top.T, U_bot.T).T
    return 0.5 * (X + X.T)


def riccati_from_hamiltonian(H: npt.ArrayLike, part: str = "stable", what: str = "Hamiltonian") -> np.ndarray:
    """Riccati solution ``X = U2 U1^-1`` from the stable or anti-stable subspace of ``H``.

    ``part="stable"`` gives the stabilising solution (``X_inf``, ``Y_inf``;
    the solution the appendix uses "for stability", after eq. i.11);
    ``part="antistable"`` the anti-stabilising one -- the appendix's "other"
    solution.  Premultiplying Fig. i.1 by ``[X -I]`` shows that ``X`` solves
    the Riccati equation (i.11).

    Parameters
    ----------
    H : array_like, shape (2n, 2n)
        Hamiltonian matrix.
    part : {"stable", "antistable"}
        Which invariant subspace.
    what : str
        Name of ``H`` used in error messages.

    Returns
    -------
    ndarray, shape (n, n)
        Symmetrised solution.

    Raises
    ------
    ValueError
        See :func:`invariant_subspace` and :func:`subspace_graph`.
    """
    U1, U2, _ = invariant_subspace(H, part, what)
    return subspace_graph(U1, U2, f"{what}: Riccati solution ({part} subspace)")


def psd_test(X: npt.ArrayLike, psd_tol: float = 1e-8) -> tuple[bool, float]:
    """Is the symmetric ``X`` positive semidefinite, ``min eig >= -psd_tol * max(1, max|eig|)``?

    Parameters
    ----------
    X : array_like, shape (n, n)
        Symmetric matrix (a Riccati solution).
    psd_tol : float
        Relative tolerance (with a unit floor on the scale).

    Returns
    -------
    ok : bool
    min_eig : float
        Smallest eigenvalue of ``X``.

    Raises
    ------
    TypeError, ValueError
        ``psd_tol`` not a non-negative finite real number.
    """
    if isinstance(psd_tol, (bool, np.bool_)) or not isinstance(psd_tol, numbers.Real) or not psd_tol >= 0 \
            or not np.isfinite(psd_tol):
        raise (ValueError if isinstance(psd_tol, numbers.Real) else TypeError)(
            f"psd_tol must be a non-negative finite real number, got {psd_tol!r}")
    X = as_finite_matrix(X, "X")
    ex = np.linalg.eigvalsh(X)
    return bool(ex.min() >= -psd_tol * max(1.0, float(np.abs(ex).max()))), float(ex.min())


# ---------------------------------------------------------------------------
# The closed loop of a Riccati solution (kept self-contained at the end of the
# file; appended for the Appendix i notebook)
# ---------------------------------------------------------------------------
__all__ += ["hamiltonian_closed_loop_eigenvalues"]


def hamiltonian_closed_loop_eigenvalues(H: npt.ArrayLike, X: npt.ArrayLike) -> np.ndarray:
    """Eigenvalues of ``H11 + H12 X``: the dynamics on the graph ``[I; X]`` of a Hamiltonian.

    With ``[I; X]`` spanning an invariant subspace of ``H`` (Fig. i.1:
    ``[I; X_inf] xdot = H [I; X_inf] x``), the first block row gives
    ``xdot = (H11 + H12 X) x``; for the Hamiltonian of Fig. i.1 this is
    ``A~ + (gamma^-2 B1 B1^T - B2 B2^T) X``, the full-information closed loop
    under the worst-case disturbance (eq. i.12).  The stabilising solution
    of eq. (i.11) gives the stable eigenvalues of ``H``, the
    anti-stabilising "other" solution (after eq. i.11) the anti-stable ones.

    Parameters
    ----------
    H : array_like, shape (2n, 2n)
        Hamiltonian matrix.
    X : array_like, shape (n, n)
        A solution of its Riccati equation (e.g. from
        :func:`riccati_from_hamiltonian`).

    Returns
    -------
    ndarray, shape (n,), complex
        The eigenvalues (:func:`numpy.linalg.eigvals`, unordered).

    Raises
    ------
    ValueError
        ``H`` not square of even size, or ``X`` not of the matching size.
    """
    H = as_finite_matrix(H, "H")
    if H.shape[0] != H.shape[1] or H.shape[0] % 2:
        raise ValueError(f"H must be square of even size, got shape {H.shape}")
    n = H.shape[0] // 2
    X = as_finite_matrix(X, "X", shape=(n, n))
    return np.linalg.eigvals(H[:n, :n] + H[:n, n:] @ X)
