# %% [markdown]
# # Chapter 3 — Identification of the Caltech Flexible Structure
#
# Chapter 3 of the thesis identifies a MIMO modal model of the Caltech
# Flexible Structure (CFS) from measured frequency response functions.  The
# inertance from input $j$ to output $i$ at frequency $\omega_k$ is modelled as
# a sum of $M$ classically damped modes plus a quasi-static residual (eq. 3.1),
#
# $$
# T_{ij}(\omega_k) = \sum_{m=1}^{M}
#   \frac{c_i^{(m)} b_j^{(m)} (-\omega_k^2)}{(f_m^2-\omega_k^2) + 2\sqrt{-1} f_m\zeta_m\omega_k}
#   + b_j^r c_i^r ,
# $$
#
# and the parameters are chosen to drive every channel error
# $f_{ij} = \sum_k |T_{ij}(\omega_k) - \gamma_{ij}(\omega_k)|^2$ (eq. 3.5) to its
# minimum.  The thesis's own algorithm (3.2) alternates two vector Newton steps
# with the Moore–Penrose pseudo-inverse, $x_{\nu+1} = x_\nu - [\nabla F(x_\nu)]^\dagger F(x_\nu)$
# (eq. 3.9), with one vector steepest-descent step (eq. 3.12), each followed by a
# line minimisation of $\|F\|_1$.  This page runs that algorithm **as written**
# (`cfs_support.identification.fit_thesis`) beside **our best method**
# (`fit_modal`: variable projection on the poles, then Levenberg–Marquardt on all
# parameters, from automatic LSCF initial estimates).
#
# The measured data are simulated: the "hardware" is the truth simulator of
# `cfs_support.truth`, tuned to Table 3.3's experimental column, and the
# "experiment" (`cfs_support.experiment`) excites it, adds sensor noise and
# divides FFTs.  The identification code never sees the truth; the notebook uses
# it only to simulate measurements and to print **labelled truth references**.

# %% parameters
# run profile and output
profile = "full"
results_dir = "../results"
# measured data and model order (3.4, 3.5.2)
frf_file = "../data/cfs_frf_full.uff"    # measured UFF-58 FRF set (a user's own file works too)
sample_rate_hz = 200.0                  # D/A and A/D rate of the experiment (3.5.1): zero-order hold
proof_mass_inputs = (3, 4, 5)           # inputs with proof-mass actuator dynamics (3.4.2), 0-based
n_modes = 9
# fits (3.2.4, 3.5.2)
freq_bounds = 0.2                       # relative limits on the frequencies during the fits (3.2.4)
fit_band = (3.0, 45.0)                  # rad/s, the band of the nine modes
freq_stride = 1                         # use every n-th frequency of the file in the 36-channel fits
# benchmark tests of the thesis algorithm (3.3)
thesis_iter_benchmark = 150             # Tables 3.1 / 3.2: 150 iterations, as in the thesis
thesis_iter_long = 600                  # Table 3.2: a longer run of the faithful algorithm (0: skip)
thesis_ensemble_size = 15               # Table 3.2: starts perturbed at 1e-12 (the 150-iteration result is chaotic)
thesis_ensemble_jobs = 1                # joblib workers for the ensemble
# 36-channel comparisons and closely spaced modes (3.5.2, 3.5.4)
compare_no_hold = True                  # also fit the 36 channels without the hold model
wrong_max_nfev = 200                    # evaluations of the fit with the pair held at 5.6 / 6.1
thesis_iter_staged = (100, 50, 100)     # staged 3.5.2 procedure: SIMO, restricted MIMO, full MIMO
thesis_iter_pair = 60                   # 3.5.4: iterations after moving one mode to 6.1 rad/s
wrong_pair = (5.6, 6.1)                 # 3.5.4: the first (wrong) guess of the first two modes
# excitation studies (3.5.1)
excitation_inputs = ["vc1", "pm1"]      # truth inputs used in the excitation studies of 3.5.1
long_record = 163.84                    # s, chirp followed by silence (the remedy)
seed = 0                                # random seed of the benchmarks and experiments
# benchmark file and your own data
bench_json = "../benchmarks/results_identification.json"
own_frf_file = ""                       # your own UFF-58 FRF file, identified in "Your own data" ("": skip)
own_n_modes = None                      # modes of your file (None: the stable poles of its diagram)
own_band_hz = None                      # (low, high) Hz band of your file to fit (None: all of it)

# %%
import json
from pathlib import Path

import numpy as np
import matplotlib.pyplot as plt

from cfs_support import identification as idf
from cfs_support import frf_model
from cfs_support.benchmark_problems import run_benchmark, run_benchmark_ensemble
from cfs_support.initial_estimation import initial_estimates
from cfs_support import experiment as ex
from cfs_support.modal import ModalModel
from cfs_support.uff import read_frf_uff
from cfs_support.modal_test import identify_uff, write_results
from cfs_support.plotting import log_frequency_axis, plot_frf_magnitude, plot_frf_phase, plot_rms_sums, show_table
from cfs_support.results import Results, thesis_values
from cfs_support import truth   # ONLY for simulating measurements and labelled truth references

# %% [markdown]
# The results collector, the thesis's printed tables (targets) and one plotting
# helper: data as plusses, models as lines, magnitude over phase.

# %%
res = Results("03_identification", profile)
t31, t32, t33 = thesis_values("table_3_1"), thesis_values("table_3_2"), thesis_values("table_3_3")


def overlay(axes, w_data, data, w_fine, models, title):
    """Data as plusses on its grid, models as lines on a fine grid (magnitude over phase)."""
    plot_frf_magnitude(axes[0], w_data, {"data": data}, styles={"data": {"ls": "none", "marker": "+"}}, title=title)
    plot_frf_phase(axes[1], w_data, {"data": data}, styles={"data": {"ls": "none", "marker": "+"}})
    styles = {"initial": {"ls": ":"}, "best method": {"ls": "--"}}
    plot_frf_magnitude(axes[0], w_fine, models, styles=styles, title=title)
    plot_frf_phase(axes[1], w_fine, models, styles=styles)

