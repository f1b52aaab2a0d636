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

``issue13`` (``--only=issue13`` updates just that part, ``--only=issue13-upper``
only its upper-bound keys): seeded random single matrices -- the mixed lower
bound's gap to the upper bound on 60 mixed structures (and, where there is one
complex block, against an independent Nelder-Mead search for a destabilising
perturbation), the real-only, mixed and complex-only upper bound against
AB13MD (single-matrix calls and batched calls), the scale invariance over
c = 1e-8..1e8 (every decade), the single-matrix timing against AB13MD (30
matrices, best of 3 each; the machine's load average is recorded) and a
200-frequency mixed sweep against an AB13MD loop.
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


def _crandn(rng, *shape):
    return rng.standard_normal(shape) + 1j * rng.standard_normal(shape)


def _brute_mixed_mu(M, n_real, rng, n_starts=20):
    """Destabilising perturbation search for real 1x1 blocks + ONE complex full block.

    For real ``d`` the real loop is closed, ``T(d) = M_CC + M_CR D (I - M_RR D)^-1 M_RC``,
    and the complex block needs ``1 / sigma_max(T(d))``: ``mu >= 1 / min_d max(|d|_inf,
    1 / sigma_max(T(d)))``, minimised by Nelder-Mead from seeded random starts.  Every point
    is an explicit destabilising perturbation: a valid lower bound, independent of ours."""
    import scipy.optimize

    r = slice(0, n_real)
    c = slice(n_real, None)

    def val(d):
        D = np.diag(d)
        try:
            T = M[c, c] + M[c, r] @ D @ np.linalg.solve(np.eye(n_real) - M[r, r] @ D, M[r, c])
        except np.linalg.LinAlgError:
            return 0.0
        return max(np.abs(d).max(), 1.0 / max(np.linalg.norm(T, 2), 1e-300))

    scale = np.linalg.norm(M, 2)
    best = np.inf
    for _ in range(n_starts):
        d0 = rng.uniform(-1, 1, n_real) / scale * rng.uniform(0.5, 3.0)
        sol = scipy.optimize.minimize(val, d0, method="Nelder-Mead",
                                      options=dict(xatol=1e-10, fatol=1e-12, maxiter=1500))
        best = min(best, sol.fun)
    return 1.0 / best


def issue13_checks(seed=1000):
    """Issue 13 measurements on seeded random single matrices (complex M)."""
    out = {}
    # 1. mixed lower bound: 60 random mixed structures (1-3 real 1x1, 1-2 complex full 1..3)
    rows = []
    t_all = time.perf_counter()
    for k in range(60):
        rng = np.random.default_rng(seed + k)
        nr = int(rng.integers(1, 4))
        full = [int(x) for x in rng.integers(1, 4, size=int(rng.integers(1, 3)))]
        st = [(1, 1, "real")] * nr + full
        n = nr + sum(full)
        M = _crandn(rng, n, n)
        res = mu_bounds(M, st, progress=False)
        row = {"structure": [list(b) for b in BlockStructure(st).blocks],
               "lower": float(res.lower[0]), "upper": float(res.upper[0]),
               "gap": float(1 - res.lower[0] / res.upper[0])}
        if len(full) == 1:
            row["brute_force_lower"] = float(_brute_mixed_mu(M, nr, np.random.default_rng(k)))
            row["lower_over_brute"] = row["lower"] / row["brute_force_lower"]
        rows.append(row)
    gaps = np.array([r["gap"] for r in rows])
    lob = np.array([r["lower_over_brute"] for r in rows if "lower_over_brute" in r])
    out["mixed_lower_bound"] = {
        "n_cases": len(rows), "seconds_total": time.perf_counter() - t_all,
        "gap_1_minus_lower_over_upper": {"min": float(gaps.min()), "median": float(np.median(gaps)),
                                          "p90": float(np.quantile(gaps, 0.9)), "max": float(gaps.max()),
                                          "n_above_1pct": int((gaps > 0.01).sum()),
                                          "n_above_5pct": int((gaps > 0.05).sum())},
        "one_complex_block_cases_vs_brute_force": {
            "n": int(lob.size), "lower_over_brute_min": float(lob.min()),
            "lower_over_brute_median": float(np.median(lob)),
            "brute_over_upper_max": float(max(r["brute_force_lower"] / r["upper"] for r in rows
                                              if "brute_force_lower" in r))},
        "cases": rows,
    }
    print(f"[mixed lower] gap median {np.median(gaps):.4f}, p90 {np.quantile(gaps, 0.9):.4f}, "
          f"max {gaps.max():.4f}; lower / brute-force min {lob.min():.4f} over {lob.size} cases")
    out.update(issue13_upper_checks(seed))
    return out


def _single_cases(seed, n=30):
    """Seeded single matrices: odd k purely real (2-5 1x1 real blocks), even k mixed."""
    cases = []
    for k in range(n):
        rng = np.random.default_rng(seed + 500 + k)
        if k % 2:
            st = [(1, 1, "real")] * int(rng.integers(2, 6))
        else:
            st = [(1, 1, "real")] * int(rng.integers(1, 4)) + [int(x) for x in rng.integers(
                1, 4, size=int(rng.integers(1, 3)))]
        s_ = BlockStructure(st)
        cases.append((s_, _crandn(rng, s_.n_rows, s_.n_cols)))
    return cases


def _rel_stats(r):
    r = np.asarray(r)
    return {"n": int(r.size), "max_rel_above_ab13md": float(r.max()), "min_rel": float(r.min()),
            "median_rel": float(np.median(r)), "n_above_1e-6": int((r > 1e-6).sum()),
            "n_below_minus_1e-6": int((r < -1e-6).sum())}


def issue13_upper_checks(seed=1000):
    """Upper-bound part of the issue 13 measurements (no lower bound): vs AB13MD, scale, timing."""
    out = {"load_average_at_start": list(os.getloadavg())}
    # 2. vs AB13MD: single-matrix calls (the default single-matrix path) and one batched call
    #    over 20 matrices (the frequency-grid path), real-only / mixed / complex-only
    ab_rows = {}
    makers = (("real_only", lambda rng: [(1, 1, "real")] * int(rng.integers(2, 6))),
              ("mixed", lambda rng: [(1, 1, "real")] * int(rng.integers(1, 4))
               + [int(x) for x in rng.integers(1, 4, size=int(rng.integers(1, 3)))]),
              ("complex_only", lambda rng: [int(x) for x in rng.integers(1, 4, size=int(rng.integers(2, 5)))]))
    for name, mk in makers:
        single, batched = [], []
        for k in range(20):
            rng = np.random.default_rng(seed + 500 + k)
            s_ = BlockStructure(mk(rng))
            Ms = _crandn(rng, 4, s_.n_rows, s_.n_cols) * np.exp(rng.standard_normal((4, s_.n_rows, 1)))
            nb, it = s_.to_ab13md()
            a = np.array([slycot.ab13md(M, nb, it)[0] for M in Ms])
            den = np.maximum(a, 1e-12 * np.linalg.norm(Ms, 2, axis=(1, 2)))   # mu = 0 cases
            u1 = float(mu_upper_bound(Ms[0], s_, progress=False).upper[0])
            single.append((u1 - a[0]) / den[0])
            batched.extend((mu_upper_bound(Ms, s_, progress=False).upper - a) / den)
        ab_rows[name] = {"single_matrix_calls": _rel_stats(single), "batched_4_per_call": _rel_stats(batched)}
        print(f"[{name} vs AB13MD] single: max {max(single):.2e} min {min(single):.2e}; "
              f"batched: max {max(batched):.2e} min {min(batched):.2e}")
    out["upper_vs_ab13md_single_matrices"] = ab_rows
    # 3. scale invariance: upper(c M) / c over c = 1e-8 .. 1e8, every decade
    inv = {}
    for name, st in (("mixed 2 real + 2x2", [(1, 1, "real"), (1, 1, "real"), 2]),
                     ("real only 3", [(1, 1, "real")] * 3), ("real only 4", [(1, 1, "real")] * 4),
                     ("complex 2,1,3", [2, 1, 3]), ("repeated complex 2 + full 2", [(2, 2, "scalar"), 2]),
                     ("repeated real 2 + 1 + 1", [(2, 2, "real"), 1, 1])):
        rng = np.random.default_rng(seed + 900)
        s_ = BlockStructure(st)
        M = _crandn(rng, 5, s_.n_rows, s_.n_cols)
        ref = mu_upper_bound(M, s_, progress=False).upper
        spread = 0.0
        for c in 10.0 ** np.arange(-8, 9):
            spread = max(spread, float(np.max(np.abs(mu_upper_bound(c * M, s_, progress=False).upper / c / ref - 1))))
        inv[name] = {"max_rel_change_c_1e-8_to_1e8_every_decade": spread}
        print(f"[scale {name}] max |upper(cM)/c / upper(M) - 1| = {spread:.2e}")
    out["scale_invariance"] = inv
    # 4. single-matrix timing: 30 seeded matrices (real-only and mixed), best of 3 per matrix
    cases = _single_cases(seed)
    fns = {"ab13md": lambda s_, M: slycot.ab13md(M, *s_.to_ab13md())[0],
           "mu_upper_bound (default)": lambda s_, M: mu_upper_bound(M, s_, progress=False).upper[0],
           "mu_upper_bound method=ab13md": lambda s_, M: mu_upper_bound(M, s_, progress=False,
                                                                       method="ab13md").upper[0]}
    times, vals = {}, {}
    for name, f in fns.items():
        f(*cases[0])
        ts, vs = [], []
        for s_, M in cases:
            best = np.inf
            for _ in range(3):
                t0 = time.perf_counter()
                v = f(s_, M)
                best = min(best, time.perf_counter() - t0)
            ts.append(best)
            vs.append(v)
        times[name], vals[name] = np.array(ts), np.array(vs)
    tm = {"n_matrices": len(cases), "structures": "odd: 2-5 real 1x1; even: 1-3 real 1x1 + 1-2 full 1..3"}
    for name in fns:
        ratio = times[name] / times["ab13md"]
        den = np.maximum(vals["ab13md"], [1e-12 * np.linalg.norm(M, 2) for _, M in cases])  # mu = 0 cases
        rel_ = (vals[name] - vals["ab13md"]) / den
        tm[name] = {"median_s": float(np.median(times[name])), "mean_s": float(times[name].mean()),
                    "ratio_to_ab13md_median": float(np.median(ratio)),
                    "ratio_to_ab13md_p90": float(np.quantile(ratio, 0.9)),
                    "ratio_to_ab13md_max": float(ratio.max()),
                    "ratio_of_total_times": float(times[name].sum() / times["ab13md"].sum()),
                    "rel_to_ab13md_max": float(rel_.max()), "rel_to_ab13md_min": float(rel_.min()),
                    "n_below_ab13md_by_1e-6": int((rel_ < -1e-6).sum()),
                    "n_above_2x_ab13md_time": int((ratio > 2).sum())}
    out["single_matrix_seconds"] = tm
    print("[single matrix]", json.dumps(tm, indent=1))
    # 5. a mixed frequency sweep (AB13MD structure): the batched path with AB13MD starts
    s_ = BlockStructure([(1, 1, "real"), 6, 6, 3, 8])
    _, M = cfs_like_frd(nf=200, n=s_.n_rows, seed=2)
    t0 = time.perf_counter()
    ours = mu_upper_bound(M, s_, progress=False)
    t_ours = time.perf_counter() - t0
    ab, t_ab = time_ab13md(M, s_, warm=True)
    r = rel(ours.upper, ab)
    out["mixed_sweep_seconds"] = {"case": "mixed 24x24: real 1 + 6,6,3 + 8 perf, 200 frequencies",
                                  "ours_upper_s": t_ours, "ab13md_warm_loop_s": t_ab,
                                  "vs_ab13md_max_rel": float(r.max()), "vs_ab13md_min_rel": float(r.min())}
    print("[mixed sweep]", out["mixed_sweep_seconds"])
    out["load_average_at_end"] = list(os.getloadavg())
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="200 frequencies, fewer dkpy points")
    ap.add_argument("--out", default=str(Path(__file__).with_name("results_mu.json")))
    ap.add_argument("--only", choices=["issue13", "issue13-upper"],
                    help="run only this part and update the results file")
    args = ap.parse_args(argv)
    if args.only:
        path = Path(args.out)
        data = json.loads(path.read_text()) if path.exists() else {}
        if args.only == "issue13":
            data["issue13"] = issue13_checks()
        else:
            data.setdefault("issue13", {}).update(issue13_upper_checks())
        path.write_text(json.dumps(data, indent=2) + "\n")
        print(f"wrote {path}")
        return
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
    Path(args.out).write_text(json.dumps({"meta": meta, "cases": rows, "issue13": issue13_checks()},
                                         indent=2) + "\n")
    print(f"\nwrote {args.out}")


if __name__ == "__main__":
    main()
