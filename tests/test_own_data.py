"""Identification on someone else's modal test (issue 16): the default automatic path on noisy MIMO H1 data.

The data are the peer-style test of :mod:`cfs_support.truth.lumped_chain` (two chains joined by a weak spring,
closest pair 0.05 of its half-power bandwidth apart, periodic random at 2 inputs, 6 displacement outputs,
2 % noise on the time signals, 16 realisations, multiple-input H1, receptance).  The levels are the issue's:
frequencies rtol 1e-3, damping rtol 2e-2, MAC >= 0.995 for the mode shapes and the participation factors.
They are what the data determine: the least-squares optimum started from the truth meets them with
margin on every seed (worst seen over 8 seeds: f 2.4e-5, zeta 4.2e-3, MAC 0.9995), so a failure here is
a failure of the automatic path, not of the data.

The accuracy test runs on the four noise seeds; every other test on noisy data runs on seed 0, its four-seed
sweep is benchmarks/test_seed_sweeps.py (issue 12: the sweeps were 60 % of this module's CPU time).  The data
of each seed and their default 6-mode fit are computed once (``noisy_test``, ``default_fit``) and shared by the
tests that assert on them: every test still runs its own other fits.
"""
import functools
import warnings

import numpy as np
import pytest

from cfs_support.identification import fit_modal, residual_noise_floor
from cfs_support.initial_estimation import initial_estimates, stabilisation
from cfs_support.truth.lumped_chain import chain_modal_test
from cfs_support.modal import FormMismatchWarning, ModalModel, canonical_form


def _mac(a, b):
    return float(np.dot(a, b) ** 2 / (np.dot(a, a) * np.dot(b, b)))


def _errors(model, system):
    m = model.sorted()
    fe = np.max(np.abs(m.f - system.f) / system.f)
    ze = np.max(np.abs(m.zeta - system.zeta) / system.zeta)
    mc = min(_mac(m.c[:, k], system.c[:, k]) for k in range(system.f.size))
    mb = min(_mac(m.b[k], system.b[k]) for k in range(system.f.size))
    return fe, ze, mc, mb


@functools.cache
def noisy_test(seed):
    """The noisy modal test of one seed (computed once; the tests only read it)."""
    return chain_modal_test(seed)


@functools.cache
def default_fit(seed):
    """The default automatic 6-mode receptance fit of ``noisy_test(seed)`` (computed once; only read)."""
    t = noisy_test(seed)
    return fit_modal(t.omega, t.H, 6, form="receptance", progress=False)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_defaults_identify_close_pairs_on_noisy_h1_data(seed):
    noisy, r = noisy_test(seed), default_fit(seed)
    fe, ze, mc, mb = _errors(r.model, noisy.system)
    assert fe <= 1e-3 and ze <= 2e-2, (fe, ze)
    assert mc >= 0.995 and mb >= 0.995, (mc, mb)
    assert r.converged, r.message
    assert all(st["converged"] for st in r.info["stages"])
    # the cost is at the noise floor: the generator's own estimate and the residual's roughness agree
    assert 0.5 < r.final_error / noisy.noise_floor < 1.5
    assert r.info["noise_ratio"] < 2


@pytest.mark.parametrize("separation", [0.1, 0.3, 1.0])
def test_defaults_at_wider_separations(separation):
    t = chain_modal_test(5, separation=separation)
    r = fit_modal(t.omega, t.H, 6, form="receptance", progress=False)
    fe, ze, mc, mb = _errors(r.model, t.system)
    assert r.converged and fe <= 1e-3 and ze <= 2e-2 and mc >= 0.995 and mb >= 0.995, (fe, ze, mc, mb)


def test_poly_reference_stabilisation_sees_both_members_of_the_pair():
    """Seed 0; the four-seed sweep is benchmarks/test_seed_sweeps.py."""
    check_poly_reference_sees_both_members_of_the_pair(0)