# %% [markdown]
# ## 3.3 Benchmark tests of the algorithm
#
# ### Table 3.1 — single input, single output, one mode
#
# A mode at 3 Hz (18.85 rad/s) with 1.6667 % damping and unit gain, started from
# 18.0 rad/s, 14 % damping and gain 0.3.  The *corrupted* set adds normal noise
# of variance 5 % of the peak amplitude to the real and imaginary parts (3.3.1).
# The thesis gives no frequency grid; `benchmark_problem` uses 1/3 Hz steps up to
# 25 Hz, on which the initial error (922.5) is close to the thesis's 916.4.  Both
# methods start from the thesis's initial estimates.

# %%
runs31 = {}
for case in ("uncorrupted", "corrupted"):
    for method in ("thesis", "best"):
        runs31[case, method] = run_benchmark(f"table_3_1_{case}", method, max_iter=thesis_iter_benchmark,
                                                 seed=seed)
P31 = {case: runs31[case, "thesis"]["problem"] for case in ("uncorrupted", "corrupted")}

# %% [markdown]
# The table: thesis columns (printed targets) beside the two runs here.

# %%
def siso_values(run):
    m = run["model"]
    return [m.f[0], 100 * m.zeta[0], m.c[0, 0] * m.b[0, 0]]


# %%
rows = []
names = ["frequency (rad/s)", "damping (%)", "gain"]
ex31 = [t31["exact"]["freq"], 100 * t31["exact"]["damping"], t31["exact"]["gain"]]
in31 = [t31["initial"]["freq"], 100 * t31["initial"]["damping"], t31["initial"]["gain"]]
for k, name in enumerate(names):
    key = ("freq", "damping", "gain")[k]
    scale = 100 if key == "damping" else 1
    rows.append([name, ex31[k], in31[k],
                 scale * t31["uncorrupted"][key], siso_values(runs31["uncorrupted", "thesis"])[k],
                 siso_values(runs31["uncorrupted", "best"])[k],
                 scale * t31["corrupted"][key], siso_values(runs31["corrupted", "thesis"])[k],
                 siso_values(runs31["corrupted", "best"])[k]])

# %%
for label, key, thesis_key in (("initial error", "initial_error", "initial_error"),
                               ("final error", "final_error", "final_error"),
                               ("minimum possible (error of the exact model)", "noise_floor", "minimum_error")):
    rows.append([label, "", ""] + [v for case in ("uncorrupted", "corrupted") for v in
                                    (t31[case][thesis_key], runs31[case, "thesis"][key], runs31[case, "best"][key])])
rows.append(["iterations", "", ""] + [v for case in ("uncorrupted", "corrupted") for v in
                                       (t31[case]["iterations"], runs31[case, "thesis"]["iterations"],
                                        runs31[case, "best"]["iterations"])])
rows.append(["wall time (s, this machine; not a claim)", "", ""] + [
    v for case in ("uncorrupted", "corrupted") for v in
    (f"{t31[case]['time_s']} (SPARCstation 1)", f"{runs31[case, 'thesis']['wall_time']:.2f}",
     f"{runs31[case, 'best']['wall_time']:.2f}")])

# %%
show_table(rows, ["variable", "exact", "initial", "uncorr.: thesis", "uncorr.: thesis alg. (here)",
                  "uncorr.: best method", "corr.: thesis", "corr.: thesis alg. (here)", "corr.: best method"],
           caption="Table 3.1 — thesis columns are the printed values (targets); 'here' columns are computed")

# %% [markdown]
# The faithful algorithm behaves as the thesis describes: it converges from the
# poor start, with the damping and gain ending slightly high after 150
# iterations (the thesis: 1.714 % and 1.028).  On the corrupted set it ends
# close to the error of the exact model (the noise floor), as the thesis's
# 237.69 does against 228.7.  The best method reaches the exact parameters on
# the uncorrupted set and an error *below* the noise floor on the corrupted one
# (it fits part of the noise).

# %%
th_u, th_c = runs31["uncorrupted", "thesis"]["model"], runs31["corrupted", "thesis"]["model"]
res.claim("table_3_1.uncorrupted.freq", th_u.f[0], thesis=t31["uncorrupted"]["freq"], tol=1e-3,
          note="faithful thesis algorithm, 150 iterations, from the thesis's initial estimates")
res.claim("table_3_1.uncorrupted.damping", th_u.zeta[0], thesis=t31["uncorrupted"]["damping"], tol=0.15,
          note="faithful algorithm; like the thesis it ends slightly above the exact 1.6667 % (grid differs)")
res.claim("table_3_1.uncorrupted.gain", th_u.c[0, 0] * th_u.b[0, 0], thesis=t31["uncorrupted"]["gain"], tol=0.1,
          note="faithful algorithm; ends slightly above the exact 1.0, as in the thesis")
res.claim("table_3_1.corrupted.freq", th_c.f[0], thesis=t31["corrupted"]["freq"], tol=2e-3,
          note="faithful algorithm; our noise realisation differs from the thesis's")

# %%
res.claim("table_3_1.corrupted.final_over_minimum_error",
          runs31["corrupted", "thesis"]["final_error"] / runs31["corrupted", "thesis"]["noise_floor"],
          thesis=t31["corrupted"]["final_error"] / t31["corrupted"]["minimum_error"], tol=0.05,
          note="final error relative to the error of the exact model (thesis: 237.69 / 228.7)")
bu = runs31["uncorrupted", "best"]["model"]
err_best31 = max(abs(bu.f[0] / P31["uncorrupted"]["exact"].f[0] - 1),
                 abs(bu.zeta[0] / P31["uncorrupted"]["exact"].zeta[0] - 1), abs(bu.c[0, 0] * bu.b[0, 0] - 1))
