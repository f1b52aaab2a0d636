"""Tests of cfs_support.benchmark_problems (thesis 3.3, Tables 3.1 and 3.2).

Numbers measured with these tests are in the docstrings (thesis values in
parentheses).
"""
import numpy as np
import pytest

from cfs_support.benchmark_problems import benchmark_problem, run_benchmark, run_benchmark_ensemble, thesis_benchmarks
from cfs_support.frf_model import total_error
from cfs_support.identification import fit_modal, fit_thesis
from cfs_support.results import thesis_values

def _relerr(a, b):
    return np.max(np.abs(np.asarray(a) - np.asarray(b)) / np.abs(np.asarray(b)))


@pytest.fixture(scope="module")
def thesis_run_3_2():
    """run_benchmark("table_3_2", "thesis"): fit_thesis from Table 3.2's initial estimates, residual "none",
    150 iterations (2 s).  Computed once for the two tests that assert on it (the single-run bounds and
    the ensemble's unperturbed member); the tests only read it."""
    return run_benchmark("table_3_2", "thesis")


def test_benchmark_definitions_are_thesis_values():
    tb = thesis_benchmarks()
    assert tb["table_3_1"]["exact"]["f"] == 18.8496
    assert tb["table_3_1"]["initial"] == {"f": 18.00, "zeta": 0.140, "gain": 0.30}
    t2 = tb["table_3_2"]
    assert t2["exact"]["b"] == [[1.00, 0.50], [1.00, -15.00]]
    assert t2["exact"]["c"] == [[0.80, 0.10], [-0.20, -1.00]]
    assert t2["initial"]["c"] == [[1e-4, 1e-4], [1e-4, 1e-4]]
    P = benchmark_problem("table_3_1_uncorrupted")
    # our grid (the thesis gives none) gives an initial error close to the thesis's 916.4
    assert abs(total_error(P["initial"], P["omega"], P["H"]) - 916.4) < 0.01 * 916.4
    assert np.allclose(benchmark_problem("table_3_2", damping_reading="percent")["exact"].zeta, 1e-4)


def test_table_3_1_best_method():
    """Uncorrupted: exact (error 922 -> 0 in ~10 LM steps). Corrupted: error 1032 -> 204.2 < noise 207.7."""
    P = benchmark_problem("table_3_1_uncorrupted")
    res = fit_modal(P["omega"], P["H"], initial=P["initial"], residual="none", progress=False)
    m = res.model
    assert abs(m.f[0] / 18.8496 - 1) < 1e-8 and abs(m.zeta[0] / 0.0166667 - 1) < 1e-8
    assert abs(m.c[0, 0] * m.b[0, 0] - 1.0) < 1e-8
    P = benchmark_problem("table_3_1_corrupted")
    res = fit_modal(P["omega"], P["H"], initial=P["initial"], residual="none", progress=False)
    noise_error = total_error(P["exact"], P["omega"], P["H"])
    assert res.final_error <= noise_error
    assert abs(res.model.f[0] / 18.8496 - 1) < 2e-3


def test_table_3_1_thesis_algorithm_behaves_as_described():
    """150 iterations (N,N,S): uncorrupted 922.5 -> 1.08, f 18.851, zeta 1.83 %, gain 1.08
    (thesis: 916.4 -> 0.367, 18.850, 1.714 %, 1.028); corrupted 1032 -> 208.2 with the
    noise floor at 207.7 (thesis 1231 -> 237.7, floor 228.7)."""
    P = benchmark_problem("table_3_1_uncorrupted")
    res = fit_thesis(P["omega"], P["H"], P["initial"], residual="none", max_iter=150, progress=False)
    assert res.n_iter == 150 and res.info["steps"][:6] == "NNSNNS"
    assert np.all(np.diff(res.history) <= 1e-9 * res.history[0])  # line minimisation never increases
    assert res.final_error < 2.0 < 900 < res.initial_error
    m = res.model
    assert abs(m.f[0] / 18.8496 - 1) < 1e-3
    assert 0.0166667 < m.zeta[0] < 0.02  # like the thesis: damping ends slightly high
    assert 1.0 < m.c[0, 0] * m.b[0, 0] < 1.15  # and the gain slightly high
    P = benchmark_problem("table_3_1_corrupted")
    res = fit_thesis(P["omega"], P["H"], P["initial"], residual="none", max_iter=150, progress=False)
    floor = total_error(P["exact"], P["omega"], P["H"])
    assert res.final_error < 1.05 * floor
    assert abs(res.model.f[0] / 18.8496 - 1) < 2e-3


@pytest.mark.parametrize("reading", ["fraction", "percent"])
def test_table_3_2_best_method_recovers_exact(reading):
    """From the thesis's initial estimates (tiny / wrong-sign weights): all parameters < 0.1 %
    (measured < 1e-9 with either damping reading)."""
    P = benchmark_problem("table_3_2", damping_reading=reading)
    res = fit_modal(P["omega"], P["H"], initial=P["initial"], residual="none", progress=False)
    m, _ = res.model.normalized(input=0)  # Table 3.2 normalisation: actuator 1 weights = 1
    ex = P["exact"]
    for got, want in ((m.f, ex.f), (m.zeta, ex.zeta), (m.c, ex.c), (m.b, ex.b)):
        assert _relerr(got, want) < 1e-3


