# %% [markdown]
# # Chapter 7 — Control of the CFS without and with Str2 attached
#
# Chapter 7 of the thesis puts H∞/μ controllers on the Caltech Flexible
# Structure (CFS): first the voice-coil controller of 7.2.3 (three voice
# coils, accelerometers 4–6, disturbance at proof mass 1), then controllers
# that must survive the *docking* of the secondary structure Str2 (7.3).
#
# Every controller on this page is designed on **identified models only**
# (the CFS model from the measured FRFs `data/cfs_frf_full.uff`, Chapter 3;
# Str2's attachment model from a simulated fixture experiment, 5.5/5.7),
# reduced (Hankel singular values above $10^{-4}$), put in block-diagonal
# real form and discretised with a zero-order hold at 200 Hz (7.2.2), and
# then evaluated **in discrete time on the truth simulators** with the
# one-sample computation delay — the loop the real computer would run.  The
# truth is used only there, clearly labelled.  The design flow is
# `cfs_support.control_design`.
#
# Performance is measured as in 7.2.1: the RMS sum, frequency by frequency,
# of the transfer functions from the disturbance to the sensors,
#
# $$r(\omega) = \Big(\sum_{i \in \{4,5,6\}} |T_{i,\mathrm{pm1}}(j\omega)|^2\Big)^{1/2},
# \qquad \text{peak reduction of mode } m = \frac{\max_{|\omega-\omega_m|\le 0.1\omega_m} r_{\rm open}}
# {\max_{|\omega-\omega_m|\le 0.1\omega_m} r_{\rm closed}}.$$

# %% parameters
profile = "full"
results_dir = "../results"
id_w_max = 45.0          # rad/s: identification band (modes up to 40 rad/s)
id_step = 1              # every id_step-th measured frequency
id_max_nfev = 60         # function evaluations per identification stage
n_modes = 9              # Table 3.3
disturbance_gain = 6.0   # Fig. 6.4 weight gain (performance level)
additive_level = 0.06    # eq. 6.7
multiplicative_level = 0.06
noise_level = 0.01
max_controller_gain = 10.0
rho_max = 0.45           # 6.5.3
n_freq_mu = 200          # mu / D-scale grid
w_mu = (1.0, 300.0)      # rad/s
n_iter = 2               # K-steps of the D-K iteration (1 = plain sub-optimal H-inf)
dscale_order = 0         # D-scale fit order
hsv_threshold = 1e-4     # 7.2.2
fs = 200.0               # Hz
n_eval = 3000            # frequencies of the discrete closed-loop evaluation
peak_target = 10.0       # 7.2.3: "modal peak reduction of at least 10:1 for the first few modes"
n_first = 5              # "the first five modes" (7.3.2)

# %%
import time
import warnings
import numpy as np
import matplotlib.pyplot as plt
import control

from cfs_support import control_design as cd
from cfs_support.docking import peak_reduction, nearest_axis_poles
from cfs_support.uff import read_frf_uff
from cfs_support.plotting import plot_frf_magnitude, plot_frf_phase, rms_sum, show_table
from cfs_support.results import Results

from slycot.exceptions import SlycotResultWarning

warnings.simplefilter("ignore", SlycotResultWarning)   # AB09MD notes non-minimal controllers (kept minimal)
res = Results("07_docked_control", profile)
VC, PM1 = [0, 1, 2], 3
ACC456 = [3, 4, 5]
t_start = time.perf_counter()

# %% [markdown]
# ## The nominal model, identified from the measured FRFs
#
# As in notebook 06: the voice-coil columns first, then the proof-mass-1
# column with its actuator dynamics (eq. 5.2), from
# `data/cfs_frf_full.uff` (chirp, 1 % sensor noise).  The controller sees
# only this model.

# %%
w_data, H_data, in_names, out_names = read_frf_uff("../data/cfs_frf_full.uff")
sel = np.where(w_data <= id_w_max)[0][::id_step]
t0 = time.perf_counter()
model = cd.identify_cfs_model(w_data[sel], H_data[sel][:, :, VC + [PM1]], n_modes, max_nfev=id_max_nfev)
G_id = model.to_statespace()
G_nom = control.StateSpace(G_id.A, G_id.B, G_id.C[ACC456], G_id.D[ACC456])   # vc1-3 + pm1 -> acc 4-6
f_id = np.sort(model.f)
print(f"identification: {time.perf_counter() - t0:.1f} s; modes (rad/s) {np.round(f_id, 3)}")

# %% [markdown]
# ## 7.2.3 Voice-coil control (Figs. 7.1–7.3)
#
# The synthesis setup of Figs. 6.9–6.10 (6 % additive and multiplicative
# uncertainty, 1 % sensor noise, effort weight 1/10, Padé model of the
# 1.5-sample delay, disturbance at proof mass 1 scaled by $g/(s+1)^2$) and a
# D-K iteration with the ρ rule of thumb of 6.5.3.