res.claim("table_3_1.uncorrupted.best_max_rel_err", err_best31, tol=1e-6,
          note="best method: largest relative error of frequency, damping and gain against the exact system")

# %% [markdown]
# Figures 3.1 and 3.2: exact data (plusses), initial estimate (dotted), the
# faithful algorithm's final fit (solid) and the best method (dashed).

# %%
fig, axes = plt.subplots(2, 2, figsize=(11, 6), sharex=True)
for col, case in enumerate(("uncorrupted", "corrupted")):
    P = P31[case]
    wf = np.linspace(P["omega"][0], P["omega"][-1], 1500)
    models = {"initial": P["initial"].frd(wf)[:, 0, 0],
              "thesis algorithm": runs31[case, "thesis"]["model"].frd(wf)[:, 0, 0],
              "best method": runs31[case, "best"]["model"].frd(wf)[:, 0, 0]}
    overlay(axes[:, col], P["omega"], P["H"][:, 0, 0], wf, models, f"Fig. 3.{col + 1} analogue: {case}")
plt.tight_layout()
plt.show()
res.figure_caption("benchmark_sdof_fits")

# %% [markdown]
# ### Table 3.2 — two inputs, two outputs, two modes
#
# The exact system has modes at 18.85 and 37.70 rad/s; the initial output
# weights are $10^{-4}$ and all initial input weights are 1, so several of them
# start with the **wrong sign** (sensor 2, actuator 2 of mode 2).  The damping
# row is printed under "Damping (%)" as 0.010 (exact) and 0.100 (initial); we read
# the printed numbers as fractions ($\zeta$ = 1 %), the reading under which the
# thesis's own algorithm ends near the thesis's final column (see
# `thesis_benchmarks`).  Weights are normalised to actuator-1 weights of 1, as in
# the table.

# %%
out32 = run_benchmark_ensemble("table_3_2", thesis_ensemble_size, thesis_iter_benchmark, seed=seed,
                               n_jobs=thesis_ensemble_jobs)
ens32 = out32["ensemble"]
# the single thesis-algorithm run of the tables is the ensemble's member 1, from the thesis's own start
runs32 = {"thesis": out32["unperturbed"], "best": run_benchmark("table_3_2", "best", max_iter=thesis_iter_benchmark)}
if thesis_iter_long:
    runs32["thesis_long"] = run_benchmark("table_3_2", "thesis", max_iter=thesis_iter_long)
P32 = runs32["thesis"]["problem"]

# %% [markdown]
# The table: exact, initial and final columns of the thesis (targets) beside the runs here.

# %%
def table32_values(model):
    return {"sensor1": model.c[0], "sensor2": model.c[1], "actuator1": model.b[:, 0],
            "actuator2": model.b[:, 1], "freq": model.f, "damping": model.zeta}


exact32 = {"sensor1": t32["exact"]["sensor1"], "sensor2": t32["exact"]["sensor2"],
           "actuator1": t32["exact"]["actuator1"], "actuator2": t32["exact"]["actuator2"],
           "freq": t32["exact"]["freq"], "damping": t32["exact"]["damping_percent"]}
vals = {m: table32_values(runs32[m]["model"]) for m in runs32}

# %%
rows = []
for key in exact32:
    thesis_key = "damping_percent" if key == "damping" else key
    for mode in range(2):
        rows.append([f"{key} (mode {mode + 1})", exact32[key][mode], t32["initial"][thesis_key][mode],
                     t32["final"][thesis_key][mode]] + [vals[m][key][mode] for m in runs32])
show_table(rows, ["variable", "exact (thesis)", "initial (thesis)", "final (thesis)",
                  f"thesis algorithm, {thesis_iter_benchmark} it. (here)", "best method (here)"]
           + ([f"thesis algorithm, {thesis_iter_long} it. (here)"] if thesis_iter_long else []),
           caption="Table 3.2 — damping shown as printed in the thesis (read as a fraction of critical)")

# %%
show_table([[m, runs32[m]["initial_error"], runs32[m]["final_error"], runs32[m]["iterations"],
             f"{runs32[m]['wall_time']:.2f}"] for m in runs32],
           ["method", "initial error", "final error", "iterations", "wall time (s, not a claim)"],
           caption="Table 3.2 runs (thesis: 150 iterations, about 150 s on a SPARCstation 1)")

# %% [markdown]
# **The faithful algorithm's 150-iteration result is chaotic.**  Its end point
# after 150 iterations depends on the last bits of the arithmetic: started from
# the thesis's estimates perturbed by one part in $10^{12}$, or run with another
# CPU's BLAS kernels, it ends at visibly different weights (the single run in
# the table above is one such draw).  So the thesis's algorithm is run from an
# ensemble of such starts (`run_benchmark_ensemble`; member 1 is the
# unperturbed start), and the "final" claims below score the ensemble
# **median** against the thesis's final column; the table shows the spread.
# The claims record the verdict (is the median within the tolerance?): the
# median of 15 draws is itself a sample statistic whose fourth digit moves
# with the kernel, so its numbers are in each claim's note and in this table.

# %%
final32 = t32["final"]
names32 = [("sensor 1, mode 1", "c", (0, 0), final32["sensor1"][0]), ("sensor 2, mode 1", "c", (1, 0), final32["sensor2"][0]),
           ("sensor 2, mode 2", "c", (1, 1), final32["sensor2"][1]), ("actuator 2, mode 1", "b", (0, 1), final32["actuator2"][0]),
           ("actuator 2, mode 2", "b", (1, 1), final32["actuator2"][1]), ("frequency 1 (rad/s)", "f", (0,), final32["freq"][0]),
           ("frequency 2 (rad/s)", "f", (1,), final32["freq"][1]), ("damping 1", "zeta", (0,), final32["damping_percent"][0]),
           ("final error", "final_error", (), "")]