def test_table_3_2_thesis_algorithm(thesis_run_3_2):
    """150 iterations: error 6.47e5 -> 1.3e3..4.4e3.  The end point is chaotic in the last bits
    (f_1 = 18.8035 / 18.8487 / 18.8453 under OpenBLAS Haswell / Sandybridge / Nehalem), so the
    bounds are those of every member of 27 measured runs (9 starts perturbed at 1e-12 under each
    of the three kernels): f within 2.5e-3 of exact (bound 5e-3), mode 2's weights within 6.3 %
    (c) and 15.4 % (b) (bounds 0.15 and 0.2), error below 0.7 % of the start (bound 1 %).
    The thesis reports near-exact values after 150 iterations; here that takes ~600
    (then c = 0.90, 0.10, -0.24, -1.00; b2 = 0.51, -15.08; zeta = 1.13 %, 1.00 %, compare
    Table 3.2's final 0.853, 0.099, -0.206, -0.998; 0.484, -15.02; 0.011, 0.010)."""
    P = benchmark_problem("table_3_2")
    res = thesis_run_3_2["result"]   # fit_thesis(P["omega"], P["H"], P["initial"], residual="none", max_iter=150)
    assert res.n_iter == 150 and np.array_equal(thesis_run_3_2["problem"]["H"], P["H"])
    assert res.final_error < 0.01 * res.initial_error
    assert np.all(np.diff(res.history) <= 1e-9 * res.history[0])  # line minimisation never increases
    m, _ = res.model.normalized(input=0)
    assert _relerr(m.f, P["exact"].f) < 5e-3
    assert abs(m.b[1, 1] / -15.0 - 1) < 0.2 and abs(m.c[1, 1] / -1.0 - 1) < 0.15
    # the wrong initial sign of sensor 2 was corrected
    assert m.c[1, 0] < 0 and m.c[1, 1] < 0


def test_table_3_2_thesis_algorithm_ensemble_median(thesis_run_3_2):
    """The ensemble median is what does not depend on the kernel: over 9 starts (1 unperturbed,
    8 perturbed at 1e-12) the median f_1 is 18.8396..18.8400 under the three kernels (0.55e-3
    below exact, the members 18.80..18.85), the median b_2^(2) -17.11..-17.18.  Asserted with 5
    members (2 s each): median f within 1e-3 of exact (measured 5.4e-4; the median of 5 moves
    by the members' IQR, 2e-5 relative), every member within the single-run bounds, the spread
    reported and the members' starts distinct."""
    out = run_benchmark_ensemble("table_3_2", n_starts=5)
    ens, P = out["ensemble"], out["problem"]
    assert ens.n_members == 5 and not ens.interrupted
    st = ens.statistics
    assert _relerr(st["f"]["median"], P["exact"].f) < 1e-3
    assert np.all(np.abs(ens.samples["f"] / P["exact"].f - 1) < 5e-3)
    assert np.all(ens.samples["c"][:, 1, :] < 0)                 # sign of sensor 2 corrected in every member
    assert np.all(ens.samples["final_error"] < 0.01 * ens.results[0].initial_error)
    assert np.all(st["f"]["min"] <= st["f"]["median"]) and np.all(st["f"]["median"] <= st["f"]["max"])
    assert np.all(ens.relative_spread("f") > 0)                     # the members differ: a spread, not a copy
    # member 0 is the unperturbed start: the same as run_benchmark's single run
    single = thesis_run_3_2
    assert np.array_equal(ens.results[0].history, single["result"].history)
    # ... and its summary is run_benchmark's
    un = out["unperturbed"]
    assert un["result"] is ens.results[0] and un["iterations"] == single["iterations"]
    assert un["final_error"] == single["final_error"] and np.array_equal(un["model"].b, single["model"].b)
    assert out["noise_floor"] == 0.0
def test_run_benchmark():
    out = run_benchmark("table_3_1_uncorrupted", method="best")
    assert out["final_error"] < 1e-12 and np.isclose(out["model"].c[0, 0], 1.0)


def test_thesis_values_come_from_the_yaml_only():
    """Every number of thesis_benchmarks is the YAML's (one home for Tables 3.1/3.2)."""
    tb, t1, t2 = thesis_benchmarks(), thesis_values("table_3_1"), thesis_values("table_3_2")
    assert tb["table_3_1"]["exact"] == {"f": t1["exact"]["freq"], "zeta": t1["exact"]["damping"],
                                        "gain": t1["exact"]["gain"]}
    assert tb["table_3_1"]["final_corrupted"]["zeta"] == t1["corrupted"]["damping"]
    assert tb["table_3_2"]["final"]["b"][1] == [t2["final"]["actuator1"][1], t2["final"]["actuator2"][1]]
    assert tb["table_3_2"]["final"]["damping_printed"] == t2["final"]["damping_percent"]
    with pytest.raises(ValueError, match="unknown benchmark"):
        benchmark_problem("table_3_3")
