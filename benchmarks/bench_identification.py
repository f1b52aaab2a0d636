"""Benchmark: identification of the 36-channel CFS data (thesis 3.5.2, Table 3.3).

Three methods on the same data (3 voice coils + 3 proof masses to 6
accelerometers, 3-45 rad/s, all nine modes):

* ``thesis``: the thesis's algorithm as written (``fit_staged`` with
  ``fit_thesis``: SIMO on voice coil 1, restricted MIMO, full MIMO; Newton /
  pseudo-inverse + steepest descent with line minimisation), started from the
  automatic initial estimates, with the zero-order-hold measurement model
  (``hold_fs``) so that only the algorithm differs from ours;
* ``best``: ``initial_estimates`` + ``fit_modal`` (variable projection +
  Levenberg-Marquardt, hold model, actuator poles fitted);
* ``sdypy-EMA``: sdypy-EMA 0.31 LSCF poles (``get_poles('lscf')``) with
  ``select_closest_poles`` at the frequencies of our automatic initial
  estimates (the automatic stand-in for picking poles in its stabilisation
  chart), then LSFD residues (``get_constants('lsfd')``), on the same 36
  channels as accelerance, in Hz.  It has no hold or proof-mass-actuator model.

Accuracy is measured against the truth simulator's modal data (Table 3.3's
experimental column): largest relative frequency and damping error over the
nine modes (both sorted by frequency), and whether modes 1 and 2 (5.557 /
5.602 rad/s) come out separated (two modes, each within a quarter of the
separation of its truth value).  Wall time is per method (initial estimates
included), single-threaded BLAS.

Part 1 uses the committed data file ``data/cfs_frf_full.uff``.  Part 2
simulates new data for ``--seeds`` noise seeds with
``cfs_support.experiment.measure_frf`` on the truth (the experiment of
``tools/make_data.py``: chirp + silence to 163.84 s, 1 % noise, 3 averages,
the 40.96 s grid) and reports the spread.  The thesis algorithm gets fewer
iterations per seed (``--seed-thesis-iter``) to keep the run short.

Usage::

    .venv/bin/python benchmarks/bench_identification.py [--seeds 10] [--skip-sdypy]

Writes ``benchmarks/results_identification.json``.  Not part of CI.
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import pathlib
import sys
import time
import warnings

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from cfs_support import identification as idf  # noqa: E402
from cfs_support.initial_estimation import initial_estimates  # noqa: E402
from cfs_support.experiment import measure_frf  # noqa: E402
from cfs_support.uff import read_frf_uff  # noqa: E402
from cfs_support import truth  # noqa: E402  (simulation and reference values only)

HERE = pathlib.Path(__file__).resolve().parent
BAND = (3.0, 45.0)
FS = 200.0
PM_INPUTS = (3, 4, 5)
N_MODES = 9
EXPERIMENT = dict(noise=0.01, n_avg=3, record=163.84, fs=FS, excitation="chirp", excitation_length=40.96,
                  band=(0.2, 20.0), hold="zoh", grid="excitation")


def accuracy(f, z, f_true, z_true):
    """Max relative frequency / damping errors and the pair-separation test."""
    f, z = np.asarray(f, float), np.asarray(z, float)
    o = np.argsort(f)
    f, z = f[o], z[o]
    if f.size != f_true.size:
        return {"max_freq_rel_err": float("inf"), "max_zeta_rel_err": float("inf"), "pair_separated": False,
                "freq": f.tolist(), "zeta": z.tolist()}
    sep = f_true[1] - f_true[0]
    separated = bool(f[1] - f[0] > 0.5 * sep and abs(f[0] - f_true[0]) < 0.25 * sep
                     and abs(f[1] - f_true[1]) < 0.25 * sep)
    return {"max_freq_rel_err": float(np.max(np.abs(f / f_true - 1))),
            "max_zeta_rel_err": float(np.max(np.abs(z / z_true - 1))),
            "pair_separated": separated, "freq": f.tolist(), "zeta": z.tolist()}


def run_best(w, H):
    t0 = time.perf_counter()
    est = initial_estimates(w, H, N_MODES, actuator_inputs=PM_INPUTS, hold_fs=FS, allow_unstable=True)
    r = idf.fit_modal(w, H, initial=est, fit_actuator_poles=True, hold_fs=FS, freq_bounds=0.2, progress=False)
    return r.model.f, r.model.zeta, time.perf_counter() - t0, est


def run_thesis(w, H, iters):
    t0 = time.perf_counter()
    est = initial_estimates(w, H, N_MODES, actuator_inputs=PM_INPUTS, hold_fs=FS, allow_unstable=True)
    r = idf.fit_staged(w, H, est, method="thesis", max_iter=iters, hold_fs=FS, progress=False)
    return r.model.f, r.model.zeta, time.perf_counter() - t0


def run_sdypy(w, H, approx_rad_s, pol_order_high=40, unit=1e-3):
    """sdypy-EMA LSCF + LSFD.  Frequencies are passed in units of ``unit`` Hz (default mHz):
    ``select_closest_poles`` refines each pick over windows of at least 2 frequency units,
    which in Hz would span the whole 0.5-7 Hz band of the CFS (poles and dampings are
    unit-independent)."""
    from sdypy import EMA

    t0 = time.perf_counter()
    frf = H.reshape(H.shape[0], -1).T  # (channels, nf)
    freq_u = w / (2 * np.pi) / unit
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = EMA.Model(frf=frf, freq=freq_u, lower=freq_u[0], upper=freq_u[-1], pol_order_high=pol_order_high,
                      frf_form="accelerance")
        m.get_poles(method="lscf", show_progress=False)
        m.select_closest_poles(list(np.asarray(approx_rad_s) / (2 * np.pi) / unit))
        m.get_constants(method="lsfd", whose_poles="own")
    return 2 * np.pi * unit * np.asarray(m.nat_freq), np.asarray(m.nat_xi), time.perf_counter() - t0


def band_select(w, H):
    sel = (w >= BAND[0]) & (w <= BAND[1])
    return w[sel], H[sel]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--thesis-iter", default="50,25,75", help="iterations per stage on the file data")
    ap.add_argument("--seed-thesis-iter", default="15,10,25", help="iterations per stage per noise seed")
    ap.add_argument("--skip-sdypy", action="store_true")
    ap.add_argument("--out", default=str(HERE / "results_identification.json"))
    args = ap.parse_args(argv)
    it_file = tuple(int(v) for v in args.thesis_iter.split(","))
    it_seed = tuple(int(v) for v in args.seed_thesis_iter.split(","))

    mp = truth.modal_properties()
    f_true, z_true = np.asarray(mp["omega"]), np.asarray(mp["zeta"])
    sys_truth = truth.cfs_truth()

    # ---------------- part 1: the committed data file
    w, H, _, _ = read_frf_uff(ROOT / "data" / "cfs_frf_full.uff")
    w, H = band_select(w, H)
    file_res = {}
    fb, zb, tb, est = run_best(w, H)
    file_res["best"] = dict(accuracy(fb, zb, f_true, z_true), wall_time_s=tb)
    print(f"best: {file_res['best']['max_freq_rel_err']:.2e} / {file_res['best']['max_zeta_rel_err']:.2e} "
          f"in {tb:.1f} s", flush=True)
    ft, zt, tt = run_thesis(w, H, it_file)
    file_res["thesis"] = dict(accuracy(ft, zt, f_true, z_true), wall_time_s=tt)
    print(f"thesis: {file_res['thesis']['max_freq_rel_err']:.2e} / {file_res['thesis']['max_zeta_rel_err']:.2e} "
          f"in {tt:.1f} s", flush=True)
    if not args.skip_sdypy:
        fs_, zs_, ts_ = run_sdypy(w, H, est.f)
        file_res["sdypy"] = dict(accuracy(fs_, zs_, f_true, z_true), wall_time_s=ts_)
        print(f"sdypy: {file_res['sdypy']['max_freq_rel_err']:.2e} / {file_res['sdypy']['max_zeta_rel_err']:.2e} "
              f"in {ts_:.1f} s", flush=True)

    # ---------------- part 2: noise seeds
    seeds = {k: [] for k in file_res}
    for s in range(args.seeds):
        ws, Hs = measure_frf(sys_truth, rng=np.random.default_rng(1000 + s), **EXPERIMENT)
        ws, Hs = band_select(ws, Hs)
        fb, zb, tb, est = run_best(ws, Hs)
        seeds["best"].append(dict(accuracy(fb, zb, f_true, z_true), wall_time_s=tb))
        ft, zt, tt = run_thesis(ws, Hs, it_seed)
        seeds["thesis"].append(dict(accuracy(ft, zt, f_true, z_true), wall_time_s=tt))
        if "sdypy" in seeds:
            fs_, zs_, ts_ = run_sdypy(ws, Hs, est.f)
            seeds["sdypy"].append(dict(accuracy(fs_, zs_, f_true, z_true), wall_time_s=ts_))
        print(f"seed {s}: " + ", ".join(f"{k} {v[-1]['max_freq_rel_err']:.1e}/{v[-1]['max_zeta_rel_err']:.1e}"
                                         f"/{'sep' if v[-1]['pair_separated'] else 'merged'}"
                                         for k, v in seeds.items()), flush=True)

    labels = {"thesis": f"thesis algorithm (staged 3.5.2, {sum(it_file)} it.; {sum(it_seed)} it. per seed)",
              "best": "best method (VarPro + LM, hold model)",
              "sdypy": "sdypy-EMA 0.31 LSCF + LSFD"}
    rows = []
    for k in ("thesis", "best", "sdypy"):
        if k not in file_res:
            continue
        sd = seeds[k]
        rows.append({
            "method": labels[k],
            "max_freq_rel_err": file_res[k]["max_freq_rel_err"],
            "max_zeta_rel_err": file_res[k]["max_zeta_rel_err"],
            "pair_separated": file_res[k]["pair_separated"],
            "wall_time_s": round(file_res[k]["wall_time_s"], 2),
            "seeds_max_freq_rel_err": max((r["max_freq_rel_err"] for r in sd), default=None),
            "seeds_median_freq_rel_err": float(np.median([r["max_freq_rel_err"] for r in sd])) if sd else None,
            "seeds_max_zeta_rel_err": max((r["max_zeta_rel_err"] for r in sd), default=None),
            "seeds_median_zeta_rel_err": float(np.median([r["max_zeta_rel_err"] for r in sd])) if sd else None,
            "seeds_pair_separated": f"{sum(r['pair_separated'] for r in sd)}/{len(sd)}",
            "seeds_mean_wall_time_s": round(float(np.mean([r["wall_time_s"] for r in sd])), 2) if sd else None,
            "file_freq": file_res[k]["freq"], "file_zeta": file_res[k]["zeta"],
        })
    import sdypy.EMA as _ema  # noqa: F401  (version string below)
    from importlib.metadata import version
    out = {
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "command": (".venv/bin/python benchmarks/bench_identification.py"
                    + (" " + " ".join(argv or sys.argv[1:])).rstrip()),
        "setup": (f"36 channels (3 voice coils + 3 proof masses -> 6 accelerometers), {BAND[0]}-{BAND[1]} rad/s "
                  f"({w.size} frequencies); errors against the truth simulator's modal data; "
                  f"{args.seeds} noise seeds simulated with cfs_support.experiment (chirp + silence, 1 % noise); "
                  f"sdypy-EMA {version('sdypy-EMA')}; OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}"),
        "truth_freq": f_true.tolist(), "truth_zeta": z_true.tolist(),
        "rows": rows,
        "seeds": {k: v for k, v in seeds.items()},
    }
    pathlib.Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