# %%
setup_kw = dict(control_inputs=VC, disturbance_inputs=[PM1], disturbance_integrators=2,
                disturbance_gain=disturbance_gain, additive=additive_level,
                multiplicative=multiplicative_level, noise=noise_level,
                max_controller_gain=max_controller_gain, delay=1.5 / fs)
w_mu_grid = np.geomspace(w_mu[0], w_mu[1], n_freq_mu)
design_kw = dict(n_iter=n_iter, order=dscale_order, rho_max=rho_max)
t0 = time.perf_counter()
des_nom = cd.design_controller(G_nom, w_mu_grid, **design_kw, **setup_kw)
print(f"design: {time.perf_counter() - t0:.1f} s; μ peak {des_nom.mu_peak:.3f}; "
      f"controller {des_nom.K.nstates} states; generalized plant {des_nom.setup.P.nstates} states")

# %% [markdown]
# Implementation (7.2.2) and evaluation on the **truth** CFS
# (`cfs_support.truth.cfs_truth`, evaluation only) at 200 Hz with the
# one-sample computation delay.  All six accelerometers are recorded so that
# Fig. 7.3 (the unsensed mid-bay sensors 1–3) can be drawn from the same loop.

# %%
from cfs_support.truth import cfs_truth   # evaluation only: the designs never see it

truth = cfs_truth()
w_eval = np.linspace(2.0, 60.0, n_eval)
ALL_ACC = list(range(6))
loop_kw = dict(control_inputs=VC, measured_outputs=ACC456, disturbance_inputs=[PM1],
               performance_outputs=ALL_ACC, omega=w_eval)
imp_nom = cd.implement_and_evaluate(des_nom.K, truth, fs=fs, hsv_threshold=hsv_threshold, **loop_kw)
cl = imp_nom.loop
H_ol, H_cl = cl.frd_open[:, 3:6], cl.frd[:, 3:6]     # acc 4-6 / pm1
pr_nom = peak_reduction(w_eval, H_ol, H_cl, f_id)
print(f"implemented loop on the truth: stable = {cl.stable}, spectral radius {cl.spectral_radius:.5f}; "
      f"controller {imp_nom.n_states_before} -> {imp_nom.n_states_after} states")

# %% [markdown]
# ### Fig. 7.1 analogue: RMS sum at accelerometers 4–6, open and closed loop

# %%
r_ol, r_cl = rms_sum(H_ol), rms_sum(H_cl)
fig, ax = plt.subplots(figsize=(7.5, 4.2))
plot_frf_magnitude(ax, w_eval, {"open loop (truth)": r_ol, "closed loop (truth, 200 Hz)": r_cl},
                   styles={"open loop (truth)": {"ls": "--"}}, ylabel="RMS sum, acc 4–6 / pm 1",
                   title="Fig. 7.1 — best voice-coil controller (truth CFS)")
ax.set_xscale("log")
plt.show()
show_table([[m + 1, pr_nom.mode_freqs[m], pr_nom.open_peak[m], pr_nom.closed_peak[m], pr_nom.ratio[m],
             pr_nom.ratio_db[m]] for m in range(n_modes)],
           ["mode", "ω identified (rad/s)", "open-loop peak", "closed-loop peak", "reduction (open:closed)", "dB"],
           caption="Peak reduction per mode (window ±10 % around each identified mode), truth, acc 4–6")
for m in range(n_modes):
    tgt = peak_target if m < n_first else 1.0
    res.claim(f"fig_7_1.peak_reduction.mode_{m + 1}", tgt / float(pr_nom.ratio[m]), tol=1.0,
              note=f"target/ratio with ratio = open:closed peak of the RMS sum at acc 4-6 (truth, 200 Hz, "
                   f"1-sample delay) = {pr_nom.ratio[m]:.3g}; target {tgt:g}:1 (first {n_first} modes: 7.2.3's "
                   "10:1; higher modes: any reduction); passes if value <= 1")
min5 = float(np.min(pr_nom.ratio[:n_first]))
res.claim("fig_7_1.peak_reduction.min_first5", peak_target / min5, tol=1.0,
          note=f"peak_target/min(ratio over the first {n_first} modes); passes if the smallest reduction "
               f"is at least {peak_target:g}:1 (7.2.3 'at least 10:1'); value {min5:.3g}:1")
res.claim("fig_7_1.stable", bool(cl.stable), note="implemented voice-coil controller on the truth CFS")
res.claim("sec_7_2_2.states_after", imp_nom.n_states_after, tol=35,
          note="states after HSV > 1e-4 truncation (thesis: around 30); passes if <= 35")