def check_poly_reference_sees_both_members_of_the_pair(seed):
    """The scalar LSCF merges the closest pair; the default poly-reference LSCF sees both members."""
    noisy = noisy_test(seed)
    lscf = stabilisation(noisy.omega, noisy.H, 6, method="lscf")
    auto = stabilisation(noisy.omega, noisy.H, 6)
    assert lscf["n_stable"] < 6                      # the scalar denominator merges the closest pair
    assert auto["method"] == "plscf" and auto["n_stable"] >= 6
    f_st = auto["f"][auto["stable"]]
    for f_true in noisy.system.f[4:]:                # the pair 0.05 bandwidths apart
        assert np.min(np.abs(f_st - f_true)) < 0.25 * np.diff(noisy.system.f[4:])[0]


@functools.cache
def exact_test():
    """Noise-free data of seed 0 and their 6-mode receptance fit (computed once; only read)."""
    t = chain_modal_test(0, noise=0.0, n_realizations=2)
    return t, fit_modal(t.omega, t.H_exact, 6, form="receptance", progress=False)


def test_exact_data_stay_exact():
    t, r = exact_test()
    m = r.model.sorted()
    # exact data: the fit stops at round-off; the closest pair's parameters are conditioned by
    # 1 / separation ~ 20 relative to the others, hence 1e-10 rather than 1e-14
    assert np.allclose(m.f, t.system.f, rtol=1e-10, atol=0)
    assert np.allclose(m.zeta, t.system.zeta, rtol=1e-8, atol=0)
    assert np.max(np.abs(m.frd(t.omega) - t.H_exact)) <= 1e-9 * np.max(np.abs(t.H_exact))
    assert r.converged


def test_a_stage_at_its_evaluation_limit_is_not_converged_and_the_remedy_works():
    """Seed 0; the four-seed sweep is benchmarks/test_seed_sweeps.py."""
    check_evaluation_limit_is_not_converged_and_the_remedy_works(0)


def check_evaluation_limit_is_not_converged_and_the_remedy_works(seed):
    """A stage stopped at max_nfev is reported NOT converged, with a remedy that works."""
    noisy = noisy_test(seed)
    r = fit_modal(noisy.omega, noisy.H, 6, form="receptance", max_nfev=2, progress=False)
    assert not r.converged
    assert "NOT converged" in r.report()
    vp = r.info["stages"][0]
    assert vp["status"] == 0 and not vp["converged"] and "evaluation limit" in vp["stopped"]
    assert "variable projection (poles) stopped at its evaluation limit" in r.message
    assert "pass max_nfev=8" in r.message
    r2 = fit_modal(noisy.omega, noisy.H, 6, form="receptance", max_nfev=8 * 4, progress=False)
    r3 = fit_modal(noisy.omega, noisy.H, 6, form="receptance", max_nfev=8, progress=False)
    # the suggested value either finishes or suggests the next one, which finishes
    assert r3.converged or "pass max_nfev=32" in r3.message
    assert r2.converged, r2.message


def test_a_missing_mode_is_far_above_the_noise_floor_and_the_remedy_works():
    """Seed 0; the four-seed sweep is benchmarks/test_seed_sweeps.py."""
    check_missing_mode_is_far_above_the_noise_floor_and_the_remedy_works(0)


def check_missing_mode_is_far_above_the_noise_floor_and_the_remedy_works(seed):
    """A 5-mode fit of 6-mode data is far above the noise floor and says n_modes=6, which converges."""
    noisy = noisy_test(seed)
    r = fit_modal(noisy.omega, noisy.H, 5, form="receptance", allow_unstable=True, progress=False)
    assert not r.converged
    assert r.info["noise_ratio"] > 20
    assert "times the noise floor" in r.message and "n_modes=6" in r.message
    r6 = default_fit(seed)                       # the remedy: the default 6-mode fit
    assert r6.converged


def test_the_hint_of_too_many_modes_works():
    """On one noise seed; the four-seed sweep of this test is benchmarks/test_seed_sweeps.py.

    The 9-mode fit is the suite's most expensive (7 s a seed, under each of three BLAS kernels) and what it
    checks -- the hint leads to a start that fits -- is not a statistical property of the noise.
    """
    check_hint_of_too_many_modes(noisy_test(0))