rows = ens32.spread_rows([e[:3] for e in names32])
show_table([[r[0], e[3]] + r[1:] for r, e in zip(rows, names32)],
           ["quantity", "thesis final", "median", "q25", "q75", "min", "max", "unperturbed start"],
           caption=f"Table 3.2, faithful algorithm after {thesis_iter_benchmark} iterations: spread over "
                   f"{ens32.n_members} starts perturbed at {ens32.perturbation:g} (relative)")

# %% [markdown]
# The best method recovers every parameter of Table 3.2 to rounding error from
# the thesis's start; the wrong signs and tiny weights do not matter, because
# variable projection eliminates the weights and iterates on the poles only.
# The faithful algorithm, after the thesis's 150 iterations, has both
# frequencies and mode 2's weights, but mode 1's weights and damping are still
# far from the thesis's final column (claim `table_3_2.final.sensor1_mode1`
# does not pass, on the median and on every member); the longer run of the
# full profile moves them closer.  The thesis does not state its frequency
# grid or the details of its line search, which set how fast this algorithm
# moves, so we cannot tell why the thesis got there in 150 iterations.

# %%
ex_model = P32["exact"]
best32 = runs32["best"]["model"]
rel = []
for got, want in ((best32.c, ex_model.c), (best32.b, ex_model.b), (best32.f, ex_model.f), (best32.zeta, ex_model.zeta)):
    rel.append(np.max(np.abs(got - want) / np.abs(want)))
res.claim("table_3_2.best.max_rel_err", max(rel), tol=1e-3,
          note="best method from the thesis's initial estimates (wrong-sign weights): largest relative error "
               "over all weights, frequencies and dampings (thesis final: 6.6 % on sensor 1 mode 1)")
res.claim("table_3_2.best.sensor1_mode1", best32.c[0, 0], thesis=t32["exact"]["sensor1"][0], tol=1e-3,
          note="best method against the EXACT value printed in Table 3.2")

# %%
th32 = runs32["thesis"]["model"]                      # the unperturbed run (one draw), for the figures
# verdicts on the ensemble median (kernel-independent); the median itself is a sample statistic that moves
# with the kernel in its 4th digit, so its numbers go to the note and the spread table, not the claim value
for cid, q, idx, want, tol in (("sensor1_mode1", "c", (0, 0), final32["sensor1"][0], 0.1),
                               ("actuator2_mode2", "b", (1, 1), final32["actuator2"][1], 0.15),
                               ("freq_1", "f", (0,), final32["freq"][0], 1e-3), ("freq_2", "f", (1,), final32["freq"][1], 1e-3)):
    st = {k: ens32.statistics[q][k][idx] for k in ("median", "q25", "q75", "min", "max")}
    res.claim(f"table_3_2.final.{cid}", bool(abs(st["median"] / want - 1) <= tol), thesis=want, tol=tol,
              note=f"True if the median of the faithful algorithm (150 iterations) over {ens32.n_members} starts "
                   f"perturbed at 1e-12 is within tol of the thesis's final value: median {st['median']:.5g} (IQR "
                   f"{st['q25']:.5g} to {st['q75']:.5g}, range {st['min']:.5g} to {st['max']:.5g}); one run is chaotic")
res.claim("table_3_2.final.sensor2_sign_corrected", bool(np.all(ens32.samples["c"][:, 1, :] < 0)),
          note="the faithful algorithm corrected the wrong initial sign of sensor 2, in every ensemble member")

# %% [markdown]
# Figures 3.3–3.6: the four channels (channel 1 = sensor 1 / actuator 1,
# 2 = sensor 2 / actuator 1, 3 = sensor 1 / actuator 2, 4 = sensor 2 / actuator 2).
# The initial estimates are far too small and too damped; on channel 2 their
# phase is off by $\pi$.

# %%
w = P32["omega"]
wf = np.linspace(w[0], w[-1], 1500)
fig, axes = plt.subplots(2, 4, figsize=(15, 6), sharex=True)
for k, (i, j) in enumerate(((0, 0), (1, 0), (0, 1), (1, 1))):
    models = {"initial": P32["initial"].frd(wf)[:, i, j], "thesis algorithm": th32.frd(wf)[:, i, j],
              "best method": best32.frd(wf)[:, i, j]}
    overlay(axes[:, k], w, P32["H"][:, i, j], wf, models, f"Fig. 3.{k + 3} analogue: channel {k + 1}")
plt.tight_layout()
plt.show()
res.figure_caption("benchmark_mimo_fits")

# %% [markdown]
# ## 3.5.1 Excitation
#
# The structure was excited by an amplitude-modulated exponential sine sweep from
# 0.2 to 20 Hz (eq. 3.13),
#
# $$
# u(t) = \sin^2\!\Big(\frac{t\pi}{T}\Big)\,
#        \sin\!\Big(\int_0^t \omega_i\, e^{\frac{\tau}{T}\ln(\omega_f/\omega_i)}\,d\tau\Big),
# $$
#
# for $T$ = 40.96 s at 200 Hz.  It starts and ends at zero (no window is needed)
# and its Fourier transform is smooth in amplitude and phase (Fig. 3.8).

# %%
t_c, u_c = ex.chirp()
w_c, U_c = ex.chirp_spectrum()
fig, axes = plt.subplots(1, 3, figsize=(15, 3.6))
axes[0].plot(t_c, u_c, lw=0.4)
axes[0].set(xlabel="time (s)", ylabel="excitation", title="eq. 3.13 chirp, 0.2–20 Hz, T = 40.96 s")
plot_frf_magnitude(axes[1], w_c, {"|U|": U_c}, title="Fig. 3.8 analogue: Fourier transform of the chirp")
log_frequency_axis(axes[1])
axes[2].plot(w_c, np.unwrap(np.angle(U_c)) / (2 * np.pi))
axes[2].set(xlabel="frequency (rad/s)", ylabel="unwrapped phase (cycles)",
            title="phase of the chirp's transform: smooth", xlim=(0, 130))
