"""Why the CFS modal-weight fit of notebook 05b does not converge (5.3.3, Fig. 5.1, Table 5.5).

Command (from the repository root)::

    .venv/bin/python tools/alpha_fit_diagnosis.py

A diagnostic, not part of the book: it combines the truth (labelled
references) with the estimation code, as the notebooks do.  The CFS base
model is identified as in 05b's quick profile (nine modes, hold model, 60
evaluations); then :func:`cfs_support.modal_weights.identify_modal_weights`
fits the weights to the truth's FRF with 0.953 kg at the bottom-plate centre,
noise-free and continuous-time (no hold, no noise, no estimation of the
start: the start is the truth's modified frequencies), once with the mass's
weight in the bay tensions (``gravity_stiffening=True``, as the data files)
and once as a pure mass.  Printed per case: convergence, the error relative
to the unmodified base model's, the weights, the modified frequencies of the
LFT, the error per modal band, a multi-start over random weights
(``alpha > 0``), the conditioning of the column-scaled Jacobian; and the
same for Case 3's mass + inertia test (port x, y, theta).  CPU ~10 s.
"""
from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from cfs_support import connection as cn                       # noqa: E402
from cfs_support import identification as idf                  # noqa: E402
from cfs_support import modal_weights as mw                    # noqa: E402
from cfs_support import truth                                  # noqa: E402
from cfs_support.experiment import band_select, exact_frf      # noqa: E402
from cfs_support.initial_estimation import initial_estimates   # noqa: E402
from cfs_support.uff import read_frf_uff                       # noqa: E402

MASS, INERTIA, FS = 0.953, 0.0048, 200.0


def _base_model():
    sensors = json.loads((ROOT / "data" / "cfs_truth.json").read_text())["sensors"]
    w, H = band_select(*read_frf_uff(ROOT / "data" / "cfs_frf_full.uff")[:2], (3.0, 45.0), stride=2)
    est = initial_estimates(w, H, 9, actuator_inputs=(3, 4, 5), hold_fs=FS, allow_unstable=True)
    base = idf.fit_modal(w, H, initial=est, fit_actuator_poles=True, hold_fs=FS, max_nfev=60, progress=False).model
    return base, w, sensors


def _lft_frequencies(base, alpha, S):
    wt = mw.AttachmentWeights(alpha=alpha, alpha_res=0.0, converged=True, message="", location="port", mass=1.0,
                              mass_unit=MASS)
    return cn.frequencies_in_band(cn.modified_frequencies(base, wt, S))


def _diagnose(base, w, S, m_hat, Hm, f_true, alpha_ref=None, n_starts=10):
    cx = S @ base.c
    T0 = base.frd(w)
    E0 = T0 - Hm
    e0 = float(np.sum(np.abs(E0) ** 2))
    fs_ = np.sort(base.f)
    edges = np.concatenate([[0.0], np.sqrt(fs_[:-1] * fs_[1:]), [np.inf]])

    def show(label, a):
        E = mw.attach_mass_frd(base, w, cx, a, m_hat) - Hm
        e = float(np.sum(np.abs(E) ** 2))
        inb = [(w >= lo) & (w < hi) for lo, hi in zip(edges[:-1], edges[1:])]
        print(f"  {label}: error / unmodified error {e / e0:.4f}")
        print(f"    alpha {np.array2string(a, precision=5)}")
        print(f"    LFT modified frequencies {np.round(_lft_frequencies(base, a, S), 3)}")
        print("    per modal band, error / unmodified error:",
              " ".join(f"{np.sum(np.abs(E[b]) ** 2) / np.sum(np.abs(E0[b]) ** 2):.3f}" for b in inb))
        print("    per modal band, share of the error      :",
              " ".join(f"{np.sum(np.abs(E[b]) ** 2) / e:.3f}" for b in inb))

    print(f"  truth modified frequencies {np.round(f_true, 3)}")
    bands = [(w >= lo) & (w < hi) for lo, hi in zip(edges[:-1], edges[1:])]
    print("  share of the unmodified error per modal band:",
          " ".join(f"{np.sum(np.abs(E0[b]) ** 2) / e0:.3f}" for b in bands))
    r = mw.identify_modal_weights(base, w, Hm, cx, m_hat, f_modified=f_true, progress=False)
    show(f"fit from the truth's modified frequencies (converged={r.converged})", r.alpha)
    if alpha_ref is not None:
        show("the pure-mass weights (weights of the fit without gravity)", alpha_ref)
        r2 = mw.identify_modal_weights(base, w, Hm, cx, m_hat, alpha0=alpha_ref, progress=False)
        show(f"fit started at the pure-mass weights (converged={r2.converged})", r2.alpha)

    def resid(la):
        try:
            E = mw.attach_mass_frd(base, w, cx, np.exp(la), m_hat) - Hm
        except ValueError:                                  # a singular LFT on the way
            return np.full(2 * Hm.size, 1e6)
        return np.concatenate([E.real.ravel(), E.imag.ravel()])

    rng = np.random.default_rng(0)
    a_ref = np.abs(r.alpha) + 1e-4
    errs = sorted(2 * least_squares(resid, np.log(a_ref) + rng.normal(0, 1.0, a_ref.size), max_nfev=200).cost / e0
                  for _ in range(n_starts))
    print(f"  {n_starts} random starts (log alpha, sd 1, alpha > 0): errors {np.round(errs, 4)}")
    idx = np.flatnonzero(r.identifiable)

    def r_free(x):
        a = r.alpha.copy()
        a[idx] = x
        E = mw.attach_mass_frd(base, w, cx, a, m_hat) - Hm
        return np.concatenate([E.real.ravel(), E.imag.ravel()])
    h = 1e-6 * np.maximum(np.abs(r.alpha[idx]), 1e-4)
    J = np.column_stack([(r_free(r.alpha[idx] + hk * e) - r_free(r.alpha[idx] - hk * e)) / (2 * hk)
                         for hk, e in zip(h, np.eye(idx.size))])
    sv = np.linalg.svd(J / np.linalg.norm(J, axis=0), compute_uv=False)
    print(f"  column-scaled Jacobian at the fit: cond {sv[0] / sv[-1]:.3g}")
    return r.alpha


