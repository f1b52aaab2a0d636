"""Benchmark: D-K iteration, cfs_support.dk vs dkpy 0.1.9 (thesis 6.3.4).

Two problems, both built here from a modal model (no truth simulator):

* ``small``: 3-mass chain (3 modes), force inputs, displacement outputs,
  synthesis setup of Fig. 6.10 (18 states, M is 12 x 12, blocks 3x3, 3x3, 6x6).
  Both implementations run 3 K-steps with order-1 D fits on 40 frequencies.
* ``cfs``: CFS-sized voice-coil problem -- the 9 modes of Table 3.3
  (frequencies and dampings of the "Experimental" column), 3 voice-coil
  inputs, 3 bottom-bay accelerometers, disturbance at proof mass 1 (with the
  two-zero roll-up of the proof-mass dynamics and the double-integration
  disturbance weight of Fig. 6.4).  Mode shapes are seeded random (the real
  ones come from identification, Chapter 3).  Only ours runs: 4 K-steps,
  order-1 fits, 150 frequencies (target: under 60 s).

dkpy is run as shipped (HinfSynSlicot = control.hinfsyn, SsvLmiBisection
through cvxpy with n_jobs=1 for a fair single-process comparison,
DScaleFitSlicot = SLICOT SB10YD).  Results -> benchmarks/results_dk.json.

Third part (``dkpy_examples``): dkpy's shipped Mackenroth (2004) airframe
examples (``examples/6_dk_iteration_airframe.py``, fit orders [4, 4], and
``examples/6_dk_iteration_non_square_perturbation.py``, fit orders [4, 4, 4]):
the same generalized plant (``dkpy.utilities.example_mackenroth2004_p430``),
grid (100 frequencies, 0.01-100 Hz) and fit order, run one after the other in
one process.  dkpy's examples use its LMI K-step with MOSEK (not installed):
both sides use SB10AD-based H-infinity synthesis here.

Usage: ``python benchmarks/bench_dk.py [--skip-dkpy] [--only=dkpy_examples|small|cfs]``
(``--only`` updates those entries of an existing results file).
"""
from __future__ import annotations

import json
import pathlib
import sys
import time
import warnings

import numpy as np
import control

from cfs_support.assembly import chain_mdk, mdk_statespace

from cfs_support.dk import closed_loop_frd, dk_iteration, to_mu_structure
from cfs_support.mu import mu_bounds
from cfs_support.synthesis import synthesis_setup

HERE = pathlib.Path(__file__).resolve().parent

# Table 3.3, "Experimental" column
CFS_FREQ = np.array([5.557, 5.602, 10.2577, 14.04, 14.50, 22.81, 24.75, 24.88, 39.99])
CFS_ZETA = np.array([1.18, 1.07, 1.11, 1.90, 1.90, 1.86, 1.32, 1.35, 1.51]) / 100


def chain_plant():
    """Three-mass chain (the tests' plant), displacement outputs, built from M, D, K."""
    M, _, K = chain_mdk([1.0, 1.2, 0.8], [0.0] * 3, [40.0, 30.0, 20.0])
    return mdk_statespace(M, 0.002 * K + 0.01 * M, K, outputs=("displacement",))


def cfs_like_plant(seed=1):
    """Modal model: inputs [voice coils 1-3, proof mass 1], outputs accelerometers 4-6."""
    rng = np.random.default_rng(seed)
    nm = CFS_FREQ.size
    Phi_in = rng.normal(0, 1, (nm, 4)) * 0.3
    Phi_out = rng.normal(0, 1, (3, nm)) * 0.3
    w, z = CFS_FREQ, CFS_ZETA
    A = np.zeros((2 * nm, 2 * nm))
    A[:nm, nm:] = np.eye(nm)
    A[nm:, :nm] = -np.diag(w ** 2)
    A[nm:, nm:] = -np.diag(2 * z * w)
    B = np.vstack([np.zeros((nm, 4)), Phi_in])
    # accelerations: y = Phi_out qdd = Phi_out (A_lower x + Phi_in f)
    C = Phi_out @ A[nm:, :]
    D = Phi_out @ Phi_in
    G = control.StateSpace(A, B, C, D)
    # proof-mass actuator dynamics on input 3: s^2/(s^2 + 2*0.7*3 s + 9)
    pm = control.ss(control.tf([1, 0, 0], [1, 2 * 0.7 * 3.0, 9.0]))
    act = control.append(*([control.ss([], [], [], [[1.0]])] * 3), pm)
    S = G * act
    return control.StateSpace(S.A, S.B, S.C, S.D)


def run_ours(setup, omega, n_iter, order):
    t = time.perf_counter()
    r = dk_iteration(setup, omega, n_iter=n_iter, order=order, progress=False)
    return time.perf_counter() - t, r


