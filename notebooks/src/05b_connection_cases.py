# %% [markdown]
# # Chapter 5.5–5.8 — Connecting a second structure to the CFS from identified models
#
# Sections 5.5–5.7 of the thesis test the response-synthesis procedure of
# 5.3 on hardware: a small beam-like structure, "Str2" (two steel masses on
# thin aluminium strips, 1.48 kg), is identified in a test fixture, a known
# mass is attached to each structure to find the modal weights, and the
# identified models are connected by the LFT of Fig. 4.13 to predict the
# Caltech Flexible Structure (CFS, "the LSS") with Str2 bolted to the centre
# of its bottom plate.  The prediction is then compared with the response
# measured on the joined hardware.
#
# Here the hardware is simulated (`cfs_support.truth`, `cfs_support.str2`:
# used **only** to produce measurements and clearly labelled truth
# references), and everything on the estimation side goes through
# `cfs_support.identification` and `cfs_support.connection`, which never see
# the simulators.  Three fixtures are compared: the thesis's Case 1 (o-ring
# flexure, exciter at mass #2, suspension wire), Case 2 (threaded rod at
# mass #1, exciter not rigidly grounded), and a **Case 3** that is not in
# the thesis: the ideal fixture suggested by its Section 5.7 (calibrated
# force and torque at the bolt point, rotation sensed there, no wire).

# %% parameters
# -- run control (injected by the book pipeline)
profile = "full"
results_dir = "../results"
# -- the CFS data and its full identification (5.5)
cfs_files = ("../data/cfs_frf_full.uff", "../data/cfs_frf_massmod_0953.uff")
cfs_geometry_file = "../data/cfs_truth.json"   # known sensor geometry only (positions, axes)
sample_rate_hz = 200.0          # D/A and A/D rate (3.5.1, 5.5.2): zero-order hold
cfs_band = (3.0, 45.0)          # rad/s, fit band of the nine CFS modes
freq_stride = 2                 # every n-th frequency of the UFF files in the CFS fits
cfs_max_nfev = 200              # evaluations of the CFS fit's LM polish
hold_iterations = 3             # alternations of data correction and alpha fit (sampled data)
# -- Str2 in its fixtures and the modification tests (5.5.2-5.5.3)
str2_band = (1.0, 60.0)         # rad/s, fit band of the Str2 case data
lss_mass = 0.953                # kg at the CFS bottom-plate centre (5.5.3)
str2_mass = 0.614               # kg on Str2 (5.5.3)
str2_total_mass = 1.48          # kg, Str2 on the scale (two steel masses and the strips)
# -- the simulated experiments
noise = 0.01                    # relative sensor noise of the simulated experiments
str2_n_avg = 3                  # averages of the Str2 experiments
combined_n_avg = 3              # averages of the joined-system experiment
combined_record = 163.84        # s, record of the joined-system experiment (as the UFF files)
seed = 5                        # seed of all simulated experiments
# -- prediction quality and the a posteriori improvement (5.6)
metric_band = (3.0, 40.0)       # rad/s, band of the prediction-quality metric
improve_max_nfev = 60           # evaluations of the a posteriori improvement (5.6.3)
improve_freeze_below = 1e-3     # decades: a parameter that moves the metric less over its range is not adjusted
# -- Case 3, the fixture of 5.7
case3_n_freq = 250              # stepped-sine frequencies of the Case 3 experiment
lss_inertia = 0.0048            # kg m^2: polar inertia of the 0.953 kg disc (0.2 m diameter) of the Case-3 CFS test

# %%
import json
import time
import warnings

import numpy as np
import matplotlib.pyplot as plt

from cfs_support import assembly as asm
from cfs_support import connection as cn
from cfs_support import frf_model
from cfs_support import identification as idf
from cfs_support import modal_weights as mw
from cfs_support import sampled_modal as sm
from cfs_support import truth     # the simulated hardware: measurements and labelled references only
from cfs_support.experiment import band_select, exact_frf, measure_frf, with_relative_noise
from cfs_support.initial_estimation import initial_estimates
from cfs_support.plotting import log_frequency_axis, plot_frf_magnitude, plot_rms_sums, show_table
from cfs_support.results import Results, rel_norm_diff, thesis_values
from cfs_support.truth import str2
from cfs_support.uff import read_frf_uff

# %%
t_start = time.perf_counter()
res = Results("05b_connection_cases", profile)
t55, t56 = thesis_values("table_5_5"), thesis_values("table_5_6")
rng = np.random.default_rng(seed)
rows_fmt = lambda x: np.round(np.asarray(x, float), 4).tolist()   # noqa: E731

# %% [markdown]
# ## The procedure (5.3)
#
# Each structure gets two experiments.  The **full identification** fits the
# modal model of eq. 5.1, multiplied for a displacement-commanded exciter
# by the actuator term of eq. 5.2 (5.5.2),
#
# $$T_{ij}(\omega_k) = \left[\sum_{m=1}^{M} \frac{c_i^{(m)} b_j^{(m)} (-\omega_k^2)}
#   {(f_m^2 - \omega_k^2) + 2\sqrt{-1} f_m \zeta_m \omega_k} + b_j^r c_i^r \right]
#   \left[\frac{m_j (-\omega_k^2)}{(\sqrt{-1}\omega_k + p_1)(\sqrt{-1}\omega_k + p_2)} \right].$$
#
# The **partial identification** attaches a known mass $\hat m$ at a point
# of known geometry and fits the modal weights $\alpha^{(m)}$ (and a residual
# weight $\alpha^{(r)}$, 5.7) in $b^{(m)}_{\rm attach} = \alpha^{(m)}
# c^{(m)}_{\rm attach}$ so that the mass LFT of Fig. 5.1 reproduces the
# modified structure.  Each structure uses its own test mass as the unit of
# mass (no calibration needed); the weights of Str2 are then multiplied by
# the mass ratio $0.953/0.614$ (5.3.3) so that both models are in the same
# generalised force unit.  Finally the attachment models are connected by
# Fig. 4.13: equal accelerations at the joint, equal and opposite forces.
#
# ## The CFS: full identification from the measured sets
#
# The two UFF-58 files are the CFS measurements of Chapter 3 (nominal) and
# of 5.5.3 (0.953 kg at the bottom-plate centre): sampled-data FRFs through
# the 200 Hz hold, fitted with the hold model (`hold_fs`).  The known sensor
# geometry — the positions and axes of the six accelerometers, read from
# the `sensors` entry of `data/cfs_truth.json` (the only part of that file
# used here: it is what an experimenter knows about their own set-up) —
# gives the artificial sensors at the bottom-plate centre (platform 3):
# accelerometers 4–6 are on the bottom plate, a rigid platform moving in its
# plane, so $x$, $y$ and $\theta$ of its centre follow from their readings
# (`modal_weights.sensor_map_at_point`).

# %%
with open(cfs_geometry_file) as fh:
    sensors = json.load(fh)["sensors"]
S_bc = mw.sensor_map_at_point(sensors, platform=3, point=(0.0, 0.0), directions=("x", "y"))
show_table([[d, *np.round(S_bc[k], 4)] for k, d in enumerate(("x", "y"))],
           ["bottom-centre motion", *[s["name"] for s in sensors]],
           caption="Artificial sensors at the bottom-plate centre from the known accelerometer geometry")

# %% [markdown]
# The nine-mode fit of the nominal set, with the hold model:

# %%
cfs_data = {key: band_select(*read_frf_uff(path)[:2], cfs_band, stride=freq_stride)
            for key, path in zip(("original", "modified"), cfs_files)}
w_cfs = cfs_data["original"][0]
est = initial_estimates(w_cfs, cfs_data["original"][1], 9, actuator_inputs=(3, 4, 5),
                            hold_fs=sample_rate_hz, allow_unstable=True)
cfs_fit = idf.fit_modal(w_cfs, cfs_data["original"][1], initial=est, fit_actuator_poles=True,
                        hold_fs=sample_rate_hz, max_nfev=cfs_max_nfev, progress=False)
cfs = cfs_fit.model
res.claim("sec_5_5.cfs_fit.converged", bool(cfs_fit.converged), note=cfs_fit.message)
res.claim("sec_5_5.cfs_fit.rel_error",
          frf_model.relative_total_error(cfs, w_cfs, cfs_data["original"][1], hold_fs=sample_rate_hz), tol=1e-3,
          note="36-channel fit (sampled-data model) vs the UFF data: sum|E|^2 / sum|H|^2")
print(f"[{time.perf_counter() - t_start:.1f} s] CFS fit: {w_cfs.size} frequencies, modes (rad/s) {np.round(cfs.f, 3)}")

# %% [markdown]
# ## Str2 in its fixtures: full identification (5.5.2, Figs. 5.6–5.7)
#
# The simulated Str2 experiment follows 5.5.2: a chirp (0.1–15 Hz) on the
# displacement command of the exciter's local loop, data at 200 Hz, FFT
# division, and the LVDT response divided out of the accelerometer FRFs, so
# the data are actuator-displacement to acceleration.  Only two
# accelerometers exist, re-oriented for each direction, so each direction
# is a separate experiment and a separate model.  Case 1 (o-ring flexure)
# is fitted without actuator dynamics ("because of the flexure, actuator
# dynamics are not needed", Fig. 5.6), Case 2 (threaded rod) with the
# factor of eq. 5.2 (Fig. 5.7).  The number of modes is what the data in
# 1–60 rad/s support: the two direction-1 pendulum modes for Case 1 (the
# flexible mode is not seen), one mode per direction for Case 2.

# %%
case_spec = {1: {"n_modes": 2, "actuator": ()}, 2: {"n_modes": 1, "actuator": (0,)}}
str2_data = {}
for case in case_spec:
    for d in (1, 2):
        for key, dm in (("original", 0.0), ("modified", str2_mass)):
            w, H, _ = str2.measure_case_frf(case, d, dm, rng=rng, noise=noise, n_avg=str2_n_avg)
            str2_data[case, d, key] = band_select(w, H, str2_band)

