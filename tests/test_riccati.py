"""Tests for cfs_support.riccati: the Hamiltonian -> Riccati kernel (Fig. i.1, eq. i.11; 6.5.3).

Independent references: scipy.linalg.solve_continuous_are (extended-pencil QZ)
and closed forms.
"""
import numpy as np
import pytest
import scipy.linalg as sla

from cfs_support import riccati as ric


def _lq_hamiltonian(A, B, Q):
    """Hamiltonian [A, -B B^T; -Q, -A^T] of 0 = A^T X + X A - X B B^T X + Q."""
    return np.block([[A, -B @ B.T], [-Q, -A.T]])


def test_invariant_subspace_errors():
    with pytest.raises(ValueError, match="square of even size"):
        ric.invariant_subspace(np.eye(3))
    with pytest.raises(ValueError, match="part must be"):
        ric.invariant_subspace(np.eye(2), part="left")
    with pytest.raises(ValueError, match="imaginary axis"):
        ric.invariant_subspace(np.array([[0.0, 1.0], [-1.0, 0.0]]))


def test_stable_and_antistable_solutions_match_scipy_are():
    """Stabilising solution = scipy's CARE; the anti-stabilising one solves the same
    equation and makes A - B B^T X anti-stable."""
    rng = np.random.default_rng(3)
    A = rng.normal(size=(4, 4))
    B = rng.normal(size=(4, 2))
    Q = np.eye(4)
    H = _lq_hamiltonian(A, B, Q)
    X = ric.riccati_from_hamiltonian(H)
    Xs = sla.solve_continuous_are(A, B, Q, np.eye(2))
    # both are backward stable; their difference is bounded by cond(CARE) * eps (a few 1e-12 here)
    assert np.linalg.norm(X - Xs) < 1e-9 * np.linalg.norm(Xs)
    Xa = ric.riccati_from_hamiltonian(H, "antistable")
    res = A.T @ Xa + Xa @ A - Xa @ B @ B.T @ Xa + Q
    assert np.linalg.norm(res) < 1e-9 * (1 + np.linalg.norm(Xa) ** 2)
    assert np.max(np.linalg.eigvals(A - B @ B.T @ Xa).real) > 0
    assert np.max(np.linalg.eigvals(A - B @ B.T @ X).real) < 0


def test_subspace_graph_and_basis():
    A = np.array([[-1.0]])
    H = _lq_hamiltonian(A, np.array([[1.0]]), np.array([[3.0]]))
    U1, U2, ev = ric.invariant_subspace(H)
    # 0 = -2x - x^2 + 3  ->  x = 1 (stabilising: -1 - x < 0)
    assert ric.subspace_graph(U1, U2)[0, 0] == pytest.approx(1.0, rel=1e-13)
    assert sorted(ev.real) == pytest.approx([-2.0, 2.0], rel=1e-13)
    with pytest.raises(ValueError, match="not a graph"):
        ric.subspace_graph(np.zeros((2, 2)), np.eye(2), "X")
    with pytest.raises(ValueError, match="U_bot has 3 rows"):
        ric.subspace_graph(np.eye(2), np.eye(3))


def test_psd_test():
    ok, m = ric.psd_test(np.diag([2.0, 0.0]))
    assert ok and m == 0.0
    # tolerance 1e-8 * 1e6 = 1e-2 below zero
    ok, m = ric.psd_test(np.diag([1e6, -1e-1]), psd_tol=1e-8)
    assert not ok and m == pytest.approx(-1e-1)
    assert ric.psd_test(np.diag([1e6, -1e-3]), psd_tol=1e-8)[0]


def test_hamiltonian_closed_loop_eigenvalues_are_the_subspace_eigenvalues():
    """On the graph [I; X] of an invariant subspace, H11 + H12 X carries exactly the
    eigenvalues of that subspace: the stable ones for the stabilising X, the anti-stable
    ones for the anti-stabilising X (compared with the Schur eigenvalues, paired)."""
    from cfs_support.results import pole_distance

    rng = np.random.default_rng(7)
    A = rng.normal(size=(4, 4))
    B = rng.normal(size=(4, 2))
    H = _lq_hamiltonian(A, B, np.eye(4))
    ev = np.linalg.eigvals(H)
    for part, sign in (("stable", -1), ("antistable", 1)):
        X = ric.riccati_from_hamiltonian(H, part)
        lam = ric.hamiltonian_closed_loop_eigenvalues(H, X)
        assert lam.shape == (4,)
        assert np.all(sign * lam.real > 0)
        # eigenvalues of a well-conditioned 4x4 problem: agreement to a few hundred eps
        assert pole_distance(lam, ev[sign * ev.real > 0]) < 1e-9
    with pytest.raises(ValueError, match="square of even size"):
        ric.hamiltonian_closed_loop_eigenvalues(np.eye(3), np.eye(1))
    with pytest.raises(ValueError, match="X"):
        ric.hamiltonian_closed_loop_eigenvalues(H, np.eye(3))


def test_invariant_subspace_eigenvalues_are_those_of_h():
    """The eigenvalues read from the ordered Schur form are H's (against an independent eigenvalue solve),
    for both parts, and the basis spans the chosen invariant subspace."""
    from cfs_support.results import pole_distance

    rng = np.random.default_rng(11)
    A = rng.normal(size=(6, 6))
    B = rng.normal(size=(6, 3))
    H = _lq_hamiltonian(A, B, np.eye(6))
    ref = np.linalg.eigvals(H)
    for part in ("stable", "antistable"):
        U1, U2, ev = ric.invariant_subspace(H, part)
        assert ev.shape == (12,)
        # a well-conditioned 12x12 problem: relative agreement to a few hundred eps
        assert pole_distance(ev, ref) < 1e-10
        U = np.vstack([U1, U2])
        HU = H @ U
        assert np.linalg.norm(HU - U @ np.linalg.lstsq(U, HU, rcond=None)[0]) < 1e-10 * np.linalg.norm(H)


def test_schur_eigenvalues_read_from_the_blocks_are_an_independent_solves():
    """Real and complex eigenvalues read from the 1x1 / 2x2 blocks of a real Schur form agree with numpy's
    solve of the original matrix (relative to its norm: a backward-stable solve of a random 9x9, a few hundred
    eps), in the order of the diagonal; a matrix that is not quasi triangular is refused."""
    import scipy.linalg as sla

    from cfs_support.results import pole_distance

    rng = np.random.default_rng(5)
    for _ in range(5):
        A = rng.normal(size=(9, 9))
        T, _ = sla.schur(A, output="real")
        ev = ric.schur_eigenvalues(T)
        assert np.any(ev.imag != 0) and np.any(ev.imag == 0)
        assert pole_distance(ev, np.linalg.eigvals(A)) < 1e-12 * np.linalg.norm(A)
        k = np.flatnonzero(np.diag(T, -1))
        single = np.ones(9, bool)
        single[k] = single[k + 1] = False
        assert np.array_equal(ev[single], np.diag(T)[single].astype(complex))   # a 1x1 block is its eigenvalue
        assert np.all(ev[k].imag > 0) and np.array_equal(ev[k + 1], np.conj(ev[k]))   # a 2x2 block: a pair
    with pytest.raises(ValueError, match="square"):
        ric.schur_eigenvalues(np.ones((2, 3)))
    with pytest.raises(ValueError, match="quasi upper triangular"):
        ric.schur_eigenvalues(np.tril(np.ones((3, 3))))
