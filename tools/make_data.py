"""Regenerate the committed data files of the CFS truth and its simulated tests.

Command (from the repository root)::

    .venv/bin/python tools/make_data.py            # all three files into data/
    .venv/bin/python tools/make_data.py --outdir /tmp/x --only frf_full

Files
-----
``data/cfs_truth.json``
    Truth parameters: ``tune_parameters(default_parameters())`` of
    :mod:`cfs_support.truth` (mass budget, geometry, tuned bay stiffnesses,
    Table 3.3 modal targets, actuator/sensor layout, assumptions), then the
    modification mass's radius of gyration calibrated to Table 5.5
    (:func:`cfs_support.truth.calibration.calibrate_added_mass`).
``data/cfs_frf_full.uff``
    The 36-channel measured set of 3.5 (voice coils vc1-vc3 and proof masses
    pm1-pm3 to accelerometers acc1-acc6), UFF 58b, one record per pair.
``data/cfs_frf_massmod_0953.uff``
    The same experiment on the truth with 0.953 kg at the bottom-plate
    centre (5.5.3), with the mass's weight in the bay tensions
    (``GRAVITY_STIFFENING = True``): the hardware hangs (3.4), so the mass
    placed on it is a mass *and* a (geometric) stiffness change.  Chapter 4
    and 5's LFT prediction models it as a pure mass, so that prediction now
    carries a physical model error, as the thesis's did (its Table 5.5 shows
    six of nine modes rising, which no pure mass can do).  With 0.953 kg the
    stiffening raises the first pair by ~2 % over the pure-mass value and
    the torsion modes by ~1 %.

Experiment (both FRF files): the eq. 3.13 chirp, 0.2-20 Hz, T = 40.96 s at
200 Hz, applied to one input at a time, exact ZOH time simulation, white
sensor noise of 1 % of each channel's RMS response, three repetitions
averaged, FFT division.  The record is the chirp followed by silence up to
163.84 s (4 x T) - the remedy for the truncation bias of the first modes
(see :func:`cfs_support.experiment.record_length_bias`) - and the FRF is
kept on the thesis's 40.96 s grid (811 bins from 0.22 to 20 Hz).  Seeds are
fixed (``SEED_FULL``, ``SEED_MASSMOD``), so the files are reproducible;
``tests/test_truth_cfs.py`` regenerates them and compares numerically.

This script is the only place (with the notebooks) where the truth and the
experiment are combined.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from cfs_support import truth                       # noqa: E402
from cfs_support.truth import calibration           # noqa: E402
from cfs_support.experiment import measure_frf      # noqa: E402
from cfs_support.uff import write_frf_uff           # noqa: E402

SEED_FULL = 1992
SEED_MASSMOD = 1993
MASS_MODIFICATION = 0.953            # kg at the bottom-plate centre (5.5.3)
#: The mass-modified data include the added mass's weight in the bay tensions
#: (pendulum stiffening), as on the hanging hardware: it raises the torsion
#: modes by ~1 %, as Table 5.5's "Modified" torsion frequencies do, and the
#: first pair falls by 9.5 % instead of 11.4 %.  Chapter 4's pure-mass LFT
#: model of the modification is therefore no longer exact (a physical model
#: error, as in the thesis).  False gives the pure mass modification.
GRAVITY_STIFFENING = True
EXPERIMENT = dict(noise=0.01, n_avg=3, record=163.84, fs=200.0, excitation="chirp",
                  excitation_length=40.96, band=(0.2, 20.0), hold="zoh", grid="excitation")
DESCRIPTION = "CFS sim: chirp 0.2-20Hz 40.96s+silence to 163.84s, 200Hz, ZOH, 3 avg, 1% noise"

#: UFF (node, direction) of every channel: node = 10*platform + index.
#: Accelerometers 1-3 sit at the mid-sides of platform 2, 4-6 at those of
#: platform 3; voice coils act at the platform-1 vertices; proof masses are
#: colocated with accelerometers 4-6.  Direction 1 = the local x-axis, taken
#: along the sensor / actuator axis.
OUTPUT_NODES = [(21, 1), (22, 1), (23, 1), (31, 1), (32, 1), (33, 1)]
INPUT_NODES = [(11, 1), (12, 1), (13, 1), (31, 1), (32, 1), (33, 1)]
INPUT_QUANTITIES = ["force"] * 3 + ["displacement"] * 3


def make_truth_json(outdir):
    """Tune the truth parameters and write ``cfs_truth.json``; return the dict."""
    params = truth.tune_parameters(truth.default_parameters())
    # the modification mass's own inertia, calibrated to Table 5.5 (declared targets, not outcomes)
    fit = calibration.calibrate_added_mass(params)
    if not fit.converged:
        raise RuntimeError(f"added-mass calibration did not converge: {fit.message}")
    params = fit.cfs_params
    truth.save_parameters(params, Path(outdir) / "cfs_truth.json")
    return params


def _measure_and_write(params, path, mass, seed):
    sys_ = truth.cfs_truth(params, mass_at_bottom_centre=mass, gravity_stiffening=GRAVITY_STIFFENING)
    omega, H = measure_frf(sys_, rng=np.random.default_rng(seed), **EXPERIMENT)
    desc = DESCRIPTION if mass == 0 else f"{DESCRIPTION[:60]}; +{mass}kg bc"
    write_frf_uff(path, omega, H, list(sys_.input_labels), list(sys_.output_labels),
                  input_nodes=INPUT_NODES, output_nodes=OUTPUT_NODES,
                  input_quantities=INPUT_QUANTITIES, description=desc[:80])
    return omega, H


def make_frf_full(outdir, params=None):
    """Write ``cfs_frf_full.uff`` (36 channels, nominal truth)."""
    params = truth.load_parameters(Path(outdir) / "cfs_truth.json") if params is None else params
    return _measure_and_write(params, Path(outdir) / "cfs_frf_full.uff", 0.0, SEED_FULL)


def make_frf_massmod(outdir, params=None):
    """Write ``cfs_frf_massmod_0953.uff`` (0.953 kg at the bottom-plate centre)."""
    params = truth.load_parameters(Path(outdir) / "cfs_truth.json") if params is None else params
    return _measure_and_write(params, Path(outdir) / "cfs_frf_massmod_0953.uff",
                              MASS_MODIFICATION, SEED_MASSMOD)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--outdir", default=str(ROOT / "data"), help="output folder (default data/)")
    ap.add_argument("--only", choices=["truth", "frf_full", "frf_massmod"], action="append",
                    help="regenerate only these files (repeatable)")
    args = ap.parse_args(argv)
    out = Path(args.outdir)
    out.mkdir(parents=True, exist_ok=True)
    todo = args.only or ["truth", "frf_full", "frf_massmod"]
    params = None
    if "truth" in todo:
        params = make_truth_json(out)
        print(f"wrote {out / 'cfs_truth.json'}")
    if params is None:
        params = truth.load_parameters(out / "cfs_truth.json")
    if "frf_full" in todo:
        make_frf_full(out, params)
        print(f"wrote {out / 'cfs_frf_full.uff'}")
    if "frf_massmod" in todo:
        make_frf_massmod(out, params)
        print(f"wrote {out / 'cfs_frf_massmod_0953.uff'}")


if __name__ == "__main__":
    main()
