"""The benchmark problems of thesis 3.3 (Tables 3.1 and 3.2): data, thesis values, runs.

One reader's question: *does the thesis's algorithm do what Tables 3.1 and
3.2 say, and what does our recommended method do on the same problems?*
The thesis's numbers (exact, initial and final columns) are read from
``data/thesis_values.yaml`` (their only home, :func:`cfs_support.results.thesis_values`);
:func:`benchmark_problem` synthesises the data of each problem and
:func:`run_benchmark` runs :func:`cfs_support.identification.fit_thesis` or
:func:`cfs_support.identification.fit_modal` from the thesis's initial
estimates; :func:`run_benchmark_ensemble` runs the thesis's algorithm from
an ensemble of round-off-perturbed initial estimates, because its
150-iteration Table 3.2 result is chaotic in the last bits.
"""
from __future__ import annotations

import numpy as np

from .frf_model import total_error
from .identification import FitEnsemble, fit_modal, fit_thesis, fit_thesis_ensemble
from .modal import ModalModel
from .results import thesis_values

__all__ = ["thesis_benchmarks", "benchmark_problem", "run_benchmark", "run_benchmark_ensemble"]


def thesis_benchmarks() -> dict:
    """Thesis values of the benchmark problems of 3.3 (Tables 3.1 and 3.2).

    Returns a dict with keys ``'table_3_1'`` and ``'table_3_2'``; every
    number comes from ``data/thesis_values.yaml`` ("thesis values", copied
    from the thesis text), re-arranged into model terms: ``f``, ``zeta``,
    ``gain`` for Table 3.1 and ``c[i, m]`` (sensor ``i``, mode ``m``),
    ``b[m, j]`` (mode ``m``, actuator ``j``), ``f``, ``damping_printed`` for
    Table 3.2.  Units: rad/s, damping as a fraction of critical for Table 3.1
    (the table prints percent).  Table 3.1's exact system is the one the text
    of 3.3.1 defines (3.0 Hz = 18.8496 rad/s, 1.66667 %); the table prints it
    rounded (18.850, 1.6667 %).

    Returns
    -------
    dict

    Notes
    -----
    Table 3.2's damping row is printed under the header "Damping (%)" as
    0.010 (exact), 0.100 (initial), 0.011 / 0.010 (final); the printed
    numbers are kept as ``damping_printed``.  Read literally they are
    percent (zeta = 1e-4); read as fractions they are zeta = 1 %.
    :func:`benchmark_problem` uses the fraction reading by default because
    the thesis's own algorithm (:func:`cfs_support.identification.fit_thesis`), run from the Table 3.2
    initial estimates, then ends near the thesis's final column (zeta ~
    1.1 % and 1.0 %, c = 0.90 / -0.24, b = 0.51 / -15.08 after 600
    iterations), while on the literal reading it stalls at once; both
    readings are available.  The thesis does not state the frequency grids;
    :func:`benchmark_problem` documents the grid chosen here.
    """
    t1, t2 = thesis_values("table_3_1"), thesis_values("table_3_2")

    def siso(d):
        return {"f": d["freq"], "zeta": d["damping"], "gain": d["gain"]}

    def mimo(d):
        return {"c": [list(d["sensor1"]), list(d["sensor2"])],
                "b": [[d["actuator1"][m], d["actuator2"][m]] for m in range(2)],
                "f": list(d["freq"]), "damping_printed": list(d["damping_percent"])}

    cases = ("uncorrupted", "corrupted")
    return {
        "table_3_1": {
            "source": "thesis Table 3.1 (3.3.1), SISO single mode",
            "exact": siso(t1["exact"]),
            "initial": siso(t1["initial"]),
            "final_uncorrupted": siso(t1["uncorrupted"]),
            "final_corrupted": siso(t1["corrupted"]),
            "initial_error": {c: t1[c]["initial_error"] for c in cases},
            "final_error": {c: t1[c]["final_error"] for c in cases},
            "minimum_possible_error": {c: t1[c]["minimum_error"] for c in cases},
            "iterations": t1["uncorrupted"]["iterations"],
            "time_s": t1["uncorrupted"]["time_s"],
            "noise": "normal, zero mean, variance = 5% of the peak response amplitude, on real and imaginary parts",
        },
        "table_3_2": {
            "source": "thesis Table 3.2 (3.3.2), 2 inputs, 2 outputs, 2 modes, noise free",
            "exact": mimo(t2["exact"]),
            "initial": mimo(t2["initial"]),
            "final": mimo(t2["final"]),
            "damping_header": "Damping (%)",
            "iterations": t2["final"]["iterations"],
            "time_s": t2["final"]["time_s"],
            "layout": "c[i, m]: sensor i, mode m; b[m, j]: mode m, actuator j",
        },
    }