axes[2].grid(True, alpha=0.3)
plt.tight_layout()
plt.show()
res.figure_caption("chirp_spectrum")

# %% [markdown]
# **Chirp versus pseudo-random excitation.**  The thesis found the pseudo-random
# signal as good in amplitude but "of lesser smoothness" in phase.  Both signals
# (same RMS, same 40.96 s record applied from rest, 1 % sensor noise, three
# averages) are applied to the truth and the measured FRFs compared with the exact
# sampled-data FRF.  *Phase roughness* is the RMS of the bin-to-bin change of
# the phase slope (radians).

# %%
sys_truth = truth.cfs_truth()
cmp_ = ex.excitation_comparison(sys_truth, inputs=excitation_inputs, rng=seed)
show_table([[k, cmp_[k]["phase_roughness"], cmp_[k]["rms_phase_error_deg"], cmp_[k]["rms_error"]]
            for k in ("chirp", "pseudo_random")] + [["exact FRF (truth)", cmp_["exact_phase_roughness"], 0.0, 0.0]],
           ["excitation", "phase roughness (rad)", "RMS phase error (deg)", "RMS error / channel peak"],
           caption=f"3.5.1 excitation comparison on the truth (inputs {', '.join(excitation_inputs)})")
res.claim("fig_3_8.excitation.chirp_phase_smoother",
          bool(cmp_["chirp"]["phase_roughness"] < cmp_["pseudo_random"]["phase_roughness"]),
          note="chirp vs pseudo-random on the truth, 40.96 s record: the chirp gives the smoother phase (3.5.1)")

# %% [markdown]
# **Record length.**  With the thesis's 40.96 s record the lightly damped first
# modes ($1/(\zeta\omega) \approx$ 15 s) have not decayed when the record ends,
# which biases the FRF near them.  The data used below were measured with the
# remedy: the chirp followed by silence up to a longer record, the FRF kept on
# the 40.96 s grid.  Both noise-free experiments are compared with the exact
# sampled-data FRF of the truth, near the first pair (4–7.5 rad/s).

# %%
bias = ex.record_length_bias(sys_truth, inputs=excitation_inputs, remedy_record=long_record)
show_table([[k, bias[k]["record"], bias[k]["max_rel_error_window"], bias[k]["peak_magnitude_error"],
             bias[k]["max_rel_error_band"]] for k in ("standard", "remedy")],
           ["experiment", "record (s)", "max error near modes 1-2 / channel peak", "peak magnitude error",
            "max error over the band"],
           caption="FRF bias of the plain record vs the chirp followed by silence (noise-free, truth)")
res.claim("fig_3_8.record_length.remedy_bias", bias["remedy"]["max_rel_error_window"], tol=1e-3,
          note=f"chirp + silence to {long_record} s: max |H_est - H_exact| / channel peak near modes 1-2 "
               f"(the plain 40.96 s record: {bias['standard']['max_rel_error_window']:.3g})")
res.claim("fig_3_8.record_length.bias_reduction",
          bias["remedy"]["max_rel_error_window"] / bias["standard"]["max_rel_error_window"], tol=0.01,
          note="bias near modes 1-2 of the chirp + silence relative to that of the plain 40.96 s record")

# %% [markdown]
# ## 3.5.2 Curve fit of the 36-channel data
#
# The measured set is read as an experimenter would, from a universal-file
# (UFF-58) FRF file: three voice coils and three proof-mass actuators to six
# accelerometers.  Set `frf_file` to use your own file (with `proof_mass_inputs`,
# `n_modes`, `fit_band` and `sample_rate_hz` to match it); the comparisons with
# the truth simulator further down (Table 3.3's truth column, the modal
# excitation check) only make sense for the CFS data set.

# %%
omega_all, H_all, input_names, output_names = read_frf_uff(frf_file)
band_sel = np.flatnonzero((omega_all >= fit_band[0]) & (omega_all <= fit_band[1]))
w_band, H_band = omega_all[band_sel], H_all[band_sel]          # for the automatic estimates
w36, H36 = w_band[::freq_stride], H_band[::freq_stride]          # for the fits
print(f"{frf_file}: {H_all.shape[0]} frequencies {omega_all[0]:.3f}-{omega_all[-1]:.2f} rad/s, "
      f"inputs {input_names}, outputs {output_names}")
print(f"initial estimates from all {w_band.size} frequencies in {fit_band} rad/s; "
      f"fits on {w36.size} of them (every {freq_stride}. point)")

# %% [markdown]
# **The measurement model.**  The excitation passes a D/A converter that holds
# each sample (3.4.4), so an FFT-division experiment measures the FRF of the
# *sampled-data* system, which differs from the continuous $T(j\omega)$ of
# eq. 3.1 by the hold's half-sample delay on the modal part (up to a quarter of
# a channel's peak at 40 rad/s).  The fits below compare the model with the data
# as `sampled_frd` sees it (the hold at the known 200 Hz rate), so the
# identified model is the continuous-time structure.  This is an addition to the
# thesis; the effect of leaving it out is shown in Table 3.3.
#
# The proof-mass inputs carry the actuator factor of 3.4.2,
# $m_j(-\omega^2)/((\sqrt{-1}\omega+p_1)(\sqrt{-1}\omega+p_2))$; its poles start
# "above the frequency range of interest" (the thesis's first guess) and are
# fitted.  The initial estimates are **automatic** (LSCF stabilisation diagram,
# linear least squares for the residues, rank-one split): no hand tuning.  As in
# 3.2.4, the frequencies are limited to ±20 % of their estimates during the fit.

# %%
est, est_info = initial_estimates(w_band, H_band, n_modes, actuator_inputs=proof_mass_inputs,
                                      hold_fs=sample_rate_hz, allow_unstable=True, return_info=True)