def main() -> None:
    warnings.simplefilter("ignore", RuntimeWarning)
    base, w, sensors = _base_model()
    print("identified base CFS frequencies", np.round(base.f, 3))
    H0 = exact_frf(truth.cfs_truth(), w)
    e_base = np.sum(np.abs(base.frd(w) - H0) ** 2) / np.sum(np.abs(H0) ** 2)
    print(f"base model vs nominal truth (continuous): {e_base:.3g}")
    S_bc = mw.sensor_map_at_point(sensors, platform=3, point=(0.0, 0.0), directions=("x", "y"))
    S_xyt = mw.sensor_map_at_point(sensors, platform=3, point=(0.0, 0.0), directions=("x", "y", "theta"))
    print("\n== the notebook's path: sampled data, hold model, start from the estimates of the modified data")
    sets = {"UFF file (noise, gravity)": band_select(*read_frf_uff(ROOT / "data" / "cfs_frf_massmod_0953.uff")[:2],
                                                     (3.0, 45.0), stride=2)[1]}
    for grav in (True, False):
        sys_ = truth.cfs_truth(mass_at_bottom_centre=MASS, gravity_stiffening=grav)
        sets[f"exact sampled truth, gravity_stiffening={grav}"] = exact_frf(sys_, w, fs=FS)
    for label, Hm in sets.items():
        est = initial_estimates(w, Hm, 9, actuator_inputs=(3, 4, 5), hold_fs=FS, allow_unstable=True)
        r = mw.identify_attachment_weights(base, w, Hm, {"bc": S_bc}, "bc", 1.0, mass_unit=MASS, hold_fs=FS,
                                           hold_iterations=3, f_modified=mw.modified_frequency_start(base.f, est.f))
        print(f"  {label}: converged={r.converged}, error / unmodified error {r.relative_error:.4f}, "
              f"LFT frequencies {np.round(_lft_frequencies(base, r.alpha, S_bc), 3)}")
    alpha_pure = None
    for grav in (False, True):
        print(f"\n== 0.953 kg point mass at the bottom centre, port (x, y), gravity_stiffening={grav}")
        Hm = exact_frf(truth.cfs_truth(mass_at_bottom_centre=MASS, gravity_stiffening=grav), w)
        f_true = truth.modal_properties(mass_at_bottom_centre=MASS, gravity_stiffening=grav)["omega"]
        a = _diagnose(base, w, S_bc, np.eye(2), Hm, np.asarray(f_true), alpha_ref=alpha_pure)
        alpha_pure = a if not grav else alpha_pure
    for grav in (False, True):
        print(f"\n== Case 3: 0.953 kg disc (J = {INERTIA} kg m^2), port (x, y, theta), gravity_stiffening={grav}")
        kw = dict(mass_at_bottom_centre=MASS, inertia_at_bottom_centre=INERTIA, gravity_stiffening=grav)
        Hm = exact_frf(truth.cfs_truth(**kw), w)
        m_hat = np.diag([1.0, 1.0, INERTIA / MASS])
        r = mw.identify_modal_weights(base, w, Hm, S_xyt @ base.c, m_hat,
                                      f_modified=np.asarray(truth.modal_properties(**kw)["omega"]), progress=False)
        print(f"  converged={r.converged}, error / unmodified error {r.relative_error:.3g}, "
              f"alpha {np.array2string(r.alpha, precision=5)}")


if __name__ == "__main__":
    main()