def run_dkpy(setup, omega, n_iter, order):
    import dkpy

    blk = [b.mussv for b in setup.blocks]
    it = dkpy.DkIterFixedOrder(
        controller_synthesis=dkpy.HinfSynSlicot(),
        structured_singular_value=dkpy.SsvLmiBisection(n_jobs=1),
        d_scale_fit=dkpy.DScaleFitSlicot(),
        n_iterations=n_iter - 1,   # dkpy counts D-steps: n_iter-1 D-steps = n_iter K-steps
        fit_order=order,
    )
    t = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        K, N, mu, info, _ = it.synthesize(setup.P, setup.nmeas, setup.ncon, omega, blk)
    return time.perf_counter() - t, K, mu


def airframe_example():
    """dkpy's Mackenroth (2004, p. 430) lateral airframe generalized plant, as dkpy ships it."""
    import dkpy

    eg = dkpy.utilities.example_mackenroth2004_p430()
    P = eg["P"]
    return control.StateSpace(P.A, P.B, P.C, P.D), eg


def run_dkpy_list_order(P, nmeas, ncon, omega, blocks, fit_orders):
    """dkpy DkIterListOrder with SB10AD K-steps, LMI-bisection mu (Clarabel), SB10YD D-fits."""
    import dkpy

    it = dkpy.DkIterListOrder(
        controller_synthesis=dkpy.HinfSynSlicot(),
        structured_singular_value=dkpy.SsvLmiBisection(n_jobs=1),
        d_scale_fit=dkpy.DScaleFitSlicot(),
        fit_orders=list(fit_orders),
    )
    t = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        K, N, mu, info, _ = it.synthesize(P, nmeas, ncon, omega, blocks)
    return time.perf_counter() - t, K, mu


def mu_peak_plant(P, nmeas, ncon, K, omega, structure):
    """mu upper-bound peak of F_l(P, K) with cfs_support.mu on ``omega``."""
    M = P.lft(K, ny=nmeas, nu=ncon)
    return float(mu_bounds(closed_loop_frd(M, omega), to_mu_structure(structure), progress=False).upper.max())


def dkpy_examples(skip_dkpy):
    """dkpy's shipped airframe examples (examples/6_dk_iteration_airframe.py and
    6_dk_iteration_non_square_perturbation.py): same plant, grid (100 frequencies,
    0.01-100 Hz) and fit orders.  dkpy's examples use HinfSynLmi/MOSEK, which is not
    installed; both sides here use SB10AD-based K-steps (ours: hinfsyn_checked)."""
    import dkpy

    P, eg = airframe_example()
    nmeas, ncon = eg["n_y"], eg["n_u"]
    omega = 2 * np.pi * np.logspace(-2, 2, 100)
    out = {}
    cases = {
        # examples/6_dk_iteration_airframe.py: fit_orders [4, 4] (3 K-steps).  As shipped
        # its performance block is ComplexFullBlock(n_z, n_w), which dkpy 0.1.9 rejects
        # ("Incompatible dimensions (9, 10) (9, 9)": the plant has 7 w and 8 z); run with
        # the orientation of the non-square example, ComplexFullBlock(n_w, n_z)
        "airframe": ([(eg["n_u_delta"], eg["n_y_delta"]), (eg["n_w"], eg["n_z"])],
                     [dkpy.ComplexFullBlock(eg["n_y_delta"], eg["n_u_delta"]),
                      dkpy.ComplexFullBlock(eg["n_w"], eg["n_z"])], [4, 4]),
        # examples/6_dk_iteration_non_square_perturbation.py: ComplexFullBlock(n_w, n_z)
        # (7 w x 8 z), fit_orders [4, 4, 4] (4 K-steps)
        "non_square_perturbation": ([(eg["n_u_delta"], eg["n_y_delta"]), (eg["n_w"], eg["n_z"])],
                                    [dkpy.ComplexFullBlock(eg["n_y_delta"], eg["n_u_delta"]),
                                     dkpy.ComplexFullBlock(eg["n_w"], eg["n_z"])], [4, 4, 4]),
    }
    for name, (ours_blocks, dk_blocks, orders) in cases.items():
        n_k = len(orders) + 1
        t = time.perf_counter()
        r = dk_iteration(P, omega, n_iter=n_k, order=orders[0], nmeas=nmeas, ncon=ncon,
                         blocks=ours_blocks, progress=False)
        t = time.perf_counter() - t
        entry = {
            "problem": f"dkpy example_mackenroth2004_p430 airframe: {P.nstates} states, M "
                       f"{sum(b[1] for b in ours_blocks)}x{sum(b[0] for b in ours_blocks)}, "
                       f"{omega.size} frequencies, {n_k} K-steps, order-{orders[0]} fits",
            "ours": {"seconds": t, "mu_peak_best": r.mu_peak, "best_iteration": r.best,
                     "stopped_reason": r.stopped_reason,
                     "recoveries": [it.recovery for it in r.iterations],
                     "per_iteration": [{k: v for k, v in row.items() if k != "d_avg"} for row in r.table()]},
        }
        print(f"[{name}] ours: {t:.2f} s, best mu peak {r.mu_peak:.4f} (iteration {r.best})")
        if not skip_dkpy:
            try:
                td, Kd, mud = run_dkpy_list_order(P, nmeas, ncon, omega, dk_blocks, orders)
                ref = mu_peak_plant(P, nmeas, ncon, Kd, omega, ours_blocks) if Kd is not None else None
                entry["dkpy"] = {"seconds": td, "mu_peak_reported": mud, "mu_peak_cfs_support_mu": ref}
                print(f"[{name}] dkpy: {td:.2f} s, mu peak reported {mud}, recomputed {ref}")
            except Exception as exc:  # pragma: no cover - report, do not hide
                entry["dkpy"] = {"error": repr(exc)}
                print(f"[{name}] dkpy failed: {exc!r}")
        out[name] = entry
    return out


