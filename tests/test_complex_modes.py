"""Tests of cfs_support.complex_modes: the modal model with a full damping matrix and its identification."""
import numpy as np
import pytest

from cfs_support import assembly as asm
from cfs_support.complex_modes import (ComplexModeModel, DampingFit, MassTestPoles, fit_modal_damping,
                                       modified_poles, nonproportionality_index, upper_poles)
from cfs_support.lft import frd
from cfs_support.modal import real_mode_model
from cfs_support.modal_weights import exact_modal_weights

EPS = np.finfo(float).eps
PORT = asm.Port(inputs=(1,), outputs=(1,))
# Table 5.1's chains (non-proportional: d1/k1 != d2/k2) and a 3-mass chain
CHAIN_I = ([1.0, 2.0], [0.001, 0.002], [1.0, 3.0])
CHAIN_II = ([5.0, 7.0], [0.002, 0.003], [4.0, 8.0])
CHAIN_3 = ([1.0, 1.5, 0.8], [0.004, 0.001, 0.003], [2.0, 1.0, 3.0])
W = np.geomspace(0.1, 5.0, 400)


def _poles(M, D, K):
    return upper_poles(asm.mdk_statespace(M, D, K).A)


def _mass_tests(M, D, K, phi, dofs, mass=0.3):
    """Exact poles of the chain with `mass` added at each DOF of `dofs` (the simulated mass tests)."""
    tests = []
    for at in dofs:
        Mm = M.copy()
        Mm[at, at] += mass
        tests.append(MassTestPoles(phi[at], mass, _poles(Mm, D, K)))
    return tests


def _rounding_tol(M, D, K, fit=None):
    """Rounding level of poles in units of the smallest decay rate, times the fit's amplification.

    An eigenvalue of the first-order form is computed to about eps ||A|| (its eigenvectors are nearly
    orthogonal in modal coordinates); divided by the smallest decay rate this is the residual level of the fit,
    and the parameters carry it times the Jacobian's condition number.
    """
    A = asm.mdk_statespace(M, D, K).A
    sig = np.min(-_poles(M, D, K).real)
    base = 100 * EPS * np.linalg.norm(A, 2) / sig
    return base if fit is None else base * fit.jacobian_condition


# ------------------------------------------------------------------ the model
@pytest.mark.parametrize("chain", [CHAIN_I, CHAIN_3])
def test_exact_model_is_the_mdk_system(chain):
    """from_mdk is an exact change of coordinates: FRF, state space and poles equal the M, D, K system's."""
    M, D, K = asm.chain_mdk(*chain)
    cm = ComplexModeModel.from_mdk(M, D, K)
    sys = asm.mdk_statespace(M, D, K, outputs=("acceleration",))
    H = frd(sys, W)
    scale = np.max(np.abs(H))
    assert np.max(np.abs(cm.frd(W) - H)) <= 1e3 * EPS * scale / np.min(-cm.poles().real / cm.omega)
    assert np.max(np.abs(frd(cm.to_statespace(), W) - H)) <= 1e3 * EPS * scale / np.min(-cm.poles().real / cm.omega)
    assert np.max(np.abs(cm.poles() - _poles(M, D, K))) <= 100 * EPS * np.linalg.norm(sys.A, 2)
    assert cm.nonproportionality() > 0.05


def test_complex_residues_reproduce_the_response():
    """The partial fractions of complex_modes sum to the FRF; for non-proportional damping they are complex."""
    M, D, K = asm.chain_mdk(*CHAIN_I)
    cm = ComplexModeModel.from_mdk(M, D, K)
    lam, shapes, R = cm.complex_modes()
    s = 1j * W[:, None, None]
    H = s**2 * sum(R[r][None] / (s - lam[r]) + R[r].conj()[None] / (s - lam[r].conj()) for r in range(lam.size))
    ref = cm.frd(W)
    assert np.max(np.abs(H - ref)) <= 1e4 * EPS * np.max(np.abs(ref))
    # non-proportional damping: the shapes are complex (small), the residues not purely imaginary
    assert np.max(np.abs(shapes.imag)) > 1e-6
    # proportional damping: real shapes to rounding
    _, shapes_p, R_p = cm.with_damping(np.diag(np.diag(cm.damping))).complex_modes()
    assert np.max(np.abs(shapes_p.imag)) <= 1e3 * EPS


def test_from_modal_model_carries_the_same_response_in_any_gauge():
    """phi = c sqrt(alpha), b_q = b / sqrt(alpha) keeps c b, so the real-mode FRF is unchanged (5.3.1)."""
    M, D, K = asm.chain_mdk(*CHAIN_I)
    base = real_mode_model(M, D, K).normalized(input=0)[0]     # gauge b_1 = 1, as in Chapter 5
    alpha = exact_modal_weights(M, K, gauge_dof=0)
    cm = ComplexModeModel.from_modal_model(base, alpha)
    ref = base.frd(W)
    assert np.max(np.abs(cm.frd(W) - ref)) <= 1e4 * EPS * np.max(np.abs(ref))
    # the mass-normalised shapes are recovered (up to sign) in this gauge
    exact = ComplexModeModel.from_mdk(M, D, K)
    assert np.allclose(np.abs(cm.phi), np.abs(exact.phi), rtol=1e-12, atol=0)
    # and the real-mode part is the real-mode model
    rm = cm.real_mode_part()
    assert np.max(np.abs(rm.frd(W) - ref)) <= 1e4 * EPS * np.max(np.abs(ref))
    assert nonproportionality_index(cm.damping) == 0.0


