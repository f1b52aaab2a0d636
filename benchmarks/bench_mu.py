"""Benchmark of the mu upper bound (eq. 6.5): cfs_support.mu vs SLICOT AB13MD vs dkpy.

Run with ``.venv/bin/python benchmarks/bench_mu.py`` (add ``--quick`` for a
200-frequency smoke run).  Writes ``benchmarks/results_mu.json``.

Problem: frequency response on 1000 log-spaced frequencies (0.1-1000 rad/s) of
a random lightly damped modal system (15 modes, damping 1-10 %, plus a direct
term) with 24 inputs/outputs and random diagonal input/output scalings, so
that the D-scales matter -- a stand-in for the closed-loop CFS synthesis setup
of Figure 6.10 (two 6x6 full uncertainty blocks, a 3x3 block and a 9x9
performance block).  A second structure with five blocks (28 x 28) and a
mixed structure (a real 1x1 parameter, D-G bound) are also timed.

Compared:

* ``cfs_support.mu.mu_upper_bound`` (batched over all frequencies), and
  ``mu_bounds`` (upper + lower bound);
* a per-frequency loop over ``slycot.ab13md`` (the Fan-Tits-Doyle upper
  bound), cold start, and warm-started with the previous frequency's ``x``;
* ``dkpy.SsvLmiBisection`` (cvxpy/Clarabel LMI + bisection, single process)
  on an evenly spaced subset of frequencies, its time extrapolated to the
  full grid (it is far too slow to run on all of them).

"Disagreement" is ``(ours - other) / other`` in the upper bound; negative
means our bound is tighter (both are valid upper bounds).
"""
from __future__ import annotations

import os

# Batched small-matrix LAPACK gains nothing from BLAS threads, and on a busy
# 2-core machine OpenBLAS threading can slow calls down by 10-50x; all methods
# (ours, AB13MD, dkpy) run single-threaded for a fair comparison.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import json
import time
import warnings
from pathlib import Path

import numpy as np
import slycot

from cfs_support.mu import BlockStructure, mu_bounds, mu_upper_bound


def cfs_like_frd(nf=1000, n=24, n_modes=15, seed=0):
    """FRD (nf, n, n) of a random lightly damped modal system and its grid."""
    rng = np.random.default_rng(seed)
    wn = np.sort(rng.uniform(1.0, 100.0, n_modes))
    zeta = rng.uniform(0.01, 0.1, n_modes)
    B = rng.standard_normal((n_modes, n))
    C = rng.standard_normal((n, n_modes))
    D = 0.3 * rng.standard_normal((n, n))
    omega = np.logspace(-1, 3, nf)
    s = 1j * omega[:, None]
    modal = 1.0 / (s ** 2 + 2 * zeta * wn * s + wn ** 2)
    H = np.einsum("im,fm,mj->fij", C, modal, B) + D
    sc = np.exp(rng.standard_normal(n))
    return omega, H * sc[None, :, None] / sc[None, None, :]


def time_ab13md(M, structure, warm):
    nblock, itype = structure.to_ab13md()
    out = np.empty(M.shape[0])
    x = None
    t0 = time.perf_counter()
    for i, Mi in enumerate(M):
        if warm and x is not None:
            out[i], _, _, x = slycot.ab13md(Mi, nblock, itype, x)
        else:
            out[i], _, _, x = slycot.ab13md(Mi, nblock, itype)
    return out, time.perf_counter() - t0


def time_dkpy(M, structure, n_sub):
    import dkpy

    blocks = [dkpy.ComplexFullBlock(p, q) for p, q, _ in structure.blocks]
    idx = np.unique(np.linspace(0, M.shape[0] - 1, n_sub).round().astype(int))
    N = np.ascontiguousarray(np.moveaxis(M[idx], 0, -1))      # dkpy wants (n, n, nf)
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mu, _, _, info = dkpy.SsvLmiBisection(n_jobs=None, initial_guess=100.0).compute_ssv(N, blocks)
    dt = time.perf_counter() - t0
    return idx, np.asarray(mu, float), dt