best = idf.fit_modal(w36, H36, initial=est, fit_actuator_poles=True, hold_fs=sample_rate_hz,
                     freq_bounds=freq_bounds, progress=False)
model = best.model
print("automatic initial frequencies (rad/s):", np.round(np.sort(est.f), 4))
print(best.report())
print("identified proof-mass actuator poles (rad/s):", np.round(np.sort(model.actuator_poles.real, axis=1), 2).tolist())

# %% [markdown]
# For comparison, the same best method **without** the hold model, and the
# thesis's **staged procedure** of 3.5.2 with the faithful algorithm: a SIMO fit
# on voice coil 1, then the other inputs' weights alone (restricted MIMO), then all
# parameters (full MIMO), started from the same automatic estimates (the thesis
# started from hand-tuned ones and "helped the iteration"; iterations per stage:
# the `thesis_iter_staged` parameter, fewer in the quick profile).

# %%
plain = (idf.fit_modal(w36, H36, initial=est, fit_actuator_poles=True, freq_bounds=freq_bounds, progress=False)
         if compare_no_hold else None)
staged = idf.fit_staged(w36, H36, est, method="thesis", max_iter=thesis_iter_staged, hold_fs=sample_rate_hz,
                        progress=False)
if plain is not None:
    print(plain.report())
print(staged.report())
print("iterations per stage:", {k: r.n_iter for k, r in staged.info["stages"].items()})

# %% [markdown]
# Without the hold model the same method loses the pair and misplaces the
# dampings (second table below): the half-sample delay of the hold rotates each
# mode's residue, which real modal weights cannot represent.  The staged
# thesis procedure, with the iterations affordable here, improves the error but
# is still far from the best method's fit.
#
# ### Table 3.3 — identified and finite element frequencies and dampings
#
# The FEM columns are **quoted from the thesis**; "truth" is the simulator's
# modal data (tuned to the thesis's experimental column, so the two agree);
# "identified" is our best method on the measured data.  Errors are relative to
# the truth.

# %%
mp = truth.modal_properties()
f_truth, z_truth = np.asarray(mp["omega"]), np.asarray(mp["zeta"])
ident_models = {"best": model.sorted(), "thesis staged": staged.model.sorted()}
if plain is not None:
    ident_models["best, no hold model"] = plain.model.sorted()

# %%
rows = []
for m in range(n_modes):
    fm, zm = ident_models["best"].f[m], ident_models["best"].zeta[m]
    rows.append([m + 1, t33["nastran"][m], t33["abaqus"][m], t33["experimental"]["freq"][m], f_truth[m], fm,
                 abs(fm / f_truth[m] - 1), 100 * t33["experimental"]["zeta"][m], 100 * z_truth[m], 100 * zm,
                 abs(zm / z_truth[m] - 1), mp["shape"][m]])
show_table(rows, ["mode", "NASTRAN (quoted)", "ABAQUS (quoted)", "thesis exp. freq", "truth freq (simulator)",
                  "identified freq", "freq rel. err", "thesis ζ (%)", "truth ζ (%)", "identified ζ (%)",
                  "ζ rel. err", "shape (truth)"],
           caption="Table 3.3 — FEM and thesis experimental columns quoted; identified = best method")

# %% [markdown]
# The same errors, largest over the nine modes, for each of the three fits.

# %%
rows = []
for name, mdl in ident_models.items():
    rows.append([name, np.max(np.abs(mdl.f / f_truth - 1)), np.max(np.abs(mdl.zeta / z_truth - 1)),
                 frf_model.total_error(mdl, w36, H36, hold_fs=sample_rate_hz)])
show_table(rows, ["fit", "max freq rel. err", "max ζ rel. err", "error ||F||_1 (hold model)"],
           caption="All nine modes: best method, best method without the hold model, thesis staged procedure")

# %%
fb, zb = ident_models["best"].f, ident_models["best"].zeta
for m in range(n_modes):
    res.claim(f"table_3_3.identified.freq_{m + 1}", fb[m], thesis=t33["experimental"]["freq"][m], tol=5e-4,
              note="best method on the measured 36-channel data (truth = thesis experimental column)")
    res.claim(f"table_3_3.identified.zeta_{m + 1}", zb[m], thesis=t33["experimental"]["zeta"][m], tol=0.03,
              note="best method; relative tolerance 3 %")
sep = f_truth[1] - f_truth[0]
separated = bool(fb[1] - fb[0] > 0.5 * sep and abs(fb[0] - f_truth[0]) < 0.25 * sep
                 and abs(fb[1] - f_truth[1]) < 0.25 * sep)
res.claim("table_3_3.identified.pair_separated", separated,
          note="modes 1 and 2 (5.557 / 5.602 rad/s, less than one 40.96 s bin apart) come out as two modes, "
               "each within a quarter of the separation of its truth value")

# %% [markdown]
# ### Figures 3.9 and 3.10 — data and model
#
# RMS sums over all 36 channels of the data, the identified model (as measured
# through the hold) and the error.  The rise with frequency comes from the
# proof-mass actuators, which track commanded displacements.

# %%
T36 = frf_model.sampled_frd(model, w36, sample_rate_hz)
wf = np.linspace(w36[0], w36[-1], 3000)
fig, ax = plt.subplots(figsize=(9, 4))
plot_rms_sums(ax, w36, {"data": H36, "model": T36, "error": H36 - T36},
              styles={"data": {"ls": "--"}, "error": {"ls": ":"}},
              title="Fig. 3.9 analogue: RMS responses of structure, model and error (36 channels)")
plt.show()
res.figure_caption("cfs_rms_fit")
fig, axes = plt.subplots(1, 2, figsize=(13, 4))
i_acc, j_vc = 0, 0
overlay(axes, w36, H36[:, i_acc, j_vc], wf, {"model": frf_model.sampled_frd(model, wf, sample_rate_hz)[:, i_acc, j_vc]},
        f"Fig. 3.10 analogue: {input_names[j_vc]} to {output_names[i_acc]}")