# %%
str2_fit = {}
for case, spec in case_spec.items():
    for d in (1, 2):
        w, H = str2_data[case, d, "original"]
        act = spec["actuator"]
        r = idf.fit_modal(w, H, spec["n_modes"], actuator_inputs=act,
                          actuator_poles=[(-150.0, -150.0)] if act else None, fit_actuator_poles=bool(act),
                          allow_unstable=True, progress=False)
        str2_fit[case, d] = r.model
        rel = frf_model.relative_total_error(r.model, w, H)
        res.claim(f"fig_5_{5 + case}.case{case}.d{d}.rel_error", rel, tol=0.1,
                  note="Str2 case fit vs its data (sum|E|^2/sum|H|^2); the data carry 1 % sensor noise, "
                       "cross-axis pick-up of the other direction and fixture modes outside the band")

# %%
fig, axes = plt.subplots(2, 2, figsize=(11, 7))
for row, case in enumerate((1, 2)):
    for col, d in enumerate((1, 2)):
        w, H = str2_data[case, d, "original"]
        plot_frf_magnitude(axes[row, col], w, {"data": H[:, 1, 0], "identified model": str2_fit[case, d].frd(w)[:, 1, 0]},
                           styles={"data": {"ls": "none", "marker": ".", "ms": 3, "color": "0.5"}},
                           title=f"Case {case}, accel. 2, direction {d}")
plt.tight_layout(); plt.show()
res.figure_caption("str2_fixture_fits")

# %% [markdown]
# *Figs. 5.6–5.7 analogue.* Str2 accelerometer #2 over the actuator
# displacement (LVDT), directions 1 and 2, data and identified models.
# Case 1 shows only the pendulum modes of the hanging structure; in Case 2
# direction 1 the flexible mode, and direction 2 is dominated by the mode
# of the whole exciter/structure assembly near 28 rad/s (5.6.2: "it is
# believed that this was not a structural mode").
#
# ## Partial identification of the modal weights (5.5.3) and Table 5.5
#
# CFS: 0.953 kg at the bottom-plate centre (its own mass unit, $\hat m = 1$),
# the UFF "modified" set, sampled-data aware (`hold_fs`: the hold model is
# inverted for the modified data with the modified model's feed-through,
# alternating with the fit).  The starting frequencies of the modified
# structure come from the automatic estimates on the modified data; a close
# pair that the estimates do not resolve gets one start for both modes.
# Str2: 0.614 kg at mass #1 (Case 1) or mass #2 (Case 2), "the actuator and
# the attachment locations were different"; the accelerometers sit on the
# masses, so the port of each mass is its accelerometer (the thesis's
# assumption that the sensors are at the attachment points).  For Case 2 the
# weights found at mass #2 are used at mass #1 (invariance of the
# $\alpha^{(m)}$ with respect to the modification location, 5.4).  Str2's
# fits include the residual modal weight $\alpha^{(r)}$ of 5.7.
#
# The fits and the predictions report what is wrong with them themselves: a
# `RuntimeWarning` as it happens (e.g. an $\alpha^{(r)}$ the test cannot
# identify, or a negative one, 5.7), and the same text in the result
# (`AttachmentWeights.warnings`, `ConnectionPrediction.messages`), which the
# tables below summarise ("α_res identifiable", "flagged").

# %%
est_mod = initial_estimates(*cfs_data["modified"], 9, actuator_inputs=(3, 4, 5), hold_fs=sample_rate_hz,
                                allow_unstable=True)
f_start = mw.modified_frequency_start(cfs.f, est_mod.f)
cfs_w = mw.identify_attachment_weights(cfs, *cfs_data["modified"], {"bottom_centre": S_bc}, "bottom_centre",
                                       1.0, mass_unit=lss_mass, hold_fs=sample_rate_hz,
                                       hold_iterations=hold_iterations, f_modified=f_start)
res.claim("table_5_5.lss.alpha_converged", cfs_w.converged, note=cfs_w.message)
print(f"[{time.perf_counter() - t_start:.1f} s] CFS modal weights (unit 0.953 kg):", np.round(cfs_w.alpha, 5))

# %%
str2_ports = {1: {"mass1": np.array([[1.0, 0.0]]), "mass2": np.array([[0.0, 1.0]])}}
mod_location = {1: "mass1", 2: "mass2"}
str2_w = {}
for case in (1, 2):
    for d in (1, 2):
        w, Hm = str2_data[case, d, "modified"]
        wt = mw.identify_attachment_weights(str2_fit[case, d], w, Hm, str2_ports[1], mod_location[case], 1.0,
                                            mass_unit=str2_mass, fit_residual=True)
        str2_w[case, d] = mw.mass_ratio_normalisation(wt, lss_mass)
        res.claim(f"table_5_5.case{case}.d{d}.alpha_converged", wt.converged, note=wt.message)

# %%
show_table([[f"Case {c}", d, rows_fmt(str2_w[c, d].alpha), str2_w[c, d].alpha_res, str2_w[c, d].alpha_res_std,
             str2_w[c, d].alpha_res_identifiable, str2_w[c, d].relative_error, str2_w[c, d].converged]
            for c in (1, 2) for d in (1, 2)],
           ["case", "direction", "α (unit 0.953 kg)", "α_res", "std. error of α_res", "α_res identifiable",
            "rel. error of the fit", "converged"],
           caption="Str2 modal weights after the mass-ratio normalisation")
print({k: (rows_fmt(v.alpha), v.alpha_res) for k, v in str2_w.items()})

# %% [markdown]
# Table 5.5: the natural frequencies of each identified model and of the
# same model with the test mass attached by the LFT with the identified
# weights (what the thesis tabulates: "these values resulted from the
# $\alpha^{(m)}$ partial identification"); for the CFS also the truth
# (labelled: a reference from the simulator, not used above).

# %%
lss_mod = cn.frequencies_in_band(cn.modified_frequencies(cfs, cfs_w, S_bc))
lss_orig = np.sort(cfs.f)
lss_truth_mod = truth.modal_properties(mass_at_bottom_centre=lss_mass)["omega"]
pair_shift_truth = 1 - np.mean(lss_truth_mod[:2]) / np.mean(truth.modal_properties()["omega"][:2])
pair_shift_thesis = 1 - np.mean(t55["lss"]["modified"][:2]) / np.mean(t55["lss"]["original"][:2])
rows = []
for i in range(9):
    res.claim(f"table_5_5.lss.original_{i + 1}", lss_orig[i], thesis=t55["lss"]["original"][i], tol=0.02)
    res.claim(f"table_5_5.lss.modified_{i + 1}", lss_mod[i], thesis=t55["lss"]["modified"][i], tol=0.06,
              reference=lss_truth_mod[i],
              note="LFT of the identified CFS model with the identified alpha; the simulated CFS's modified pair "
                   f"sits lower than the thesis's (its 0.953 kg shifts the pair by {100 * pair_shift_truth:.1f} %, "
                   f"the thesis's by {100 * pair_shift_thesis:.1f} %: calibration targets missed, see the testbed "
                   f"chapter); alpha fit: {'converged' if cfs_w.converged else 'NOT converged'}")
    res.claim(f"table_5_5.lss.modified_{i + 1}_truth_err", abs(lss_mod[i] / lss_truth_mod[i] - 1), tol=5e-3,
              note="identified + LFT vs the modified truth (reference)")
    rows.append([i + 1, lss_orig[i], t55["lss"]["original"][i], lss_mod[i], lss_truth_mod[i], t55["lss"]["modified"][i]])

# %%
show_table(rows, ["mode", "original (identified)", "original (thesis)", "modified (LFT, identified α)",
                  "modified (truth)", "modified (thesis)"], caption="Table 5.5, Caltech LSS (rad/s)")

# %% [markdown]
# The same for Str2 in Cases 1 and 2: each direction's identified model,
# and the same model with the 0.614 kg at the modification location (mass
# #1 in Case 1, mass #2 in Case 2), by the LFT with its identified weights.

# %%
# the thesis's Str2 entry that each case/direction's main mode corresponds to: (case, index in Table 5.5)
th_entry = {(1, 1): ("case1", 2), (2, 1): ("case2", 0), (2, 2): ("case2", 2)}
rows = []
for case in (1, 2):
    for d in (1, 2):
        orig = np.sort(str2_fit[case, d].f)
        modf = cn.frequencies_in_band(cn.modified_frequencies(str2_fit[case, d], str2_w[case, d],
                                                              str2_ports[1][mod_location[case]]), (0.3, 150))
        if (case, d) in th_entry:
            key, k = th_entry[case, d]
            res.claim(f"table_5_5.case{case}.d{d}.original_main", orig[-1], thesis=t55[key]["original"][k], tol=0.1,
                      note="highest identified Str2 mode in the fit band (Case 1: pendulum, Case 2 d1: flexible, "
                           "d2: exciter/structure assembly) vs the thesis's hardware")
            res.claim(f"table_5_5.case{case}.d{d}.modified_main", cn.shifted_mode(modf, orig[-1]),
                      thesis=t55[key]["modified"][k], tol=0.2,
                      note="the same mode with 0.614 kg (LFT with the identified alpha)")
        rows.append([f"Case {case}", d, rows_fmt(orig), rows_fmt(modf)])

# %%
rows.append(["Case 1 (thesis)", "", t55["case1"]["original"], t55["case1"]["modified"]])
rows.append(["Case 2 (thesis)", "", t55["case2"]["original"], t55["case2"]["modified"]])
show_table(rows, ["case", "direction", "original (rad/s)", "modified (LFT, identified α)"],
           caption="Table 5.5, Str2 Cases 1 and 2 (thesis values are targets)")