def test_modified_poles_equal_the_lft_mass_addition():
    """The modal-coordinate mass addition equals assembly.add_mass (Fig. 4.7) and the rebuilt chain."""
    m, d, k = CHAIN_I
    M, D, K = asm.chain_mdk(m, d, k)
    cm = ComplexModeModel.from_mdk(M, D, K)
    p = modified_poles(cm, cm.phi[1], 0.3)
    lft = upper_poles(asm.add_mass(cm.to_statespace(), 0.3, PORT).A)
    Mm = M.copy()
    Mm[1, 1] += 0.3
    direct = _poles(Mm, D, K)
    tol = 100 * EPS * np.linalg.norm(asm.mdk_statespace(Mm, D, K).A, 2)
    assert np.max(np.abs(p - direct)) <= tol
    assert np.max(np.abs(lft - direct)) <= 1e3 * tol


def test_nonproportionality_index_is_gauge_invariant():
    C = np.array([[2.0, 0.3, -0.1], [0.3, 1.0, 0.2], [-0.1, 0.2, 4.0]])
    S = np.diag([0.5, 3.0, 1.7])
    expected = max(0.3 / np.sqrt(2.0), 0.1 / np.sqrt(8.0), 0.2 / 2.0)
    assert nonproportionality_index(C) == pytest.approx(expected, rel=1e-15)
    assert nonproportionality_index(S @ C @ S) == pytest.approx(expected, rel=1e-14)
    assert nonproportionality_index(np.diag([1.0, 2.0])) == 0.0


# ------------------------------------------------------------- identification
@pytest.mark.parametrize("chain, dofs", [(CHAIN_I, (1, 0)), (CHAIN_I, (1,)), (CHAIN_II, (1, 0)), (CHAIN_3, (2, 0))])
def test_fit_recovers_a_known_nonproportional_system(chain, dofs):
    """From the exact shapes and the exact poles of the original and mass-modified structures, the fit starting
    from the real-mode diagonal recovers Omega, the full C and every pole to rounding."""
    M, D, K = asm.chain_mdk(*chain)
    exact = ComplexModeModel.from_mdk(M, D, K)
    start = ComplexModeModel.from_modal_model(real_mode_model(M, D, K), np.ones(exact.n_modes))
    tests = _mass_tests(M, D, K, exact.phi, dofs)
    fit = fit_modal_damping(start, _poles(M, D, K), tests)
    assert isinstance(fit, DampingFit)
    assert fit.converged, fit.message
    assert fit.rank == fit.n_unknowns
    tol = _rounding_tol(M, D, K, fit)
    assert np.max(np.abs(fit.residuals)) <= _rounding_tol(M, D, K) * fit.jacobian_condition
    C_scale = np.max(np.abs(np.diag(exact.damping)))
    assert np.max(np.abs(fit.model.damping - exact.damping)) <= tol * C_scale
    assert np.max(np.abs(fit.model.omega / exact.omega - 1)) <= tol * np.max(-exact.poles().real / exact.omega)
    for t in tests:      # the modified poles, real and imaginary parts
        sig = np.min(-t.poles.real)
        assert np.max(np.abs(modified_poles(fit.model, t.shape, t.mass) - t.poles)) <= tol * sig
    # the real-mode start was off by the model-form error: the off-diagonal terms are not small
    assert nonproportionality_index(fit.model.damping) > 0.05


def test_complex_mode_coupling_agrees_with_direct_assembly():
    """Structures I and II, identified (exactly) as complex-mode models and connected at m2 (Fig. 4.13), have
    the poles of the directly assembled M, D, K system (Table 5.4's exact column) to rounding; the real-mode
    models of the same fits do not (the model-form error of eq. 5.1)."""
    mats = [asm.chain_mdk(*c) for c in (CHAIN_I, CHAIN_II)]
    fitted, real = [], []
    for M, D, K in mats:
        exact = ComplexModeModel.from_mdk(M, D, K)
        start = ComplexModeModel.from_modal_model(real_mode_model(M, D, K), np.ones(2))
        fit = fit_modal_damping(start, _poles(M, D, K), _mass_tests(M, D, K, exact.phi, (1, 0)))
        assert fit.converged, fit.message
        fitted.append(fit.model.to_statespace())
        real.append(fit.model.real_mode_part().to_statespace())
    Mj, Dj, Kj, _ = asm.join_mdk(*mats[0], *mats[1], dofs1=[1], dofs2=[1])
    direct = _poles(Mj, Dj, Kj)
    joined = upper_poles(asm.remove_dropped_modes(asm.connect(*fitted, PORT, PORT), 1).A)
    joined_real = upper_poles(asm.remove_dropped_modes(asm.connect(*real, PORT, PORT), 1).A)
    sig = np.min(-direct.real)
    assert np.max(np.abs(joined - direct)) <= 1e3 * _rounding_tol(Mj, Dj, Kj) * sig
    # the real-mode prediction misses the decay rates by percent (much more than rounding)
    assert np.max(np.abs(joined_real.real / direct.real - 1)) > 1e-2