plt.tight_layout()
plt.show()
res.figure_caption("cfs_channel_fit")

# %% [markdown]
# ## 3.5.4 Closely spaced modes
#
# The thesis first believed in modes at 5.6 and 6.1 rad/s (a large bump at 5.6
# and a small one at 6.1).  Some channels then fit well, others do not
# (Fig. 3.11); with two modes near 5.6 rad/s all channels fit (Fig. 3.12).  Here
# the "wrong" model is the best method run with the first two frequencies **held**
# at 5.6 and 6.1 rad/s (`wrong_pair`), everything else free (left free, the
# frequency returns to the pair, see the robustness check below); the right
# model is the fit above, started automatically with two modes near 5.6 rad/s.
# The table gives, per channel, the error in the 5–6.5 rad/s window relative to
# the channel's data energy there.

# %%
start_wrong = ModalModel(f=np.r_[wrong_pair, est.sorted().f[2:]], zeta=est.sorted().zeta, c=est.sorted().c,
                         b=est.sorted().b, residual=est.residual, actuator_inputs=est.actuator_inputs,
                         actuator_gain=est.actuator_gain, actuator_poles=model.actuator_poles)
hold_f = np.ones(n_modes, bool)
hold_f[:2] = False
wrong = idf.fit_modal(w36, H36, initial=start_wrong, free={"f": hold_f}, hold_fs=sample_rate_hz,
                      max_nfev=wrong_max_nfev, progress=False).model
e_wrong, e_right = (frf_model.window_relative_errors(mdl, w36, H36, (5.0, 6.5), hold_fs=sample_rate_hz)
                    for mdl in (wrong, model))

# %%
rows = [[f"{output_names[i]}/{input_names[j]}", e_wrong[i, j], e_right[i, j]]
        for i in range(len(output_names)) for j in range(len(input_names))]
show_table(rows, ["channel", f"rel. error, pair at {wrong_pair}", "rel. error, pair at "
                  f"{model.sorted().f[0]:.3f}/{model.sorted().f[1]:.3f}"],
           caption="Per-channel error near the first pair (5–6.5 rad/s)")

# %%
fail = e_wrong > 0.1
print(f"channels with > 10 % error with the pair at {wrong_pair}: {int(fail.sum())} of {fail.size}; "
      f"with the identified pair: {int((e_right > 0.1).sum())}")
res.claim("fig_3_11.wrong_pair.some_channels_fail", bool(0 < fail.sum() < fail.size),
          note=f"with the pair held at 5.6 / 6.1 rad/s, {int(fail.sum())} of {fail.size} channels have > 10 % "
               "window error and the others fit (thesis: some channels fit like Channel 3, others like Channel 2)")
res.claim("fig_3_12.right_pair.max_window_error", float(e_right.max()), tol=0.1,
          note="largest per-channel window error (5-6.5 rad/s) of the identified model")

# %% [markdown]
# Figures 3.11 and 3.12: the channel that fails worst with the wrong pair and the
# channel it fits best, under both models.

# %%
i2, j2 = np.unravel_index(np.argmax(e_wrong), e_wrong.shape)
i3, j3 = np.unravel_index(np.argmin(e_wrong), e_wrong.shape)
view = (w36 >= 4.5) & (w36 <= 7.0)
wf = np.linspace(4.5, 7.0, 500)
fig, axes = plt.subplots(2, 4, figsize=(15, 6), sharex=True)
for col, (mdl, label) in enumerate(((wrong, "Fig. 3.11 analogue (pair 5.6/6.1)"),
                                    (model, "Fig. 3.12 analogue (identified pair)"))):
    Tm = frf_model.sampled_frd(mdl, wf, sample_rate_hz)
    for k, (i, j) in enumerate(((i2, j2), (i3, j3))):
        overlay(axes[:, 2 * col + k], w36[view], H36[view][:, i, j], wf, {"model": Tm[:, i, j]},
                f"{label}\n{output_names[i]}/{input_names[j]}")
plt.tight_layout()
plt.show()
res.figure_caption("close_pair_fits")

# %% [markdown]
# **Robustness (3.5.4).**  "The frequency of one of these modes was moved back
# to 6.1 rad/s.  After a few iterations, the frequency moved back to about
# 5.60 rad/s."  Both algorithms are started from the identified model with its
# second mode displaced to 6.1 rad/s, on all frequencies of the band.

# %%
displaced = model.sorted()
f_disp = displaced.f.copy()
f_disp[1] = wrong_pair[1]
displaced = ModalModel(f=f_disp, zeta=displaced.zeta, c=displaced.c, b=displaced.b, residual=displaced.residual,
                       actuator_inputs=displaced.actuator_inputs, actuator_gain=displaced.actuator_gain,
                       actuator_poles=displaced.actuator_poles)
back_thesis = idf.fit_thesis(w_band, H_band, displaced, max_iter=thesis_iter_pair, hold_fs=sample_rate_hz,
                             progress=False)
back_best = idf.fit_modal(w_band, H_band, initial=displaced, fit_actuator_poles=True, hold_fs=sample_rate_hz,
                          freq_bounds=freq_bounds, progress=False)

# %%
rows = [[name, r.model.sorted().f[0], r.model.sorted().f[1], r.n_iter]
        for name, r in (("thesis algorithm", back_thesis), ("best method", back_best))]
show_table(rows, ["method", "mode 1 (rad/s)", "mode 2 (rad/s)", "iterations"],
           caption=f"Started with mode 2 at {wrong_pair[1]} rad/s")
res.claim("fig_3_12.robustness.best_freq_2", back_best.model.sorted().f[1],
          thesis=t33["experimental"]["freq"][1], tol=5e-4,
          note="best method started with mode 2 at 6.1 rad/s returns to the pair")