# %% [markdown]
# **The CFS weight fit does not converge, and says so.**  The simulated CFS
# hangs, as the hardware does (3.4), so the weight of the 0.953 kg on its
# bottom plate adds to every bay's tension: the test is a mass *and* a
# stiffness change (gravity stiffening, see the testbed chapter).  The LFT of
# Fig. 5.1 is a pure mass: it can only lower natural frequencies, and only
# those of modes the mass loads.  In the modified truth the torsion modes
# rise and the bending pairs fall less than the mass alone would make them
# fall, so no set of $\alpha^{(m)}$ explains the modified data: the fit stops
# far above its bound (`table_5_5.lss.alpha_converged`, with the error in its
# note), with negative (non-physical) weights for the torsion modes, and the
# LFT's second bending pair, bent to absorb the misfit of the torsion modes,
# misses the modified truth (`table_5_5.lss.modified_4_truth_err`,
# `table_5_5.lss.modified_5_truth_err`).  This is the model error, not
# the optimiser: `tools/alpha_fit_diagnosis.py` fits the noise-free truth
# from the truth's modified frequencies, from the pure-mass weights and from
# random starts and finds the same minimum (the Jacobian is well
# conditioned), while the same fit of the truth *without* the weight in the
# tensions converges and reproduces the modified frequencies.  The modified
# entries of Table 5.5 above are therefore not an identification result to
# trust, and what uses these weights (Figs. 5.8–5.9, Table 5.6, Case 3)
# carries the same error.  The thesis's hardware hung too: its Table 5.5,
# which came from its own $\alpha^{(m)}$ identification, has six of nine
# modes above the original ones, which a pure mass with positive weights
# cannot give.
#
# The thesis's Str2 values are those of its hardware: Case 1's pendulum
# modes near 8.3 rad/s (the simulated wire gives 3.65 and 8.84), Case 2's
# flexible mode at 10.64 (simulated 11.09) and the exciter/structure mode at
# 29.7 (simulated 28.3).  The simulated modes above 60 rad/s (clamps, rod
# rocking) are outside our fit band.
#
# ## Figs. 5.8–5.9 — RMS sums of the original and modified systems

# %%
w, Hm = cfs_data["modified"]
sysP, portP = cn.attachment_model(cfs, cfs_w, S_bc)
H_lft = exact_frf(asm.add_mass(sysP, cfs_w.mass, portP), w, fs=sample_rate_hz)[:, :6, :6]
e_lss = rel_norm_diff(H_lft, Hm)
res.claim("fig_5_8.lss.lft_rel_err", e_lss, tol=0.05,
          note="sampled-data FRF of the LFT-modified identified CFS vs the modified UFF data (relative 2-norm)")

# %%
fig, axes = plt.subplots(1, 3, figsize=(14, 3.8))
plot_rms_sums(axes[0], w, {"original data": cfs_data["original"][1], "modified data": Hm,
                           "modified, LFT of identified model": H_lft},
              styles={"original data": {"ls": ":"}}, title="Fig. 5.8: CFS, 0.953 kg at bottom centre")
for k, case in enumerate((1, 2)):
    d = 1
    w, H = str2_data[case, d, "original"]
    sysS, portS = cn.attachment_model(str2_fit[case, d], mw.mass_ratio_normalisation(str2_w[case, d], str2_mass),
                                      str2_ports[1][mod_location[case]], inputs=[0])
    modS = asm.add_mass(sysS, 1.0, portS)
    plot_rms_sums(axes[k + 1], w, {"original data": H, "modified data": str2_data[case, d, "modified"][1],
                                   "modified, LFT of identified model": exact_frf(modS, w)[:, :2, :1]},
                  styles={"original data": {"ls": ":"}}, title=f"Fig. 5.9: Str2 Case {case}, direction 1")
plt.tight_layout(); plt.show()
res.figure_caption("modified_rms")

# %% [markdown]
# ## The "experimental" joined system and the predictions (5.5.4, Table 5.6)
#
# The joined hardware is the CFS truth with Str2 bolted on
# (`str2.measure_bolted_frf`), measured with the same simulated experiment
# as the UFF files (chirp 0.2–20 Hz, 200 Hz hold, 1 % noise).  Its outputs
# are the six CFS accelerometers and Str2's two accelerometers in both
# directions; inputs the three voice coils and three proof masses.
#
# The predictions connect the CFS attachment model (ports $x$, $y$ at the
# bottom centre with $b = \alpha c$) to the two-direction Str2 attachment
# model (ports at mass #1) through `connection.predict_connection`; the
# pair per direction that drops out of the constraint is removed by the
# nearest-zero truncation (the models carry residuals).  The predicted FRFs
# are evaluated as sampled-data FRFs (`exact_frf` with the hold), like the
# data.

# %%
exp_settings = dict(noise=noise, n_avg=combined_n_avg, record=combined_record, fs=sample_rate_hz, excitation="chirp",
                    excitation_length=40.96, band=(0.2, 20.0), hold="zoh", grid="excitation")
w_exp, H_exp, lab_exp = str2.measure_bolted_frf(rng=rng, **exp_settings)
w_exp, H_exp = band_select(w_exp, H_exp, (1.0, 45.0))
bolted_truth = str2.str2_bolted_to_cfs()
truth_modes = cn.frequencies_in_band(str2.damped_modes(bolted_truth, band=(0.5, 45.0))[0])
print(f"[{time.perf_counter() - t_start:.1f} s] outputs:", lab_exp["outputs"])
print("truth joined modes (reference):", np.round(truth_modes, 3))

# %%
P_sys, P_port = cn.attachment_model(cfs, cfs_w, S_bc)
# the experiment's channels: CFS inputs to acc1..acc6, Str2 acc1/acc2 of direction 1, of direction 2
exp_inputs, exp_outputs = list(range(6)), list(range(6)) + [P_sys.noutputs + k for k in (0, 1, 3, 4)]
S_bolt = str2_ports[1]["mass1"]        # both Str2 directions connect at mass #1 (the bolt)

preds = {}
for case in (1, 2):
    preds[case] = cn.predict_directional_connection(P_sys, P_port, [str2_fit[case, d] for d in (1, 2)],
                                                    [str2_w[case, d] for d in (1, 2)], S_bolt, p_weights=cfs_w,
                                                    allow_unconverged=True)   # flagged if a fit did not converge
    print(f"Case {case}: {preds[case].joined.nstates} states; unstable poles of the full model: "
          f"{np.round(preds[case].unstable_poles, 4)}; flagged: {preds[case].flagged}")

# %% [markdown]
# **The quasi-static term the tests cannot see.**  The table of weights
# above gives each fitted $\alpha^{(r)}$ with its standard error (from the
# fit's Jacobian, robust to the per-cent noise).  In no case is it two
# standard errors above zero, so these modification tests do not determine
# the quasi-static inertance at the port, and both predictions above are
# flagged (`ConnectionPrediction.flagged`).  The one quasi-static fact an
# experimenter has regardless is the structure's weight: a free body's
# translational inertance below its modes is $1/M$
# (`modal_weights.weighed_mass_residual`, with `str2_total_mass`).  The same
# safeguard is applied to **both** cases, as a second pair of predictions
# ("weighed" below); the thesis's procedure (the fitted $\alpha^{(r)}$)
# stays the primary one, as in Tables 5.5-5.6.

# %%
str2_w_weighed = {(c, d): mw.weighed_mass_residual(str2_fit[c, d], str2_w[c, d], str2_total_mass)
                  for c in (1, 2) for d in (1, 2)}
for case in (1, 2):
    preds[f"{case}w"] = cn.predict_directional_connection(
        P_sys, P_port, [str2_fit[case, d] for d in (1, 2)], [str2_w_weighed[case, d] for d in (1, 2)], S_bolt,
        p_weights=cfs_w, allow_unconverged=True)
    print(f"Case {case}, weighed-mass α_res {[round(str2_w_weighed[case, d].alpha_res, 6) for d in (1, 2)]}: "
          f"unstable poles {np.round(preds[f'{case}w'].unstable_poles, 4)}, flagged {preds[f'{case}w'].flagged}")

# %% [markdown]
# ### Table 5.6 — predicted joined-system modes and their origin
#
# The origin of each predicted mode is decided from its eigenvector: the
# share of its energy in the states of each substructure's model, with the
# modal states of `ModalModel.to_statespace` weighted by $1/\alpha^{(m)}$
# (the inverse modal weights are the modal masses, 5.7, in the common
# normalised unit; `connection.mode_origins`).

# %%
table56 = {}
for case in (1, 2):
    org = cn.prediction_mode_origins(preds[case], [cfs_w], [str2_w[case, d] for d in (1, 2)],
                                     n_extra_first=2 * len(cfs.actuator_inputs), band=(0.3, 150.0))
    table56[case] = org
    show_table([[k + 1, o["omega"], o["zeta"], o["fraction_first"], o["origin"]] for k, o in enumerate(org)],
               ["mode", "ω predicted (rad/s)", "ζ", "energy share in the LSS model", "origin"],
               caption=f"Table 5.6, Case {case}: predicted joined modes (before removing the dropped pairs)")

# %%
th = [[c, rows_fmt([x if x is not None else np.nan for x in t56[f"case{c}"]["combined"]]), t56[f"case{c}"]["origin"]]
      for c in (1, 2)]
show_table(th, ["case", "thesis: combined (rad/s)", "thesis: origin"], caption="Table 5.6 as printed (targets)")

# %% [markdown]
# ## Figs. 5.10–5.11 — RMS sums of the combined behaviour, and the metric
#
# The prediction quality is summarised by one number per case:
#
# $$E = \sqrt{\frac{1}{N}\sum_{k,i,j} \bigl(\log_{10}|\hat T_{ij}(\omega_k)| - \log_{10}|T_{ij}(\omega_k)|\bigr)^2},
#   \qquad 3 \le \omega_k \le 40\ \text{rad/s},$$
#
# over all 60 channels (`connection.log_magnitude_rms_error`), in decades.
# Each combined mode of the truth (reference) below 40 rad/s is also matched
# to the nearest predicted mode.