def rel(a, b):
    return (a - b) / b


def run_case(name, structure, nf, n_dkpy, seed, reps=3):
    s = BlockStructure(structure)
    omega, M = cfs_like_frd(nf=nf, n=s.n_rows, seed=seed)
    row = {"case": name, "structure": [list(b) for b in s.blocks], "n": s.n_rows, "nf": nf}

    # ours: median of `reps` runs (the machine is shared; AB13MD's long loop averages itself)
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        ours = mu_upper_bound(M, s, progress=False)
        times.append(time.perf_counter() - t0)
    row["ours_upper_s"] = float(np.median(times))
    row["ours_upper_s_runs"] = times
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        both = mu_bounds(M, s, progress=False)
        times.append(time.perf_counter() - t0)
    row["ours_bounds_s"] = float(np.median(times))
    if not s.has_real:
        # D-scales really achieve the reported bound
        A = both.D_left @ M @ np.linalg.inv(both.D_right)
        row["dscale_check_max_rel"] = float(np.max(np.abs(
            np.linalg.svd(A, compute_uv=False)[:, 0] / both.upper - 1)))
    else:
        # D-G certificate: M^* X_L M + j(G M - M^* G) - upper^2 X_R <= 0
        XL = np.conj(np.swapaxes(both.D_left, 1, 2)) @ both.D_left
        XR = np.conj(np.swapaxes(both.D_right, 1, 2)) @ both.D_right
        MH = np.conj(np.swapaxes(M, 1, 2))
        G = both.G
        L = MH @ XL @ M + 1j * (G @ M - MH @ np.conj(np.swapaxes(G, 1, 2))) \
            - both.upper[:, None, None] ** 2 * XR
        row["dscale_check_max_rel"] = float(np.max(
            np.linalg.eigvalsh(L)[:, -1] / (both.upper ** 2 * np.linalg.eigvalsh(XR)[:, -1])))
        cplx = mu_upper_bound(M, s, progress=False, mixed=False)
        row["mixed_over_complex_median"] = float(np.median(ours.upper / cplx.upper))
        row["mixed_over_complex_min"] = float(np.min(ours.upper / cplx.upper))
    row["lower_over_upper_min"] = float(np.min(both.lower / both.upper))
    row["lower_over_upper_median"] = float(np.median(both.lower / both.upper))

    ab, row["ab13md_cold_s"] = time_ab13md(M, s, warm=False)
    ab_w, row["ab13md_warm_s"] = time_ab13md(M, s, warm=True)
    r = rel(ours.upper, ab)
    row["vs_ab13md_max_abs_rel"] = float(np.max(np.abs(r)))
    row["vs_ab13md_max_rel"] = float(np.max(r))        # > 0: ours above AB13MD
    row["vs_ab13md_min_rel"] = float(np.min(r))
    row["vs_ab13md_warm_max_abs_rel"] = float(np.max(np.abs(rel(ours.upper, ab_w))))
    row["speedup_vs_ab13md_cold"] = row["ab13md_cold_s"] / row["ours_upper_s"]
    row["speedup_vs_ab13md_warm"] = row["ab13md_warm_s"] / row["ours_upper_s"]
    row["peak_mu_upper"] = float(ours.upper.max())
    row["peak_omega"] = float(omega[np.argmax(ours.upper)])

    if n_dkpy:
        idx, mu_dk, dt = time_dkpy(M, s, n_dkpy)
        row["dkpy_n_freq"] = int(idx.size)
        row["dkpy_s_measured"] = dt
        row["dkpy_s_extrapolated"] = dt * nf / idx.size
        r = rel(ours.upper[idx], mu_dk)
        row["vs_dkpy_max_abs_rel"] = float(np.max(np.abs(r)))
        row["vs_dkpy_min_rel"] = float(np.min(r))
        row["speedup_vs_dkpy"] = row["dkpy_s_extrapolated"] / row["ours_upper_s"]
    return row


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="200 frequencies, fewer dkpy points")
    ap.add_argument("--out", default=str(Path(__file__).with_name("results_mu.json")))
    args = ap.parse_args(argv)
    nf = 200 if args.quick else 1000
    # dkpy needs ~40-80 s per frequency on this machine: a few frequencies only
    cases = [
        ("CFS-like 24x24: 6,6,3 + 9 perf", [6, 6, 3, 9], 2 if args.quick else 3, 3),
        ("28x28: 6,6,3,3 + 10 perf", [6, 6, 3, 3, 10], 0 if args.quick else 1, 3),
        # mixed mu: a real 1x1 parameter (AB13MD handles real blocks of size 1
        # only; dkpy none), D-G bound
        ("mixed 24x24: real 1 + 6,6,3 + 8 perf", [(1, 1, "real"), 6, 6, 3, 8], 0, 1),
    ]
    rows = [run_case(name, st, nf, n_dkpy, seed=i, reps=reps)
            for i, (name, st, n_dkpy, reps) in enumerate(cases)]

    hdr = f"{'method':34s} {'time [s]':>10s} {'x ours':>8s} {'max |rel| vs ours':>18s}"
    for row in rows:
        print(f"\n{row['case']}  ({row['nf']} frequencies)")
        print(hdr)
        print("-" * len(hdr))
        print(f"{'ours: mu_upper_bound':34s} {row['ours_upper_s']:10.2f} {1.0:8.1f} {'-':>18s}")
        print(f"{'ours: mu_bounds (upper+lower)':34s} {row['ours_bounds_s']:10.2f} "
              f"{row['ours_bounds_s'] / row['ours_upper_s']:8.1f} {'-':>18s}")
        print(f"{'slycot.ab13md loop (cold)':34s} {row['ab13md_cold_s']:10.2f} "
              f"{row['speedup_vs_ab13md_cold']:8.1f} {row['vs_ab13md_max_abs_rel']:18.2e}")
        print(f"{'slycot.ab13md loop (warm x)':34s} {row['ab13md_warm_s']:10.2f} "
              f"{row['speedup_vs_ab13md_warm']:8.1f} {row['vs_ab13md_warm_max_abs_rel']:18.2e}")
        if "dkpy_s_extrapolated" in row:
            print(f"{'dkpy SsvLmiBisection (extrap.)':34s} {row['dkpy_s_extrapolated']:10.2f} "
                  f"{row['speedup_vs_dkpy']:8.1f} {row['vs_dkpy_max_abs_rel']:18.2e}"
                  f"   ({row['dkpy_n_freq']} freq in {row['dkpy_s_measured']:.1f} s)")
        print(f"ours - AB13MD relative: min {row['vs_ab13md_min_rel']:.2e}, max {row['vs_ab13md_max_rel']:.2e}; "
              f"lower/upper min {row['lower_over_upper_min']:.4f}, median {row['lower_over_upper_median']:.4f}; "
              f"D-scale recheck {row['dscale_check_max_rel']:.1e}")
        if "mixed_over_complex_median" in row:
            print(f"mixed (D-G) / complex upper bound: median {row['mixed_over_complex_median']:.4f}, "
                  f"min {row['mixed_over_complex_min']:.4f}")
    meta = {"numpy": np.__version__, "slycot": getattr(slycot, "__version__", "?")}
    try:
        import dkpy
        meta["dkpy"] = getattr(dkpy, "__version__", "?")
    except ImportError:  # pragma: no cover
        pass
    Path(args.out).write_text(json.dumps({"meta": meta, "cases": rows}, indent=2) + "\n")
    print(f"\nwrote {args.out}")


if __name__ == "__main__":
    main()
