"""Tests of cfs_support.truth.calibration: declared targets, evaluation, fit (issue 14)."""
import copy
import functools
import re

import numpy as np
import pytest
import yaml

from cfs_support import truth
from cfs_support.truth import calibration as cal
from cfs_support.truth import str2


@pytest.fixture(scope="module")
def targets():
    return cal.load_targets()


@pytest.fixture(scope="module")
def params():
    return truth.load_parameters()


# --- no outcome is a target -----------------------------------------------------
#: Outcomes of 5.6 and 7.3 named in issue 14 (claim ids of the book): predictions.
OUTCOME_CLAIMS = [
    "sec_5_6.ordering.case1_worse_than_case2", "sec_5_6.ordering.improved_better_than_case2",
    "table_5_6.case2.mode_1_freq_err", "table_5_6.case1.mode_3_freq_err",
    "fig_7_11.docked.stable", "fig_7_11.docked.str2_mode_unstable", "fig_7_12.docked.stable",
    "sec_7_3_2.docking_sim.nominal_str2_grows", "fig_7_1.peak_reduction.mode_4", "fig_7_1.peak_reduction.min_first5",
    "fig_7_12.mu_peak", "sec_6_3_4.iter_1.mu_peak",
]


def test_no_outcome_is_a_target(targets):
    """5.6's Case ordering, Table 5.6, 7.3's docked stability, the 10:1 reductions and
    the mu levels are declared outcomes, and no target is scored by one or cites one."""
    assert {o.id for o in targets.outcomes} >= {"sec_5_6.case_ordering", "table_5_6.errors",
                                                "sec_7_3.docked_stability", "fig_7_1.reductions", "mu_levels"}
    for c in OUTCOME_CLAIMS:
        assert any(o.matches_claim(c) for o in targets.outcomes), f"claim {c} is not covered by an outcome"
    assert cal.outcome_conflicts(targets.targets, targets.outcomes) == []
    for t in targets.targets:
        for c in t.scored_by:
            assert not any(o.matches_claim(c) for o in targets.outcomes), (t.id, c)
        assert str(t.source.get("table")) != "5.6", t.id
        figs = t.source.get("figure", [])
        figs = figs if isinstance(figs, list) else [figs]
        assert not set(map(str, figs)) & {"7.10", "7.11", "7.12", "7.13", "5.10", "5.11", "5.14"}, t.id


def test_calibration_checks_name_the_claims_that_score_targets(targets):
    checks = cal.calibration_checks(targets)
    assert checks["table_3_3.identified.freq_1"] == "cfs.table_3_3.freq_1"
    assert checks["sec_5_6.experiment.str2_flexible_mode"] == "str2.bolted.flexible_mode"
    assert checks["table_5_5.lss.modified_1"] == "cfs.table_5_5.ratio_1"
    assert not any(o.matches_claim(c) for c in checks for o in targets.outcomes)


@functools.cache
def _declared_targets() -> dict:
    """The committed targets file as parsed YAML, read once (each test mutates its own deep copy)."""
    return yaml.safe_load(cal.TARGETS_FILE.read_text())


def _write_with(tmp_path, mutate):
    data = copy.deepcopy(_declared_targets())
    mutate(data)
    p = tmp_path / "targets.yaml"
    # libyaml's emitter where PyYAML has it (the same YAML as safe_dump's, in a third of the time)
    p.write_text(yaml.dump(data, Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper)))
    return p


@pytest.mark.parametrize("mutate,match", [
    (lambda d: d["targets"][0].update(scored_by=["fig_7_11.docked.stable"]), "outcomes may not be calibration targets"),
    (lambda d: d["targets"][0].update(source={"table": "5.6", "page": 101}), "cites Table 5.6"),
    (lambda d: d["targets"][0].update(source={"figure": "7.11"}), "cites Fig. 7.11"),
    (lambda d: d["targets"].append(dict(d["targets"][0])), "ids repeat"),
    (lambda d: d["targets"][0].update(tolerance={"rel": -1}), "tolerance must be"),
    (lambda d: d["targets"][0].update(evaluator={"name": "cfs.nonsense"}), "unknown evaluator"),
    (lambda d: d["targets"][0].pop("unit"), "lacks"),
    (lambda d: d["targets"][0].update(kind="vector"), "kind must be one of"),
])
def test_load_targets_refuses_bad_declarations(tmp_path, mutate, match):
    with pytest.raises(ValueError, match=match):
        cal.load_targets(_write_with(tmp_path, mutate))