# %%
H_pred = {case: cn.prediction_frf(preds[case], w_exp, exp_inputs, exp_outputs, hold_fs=sample_rate_hz)
          for case in (1, 2, "1w", "2w")}
metric = {case: cn.log_magnitude_rms_error(w_exp, H_pred[case], H_exp, band=metric_band) for case in H_pred}
H_cfs_alone = frf_model.sampled_frd(cfs, w_exp, sample_rate_hz)
fig, axes = plt.subplots(1, 2, figsize=(12, 4))
for k, case in enumerate((1, 2)):
    plot_rms_sums(axes[k], w_exp, {"original LSS (model)": H_cfs_alone, "experimental combined": H_exp[:, :6],
                                   f"predicted, Case {case}": H_pred[case][:, :6]},
                  styles={"original LSS (model)": {"ls": ":"}, "experimental combined": {"ls": "--"}},
                  title=f"Fig. 5.{10 + k}: combined behaviour, Case {case} (36 CFS channels)")
plt.tight_layout(); plt.show()
res.figure_caption("combined_rms")

# %% [markdown]
# The metric of each prediction, and each truth mode against the nearest
# predicted mode:

# %%
ref = truth_modes[truth_modes < 40.0]    # the joined truth's modes below 40 rad/s (reference)
rows = []
for case in (1, 2):
    om, _, err = cn.predicted_mode_errors(preds[case], ref, band=(0.3, 150))
    res.claim(f"fig_5_{9 + case}.case{case}.log_rms_error", metric[case], tol=1.0,
              note="RMS of log10|pred| - log10|exp| over all 60 channels, 3-40 rad/s (decades); "
                   "bound 1 decade = informational")
    for i, e in enumerate(err):
        res.claim(f"table_5_6.case{case}.mode_{i + 1}_freq_err", abs(e), tol=0.5,
                  note=f"nearest predicted mode vs the joined truth mode {ref[i]:.4g} rad/s (relative); "
                       "informational bound 50 %")
    rows.append([f"Case {case}", metric[case], rows_fmt(om[om < 45]), rows_fmt(err)])

# %%
for case in (1, 2):
    om, _, err = cn.predicted_mode_errors(preds[f"{case}w"], ref, band=(0.3, 150))
    res.claim(f"sec_5_7.case{case}_weighed.log_rms_error", metric[f"{case}w"], tol=1.0,
              note="the same with the weighed-mass quasi-static term (weighed_mass_residual); bound 1 decade = "
                   "informational")
    rows.append([f"Case {case}, weighed-mass α_res", metric[f"{case}w"], rows_fmt(om[om < 45]), rows_fmt(err)])
show_table(rows, ["prediction", "log-RMS error (decades)", "predicted modes < 45 rad/s", "rel. freq. error per truth mode"],
           caption=f"Prediction quality; truth joined modes (reference): {rows_fmt(truth_modes)}")

# %% [markdown]
# ## The thesis's experiment and today's, side by side (issue 15)
#
# Everything above ran the Str2 tests on **today's fixtures** (the book's
# earlier, idealised rig: a 1.5 m wire and a 10 N/m flexure in Case 1, whose
# swing mode near 3.6 rad/s lies inside the chirp band, and a kinematically
# stiff threaded rod in Case 2).  The **thesis's fixtures**
# (`fixture="thesis"` of `str2.str2_case_truth`) are calibrated with
# `cfs_support.truth.calibration` to the fixture frequencies the thesis
# measured (Table 5.5's Str2 rows; the residuals are in the calibration
# report of Chapter 2), never to a 5.6 outcome:
#
# * Case 1: the suspension and the flexure put the very low modes at
#   Table 5.5's 0.113 / 0.085 rad/s, **below** the 0.1 Hz (0.63 rad/s) start
#   of the chirp, as the thesis's were ("not enough data at low frequencies
#   to fully identify").  Such modes need a wire of the order of a kilometre
#   (the calibrated length is printed below): no laboratory wire does that, so
#   the thesis's 0.084-0.113 rad/s figures are best read as what its fits put
#   below the data, and the truth reproduces the fact that matters here,
#   that the suspension is not seen inside the chirp band;
# * Case 2: the push-rod coupling of the threaded rod is compliant and
#   carries 30 g with mass #1, calibrated to every Case-2 row of Table 5.5.
#
# The same identification, modal-weight and connection procedure is then
# run on both, with the thesis's chirp band (the fit band starts at the
# chirp's 0.63 rad/s), and each prediction is scored against the same
# combined "experiment".

# %%
def run_str2_experiment(fixture, spec_by_case, exciter_at=None, cases=(1, 2), fit_band=str2_band, seed_offset=0):
    """Str2 tests on a fixture variant -> fits, weights, predictions, metrics (the procedure above).

    The predictions are made even from unconverged modal weights (as the thesis had to), flagged
    (``ConnectionPrediction.flagged``) and reported in the table below.
    """
    rng_x = np.random.default_rng(seed + 100 + seed_offset)
    out = {"fit": {}, "w": {}, "pred": {}, "metric": {}, "H": {}}
    for case in cases:
        spec = spec_by_case[case]
        for d in (1, 2):
            data = {}
            for key, dm in (("original", 0.0), ("modified", str2_mass)):
                w, H, _ = str2.measure_case_frf(case, d, dm, rng=rng_x, noise=noise, n_avg=str2_n_avg,
                                                fixture=fixture, exciter_at=exciter_at if case == 1 else None)
                data[key] = band_select(w, H, fit_band)
            act = spec["actuator"]
            r = idf.fit_modal(*data["original"], spec["n_modes"], actuator_inputs=act,
                              actuator_poles=[(-150.0, -150.0)] if act else None, fit_actuator_poles=bool(act),
                              allow_unstable=True, progress=False)
            out["fit"][case, d] = r.model
            wt = mw.identify_attachment_weights(r.model, *data["modified"], str2_ports[1], mod_location[case], 1.0,
                                                mass_unit=str2_mass, fit_residual=True)
            out["w"][case, d] = mw.mass_ratio_normalisation(wt, lss_mass)
        out["pred"][case] = cn.predict_directional_connection(
            P_sys, P_port, [out["fit"][case, d] for d in (1, 2)], [out["w"][case, d] for d in (1, 2)], S_bolt,
            p_weights=cfs_w, allow_unconverged=True)
        out["H"][case] = cn.prediction_frf(out["pred"][case], w_exp, exp_inputs, exp_outputs, hold_fs=sample_rate_hz)
        out["metric"][case] = cn.log_magnitude_rms_error(w_exp, out["H"][case], H_exp, band=metric_band)
    return out


chirp_band = (2 * np.pi * 0.1, str2_band[1])          # rad/s: the thesis's chirp starts at 0.1 Hz (5.5.2)
# modes the thesis's data support in the band: Case 1 the pendulum pair's mode per direction (the
# suspension is below the band), Case 2 the flexible / assembly mode and the coupling mode of the rod
thesis_spec = {1: {"n_modes": 1, "actuator": ()}, 2: {"n_modes": 2, "actuator": (0,)}}
experiments = {"today": {"fit": str2_fit, "w": str2_w, "pred": {c: preds[c] for c in (1, 2)},
                         "metric": {c: metric[c] for c in (1, 2)}, "H": {c: H_pred[c] for c in (1, 2)}},
               "thesis": run_str2_experiment("thesis", thesis_spec, fit_band=chirp_band)}
s2p = str2.load_parameters()                         # the simulator's parameters, for the labels below
print(f"[{time.perf_counter() - t_start:.1f} s] thesis's experiment done; calibrated Case-1 wire "
      f"{s2p['thesis_fixtures']['1']['wire_length']:.4g} m, flexure "
      f"{s2p['connectors']['o_ring_flexure_thesis']['axial_stiffness']:.3g} N/m, Case-2 coupling "
      f"{s2p['connectors']['threaded_rod_thesis']['axial_stiffness']:.4g} N/m (truth parameters, labels only)")

# %% [markdown]
# The identified models, the residual weights $\alpha^{(r)}$ (is the inertia
# at the bolt seen?) and the predictions of both experiments:

# %%
rows = []
for name, ex in experiments.items():
    for c in (1, 2):
        for d in (1, 2):
            wt = ex["w"][c, d]
            rows.append([name, f"Case {c}", d, rows_fmt(np.sort(ex["fit"][c, d].f)), wt.alpha_res, wt.alpha_res_std,
                         wt.alpha_res_identifiable, wt.converged, ex["pred"][c].flagged, ex["metric"][c]])
show_table(rows, ["experiment", "case", "direction", "identified modes (rad/s)", "α_res", "std. error",
                  "α_res identifiable", "weights converged", "prediction flagged",
                  "log-RMS error of the prediction (decades)"],
           caption="Str2 in the thesis's fixtures and in today's: models, residual weights, prediction error")
rows = []
for (c, d), (key, k) in th_entry.items():    # Table 5.5's Str2 rows from the thesis's experiment
    ex = experiments["thesis"]
    orig = np.sort(ex["fit"][c, d].f)
    main = orig[np.argmin(np.abs(orig - t55[key]["original"][k]))]
    modf = cn.frequencies_in_band(cn.modified_frequencies(ex["fit"][c, d], ex["w"][c, d],
                                                          str2_ports[1][mod_location[c]]), (0.3, 150))
    res.claim(f"table_5_5.thesis_experiment.case{c}.d{d}.original_main", main, thesis=t55[key]["original"][k],
              tol=0.1, note="identified mode of the thesis's fixture nearest the thesis's entry")
    res.claim(f"table_5_5.thesis_experiment.case{c}.d{d}.modified_main", cn.shifted_mode(modf, main),
              thesis=t55[key]["modified"][k], tol=0.2, note="the same mode with 0.614 kg (LFT, identified alpha)")
    rows.append([f"Case {c}", d, main, cn.shifted_mode(modf, main), t55[key]["original"][k], t55[key]["modified"][k]])