# %% [markdown]
# ### How close to the rigid-body limit?
#
# 7.2.3: "the response of the system appears to be approaching that of a
# double differentiator", $r(\omega) \approx c\,\omega^2$: a rigid structure
# shaken through the proof-mass dynamics.  A log least-squares fit of
# $c\,\omega^2$ to the open- and closed-loop RMS sums (band 3–45 rad/s) and
# the deviation from it: the closer to 0 dB, the more rigid the structure
# looks.

# %%
dd_band = (3.0, 45.0)
dd_ol = cd.double_differentiator_fit(w_eval, r_ol, dd_band)
dd_cl = cd.double_differentiator_fit(w_eval, r_cl, dd_band)
show_table([["open loop", dd_ol.slope, dd_ol.rms_db, dd_ol.max_db], ["closed loop", dd_cl.slope, dd_cl.rms_db, dd_cl.max_db]],
           ["truth", "free log-log slope", "RMS deviation from c·ω² (dB)", "max deviation (dB)"],
           caption="Distance from the double-differentiator (rigid-body) limit, acc 4–6 / pm 1")
res.claim("sec_7_2_3.double_differentiator.rms_db_closed", dd_cl.rms_db, tol=dd_ol.rms_db,
          note="RMS dB deviation of the closed-loop RMS sum from the best c w^2; passes if smaller than the "
               "open loop's (the controller moves the response toward the rigid-body limit)")

# %% [markdown]
# ### Fig. 7.2 analogue: proof mass 1 to accelerometer 6
#
# The thesis notes that the controller seems to remove transmission zeros
# (near 18 rad/s) and that the phase becomes smooth.

# %%
fig, axs = plt.subplots(2, 1, figsize=(7.5, 6), sharex=True)
c62 = {"open loop (truth)": cl.frd_open[:, 5, 0], "closed loop (truth)": cl.frd[:, 5, 0]}
sty = {"open loop (truth)": {"ls": "--"}}
plot_frf_magnitude(axs[0], w_eval, c62, styles=sty, title="Fig. 7.2 — proof mass 1 to accelerometer 6")
plot_frf_phase(axs[1], w_eval, c62, styles=sty)
axs[0].set_xscale("log")
plt.show()

# %% [markdown]
# ### Fig. 7.3 analogue: all six accelerometers
#
# Energy removed from the modal peaks at the controlled sensors moves into
# the open-loop valleys and to the unsensed mid-bay accelerometers 1–3.

# %%
r_ol6, r_cl6 = rms_sum(cl.frd_open), rms_sum(cl.frd)
r_ol13, r_cl13 = rms_sum(cl.frd_open[:, :3]), rms_sum(cl.frd[:, :3])
fig, ax = plt.subplots(figsize=(7.5, 4.2))
plot_frf_magnitude(ax, w_eval, {"open loop, all six": r_ol6, "closed loop, all six": r_cl6,
                                "closed loop, acc 1–3 only": r_cl13},
                   styles={"open loop, all six": {"ls": "--"}, "closed loop, acc 1–3 only": {"ls": ":"}},
                   ylabel="RMS sum / pm 1", title="Fig. 7.3 — response at all accelerometers (truth)")
ax.set_xscale("log")
plt.show()
pr6 = peak_reduction(w_eval, cl.frd_open, cl.frd, f_id)
pr13 = peak_reduction(w_eval, cl.frd_open[:, :3], cl.frd[:, :3], f_id)
show_table([[m + 1, pr_nom.ratio[m], pr6.ratio[m], pr13.ratio[m]] for m in range(n_modes)],
           ["mode", "acc 4–6", "all six", "acc 1–3 (unsensed)"], caption="Peak reduction per mode by sensor group")
amp_13 = float(np.max(r_cl13 / r_ol13))
print(f"largest closed/open amplification: acc 4-6 {pr_nom.max_amplification:.2f} at "
      f"{pr_nom.max_amplification_freq:.1f} rad/s; acc 1-3 {amp_13:.2f} at {w_eval[np.argmax(r_cl13 / r_ol13)]:.1f} rad/s")
res.claim("fig_7_3.energy_shifted_to_unsensed", bool(amp_13 > 1.0),
          note="somewhere the closed-loop response at the unsensed accelerometers 1-3 exceeds the open loop "
               "(7.2.3: energy shifted to locations without control sensing)")

# %% [markdown]
# ## Claims of this chapter

# %%
print(f"total run time {time.perf_counter() - t_start:.1f} s")
show_table([[c.id, c.value, c.tol, c.passed] for c in res.claims], ["claim", "computed", "tol", "pass"])
res.write(results_dir);