def mu_peak_of(setup, K, omega):
    """Reference mu peak of F_l(P, K) with cfs_support.mu (same grid)."""
    M = setup.P.lft(K, ny=setup.nmeas, nu=setup.ncon)
    res = mu_bounds(closed_loop_frd(M, omega), to_mu_structure(setup.blocks), progress=False)
    return float(res.upper.max())


def main(argv):
    skip_dkpy = "--skip-dkpy" in argv
    only = [a.split("=", 1)[1] for a in argv if a.startswith("--only=")]
    path = HERE / "results_dk.json"
    out = json.loads(path.read_text()) if (only and path.exists()) else {}
    if not only or "dkpy_examples" in only:
        out["dkpy_examples"] = dkpy_examples(skip_dkpy)
        path.write_text(json.dumps(out, indent=2, default=float))
    if only and "small" not in only and "cfs" not in only:
        print(f"wrote {path}")
        return

    # ---- small problem: ours vs dkpy
    S = synthesis_setup(chain_plant(), disturbance_gain=10.0, delay=1.5 / 200)
    w = np.logspace(-1, 3, 40)
    t, r = run_ours(S, w, 3, 1)
    out["small"] = {
        "problem": f"3-mode chain, {S.P.nstates} states, M {S.n_z}x{S.n_w}, {w.size} frequencies, "
                   "3 K-steps, order-1 fits",
        "ours": {"seconds": t, "mu_peak_best": r.mu_peak, "best_iteration": r.best,
                 "per_iteration": [{k: v for k, v in row.items() if k != "d_avg"} for row in r.table()]},
    }
    print(f"[small] ours: {t:.2f} s, best mu peak {r.mu_peak:.4f} (iteration {r.best})")
    if not skip_dkpy:
        try:
            td, Kd, mud = run_dkpy(S, w, 3, 1)
            ref = mu_peak_of(S, Kd, w) if Kd is not None else None
            out["small"]["dkpy"] = {"seconds": td, "mu_peak_reported": mud,
                                    "mu_peak_cfs_support_mu": ref}
            print(f"[small] dkpy: {td:.2f} s, mu peak reported {mud:.4f}, "
                  f"recomputed with cfs_support.mu {ref:.4f}")
        except Exception as exc:  # pragma: no cover - report, do not hide
            out["small"]["dkpy"] = {"error": repr(exc)}
            print(f"[small] dkpy failed: {exc!r}")

    # ---- CFS-sized voice-coil problem: ours only
    G = cfs_like_plant()
    S = synthesis_setup(G, control_inputs=[0, 1, 2], disturbance_inputs=[3],
                        disturbance_integrators=2, disturbance_gain=150.0, disturbance_corner=1.0,
                        delay=1.5 / 200)
    w = np.logspace(0, 2.7, 150)
    t, r = run_ours(S, w, 4, 1)
    out["cfs_voice_coil"] = {
        "problem": "9 modes (Table 3.3), 3 voice coils -> accelerometers 4-6, proof-mass-1 "
                   f"disturbance with double integration; {S.P.nstates} states, M {S.n_z}x{S.n_w}, "
                   f"{w.size} frequencies, 4 K-steps, order-1 fits",
        "ours": {"seconds": t, "mu_peak_best": r.mu_peak, "best_iteration": r.best,
                 "per_iteration": [{k: v for k, v in row.items() if k != "d_avg"} for row in r.table()]},
        "target_seconds": 60.0,
    }
    print(f"[cfs] ours: {t:.2f} s (target < 60 s), best mu peak {r.mu_peak:.4f} "
          f"(iteration {r.best}); per iteration:")
    for row in r.table():
        print(f"   it {row['iteration']}  gamma {row['gamma']:.4f}  mu {row['mu_peak']:.4f}  "
              f"rho {row['rho']:.3f}  states P {row['n_states_plant']}  K {row['n_states_K']}  "
              f"{row['seconds']:.2f} s")
    (HERE / "results_dk.json").write_text(json.dumps(out, indent=2, default=float))
    print(f"wrote {HERE / 'results_dk.json'}")


if __name__ == "__main__":
    main(sys.argv[1:])