show_table(rows, ["case", "direction", "original (thesis's fixture)", "modified (LFT)", "original (thesis, target)",
                  "modified (thesis, target)"], caption="Table 5.5's Str2 rows from the thesis's experiment")
for c in (1, 2):
    for d in (1, 2):
        wt = experiments["thesis"]["w"][c, d]
        res.claim(f"sec_5_7.thesis_experiment.case{c}.d{d}.alpha_res_identifiable", bool(wt.alpha_res_identifiable),
                  note=f"alpha_res = {wt.alpha_res:.3g} +- {wt.alpha_res_std:.2g} (thesis's fixture; informative)")

# %% [markdown]
# ### Table 5.6 scored against the thesis's numbers
#
# The thesis's predicted joined modes (Table 5.6, **thesis values as
# targets**) against the predictions of each experiment: each printed mode
# is matched to a predicted mode (`connection.predicted_mode_errors`, one to
# one), and the relative difference is the score (within 10 % counts as
# reproduced).  This compares prediction with prediction, not with the
# joined truth: it asks whether our procedure on our fixtures lands where
# the thesis's landed.

# %%
rows = []
for name, ex in experiments.items():
    for c in (1, 2):
        th_c = np.array([x for x in t56[f"case{c}"]["combined"] if x is not None], float)
        th_c = th_c[th_c < 45.0]
        om, pairs, err = cn.predicted_mode_errors(ex["pred"][c], np.sort(th_c), band=(0.05, 150))
        for k, (ip, ir) in enumerate(pairs):
            res.claim(f"table_5_6.{name}_experiment.case{c}.mode_{k + 1}", float(om[ip]), thesis=float(np.sort(th_c)[ir]),
                      tol=0.1, note=f"predicted joined mode ({name}'s fixtures) vs the thesis's predicted mode "
                                    "(Table 5.6, target)")
        n_ok = int(np.sum(np.abs(err) <= 0.1))
        rows.append([name, f"Case {c}", rows_fmt(np.sort(th_c)), rows_fmt(om[om < 45]), f"{n_ok} of {th_c.size}"])
show_table(rows, ["experiment", "case", "thesis: predicted (target)", "predicted here", "within 10 %"],
           caption="Table 5.6 against the thesis's numbers, for the thesis's experiment and today's")

# %% [markdown]
# ### The Case 1 / Case 2 ordering on the thesis's experiment

# %%
E_th = experiments["thesis"]["metric"]
res.claim("sec_5_6.ordering.thesis_experiment.case1_worse_than_case2", bool(E_th[1] > E_th[2]), expected=True,
          note=f"thesis's fixtures: E1 = {E_th[1]:.4g}, E2 = {E_th[2]:.4g} decades (today's: "
               f"E1 = {metric[1]:.4g}, E2 = {metric[2]:.4g})")
res.claim("fig_5_10.thesis_experiment.case1.log_rms_error", E_th[1], tol=1.0,
          note="Case 1 prediction on the thesis's fixtures (decades; bound 1 decade = informational)")
res.claim("fig_5_11.thesis_experiment.case2.log_rms_error", E_th[2], tol=1.0,
          note="Case 2 prediction on the thesis's fixtures (decades; bound 1 decade = informational)")
order_th = "worse" if E_th[1] > E_th[2] else "better"
print(f"thesis's experiment: Case 1 is {order_th} than Case 2 (E1 = {E_th[1]:.3f}, E2 = {E_th[2]:.3f}); "
      f"today's: E1 = {metric[1]:.3f}, E2 = {metric[2]:.3f}")
for c in (1, 2):     # the computed facts the explanation below rests on
    ex = experiments["thesis"]
    print(f"thesis's Case {c}: modal-weight fits converged {[ex['w'][c, d].converged for d in (1, 2)]}, "
          f"relative error of the modified fit {[round(ex['w'][c, d].relative_error, 3) for d in (1, 2)]}, "
          f"alpha_res identifiable {[ex['w'][c, d].alpha_res_identifiable for d in (1, 2)]}, "
          f"prediction flagged {ex['pred'][c].flagged}, unstable poles {ex['pred'][c].unstable_poles.size}")

# %%
fig, axes = plt.subplots(1, 2, figsize=(12, 4))
for k, c in enumerate((1, 2)):
    plot_rms_sums(axes[k], w_exp, {"experimental combined": H_exp[:, :6],
                                   f"Case {c}, thesis's fixture": experiments["thesis"]["H"][c][:, :6],
                                   f"Case {c}, today's fixture": experiments["today"]["H"][c][:, :6]},
                  styles={"experimental combined": {"ls": "--"}, f"Case {c}, today's fixture": {"ls": ":"}},
                  title=f"Case {c}: thesis's vs today's fixture (36 CFS channels)")
plt.tight_layout(); plt.show()
res.figure_caption("thesis_vs_today_fixtures")

# %% [markdown]
# *The thesis's fixtures against today's.* The RMS sums of the 36 CFS
# channels of the combined experiment and of the two predictions of each case.
#
# **Why the ordering comes out as it does.**  The claim
# `sec_5_6.ordering.thesis_experiment.case1_worse_than_case2` is computed,
# not tuned; the printed lines above give the facts that decide it.
#
# * *Case 1.* The thesis's suspension modes sit below the chirp band, so
#   the identified Case-1 model has no mode for them, only the pendulum
#   pair's mode in band and the quasi-static residual.  The mass test at
#   mass #1 then loads the residual: its $\alpha^{(r)}$ carries the hanging
#   structure's rigid-body inertia (the "α_res identifiable" column); where
#   the connection then puts the CFS's first pair is in the Table 5.6
#   scoring above (the thesis's connection, with a mode *fitted* below its
#   data, produced the spurious "LSS" modes at 0.11 and 0.79 rad/s).
# * *Case 2.* The compliant coupling puts a mode of mass #1 on the rod
#   inside the band.  The Case-2 model carries the actuator factor of
#   eq. 5.2, and the mass LFT of Fig. 5.1 treats the added mass as a force
#   on a structure whose input is a force; with the rod compliant, the
#   added mass also changes how the displacement-tracking loop and the rod
#   share the motion - a plausible reason (not proven here) why weights on
#   the identified modes may not reproduce the modified data.  Where the
#   printed line shows the Case-2 modal-weight fits not converged, the prediction is made anyway (flagged, as the thesis had
#   to) and its error says how far such weights carry.  The thesis met the
#   same difficulty in its own words: "poor identification of these
#   parameters led to the large change of the 5.6 rad/sec mode" (5.6.2).
#
# So with the fixtures calibrated to the thesis's measured fixture modes,
# this simulation does not reproduce the thesis's ranking; the thesis's
# Case 2 was ranked better on its RMS plots (Figs. 5.10-5.11), from hardware
# whose fixture compliance and actuator loop the simulation knows only
# through Table 5.5.
#
# ### Where was Case 1 excited? Both readings of the thesis
#
# 5.5.2 and 5.5.3 say Case 1 was excited at mass #2 (and 5.5.3 puts its
# modification mass at mass #1, away from the exciter, as the procedure
# requires); 5.6.1 says "excitation at mass #1" (errata `case-1-excitation`).
# Both readings are run on the thesis's fixture:

# %%
readings = {"mass #2 (5.5.2-5.5.3)": experiments["thesis"],
            "mass #1 (5.6.1)": run_str2_experiment("thesis", thesis_spec, exciter_at=1, cases=(1,),
                                                   fit_band=chirp_band, seed_offset=1)}
rows = []
th_c1 = np.sort(np.array([x for x in t56["case1"]["combined"] if x is not None], float))
th_c1 = th_c1[th_c1 < 45.0]
for key, (label, ex) in zip(("mass2", "mass1"), readings.items()):
    om, pairs, err = cn.predicted_mode_errors(ex["pred"][1], th_c1, band=(0.05, 150))
    n_ok = int(np.sum(np.abs(err) <= 0.1))
    res.claim(f"sec_5_6_1.excitation_{key}.log_rms_error", ex["metric"][1], tol=1.0,
              note=f"Case 1 (thesis's fixture) excited at {label}: prediction error (decades; informational)")
    res.claim(f"sec_5_6_1.excitation_{key}.table_5_6_within_10pct", n_ok / th_c1.size, tol=1.0,
              note=f"share of the thesis's Case-1 predicted modes reproduced within 10 % (excited at {label})")
    rows.append([label, ex["metric"][1], rows_fmt(om[om < 45]), f"{n_ok} of {th_c1.size}",
                 [ex["w"][1, d].alpha_res_identifiable for d in (1, 2)]])
show_table(rows, ["Case 1 excited at", "log-RMS error (decades)", "predicted modes < 45 rad/s",
                  "Table 5.6 modes within 10 %", "α_res identifiable (d1, d2)"],
           caption="The two readings of Case 1's excitation location, computed")

# %% [markdown]
# ## Figs. 5.12–5.13 — voice coil #1 to Str2 accelerometer #2

# %%
fig, axes = plt.subplots(2, 2, figsize=(11, 7))
for row, case in enumerate((1, 2)):
    for col, d in enumerate((1, 2)):
        o = 7 if d == 1 else 9
        plot_frf_magnitude(axes[row, col], w_exp, {"experimental": H_exp[:, o, 0], f"predicted Case {case}": H_pred[case][:, o, 0]},
                           styles={"experimental": {"ls": "--"}},
                           title=f"Fig. 5.{12 + row}: VC1 → Str2 accel. 2, dir. {d}")
plt.tight_layout(); plt.show()
res.figure_caption("str2_channel_predictions")