def benchmark_problem(name: str, seed: int = 0, damping_reading: str = "fraction") -> dict:
    """Synthetic data for a benchmark of 3.3, with the thesis's exact and initial models.

    Parameters
    ----------
    name : {'table_3_1_uncorrupted', 'table_3_1_corrupted', 'table_3_2'}
    seed : int
        Seed of the noise generator (corrupted case).
    damping_reading : {'fraction', 'percent'}
        Table 3.2 only: read its printed dampings (0.010, 0.100) as fractions
        (zeta = 1 %, default) or literally as percent (zeta = 1e-4); see
        :func:`thesis_benchmarks`.

    Returns
    -------
    dict with ``omega``, ``H``, ``H_exact``, ``exact`` and ``initial``
    (ModalModel, inertance, no residual) and ``thesis`` (the table values).

    Notes
    -----
    Decisions (the thesis gives no grid): the grid is ``w_k = 2 pi k / 3``,
    ``k = 1..75`` (1/3 Hz steps up to 25 Hz).  On it the uncorrupted
    Table 3.1 initial error is 922.5 (thesis 916.4) and the expected minimum
    error of the corrupted case is ``2 K sigma^2 = 225`` (thesis 228.7).
    The 5 % noise is normal with variance ``0.05 * max|H|`` on real and
    imaginary parts separately (3.3.1).  The SISO gain is split as
    ``c = gain``, ``b = 1``.
    """
    tb = thesis_benchmarks()
    omega = 2 * np.pi * np.arange(1, 76) / 3.0
    if name in ("table_3_1_uncorrupted", "table_3_1_corrupted"):
        t = tb["table_3_1"]
        ex, ini = t["exact"], t["initial"]
        exact = ModalModel(f=[ex["f"]], zeta=[ex["zeta"]], c=[[ex["gain"]]], b=[[1.0]])
        initial = ModalModel(f=[ini["f"]], zeta=[ini["zeta"]], c=[[ini["gain"]]], b=[[1.0]])
    elif name == "table_3_2":
        t = tb["table_3_2"]
        ex, ini = t["exact"], t["initial"]
        if damping_reading not in ("fraction", "percent"):
            raise ValueError(f"damping_reading must be 'fraction' or 'percent', got {damping_reading!r}")
        scale = 1.0 if damping_reading == "fraction" else 0.01
        exact = ModalModel(f=ex["f"], zeta=np.multiply(ex["damping_printed"], scale), c=ex["c"], b=ex["b"])
        initial = ModalModel(f=ini["f"], zeta=np.multiply(ini["damping_printed"], scale), c=ini["c"], b=ini["b"])
    else:
        raise ValueError(f"unknown benchmark {name!r}; choose table_3_1_uncorrupted, table_3_1_corrupted, table_3_2")
    H0 = exact.frd(omega)
    H = H0.copy()
    if name == "table_3_1_corrupted":
        rng = np.random.default_rng(seed)
        sigma = np.sqrt(0.05 * np.max(np.abs(H0)))
        H = H0 + sigma * (rng.standard_normal(H0.shape) + 1j * rng.standard_normal(H0.shape))
    return {"omega": omega, "H": H, "H_exact": H0, "exact": exact, "initial": initial, "thesis": t}