def test_proportional_damping_reduces_to_the_real_mode_result():
    """Rayleigh damping D = a M + b K: the fitted C is diagonal to rounding and the coupled prediction equals
    the connection of the real-mode models."""
    mats = []
    for m, _, k in (CHAIN_I, CHAIN_II):
        M, _, K = asm.chain_mdk(m, [0.0, 0.0], k)
        mats.append((M, 1e-4 * M + 5e-4 * K, K))
    cms, rms = [], []
    for M, D, K in mats:
        rm = real_mode_model(M, D, K)
        start = ComplexModeModel.from_modal_model(rm, np.ones(2))
        # start away from the answer: a spurious off-diagonal term to be removed
        C0 = start.damping.copy()
        C0[0, 1] = C0[1, 0] = 0.3 * np.sqrt(C0[0, 0] * C0[1, 1])
        fit = fit_modal_damping(start.with_damping(C0), _poles(M, D, K),
                                _mass_tests(M, D, K, start.phi, (1, 0)))
        assert fit.converged, fit.message
        tol = _rounding_tol(M, D, K, fit)
        assert nonproportionality_index(fit.model.damping) <= tol
        cms.append(fit.model.to_statespace())
        rms.append(rm.to_statespace())
    p_cm = upper_poles(asm.remove_dropped_modes(asm.connect(*cms, PORT, PORT), 1).A)
    p_rm = upper_poles(asm.remove_dropped_modes(asm.connect(*rms, PORT, PORT), 1).A)
    Mj, Dj, Kj, _ = asm.join_mdk(*mats[0], *mats[1], dofs1=[1], dofs2=[1])
    assert np.max(np.abs(p_cm - p_rm)) <= 1e3 * _rounding_tol(Mj, Dj, Kj) * np.min(-p_rm.real)


def test_unidentifiable_test_is_not_converged():
    """A mass at a node of one mode does not mix the modes: the off-diagonal damping is not identifiable."""
    M, D, K = asm.chain_mdk(*CHAIN_I)
    full = ComplexModeModel.from_mdk(M, D, K)
    exact = full.with_damping(np.diag(np.diag(full.damping)))    # data from the diagonal-damping model
    shape = exact.phi[1].copy()
    shape[0] = 0.0
    test = MassTestPoles(shape, 0.3, modified_poles(exact, shape, 0.3))
    fit = fit_modal_damping(exact, exact.poles(), [test])
    assert not fit.converged
    assert "not identifiable" in fit.message


# ------------------------------------------------------------------ bad input
def test_bad_input_gives_named_errors():
    M, D, K = asm.chain_mdk(*CHAIN_I)
    cm = ComplexModeModel.from_mdk(M, D, K)
    p = cm.poles()
    good = MassTestPoles(cm.phi[1], 0.3, modified_poles(cm, cm.phi[1], 0.3))
    with pytest.raises(ValueError, match="symmetric"):
        ComplexModeModel(omega=[1.0, 2.0], damping=[[1.0, 0.1], [0.0, 1.0]], phi=np.eye(2), b=np.eye(2))
    with pytest.raises(ValueError, match="positive"):
        ComplexModeModel(omega=[1.0, -2.0], damping=np.eye(2), phi=np.eye(2), b=np.eye(2))
    with pytest.raises(ValueError, match="phi"):
        ComplexModeModel(omega=[1.0, 2.0], damping=np.eye(2), phi=np.eye(3), b=np.eye(2))
    with pytest.raises(ValueError, match="2 finite poles"):
        fit_modal_damping(cm, p[:1], [good])
    with pytest.raises(ValueError, match="stable"):
        fit_modal_damping(cm, -p.conj(), [good])
    with pytest.raises(ValueError, match="at least one"):
        fit_modal_damping(cm, p, [])
    with pytest.raises(ValueError, match="positive"):
        fit_modal_damping(cm, p, [MassTestPoles(cm.phi[1], -0.3, good.poles)])
    with pytest.raises(ValueError, match="shape"):
        modified_poles(cm, [1.0, 2.0, 3.0], 0.3)
    with pytest.raises(TypeError, match="MassTestPoles"):
        fit_modal_damping(cm, p, [cm.phi[1]])
    with pytest.raises(TypeError, match="ComplexModeModel"):
        fit_modal_damping(real_mode_model(M, D, K), p, [good])
    with pytest.raises(ValueError, match="diagonal"):
        nonproportionality_index([[0.0, 1.0], [1.0, 1.0]])
    with pytest.raises(ValueError, match="alpha"):
        ComplexModeModel.from_modal_model(real_mode_model(M, D, K), [1.0, -1.0])
    # a single test need not be wrapped in a list
    assert fit_modal_damping(cm, p, good).converged