def test_load_targets_missing_file(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        cal.load_targets(tmp_path / "none.yaml")


def test_every_declared_target_has_a_thesis_source(targets):
    for t in targets.targets:
        assert t.source.get("page") is not None, t.id
        assert {"section", "table", "figure"} & set(t.source), t.id
        assert t.kind in cal.KINDS and t.evaluator["name"] in cal.EVALUATORS


# --- evaluation reproduces the truth's own numbers -----------------------------------
def test_evaluation_reproduces_the_truth(targets, params):
    res = {r.target.id: r for r in cal.evaluate(targets)}
    assert len(res) == len(targets)
    mp = truth.modal_properties(params)
    for i in range(9):
        assert res[f"cfs.table_3_3.freq_{i + 1}"].truth == mp["omega"][i]
        assert res[f"cfs.table_3_3.zeta_{i + 1}"].truth == mp["zeta"][i]
        assert res[f"cfs.table_3_3.shape_{i + 1}"].truth == mp["shape"][i]
    for grav in (False, True):
        mm = truth.modal_properties(params, mass_at_bottom_centre=0.953, gravity_stiffening=grav)
        rg = {r.target.id: r for r in cal.evaluate(targets, gravity_stiffening=grav,
                                                   ids=[f"cfs.table_5_5.ratio_{i + 1}" for i in range(9)])}
        for i in range(9):
            assert rg[f"cfs.table_5_5.ratio_{i + 1}"].truth == pytest.approx(
                mm["undamped_omega"][i] / mp["undamped_omega"][i], rel=1e-14)
    assert res["cfs.total_mass"].truth == truth.mass_budget(params)["total"]
    assert res["str2.total_mass"].truth == str2.mass_budget()["total"]
    assert res["str2.bolted.flexible_mode"].truth == str2.bolted_flexible_mode()[0]
    # the plate geometry inverted from the truth's masses and inertias is the 3.4 geometry it was built from
    for i, v in ((1, 0.00953), (2, 0.0064), (3, 0.0064)):
        assert res[f"cfs.plate{i}_thickness"].truth == pytest.approx(v, rel=1e-12)
    assert res["cfs.plate2_cutout"].truth == pytest.approx(0.3556, rel=1e-12)
    # residuals are in tolerances and 'within' follows them
    for r in res.values():
        if r.target.kind in ("value", "ratio") and r.target.scale > 0:
            assert r.residual == pytest.approx((r.truth - r.target.target) / r.target.scale)
            assert r.within == (abs(r.residual) <= 1)
    # Table 5.5: a pure mass can raise no mode, so the pure-mass truth misses every rising mode
    rising = [i for i in range(9) if targets[f"cfs.table_5_5.ratio_{i + 1}"].target > 1]
    assert len(rising) == 6
    pure = {r.target.id: r for r in cal.evaluate(targets, gravity_stiffening=False,
                                                 ids=[f"cfs.table_5_5.ratio_{i + 1}" for i in rising])}
    assert all(pure[f"cfs.table_5_5.ratio_{i + 1}"].truth <= 1 + 1e-12 for i in rising)
    # the default evaluation is the hanging truss's (the weight in the tensions): the torsion modes rise
    assert all(res[f"cfs.table_5_5.ratio_{i}"].truth > 1 for i in (3, 6, 9))


def test_label_and_interval_targets(targets):
    t = targets["cfs.pm_pole_between_modes_8_9"]
    assert cal.target_residual(t, 31.0) == (0.0, True)
    r, ok = cal.target_residual(t, 40.0 + 0.1511)
    assert not ok and r == pytest.approx(0.1611 / (39.99 - 24.88))
    s = targets["cfs.table_3_3.shape_3"]
    assert cal.target_residual(s, "torsion") == (0.0, True)
    assert cal.target_residual(s, "bending")[1] is False


def test_report(targets):
    res = cal.evaluate(targets)
    rows = cal.report_table(res)
    assert [r["id"] for r in rows] == targets.ids
    md = cal.report_markdown(res)
    assert all(t in md for t in targets.ids)
    assert f"of {len(targets)} targets within tolerance" in md
    assert "Table 5.5" in rows[targets.ids.index("cfs.table_5_5.ratio_1")]["source"]


# --- the fit recovers known parameters -------------------------------------------
FIT_PARAMETERS = ["cfs:bays.1.k_u", "cfs:bays.2.k_theta", "cfs:components.cable_clamp_p3.mass"]


def test_fit_recovers_known_parameters(targets, params):
    """Targets made from a perturbed truth; the fit from the committed truth recovers
    the perturbation (Table 3.3 frequencies, Table 5.5 ratios, the total mass)."""
    truth_true = copy.deepcopy(params)
    factors = [1.05, 0.97, 1.2]
    for name, f in zip(FIT_PARAMETERS, factors):
        path = name.split(":", 1)[1]
        cal.set_parameter(truth_true, path, cal.get_parameter(truth_true, path) * f)
    ids = [i for i in targets.ids if i.startswith(("cfs.table_3_3.freq", "cfs.table_5_5"))] + ["cfs.total_mass"]
    synthetic = targets.with_values({r.target.id: r.truth for r in cal.evaluate(targets, truth_true, ids=ids)})
    start = cal.evaluate(synthetic, params, ids=ids)
    assert max(abs(r.residual) for r in start) > 1.0          # the start is visibly off
    f = cal.fit(FIT_PARAMETERS, synthetic, ids=ids, cfs_params=params)
    assert f.converged, f.message
    assert f.cost < 1e-16
    want = np.array([cal.get_parameter(truth_true, n.split(":", 1)[1]) for n in FIT_PARAMETERS])
    assert np.allclose(f.values, want, rtol=1e-6)
    assert np.allclose(f.initial / want, 1 / np.array(factors))
    # the input parameters are not modified; the fitted ones are returned
    assert cal.get_parameter(params, "bays.1.k_u") == f.initial[0]
    assert cal.get_parameter(f.cfs_params, "bays.1.k_u") == pytest.approx(want[0], rel=1e-6)


def test_fit_bad_inputs(targets, params):
    with pytest.raises(ValueError, match="'cfs:<path>' or 'str2:<path>'"):
        cal.fit(["bays.1.k_u"], targets, cfs_params=params)
    with pytest.raises(ValueError, match="no entry 'k_w'"):
        cal.fit(["cfs:bays.1.k_w"], targets, cfs_params=params)
    with pytest.raises(ValueError, match="no list entry named 'plate9'"):
        cal.fit(["cfs:components.plate9.mass"], targets, cfs_params=params)
    with pytest.raises(ValueError, match="finite positive number"):
        cal.fit(["cfs:bays.1.psi_deg"], targets, cfs_params={**params, "bays": [dict(b, psi_deg=0.0)
                                                                                  for b in params["bays"]]})
    with pytest.raises(ValueError, match="no numeric target"):
        cal.fit(["cfs:bays.1.k_u"], targets, ids=["cfs.n_bays"], cfs_params=params)
    with pytest.raises(KeyError, match="unknown calibration target"):
        cal.fit(["cfs:bays.1.k_u"], targets, ids=["cfs.nothing"], cfs_params=params)
    with pytest.raises(ValueError, match="at least one parameter"):
        cal.fit([], targets)


def test_fit_does_not_claim_convergence_it_did_not_reach(targets, params):
    f = cal.fit(FIT_PARAMETERS, targets, ids=[i for i in targets.ids if i.startswith("cfs.table_5_5")],
                cfs_params=params, max_nfev=2)
    assert not f.converged
    assert re.search("maximum number of function evaluations", f.message)


# --- the mass-modification sum rule (why Table 5.5 is not met) -------------------------
def test_trace_sum_rule_is_exact_for_a_pure_mass(params):
    """sum 1/omega'^2 - sum 1/omega^2 = m c^T K^-1 c for a point mass (no stiffness change),
    computed here from the static flexibility (a linear solve), not from eigenvalues.  Both
    sides are sums of 1/omega^2 ~ 0.03 s^2 from a pencil of condition ~ (40/5.5)^2, so they
    agree to ~1e-12 relative."""
    m = 0.953
    K = truth.cfs_truth_matrices(params)[2]
    c = truth.bottom_centre_map(params)
    flex = sum(float(c[i] @ np.linalg.solve(K, c[i])) for i in (0, 1))       # x and y of the point mass
    w0 = truth.modal_properties(params)["undamped_omega"]
    w1 = truth.modal_properties(params, mass_at_bottom_centre=m, inertia_at_bottom_centre=0.0,
                                gravity_stiffening=False)["undamped_omega"]
    assert np.sum(1 / w1 ** 2 - 1 / w0 ** 2) == pytest.approx(m * flex, rel=1e-10)


def test_mass_modification_bound(targets, params):
    """The pure-mass lower bound m S / M_moving holds for the truth (its bottom is its most
    flexible point), Table 5.5's change is below it (no pure mass can give Table 5.5), the
    gravity stiffening lowers the truth's change, and the first-pair ratio bound is consistent."""
    b = cal.mass_modification_bound(targets, params)
    w = np.array([targets[f"cfs.table_3_3.freq_{k}"].target for k in range(1, 10)])
    bend = [0, 1, 3, 4, 6, 7]
    assert b.pure_mass_lower_bound == pytest.approx(0.953 * np.sum(1 / w[bend] ** 2)
                                                    / truth.mass_budget(params)["moving"], rel=1e-12)
    assert b.truth_pure_mass >= b.pure_mass_lower_bound
    assert b.thesis < b.pure_mass_lower_bound
    assert b.stiffening_needed == pytest.approx(b.pure_mass_lower_bound - b.thesis, rel=1e-12)
    assert 0 < b.truth_gravity < b.truth_pure_mass
    assert b.gravity_stiffening_effect == pytest.approx(b.truth_pure_mass - b.truth_gravity, rel=1e-12)
    assert b.first_pair_ratio_bound < b.thesis_first_pair_ratio < 1
    # the ratio bound: modes 1-2 at that ratio and modes 3-9 at Table 5.5's take the bound exactly
    rat = np.array([targets[f"cfs.table_5_5.ratio_{k}"].target for k in range(1, 10)])
    rat[:2] = b.first_pair_ratio_bound
    assert np.sum(1 / (rat * w) ** 2 - 1 / w ** 2) == pytest.approx(b.pure_mass_lower_bound, rel=1e-9)
    with pytest.raises(ValueError, match="lacks a Table 3.3 / 5.5 target"):
        cal.mass_modification_bound(cal.TargetSet(targets=targets.targets[:5], outcomes=()), params)


def test_fit_with_retune_keeps_table_3_3(targets, params):
    """Fitting a mass with retune=True keeps Table 3.3's frequencies exactly (the nine bay
    stiffnesses are re-solved after every step) and lowers the Table 5.5 residual."""
    ids = [i for i in targets.ids if i.startswith(("cfs.table_3_3.freq", "cfs.table_5_5"))]
    f = cal.fit(["cfs:components.proof_mass_actuator1.mass"], targets, ids=ids, cfs_params=params,
                retune=True, max_factor=1.2, max_nfev=8)
    w = truth.modal_properties(f.cfs_params)["undamped_omega"]
    assert np.allclose(w, [targets[f"cfs.table_3_3.freq_{k}"].target for k in range(1, 10)], rtol=1e-9)
    assert 2 * f.cost <= np.sum(cal.residual_vector(f.before) ** 2)


# --- the modification mass's own inertia (issue 14) -----------------------------------------------
def test_added_mass_inertia_is_m_rg_squared_unless_given():
    p = truth.load_parameters()
    rg = p["added_mass"]["radius_of_gyration"]
    assert truth.added_mass_inertia(0.953, None, p) == pytest.approx(0.953 * rg ** 2, rel=1e-15)
    assert truth.added_mass_inertia(0.953, 0.0, p) == 0.0                    # explicit point mass
    q = copy.deepcopy(p)
    del q["added_mass"]
    assert truth.added_mass_inertia(0.953, None, q) == 0.0                   # no entry: a point mass
    q["added_mass"] = {"radius_of_gyration": -0.01}
    with pytest.raises(ValueError, match="radius_of_gyration"):
        truth.added_mass_inertia(0.953, None, q)
    # build_mdk's default uses it: same M as an explicit inertia
    a = truth.build_mdk(p, mass_at_bottom_centre=0.953)
    b = truth.build_mdk(p, mass_at_bottom_centre=0.953, inertia_at_bottom_centre=0.953 * rg ** 2)
    assert np.array_equal(a["M"], b["M"])


def test_added_mass_inertia_lowers_torsion_only():
    """Inertia at the bottom centre lowers the torsion modes and leaves bending (nearly) alone: the
    bending modes twist only through the small psi / cable-clamp couplings (torsion fraction < 1 %)."""
    p = truth.load_parameters()
    w_point = truth.modal_properties(p, 0.953, inertia_at_bottom_centre=0.0)["undamped_omega"]
    w_body = truth.modal_properties(p, 0.953)["undamped_omega"]
    shapes = truth.modal_properties(p)["shape"]
    for k, s in enumerate(shapes):
        if s == "torsion":
            assert w_body[k] < w_point[k] * (1 - 1e-4)
        else:
            assert abs(w_body[k] / w_point[k] - 1) < 1e-3


def test_committed_radius_of_gyration_is_the_calibrated_one():
    """calibrate_added_mass from another start returns the committed r_g exactly (a least-squares
    fit in the targets' tolerances, ~1e-6 relative spread with the start, rounded to 0.1 mm)."""
    p = truth.load_parameters()
    f = cal.calibrate_added_mass(p, start=0.02)
    assert f.converged
    assert f.cfs_params["added_mass"]["radius_of_gyration"] == p["added_mass"]["radius_of_gyration"]
    with pytest.raises(ValueError, match="start"):
        cal.calibrate_added_mass(p, start=-1.0)