def check_hint_of_too_many_modes(noisy):
    """The hint of ``initial_estimates`` for too many modes, followed, gives a fit with that many modes."""
    with pytest.raises(ValueError, match="pass allow_unstable=True"):
        initial_estimates(noisy.omega, noisy.H, 9, form="receptance")
    m = initial_estimates(noisy.omega, noisy.H, 9, form="receptance", allow_unstable=True)
    assert m.n_modes == 9
    r = fit_modal(noisy.omega, noisy.H, initial=m, progress=False)
    assert r.model.n_modes == 9 and isinstance(r.converged, bool)


def test_wrong_form_warns_and_right_form_does_not():
    """Seed 0; the four-seed sweep is benchmarks/test_seed_sweeps.py."""
    check_wrong_form_warns_and_right_form_does_not(0)


def check_wrong_form_warns_and_right_form_does_not(seed):
    """initial_estimates warns (naming the right form) when the data do not fit the form given."""
    noisy = noisy_test(seed)
    with pytest.warns(FormMismatchWarning, match="pass form='receptance'"):
        initial_estimates(noisy.omega, noisy.H, 6)              # default form: inertance
    with pytest.warns(FormMismatchWarning, match="pass form='receptance'"):
        initial_estimates(noisy.omega, noisy.H, 6, form="mobility")
    with warnings.catch_warnings():
        warnings.simplefilter("error", FormMismatchWarning)
        initial_estimates(noisy.omega, noisy.H, 6, form="receptance")
    # accelerance data of the same structure (a = -w^2 x) fit the inertance form and warn as receptance
    Ha = -(noisy.omega**2)[:, None, None] * noisy.H
    with warnings.catch_warnings():
        warnings.simplefilter("error", FormMismatchWarning)
        initial_estimates(noisy.omega, Ha, 6, form="accelerance")
    with pytest.warns(FormMismatchWarning, match="pass form='inertance'"):
        initial_estimates(noisy.omega, Ha, 6, form="receptance")


def test_form_aliases():
    for alias, name in [("accelerance", "inertance"), ("Inertance", "inertance"), ("compliance", "receptance"),
                        ("dynamic flexibility", "receptance"), ("dynamic-flexibility", "receptance"),
                        ("receptance", "receptance"), ("mobility", "mobility")]:
        assert canonical_form(alias) == name
    m = ModalModel(f=[1.0], zeta=[0.01], c=[[1.0]], b=[[1.0]], form="compliance")
    assert m.form == "receptance"
    with pytest.raises(ValueError, match="accelerance.*compliance"):
        canonical_form("impedance")
    t, b = exact_test()                          # b: the same data fitted with form="receptance"
    a = fit_modal(t.omega, t.H_exact, 6, form="dynamic flexibility", progress=False)
    assert a.model.form == "receptance" and np.array_equal(a.model.f, b.model.f)


def test_output_first_layout_through_an_explicit_argument():
    """Seed 0; the four-seed sweep is benchmarks/test_seed_sweeps.py."""
    check_output_first_layout_through_an_explicit_argument(0)


def check_output_first_layout_through_an_explicit_argument(seed):
    """Output-first FRF arrays are refused with the layout to pass, and with it fit like the default."""
    noisy = noisy_test(seed)
    Hy = np.transpose(noisy.H, (1, 0, 2))                      # (n_out, n_freq, n_in)
    with pytest.raises(ValueError, match="pass layout='ny,nf,nu'"):
        fit_modal(noisy.omega, Hy, 6, form="receptance", progress=False)
    a = fit_modal(noisy.omega, Hy, 6, form="receptance", layout="ny,nf,nu", progress=False)
    b = default_fit(seed)                        # the same data in the default layout
    assert np.array_equal(a.model.f, b.model.f)


def test_noise_floor_of_white_noise_is_its_energy():
    rng = np.random.default_rng(7)
    E = rng.standard_normal((2000, 3, 2)) + 1j * rng.standard_normal((2000, 3, 2))
    E *= np.linspace(0.5, 2.0, 2000)[:, None, None]            # slowly varying variance
    # chi-square with ~24000 degrees of freedom and a 3-tap filter: a few per cent
    assert residual_noise_floor(E) == pytest.approx(np.sum(np.abs(E) ** 2), rel=0.05)
    smooth = np.exp(1j * np.linspace(0, 3, 2000))[:, None, None] * np.ones((1, 3, 2))
    assert residual_noise_floor(smooth) < 1e-6 * np.sum(np.abs(smooth) ** 2)