def run_benchmark(name: str, method: str = "thesis", max_iter: int = 150, seed: int = 0,
                  damping_reading: str = "fraction", progress: bool = False) -> dict:
    """Run one 3.3 benchmark from the thesis's initial estimates and summarise it.

    Parameters
    ----------
    name : str
        See :func:`benchmark_problem`.
    method : {'thesis', 'best'}
        :func:`cfs_support.identification.fit_thesis` (``max_iter`` iterations) or
        :func:`cfs_support.identification.fit_modal`.

    Returns
    -------
    dict
        ``result`` (IdentificationResult), ``model`` (normalised to actuator
        1 weights = 1 as in Table 3.2), ``initial_error``, ``final_error``,
        ``noise_floor`` (error of the exact model), ``iterations``,
        ``wall_time`` and ``problem``.
    """
    P = benchmark_problem(name, seed=seed, damping_reading=damping_reading)
    w, H = P["omega"], P["H"]
    if method == "thesis":
        res = fit_thesis(w, H, P["initial"], residual="none", max_iter=max_iter, progress=progress)
    elif method == "best":
        res = fit_modal(w, H, initial=P["initial"], residual="none", progress=progress)
    else:
        raise ValueError(f"method must be 'thesis' or 'best', got {method!r}")
    return _summary(res, P)


def _summary(res, P):
    """:func:`run_benchmark`'s dict of one fit ``res`` of the problem ``P``."""
    model, _ = res.model.normalized(input=0)
    return {"result": res, "model": model, "initial_error": res.initial_error, "final_error": res.final_error,
            "noise_floor": total_error(P["exact"], P["omega"], P["H"]), "iterations": res.n_iter,
            "wall_time": res.wall_time, "problem": P}


def run_benchmark_ensemble(name: str, n_starts: int = 9, max_iter: int = 150, *, perturbation: float = 1e-12,
                           seed: int = 0, damping_reading: str = "fraction", n_jobs: int = 1,
                           progress: bool = False) -> dict:
    """The thesis's algorithm on a 3.3 benchmark from an ensemble of perturbed initial estimates.

    :func:`cfs_support.identification.fit_thesis_ensemble` from the
    thesis's initial estimates (member 0 unperturbed, the others perturbed
    by ``perturbation`` relative, seeded), the models normalised to
    actuator-1 weights of 1 as in Table 3.2.  On Table 3.2 after 150
    iterations the members spread (measured: ``f_1`` 18.80-18.84 rad/s,
    ``b_2^(2)`` -15.9 to -17.3) while the ensemble median moves by far less:
    the numbers to compare with the thesis's final column.

    Parameters
    ----------
    name : str
        See :func:`benchmark_problem`.
    n_starts : int
        Ensemble members.
    max_iter : int
        Iterations per member (the thesis: 150).
    perturbation, seed, n_jobs, progress
        As :func:`cfs_support.identification.fit_thesis_ensemble`.
    damping_reading : str
        As :func:`benchmark_problem`.

    Returns
    -------
    dict
        ``ensemble`` (:class:`cfs_support.identification.FitEnsemble`),
        ``noise_floor`` (error of the exact model), ``problem`` and
        ``unperturbed``: member 0, the run from the thesis's own start,
        summarised as :func:`run_benchmark` does (the same run as
        ``run_benchmark(name, 'thesis', max_iter)``, not computed twice).
    """
    P = benchmark_problem(name, damping_reading=damping_reading)
    ens: FitEnsemble = fit_thesis_ensemble(P["omega"], P["H"], P["initial"], n_starts=n_starts,
                                           perturbation=perturbation, seed=seed, normalize_input=0,
                                           n_jobs=n_jobs, progress=progress, residual="none", max_iter=max_iter)
    return {"ensemble": ens, "noise_floor": total_error(P["exact"], P["omega"], P["H"]), "problem": P,
            "unperturbed": _summary(ens.results[0], P)}