# %% [markdown]
# **What the simulation says about Case 2.**  The threaded rod and the
# displacement-tracking exciter hold mass #1: in the identified model the
# output weights of the flexible mode at mass #1 are tiny, and the
# low-frequency "following" of the rod is the quasi-static residual times
# the actuator term (5.5.2: "these residual components balance the actuator
# controller dynamics").  At the bolt (mass #1) the attachment model's
# inertance then comes almost only from the residual weight
# $\alpha^{(r)}$, and the modification test with the mass at mass #2
# cannot determine it: the rod imposes the motion of mass #1 kinematically,
# whatever mass is added.  The fit returns $\alpha^{(r)} \approx 0$,
# slightly negative in both directions, and the connection predicts two
# real unstable poles (5.7: "if $\alpha^{(res)}$ is negative ... the method
# predicted unstable poles"; see the Sec. 5.7 table below) and a Str2 that
# is rigid and massless at the bolt, which clamps the bottom plate.  That is
# why, in this simulation, Case 2 is *worse* than Case 1, the reverse of the
# thesis's ranking.  With the weighed-mass safeguard (the "weighed" rows of
# the prediction-quality table) the clamp and the unstable poles are gone
# and Case 2 improves greatly, but Case 1 improves as well (its fitted
# $\alpha^{(r)}$ was not identified either), and stays the better of the
# two here.
#
# ## Figs. 5.14–5.15 — a posteriori improvement of Case 2 (5.6.3)
#
# The thesis adjusted Case 2's model by hand against the combined data:
# the residual participation of direction 2 was reduced, Str2's mode 1 was
# moved from 10.63 to 11.0 rad/s and its participation increased.  Here the
# same kind of parameters are optimised (`connection.a_posteriori_improvement`,
# bounded least squares on the log-magnitude error of all 60 channels): the
# static port inertance $\alpha^{(r)} (c_x^{(r)})^2$ of each direction (the
# quasi-static component), the frequency of the direction-1 mode and a
# factor on its output participation factors.  The search starts from the
# safeguarded Case 2 (the weighed-mass quasi-static term: a passive,
# physical point; the fitted one clamps the plate, and a local search from
# there stalls), so the "start" column of the table is that prediction.
# A parameter whose move to either bound changes the metric by less than
# `improve_freeze_below` is not determined by the combined data and stays at
# its identified value (`freeze_below`; a search would move it wherever
# round-off sends it); the table says which, and the metric along Str2's
# mode-1 frequency at the improved point shows it.

# %%
fits2, weights2 = [str2_fit[2, d] for d in (1, 2)], [str2_w_weighed[2, d] for d in (1, 2)]