res.claim("fig_3_12.robustness.thesis_freq_2", back_thesis.model.sorted().f[1],
          thesis=t33["experimental"]["freq"][1], tol=0.02,
          note=f"faithful algorithm after {thesis_iter_pair} iterations from mode 2 at 6.1 rad/s "
               "(thesis: 'moved back to about 5.60 rad/s')")

# %% [markdown]
# Our method returns to the pair.  The faithful algorithm needs many more
# iterations: with 36 channel errors and about 140 parameters its minimum-norm
# Newton step spreads each correction over all the weights, and the
# steepest-descent steps are short.  It nevertheless moves back to about
# 5.60 rad/s within a few iterations, as the thesis reports.  (On every second
# frequency only, it stalls near 6 rad/s: the sparser data leave the lightly
# damped pair resolved by fewer points.)

# %% [markdown]
# **Modal excitation.**  The identified input weights of the pair give
# voice-coil force ratios that excite one mode and not the other: with $B$ the
# $2\times3$ matrix of voice-coil weights of modes 1 and 2, the columns of its
# pseudo-inverse $B^\dagger$ are the ratios.  The truth is driven by these
# sinusoids at the identified frequency of each mode; the steady-state modal
# coordinates are computed from the **truth's** mass-normalised mode shapes
# (labelled truth).  The purity is the other mode's modal amplitude divided by the
# driven mode's.  For contrast: the weights of the wrong (5.6 / 6.1) model, and
# voice coil 1 alone.

# %%
M_truth = truth.cfs_truth_matrices()[0]
Phi = np.asarray(mp["Phi"])
vc = [k for k, nm in enumerate(input_names) if nm.startswith("vc")] or [0, 1, 2]


def modal_ratio(weights_vc, omega, target):
    """Other / target modal amplitude of the truth driven by the voice coils (labelled truth)."""
    return ex.modal_excitation_purity(sys_truth, omega, weights_vc, Phi, M_truth, target, 1 - target,
                                      inputs=[f"vc{k + 1}" for k in range(3)])

# %% [markdown]
# The force ratios of both models' pairs, and voice coil 1 alone, on the truth.

# %%
rows, purity = [], {}
for name, mdl in (("identified pair", model.sorted()), ("wrong pair (5.6 / 6.1)", wrong.sorted())):
    U = ex.modal_force_ratios(mdl.b, 2, vc[:3])
    for m in range(2):
        r = modal_ratio(U[:, m], mdl.f[m], m)
        purity[name, m] = r
        rows.append([name, f"mode {m + 1}", mdl.f[m], np.round(U[:, m] / np.max(np.abs(U[:, m])), 4).tolist(), r])
for m in range(2):
    rows.append(["voice coil 1 alone", f"mode {m + 1}", model.sorted().f[m], [1.0, 0.0, 0.0],
                 modal_ratio(np.array([1.0, 0.0, 0.0]), model.sorted().f[m], m)])
show_table(rows, ["input weights from", "target", "drive freq (rad/s)", "vc1:vc2:vc3", "other / target modal amplitude (truth)"],
           caption="Modal excitation check on the truth (steady state)")

# %%
for m in range(2):
    res.claim(f"fig_3_12.modal_excitation.mode{m + 1}_purity", purity["identified pair", m], tol=0.01,
              note="truth driven by pinv(identified voice-coil weights of modes 1-2) at the identified "
                   "frequency: other mode's / target mode's modal amplitude (truth modal coordinates)")

# %% [markdown]
# ## Benchmark: thesis algorithm, best method and sdypy-EMA
#
# ```{note}
# The table below is **read from** `benchmarks/results_identification.json`, a
# benchmark result produced by the command
# `.venv/bin/python benchmarks/bench_identification.py` (date in the file).  It
# is **not** computed in this notebook run and no claim is made from it.
# ```

# %%
bench_path = Path(bench_json)
if bench_path.exists():
    bench = json.loads(bench_path.read_text())
    print(f"benchmark produced {bench['date']} by `{bench['command']}`")
    print(bench.get("setup", ""))
    show_table([[r["method"], r["max_freq_rel_err"], r["max_zeta_rel_err"], r["pair_separated"],
                 r["wall_time_s"], r["seeds_max_freq_rel_err"], r["seeds_max_zeta_rel_err"],
                 r["seeds_pair_separated"]] for r in bench["rows"]],
               ["method", "max freq rel. err (file data)", "max ζ rel. err", "pair separated", "wall time (s)",
                "10 seeds: worst freq err", "10 seeds: worst ζ err", "10 seeds: pair separated"],
               caption="Benchmark result (from the JSON file, not this run)")
else:
    print(f"{bench_path} not found: run `.venv/bin/python benchmarks/bench_identification.py`")

# %% [markdown]
# ## Your own data
#
# The same automatic path on your own UFF-58 FRF file (parameter `own_frf_file`;
# `papermill ... -p own_frf_file my.uff`): stabilisation diagram (with two or more
# inputs the poly-reference LSCF, which separates close modes the inputs excite
# differently), automatic initial estimates, variable projection and
# Levenberg-Marquardt, with the response form and the frequency units read from
# the file's headers.  It is what `python -m cfs_support identify my.uff` runs; the
# model (UFF-55, JSON), the stabilisation diagram, the fit report and the FRF
# overlays go to `results_dir/own_data/`.  No claim is made from it.

# %%
if own_frf_file:
    own = identify_uff(own_frf_file, own_n_modes, band_hz=own_band_hz)
    own_paths = write_results(own, Path(results_dir) / "own_data")
    print(own.report_text())
    print("written:", ", ".join(str(p) for p in own_paths.values()))
else:
    print("own_frf_file not set: nothing to identify")

# %% [markdown]
# ## Claims of this page

# %%
show_table([[c.id, c.thesis, c.value, c.rel_diff, c.passed] for c in res.claims],
           ["claim", "thesis", "computed", "rel. diff", "pass"])
res.write(results_dir);
