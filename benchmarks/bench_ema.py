"""Benchmark: a peer-style MIMO modal test, our default identification against sdypy-EMA (issue 16).

The case (:func:`cfs_support.truth.lumped_chain.chain_modal_test`): two 3-mass
chains joined by a weak spring (6 modes in 3 close pairs, the closest
``separation`` half-power bandwidths apart), periodic random excitation at 2
force inputs, 6 displacement outputs, 2 % noise on every measured time
signal, 16 realisations, multiple-input H1 estimate (receptance), 2-25 Hz
(1151 lines).  For each closest-pair separation and noise seed:

* ``ours``: the package's default automatic path,
  ``fit_modal(omega, H, 6, form='receptance')`` (automatic initial
  estimates, variable projection, Levenberg-Marquardt);
* ``sdypy``: sdypy-EMA's single-reference LSCF poles
  (``get_poles('lscf')``, ``pol_order_high=30``) on all 12 FRFs with
  ``select_closest_poles`` at the *true* natural frequencies (an oracle pick,
  the best case for it), then LSFD modal constants
  (``get_constants('lsfd')``, ``frf_form='receptance'``); shapes and
  participation factors are the dominant singular pair of each mode's 6 x 2
  constant matrix.

Accuracy against the truth: largest relative frequency and damping errors
over the 6 modes (both sorted by frequency), smallest MAC of the mode shapes
(outputs) and of the participation factors (inputs), and whether the
closest pair is resolved to the issue's levels (frequencies rtol 1e-3,
damping rtol 2e-2, MAC >= 0.995).  Wall time per fit, single-threaded BLAS.

Usage::

    .venv/bin/python benchmarks/bench_ema.py [--seeds 4] [--separations 0.05 0.1 0.2 0.5 1.0]

Writes ``benchmarks/results_ema.json``.  Not part of CI.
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

from cfs_support.identification import fit_modal  # noqa: E402
from cfs_support.truth.lumped_chain import chain_modal_test  # noqa: E402  (simulation and reference values only)

HERE = pathlib.Path(__file__).resolve().parent
LEVELS = {"freq_rtol": 1e-3, "zeta_rtol": 2e-2, "mac_min": 0.995}


def mac(a, b):
    """Modal assurance criterion of two (possibly complex) vectors."""
    a, b = np.asarray(a), np.asarray(b)
    return float(np.abs(np.vdot(a, b)) ** 2 / (np.vdot(a, a).real * np.vdot(b, b).real))


def accuracy(f, z, shapes, parts, system):
    """Errors of (f, zeta, shapes (ny, M), participation (M, nu)) against the truth, modes sorted by f."""
    o = np.argsort(f)
    f, z, shapes, parts = np.asarray(f)[o], np.asarray(z)[o], np.asarray(shapes)[:, o], np.asarray(parts)[o]
    fe = np.abs(f - system.f) / system.f
    ze = np.abs(z - system.zeta) / system.zeta
    mc = [mac(shapes[:, k], system.c[:, k]) for k in range(system.f.size)]
    mb = [mac(parts[k], system.b[k]) for k in range(system.f.size)]
    ok = bool(fe.max() <= LEVELS["freq_rtol"] and ze.max() <= LEVELS["zeta_rtol"]
              and min(mc) >= LEVELS["mac_min"] and min(mb) >= LEVELS["mac_min"])
    return {"max_freq_rel_err": float(fe.max()), "max_zeta_rel_err": float(ze.max()),
            "min_mac_shapes": float(min(mc)), "min_mac_participation": float(min(mb)), "meets_levels": ok}


def run_ours(t):
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            r = fit_modal(t.omega, t.H, 6, form="receptance", progress=False)
        except ValueError as exc:
            return {"error": str(exc), "wall_time_s": time.perf_counter() - t0}
    dt = time.perf_counter() - t0
    m = r.model
    out = accuracy(m.f, m.zeta, m.c, m.b, t.system)
    out.update(wall_time_s=dt, converged=bool(r.converged), message=r.message,
               stages=[(s["stage"], int(s["nfev"]), int(s["status"])) for s in r.info.get("stages", [])],
               warnings=sorted({type(w.message).__name__ for w in caught}))
    return out


def run_sdypy(t, pol_order_high=30, unit=1e-3):
    """sdypy-EMA LSCF + LSFD on all 12 FRFs; frequencies in mHz (see bench_identification.run_sdypy)."""
    from sdypy import EMA

    t0 = time.perf_counter()
    nf, ny, nu = t.H.shape
    frf = t.H.reshape(nf, -1).T                     # (12 channels, nf), channel i*nu + j
    freq_u = t.omega / (2 * np.pi) / unit
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = EMA.Model(frf=frf, freq=freq_u, lower=freq_u[0], upper=freq_u[-1], pol_order_high=pol_order_high,
                      frf_form="receptance")
        m.get_poles(method="lscf", show_progress=False)
        m.select_closest_poles(list(t.system.f / (2 * np.pi) / unit))
        m.get_constants(method="lsfd", whose_poles="own")
    dt = time.perf_counter() - t0
    f = 2 * np.pi * unit * np.asarray(m.nat_freq)
    z = np.asarray(m.nat_xi)
    M = f.size
    shapes = np.zeros((ny, M), complex)
    parts = np.zeros((M, nu), complex)
    for k in range(M):
        U, s, Vh = np.linalg.svd(np.asarray(m.A)[:, k].reshape(ny, nu))
        shapes[:, k] = U[:, 0]
        parts[k] = Vh[0].conj()
    out = accuracy(f, z, shapes, parts, t.system)
    out.update(wall_time_s=dt, distinct_poles=int(np.unique(np.round(f, 9)).size))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--separations", type=float, nargs="+", default=[0.05, 0.1, 0.2, 0.5, 1.0])
    ap.add_argument("--out", default=str(HERE / "results_ema.json"))
    args = ap.parse_args(argv)
    from importlib.metadata import version

    rows = []
    for sep in args.separations:
        for seed in range(args.seeds):
            t = chain_modal_test(seed, separation=sep)
            ours = run_ours(t)
            ema = run_sdypy(t)
            rows.append({"separation": sep, "seed": seed, "closest_pair_separation": float(min(t.info["separations"])),
                         "ours": ours, "sdypy": ema})
            print(f"sep {sep:5.2f} seed {seed}: ours f {ours.get('max_freq_rel_err', float('nan')):.1e} "
                  f"z {ours.get('max_zeta_rel_err', float('nan')):.1e} "
                  f"MAC {ours.get('min_mac_shapes', float('nan')):.4f}/"
                  f"{ours.get('min_mac_participation', float('nan')):.4f} "
                  f"{ours['wall_time_s']:.1f}s | sdypy f {ema['max_freq_rel_err']:.1e} z {ema['max_zeta_rel_err']:.1e} "
                  f"MAC {ema['min_mac_shapes']:.4f}/{ema['min_mac_participation']:.4f} {ema['wall_time_s']:.1f}s",
                  flush=True)
    summary = {}
    for sep in args.separations:
        sel = [r for r in rows if r["separation"] == sep]
        summary[str(sep)] = {
            meth: {"meets_levels": f"{sum(bool(r[meth].get('meets_levels')) for r in sel)}/{len(sel)}",
                   "median_wall_time_s": float(np.median([r[meth]["wall_time_s"] for r in sel]))}
            for meth in ("ours", "sdypy")}
    res = {
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "command": "python benchmarks/bench_ema.py " + " ".join(argv if argv is not None else sys.argv[1:]),
        "setup": ("cfs_support.truth.lumped_chain.chain_modal_test: 2 chains x 3 masses joined by a weak spring, "
                  "periodic random at 2 inputs, 6 displacement outputs, 2 % time-signal noise, 16 realisations, "
                  "multiple-input H1 (receptance), 2-25 Hz; ours = fit_modal(omega, H, 6, form='receptance') "
                  "defaults; sdypy = sdypy-EMA LSCF (pol_order_high=30) + select_closest_poles at the true "
                  f"frequencies + LSFD; sdypy-EMA {version('sdypy-EMA')}; "
                  f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}"),
        "levels": LEVELS,
        "summary": summary,
        "runs": rows,
    }
    pathlib.Path(args.out).write_text(json.dumps(res, indent=1) + "\n")
    print(json.dumps(summary, indent=1))
    return res


if __name__ == "__main__":
    main()