def predict_variant(x):
    """The Case-2 prediction with the 5.6.3 parameters x (weights modified on purpose: not checked).

    The one ``catch_warnings`` of this page: the search evaluates this at every point it visits, many of
    them unphysical on purpose, and each would warn; the prediction kept (``preds["2i"]``) carries its
    own warnings in ``ConnectionPrediction.messages``, printed below.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return cn.predict_directional_connection(P_sys, P_port, *cn.improvement_variant(fits2, weights2, x),
                                                 S_bolt, check_weights=False)


def predict_variant_frf(x):
    return cn.prediction_frf(predict_variant(x), w_exp, exp_inputs, exp_outputs, hold_fs=sample_rate_hz)


# %%
x0 = cn.improvement_start(fits2, weights2)     # from the weighed-mass Case 2
f_bounds = (0.8 * x0[2], 1.25 * x0[2])
imp = cn.a_posteriori_improvement(predict_variant_frf, x0, w_exp, H_exp,
                                  bounds=([0.0, 0.0, f_bounds[0], 0.2], [5.0, 5.0, f_bounds[1], 5.0]),
                                  band=metric_band, max_nfev=improve_max_nfev, freeze_below=improve_freeze_below,
                                  progress=False)
preds["2i"] = predict_variant(imp.x)
H_pred["2i"] = cn.prediction_frf(preds["2i"], w_exp, exp_inputs, exp_outputs, hold_fs=sample_rate_hz)
metric["2i"] = cn.log_magnitude_rms_error(w_exp, H_pred["2i"], H_exp, band=metric_band)
print(f"[{time.perf_counter() - t_start:.1f} s] improvement done")
for msg in preds["2i"].messages:
    print("improved Case 2: warning:", msg)

# %%
show_table([["direction-1 static port inertance α_res (c_x^r)² (1/unit mass)", imp.x0[0], imp.x[0]],
            ["direction-2 static port inertance α_res (c_x^r)²", imp.x0[1], imp.x[1]],
            ["Str2 mode 1 (direction 1) frequency, rad/s", imp.x0[2], imp.x[2]],
            ["mode 1 output participation factor (factor)", imp.x0[3], imp.x[3]],
            ["log-RMS error (decades)", imp.cost0, imp.cost]],
           ["parameter", "start (Case 2, weighed-mass α_res)", "improved"],
           caption=f"5.6.3 improvement: {imp.message}; not determined by the combined data, left at the "
                   f"start: parameters {[k + 1 for k in imp.frozen]}")

# %% [markdown]
# The improved error, and the metric along Str2's mode-1 frequency at the
# improved point:

# %%
res.claim("fig_5_14.improved.log_rms_error", metric["2i"], tol=metric[2],
          note="Case 2 after the a posteriori improvement; bound: Case 2's own error")
f_scan = cn.metric_along(predict_variant_frf, imp.x, 2, np.linspace(*f_bounds, 7), w_exp, H_exp, band=metric_band)
res.claim("fig_5_14.improved.str2_mode1", imp.x[2], thesis=t56["improved_case2"]["str2_mode1_to"], tol=0.1,
          note=f"improved frequency of Str2's direction-1 mode (thesis: moved by hand from 10.63 to 11.0); the "
               f"metric changes by only {np.ptp(f_scan):.2g} decades over {f_bounds[0]:.3g}-{f_bounds[1]:.3g} rad/s, "
               f"(frozen: {2 in imp.frozen}): the combined data do not place it")
res.claim("fig_5_14.improved.str2_mode1_metric_range", float(np.ptp(f_scan)), tol=0.01,
          note="range of the metric (decades) along Str2's mode-1 frequency at the improved point: below 0.01 "
               "decade = not determined by the combined data (informative)")

# %% [markdown]
# The improved Case 2 against the combined data: the RMS sums of the 36
# CFS channels (Fig. 5.14) and voice coil #1 to Str2 accelerometer #2 in
# both directions (Fig. 5.15).

# %%
fig, axes = plt.subplots(1, 3, figsize=(15, 4))
plot_rms_sums(axes[0], w_exp, {"experimental combined": H_exp[:, :6], "predicted Case 2": H_pred[2][:, :6],
                               "improved Case 2": H_pred["2i"][:, :6]},
              styles={"experimental combined": {"ls": "--"}, "predicted Case 2": {"ls": ":"}},
              title="Fig. 5.14: RMS, improved Case 2")
for col, d in enumerate((1, 2)):
    o = 7 if d == 1 else 9
    plot_frf_magnitude(axes[col + 1], w_exp, {"experimental": H_exp[:, o, 0], "improved Case 2": H_pred["2i"][:, o, 0]},
                       styles={"experimental": {"ls": "--"}}, title=f"Fig. 5.15: VC1 → Str2 accel. 2, dir. {d}")
plt.tight_layout(); plt.show()
res.figure_caption("improved_case2")

# %% [markdown]
# ## Beyond the thesis: Case 3, the fixture of 5.7
#
# 5.7: "the best approach is to fully sense all directions of motion at the
# attachment locations."  Case 3 is that fixture: a rigidly grounded
# exciter with a load cell gives a calibrated force and a torque at the top
# face of mass #1 (where the bolt goes), the translations and the rotations
# about the two horizontal axes are sensed there, and the weight is carried
# by a soft suspension instead of a wire (no pendulum of its own).  With a
# calibrated colocated port the model is "immediately compatible" (5.2): no
# mass test is needed on Str2, and its weights are in kg, so the CFS weights
# are normalised to a 1 kg unit.  The connection constrains the two
# translations to the CFS's bottom centre and the two rotations to zero:
# the CFS model has no tilt sensors, and its bottom plate is taken as rigid
# in tilt (two zero "ground" channels on the CFS side, `n_ground=2`).  The
# twist about the vertical is constrained too (Str2's torque port about
# the vertical, the CFS's $\theta$ at the bottom centre): that needs one
# more CFS test, below.

# %% [markdown]
# **The experiment.** With the soft suspension the rigid-body modes of
# Case 3 are near 0.08 rad/s (a 77 s period): a 41 s chirp record never
# reaches a steady state, and the chirp FRFs of `measure_case_frf` are
# dominated by the rigid-body transient below 10 rad/s (leakage).  The
# ideal fixture gets the ideal experiment: a stepped-sine test (steady-state
# phasors through the 200 Hz hold, `exact_frf` with `fs`, each value with
# 1 % complex sensor noise, averaged `str2_n_avg` times), from 1 to 400 rad/s so that the
# flexible modes of direction 1 are inside the data.
#
# **The fit.** Two features of these data decide the model's quality.
#
# * *The hold.* The hold model of `fit_modal` (`sampled_frd`) is first
#   order in the hold, accurate for modes far below the Nyquist frequency
#   (628 rad/s at 200 Hz).  Direction 2 has stiff local modes above the
#   band, even above the Nyquist frequency, whose aliased response is felt
#   in band, and the rotational port channels are, at low frequency, small
#   differences of large residues (the small local inertia at the bolt):
#   there a first-order hold error is a large error of the channel.
#   `sm.fit_sampled_modal` therefore uses the exact zero-order-hold
#   discretisation of every mode (`frf_model.sampled_inertance_basis`), and it
#   weighs each point by the inverse of the data's magnitude, so that the
#   relative sensor noise counts alike in every channel and at every
#   frequency (the small low-frequency rotational values included).
# * *The suspension.*  Its modes lie below the band; in band they are the
#   mass line plus a $1/s$ (damping) and a $1/s^2$ term, which a constant
#   residual cannot follow.  They are fitted as modes below the band, and
#   without a constant residual: every residue then belongs to a mode,
#   the mass line is a sum of modal residues, and the port model stays
#   passive (a constant residual traded against a poorly resolved
#   suspension residue can come out with a negative part).
#
# The two directions and the twist are decoupled input groups: each
# group's columns (all nine outputs, since the cross-axis sensitivity and
# the offset accelerometers see the other groups) are fitted with one mode
# below the band, the modes in the band (started at the peaks, and where
# the fit misses most for modes without a peak) and, in direction 2, two
# modes above the band (`sm.fit_sampled_modal_groups`); every mode is rank
# one (eq. 5.1).

# %%
sys3 = str2.str2_case_truth(3, direction="both", twist_port=True)   # the simulated hardware (measurement only)
w3 = np.geomspace(1.0, 400.0, case3_n_freq)
H3 = with_relative_noise(exact_frf(sys3, w3, fs=sample_rate_hz), noise, rng, n_avg=str2_n_avg)
oi = {n: k for k, n in enumerate(sys3.output_labels)}
ii = {n: k for k, n in enumerate(sys3.input_labels)}

# %% [markdown]
# The fit, per input group:

# %%
# input group: (inputs, modes in the band, below it, above it)
case3_groups = {"direction 1": (["force_d1_m1", "torque_r2_m1"], 3, 1, 0),
                "direction 2": (["force_d2_m1", "torque_r1_m1"], 1, 1, 2),
                "twist": (["torque_z_m1"], 0, 1, 0)}
case3 = sm.fit_sampled_modal_groups(w3, H3, [([ii[i] for i in ins], n_in, n_lo, n_hi)
                                             for ins, n_in, n_lo, n_hi in case3_groups.values()],
                                    hold_fs=sample_rate_hz)
noise_level3 = noise ** 2 / str2_n_avg                       # expected relative error power of the noise
show_table([[name, np.round(case3.f[g["modes"]], 3).tolist(), np.round(case3.zeta[g["modes"]], 4).tolist(),
             2 * g["cost"] / noise_level3] for name, g in zip(case3_groups, case3.info["groups"])],
           ["input group", "modes (rad/s)", "damping", "error / noise level"],
           caption="Case 3: the fixture model, fitted per input group with the exact hold")

# %%
H3_fit = exact_frf(case3.to_statespace(), w3, fs=sample_rate_hz)
rel3 = frf_model.relative_error_power(H3_fit, H3)
res.claim("sec_5_7.case3.fit_rel_error", rel3, tol=2 * noise_level3,
          note="Case 3 model (9 outputs x 5 inputs, twist port included) vs its stepped-sine data, relative error "
               f"power; the noise alone gives about {noise_level3:.2g} (target: within twice that)")
fig, axes = plt.subplots(1, 2, figsize=(12, 4))
for ax, (o, i) in zip(axes, [("rotacc_r1_m1", "torque_r1_m1"), ("str2_acc2_d1", "force_d1_m1")]):
    plot_frf_magnitude(ax, w3, {"data": H3[:, oi[o], ii[i]], "model": H3_fit[:, oi[o], ii[i]],
                                "|model - data|": H3_fit[:, oi[o], ii[i]] - H3[:, oi[o], ii[i]]},
                       styles={"data": {"ls": "--"}, "|model - data|": {"ls": ":"}}, title=f"Case 3: {i} → {o}")
    log_frequency_axis(ax)
plt.tight_layout(); plt.show()
res.figure_caption("case3_fit")

# %% [markdown]
# Str2's five-direction port at the bolt (translations, twist and the two
# tilts of mass #1):

# %%
port_in = [ii[n] for n in ("force_d1_m1", "force_d2_m1", "torque_z_m1", "torque_r2_m1", "torque_r1_m1")]
port_out = [oi[n] for n in ("acc_d1_m1", "acc_d2_m1", "rotacc_z_m1", "rotacc_r2_m1", "rotacc_r1_m1")]
K3, K3_port = cn.port_model(case3, port_in, port_out)

# %% [markdown]
# **The twist needs the CFS's torsional modal weights.**  Str2's
# accelerometers sit off the vertical axis, so in the bolted structure they
# see the twist of the CFS bottom plate (5.6.2 suspected exactly this);
# constraining the twist needs the weights $\alpha^{(m)}$ of the CFS's
# torsional modes, which a point mass at the centre cannot give (it does
# not load them).  So Case 3 adds one more CFS partial identification: the
# same 0.953 kg as a disc of known polar inertia $J$ (`lss_inertia`) at the
# bottom-plate centre, measured with the same experiment as the UFF files,
# and the Fig. 5.1 LFT with the generalised mass ${\rm diag}(\hat m, \hat m, J)$
# on the port $(x, y, \theta)$ of the bottom centre.

# %%
cfs_inertia_test = truth.cfs_truth(mass_at_bottom_centre=lss_mass, inertia_at_bottom_centre=lss_inertia)
w_j, H_j = band_select(*measure_frf(cfs_inertia_test, rng=rng, **exp_settings), cfs_band, stride=freq_stride)
S_xyt = mw.sensor_map_at_point(sensors, platform=3, point=(0.0, 0.0), directions=("x", "y", "theta"))
est_j = initial_estimates(w_j, H_j, 9, actuator_inputs=(3, 4, 5), hold_fs=sample_rate_hz, allow_unstable=True)
cfs_wj = mw.identify_attachment_weights(cfs, w_j, H_j, {"bottom_centre_xyt": S_xyt}, "bottom_centre_xyt",
                                        [1.0, 1.0, lss_inertia / lss_mass], mass_unit=lss_mass,
                                        hold_fs=sample_rate_hz, hold_iterations=hold_iterations,
                                        f_modified=mw.modified_frequency_start(cfs.f, est_j.f))
res.claim("sec_5_7.case3.cfs_inertia_test.alpha_converged", cfs_wj.converged, note=cfs_wj.message)
print("CFS modal weights from the mass + inertia test (unit 0.953 kg):", np.round(cfs_wj.alpha, 5))


# %% [markdown]
# **The Case-3 prediction.** The CFS weights are converted to a 1 kg unit
# (Str2's port is calibrated), the CFS attachment model gets the port
# $(x, y, \theta)$ of the bottom centre plus the two tilt "ground" channels, and
# it is connected to Str2's five-direction port model with no pairs
# removed (`n_drop=0`).
# The prediction is compared with the combined data (metric) and each
# joined truth mode below 40 rad/s with the nearest predicted mode.

# %%
cfs_w_kg = mw.mass_ratio_normalisation(cfs_wj, 1.0)        # Str2's port is calibrated in N and kg
P3, P3_port = cn.attachment_model(cfs, cfs_w_kg, S_xyt, n_ground=2)
preds[3] = cn.predict_connection(P3, K3, P3_port, K3_port, weights=[cfs_wj], n_drop=0, allow_unconverged=True)
outs3 = list(range(6)) + [P3.noutputs + oi[n] for n in ("str2_acc1_d1", "str2_acc2_d1", "str2_acc1_d2", "str2_acc2_d2")]
H_pred[3] = cn.prediction_frf(preds[3], w_exp, exp_inputs, outs3, hold_fs=sample_rate_hz)
metric[3] = cn.log_magnitude_rms_error(w_exp, H_pred[3], H_exp, band=metric_band)
om3, pairs3, err3 = cn.predicted_mode_errors(preds[3], ref, band=(0.3, 150))
print("Case 3 predicted modes (rad/s):", np.round(om3[om3 < 45], 3))

# %%
# (Case 3 joins by a rigid bolt - both tilts of mass #1 constrained to the non-tilting plate - while the
# truth's joint is compliant, calibrated to the 11.0 rad/s of 5.6: the exact-fixture reference below shows
# what that modelling error alone costs.)
res.claim("sec_5_7.case3.log_rms_error", metric[3], tol=0.1,
          note="Case 3 prediction, all 60 channels, 3-40 rad/s (target: below 0.1 decade)")
res.claim("sec_5_7.case3.max_mode_freq_err", float(np.max(np.abs(err3))), tol=0.01, expected=True,
          note="every combined truth mode below 40 rad/s vs the nearest Case-3 predicted mode: within 1 %")
for i, e in enumerate(err3):
    res.claim(f"sec_5_7.case3.mode_{i + 1}_freq_err", abs(e), tol=0.01,
              note=f"joined truth mode {ref[i]:.4g} rad/s (relative)")

# %% [markdown]
# **Reference: the exact fixture model.** The same connection with the
# simulator's exact Case-3 fixture model instead of the identified one
# (a truth reference, not an estimate) separates the identification error
# of Str2's port model from the error of the connection method itself.

# %%
Kx, Kx_port = sys3, asm.Port(inputs=tuple(port_in), outputs=tuple(port_out))
pred3x = cn.predict_connection(P3, Kx, P3_port, Kx_port, weights=[cfs_wj], n_drop=0, allow_unconverged=True)
_, _, err3x = cn.predicted_mode_errors(pred3x, ref, band=(0.3, 150))
res.claim("sec_5_7.case3_exact_fixture.max_mode_freq_err", float(np.max(np.abs(err3x))), tol=0.01,
          note="identified CFS (+ mass/inertia test) joined to the exact Case-3 fixture model (truth reference): "
               "the method with a perfect Str2 port model")
show_table([[i + 1, ref[i], om3[pairs3[i][0]], err3[i], err3x[i]] for i in range(ref.size)],
           ["mode", "truth joined (reference)", "Case 3 predicted", "rel. error",
            "rel. error with the exact fixture model (reference)"],
           caption="Case 3: predicted vs the joined truth")

# %%
fig, axes = plt.subplots(1, 2, figsize=(12, 4))
plot_rms_sums(axes[0], w_exp, {"experimental combined": H_exp[:, :6], "predicted Case 2": H_pred[2][:, :6],
                               "predicted Case 3": H_pred[3][:, :6]},
              styles={"experimental combined": {"ls": "--"}, "predicted Case 2": {"ls": ":"}},
              title="Case 3 vs Case 2: RMS of the 36 CFS channels")
plot_frf_magnitude(axes[1], w_exp, {"experimental": H_exp[:, 7, 0], "predicted Case 3": H_pred[3][:, 7, 0]},
                   styles={"experimental": {"ls": "--"}}, title="Case 3: VC1 → Str2 accel. 2, dir. 1")
plt.tight_layout(); plt.show()
res.figure_caption("case3_prediction")

# %% [markdown]
# ## Section 5.7 — negative residual weights and unstable predictions
#
# If a fitted $\alpha^{(r)}$ is negative the prediction of a passive system
# has unstable poles (5.7).  The fits above:

# %%
rows = []
for case in (1, 2):
    for d in (1, 2):
        wt = str2_w[case, d]
        rows.append([f"Case {case}", d, wt.alpha_res, wt.alpha_res_std,
                     "negative: warned" if wt.alpha_res < 0 else "≥ 0",
                     "yes" if wt.alpha_res_identifiable else "no: prediction flagged"])
show_table(rows, ["case", "direction", "α_res (unit 0.953 kg)", "std. error", "sign", "identifiable"],
           caption="Residual modal weights")

# %% [markdown]
# The unstable poles of every prediction:

# %%
for case in (1, 2, "1w", "2w", "2i", 3):
    up = preds[case].unstable_poles
    print(f"Case {case}: {up.size} unstable poles in the full connected model" +
          (f": {np.round(up, 4)}" if up.size else ""))
    negative = case in (1, 2) and any(str2_w[case, d].alpha_res < 0 for d in (1, 2))
    if negative:     # 5.7: a negative fitted alpha_res -> warn and show the unstable poles; never silent
        res.claim(f"sec_5_7.case{case}.negative_alpha_res_flagged", bool(preds[case].flagged), expected=True,
                  note=f"a fitted alpha_res is negative: the prediction has {up.size} unstable poles "
                       f"{np.round(up, 4).tolist()} and must be flagged, not returned silently")
    else:
        res.claim(f"sec_5_7.case{case}.n_unstable_poles", int(up.size), tol=0,
                  note="poles with positive real part of the full connected model (Fig. 4.13); a passive "
                       "joined structure has none")

# %% [markdown]
# ## The ordering of the prediction quality
#
# Required by the analysis (and checked on synthetic data in
# `tests/test_connection.py`): Case 1 worse than Case 2, the improved Case
# 2 better than Case 2, Case 3 best.  The claims below state what this
# simulation gives; they are not tuned to pass.  The improved Case 2 is
# better than Case 2 and Case 3 is the best, but **Case 1 comes out better
# than Case 2**, with the thesis's procedure (fitted $\alpha^{(r)}$) and with
# the weighed-mass safeguard applied to both alike: the simulated rod
# fixture holds mass #1 kinematically, so the Case-2 test sees neither
# Str2's inertia at the bolt nor how the flexible mode loads it, while the
# soft flexure of Case 1 leaves the masses' inertia in the pendulum modes,
# which the mass test at mass #1 does weigh.  The thesis's Case 2 hardware
# evidently coupled the rod less rigidly; today's rod, being exactly
# kinematic, cannot (the thesis's compliant rod is run in "The thesis's
# experiment and today's, side by side" above).  The other half of the reversal is
# that our Case 1 is *better* than the thesis's: the thesis's Case-1 model
# had two modes at 0.084 and 0.113 rad/s (Table 5.6), below the 0.1 Hz
# (0.63 rad/s) start of its chirp and far below any wire pendulum, which
# its connection turned into "LSS" modes at 0.11 and 0.79 rad/s; the
# simulated wire's lower pendulum mode lies inside our fit band (Table 5.5
# section above), so our Case-1 model carries no such artefact and
# predicts the first bending pair well.

# %%
print({k: round(v, 4) for k, v in metric.items()})
show_table([[f"Case {k}", metric[k]] for k in (1, 2, "1w", "2w", "2i", 3)], ["prediction", "log-RMS error (decades)"],
           caption="Prediction-quality metric, 3-40 rad/s, all 60 channels")

# %%
res.claim("sec_5_6.ordering.case1_worse_than_case2", bool(metric[1] > metric[2]), expected=True,
          note=f"E1 = {metric[1]:.4g}, E2 = {metric[2]:.4g}")
res.claim("sec_5_6.ordering_weighed.case1_worse_than_case2", bool(metric["1w"] > metric["2w"]), expected=True,
          note=f"with the weighed-mass safeguard on both: E1w = {metric['1w']:.4g}, E2w = {metric['2w']:.4g}")
res.claim("sec_5_6.ordering.improved_better_than_case2", bool(metric["2i"] < min(metric[2], metric["2w"])),
          expected=True, note=f"E2i = {metric['2i']:.4g} below both Case-2 predictions")
res.claim("sec_5_7.ordering.case3_best", bool(metric[3] < min(v for k, v in metric.items() if k != 3)), expected=True,
          note=f"E3 = {metric[3]:.4g}")
res.claim("sec_5_7.case3_vs_case2.log_rms_ratio", metric[3] / metric[2], tol=1.0,
          note="how far Case 3's error falls below Case 2's (ratio)")

# %% [markdown]
# ## Qualitative targets of 5.6
#
# * The joined truth has its first bending pair near 4.6 rad/s (thesis: the
#   5.5/5.6 pair "moved to about 4.7") and the Str2 flexible mode at the
#   thesis's 11.0 rad/s: the compliance of the bolted joint is *calibrated*
#   to that measured mode (target `str2.bolted.flexible_mode`), so
#   `sec_5_6.experiment.str2_flexible_mode` is a calibration check, not a
#   prediction.  With a rigid bolt the strips that give 5.5.1's "about 12"
#   clamped would put it higher (bolting onto the CFS raises it); only a
#   joint softer than the clamp reconciles both figures.  The price: the soft
#   joint adds a joined mode of Str2 tilting on it (in the truth's joined
#   modes printed above), and Case 3 below, which joins Str2 by a rigid
#   bolt (tilts constrained), no longer models the joint the truth has.
# * Case 1 (Table 5.6 above): as in the thesis, the Str2 pendulum modes are
#   constrained into the lowest joined modes (near 1.5 rad/s), the upper
#   pendulum pair moves down from about 8.8 to about 7 rad/s (thesis: from
#   8.3 to 5.9 and 6.0) and the flexible mode is not predicted (the
#   identified Case 1 model has none); the CFS pair is predicted *above*
#   the joined truth, as the thesis's Case 1 seemed to move it up.
# * Case 2: the thesis predicted the fundamental near 4.9 and pushed the
#   second first-bending mode down to 3.2 rad/s; here the whole bottom plate
#   is clamped by the massless, rigid Str2 model and the unstable pair
#   appears instead (see above); the weighed-mass safeguard removes the
#   clamp and the unstable pair, and the a posteriori improvement, started
#   there, lowers the error further through the quasi-static terms (the
#   Str2 mode's frequency is not determined by the combined data, see the
#   improvement table).
# * Case 3 (not in the thesis): the fixture model is fitted to the noise
#   level (exact hold, suspension modes below the band, stiff local modes
#   above it), and the prediction with the simulator's exact fixture model
#   is as good as with the identified one
#   (`sec_5_7.case3_exact_fixture.max_mode_freq_err`): Str2's port no longer
#   limits the prediction.  The CFS side does: its mass + inertia test has
#   the same gravity stiffening as the mass test above, its weight fit does
#   not converge (`sec_5_7.case3.cfs_inertia_test.alpha_converged`), and the
#   joined modes near the second bending pair miss the truth by more than
#   the 1 % of `sec_5_7.case3.max_mode_freq_err`.

# %%
pair = truth_modes[:2]
res.claim("sec_5_6.experiment.first_bending_pair", float(np.mean(pair)), thesis=t56["experiment"]["first_bending_pair"],
          tol=0.05, note="mean of the joined truth's first bending pair (rad/s)")
res.claim("sec_5_6.experiment.str2_flexible_mode", float(str2.bolted_flexible_mode()[0]), thesis=t56["experiment"]["str2_flexible_mode"],
          tol=0.1, note="Str2 flexible mode in the joined truth (rad/s); a calibration target of the twin "
                        "(str2.bolted.flexible_mode), so a check of the calibration, not a prediction")
# counted up to 45 rad/s (the band truth_modes was taken in), not the metric band's 40: the CFS's mode 9
# sits at 40 rad/s, and Str2's weight on the bays lifts it across a 40 rad/s edge
count_band = (metric_band[0], 45.0)
n_cfs_band = int(np.sum((truth.modal_properties()["omega"] > count_band[0]) & (truth.modal_properties()["omega"] < count_band[1])))
n_joined_band = int(np.sum((truth_modes > count_band[0]) & (truth_modes < count_band[1])))
res.claim("sec_5_6.experiment.added_modes", n_joined_band - n_cfs_band, thesis=t56["experiment"]["added_modes"], tol=0,
          note=f"modes the joined truth has in {count_band[0]:g}-{count_band[1]:g} rad/s beyond the CFS's own (truth "
               "reference); the thesis's combined data showed one (5.6: 'additional dynamics ... at 11.0 rad/sec')")
print(f"wall time: {time.perf_counter() - t_start:.1f} s")

# %% [markdown]
# ## Claims of this page

# %%
show_table([[c.id, c.thesis, c.value, c.rel_diff, c.passed] for c in res.claims],
           ["claim", "thesis", "computed", "rel. diff", "pass"])
res.write(results_dir);
