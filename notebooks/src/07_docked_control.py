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
#
# **How the disturbance enters.**  The disturbance is taken as a physical,
# continuous input (an analogue sinusoid at the proof-mass command), and the
# accelerations are read at the 200 Hz sampling instants
# (`closed_loop_discrete(..., disturbance="analog")`: exact for the sampled
# loop).  The alternative, a disturbance written by the computer through the
# same zero-order hold, is shown beside it for the voice-coil controller:
# with the truth's idealised proof-mass loop (eq. 3.14: its force is flat,
# $m_p p_1 p_2 d$, far above the band) every jump of a held staircase goes
# straight into the sampled accelerations, a broadband floor that no
# controller can remove and that a real actuator's roll-off would not have.

# %% parameters
# --- run and output
profile = "full"
results_dir = "../results"
seed = 7
# --- identification of the nominal CFS model (Chapter 3, notebook 06)
id_w_max = 45.0          # rad/s: identification band (modes up to 40 rad/s)
id_step = 1              # every id_step-th measured frequency
id_max_nfev = 60         # function evaluations per identification stage
n_modes = 9              # Table 3.3
# --- voice-coil synthesis setup (Figs. 6.9-6.10, 7.2.3)
disturbance_gain = 6.0   # Fig. 6.4 weight gain (performance level)
additive_level = 0.06    # eq. 6.7
multiplicative_level = 0.06
noise_level = 0.01
max_controller_gain = 10.0
emphasis_gains = [3.0, 8.0]    # band emphasis on the 14 rad/s pair (performance-weight shape), see 7.2.3 below
emphasis_width = 0.3           # its relative width
fig74_disturbance_gain = 2.0   # Fig. 7.4: less performance specified ...
fig74_uncertainty = 0.15       # ... and more (additive and multiplicative) uncertainty
# --- D-K iteration and mu grid (6.5)
rho_max = 0.45           # 6.5.3
n_freq_mu = 200          # mu / D-scale grid
w_mu = (1.0, 300.0)      # rad/s
n_iter = 2               # K-steps of the D-K iteration; 1: plain sub-optimal H-inf
dscale_order = 0         # D-scale fit order
# --- implementation and discrete evaluation (7.2.2)
hsv_threshold = 1e-4     # 7.2.2
fs = 200.0               # Hz
n_eval = 3000            # frequencies of the discrete closed-loop evaluation
disturbance_entry = "analog"   # "analog" (continuous disturbance) or "held" (through the D/A hold), see text
# --- targets (7.2.3, 7.3.2)
peak_target = 10.0       # 7.2.3: "modal peak reduction of at least 10:1 for the first few modes"
n_first = 5              # "the first five modes" (7.3.2)
# --- CFS attachment model from the mass-modified set (5.5.3)
mass_mod_file = "../data/cfs_frf_massmod_0953.uff"   # 5.5.3: 0.953 kg at the bottom-plate centre
cfs_geometry_file = "../data/cfs_truth.json"        # known sensor geometry only (positions, axes)
lss_mass = 0.953         # kg (5.5.3)
alpha_band = (3.0, 45.0) # rad/s, band of the partial identification
alpha_stride = 2         # every n-th frequency of the mass-modified set
# --- Str2 attachment model from the fixture (5.7)
str2_noise = 0.01        # relative noise on the Str2 fixture FRFs
str2_n_freq = 400        # frequencies of the Str2 fixture FRFs
str2_band = (1.0, 60.0)  # rad/s
# --- docking controllers and the docked truth (7.3.2)
robust_levels = 0.10     # 7.3.2, Fig. 7.13: 10 % additive and 10 % multiplicative
f_nyquist_keep = 90.0    # Hz: truth modes above are residualised for the 200 Hz loop (see text)
# --- design (b) by the thesis's procedure: lower the performance level until mu <= 1 (7.3.2)
level_low = 0.1          # lowest performance level (x disturbance_gain) searched
level_steps = 5          # bisection steps in log(level)
level_n_iter = 2         # K-steps of the D-K iteration per level tried
# --- the docking map (beyond the thesis): the uncertain parameters of the docked Str2
map_orientations_deg = [0.0, 30.0, 60.0, 90.0, 120.0, 150.0]   # Str2's direction 1 from the CFS x axis (Fig. 5.5)
map_thickness = [0.88, 0.94, 1.0, 1.06]   # strip thickness factors: Str2's stiffness (its flexible mode)
map_damping = [0.25, 1.0, 4.0]            # factors on Str2's strip damping (1: the truth's 1 % clamped)
map_mass = [0.9, 1.0, 1.1]                # factors on Str2's two block masses
map_levels = [0.5, 2.0, 4.0]              # performance levels (x disturbance_gain) of further nominal designs
plausible_band = (10.6, 12.2)             # rad/s, assumption: the thesis's Str2 direction-1 figures, 10.637 (Case 2,
                                          # 5.5.3) to "about 12" (clamped, 5.5.1), rounded outward
# --- proof-mass control (7.2.4)
pm_id_max_nfev = 20      # evaluations to add the proof-mass columns 2-3 to the identified model
pm_noise_level = 1.0     # sensor-noise weight of the proof-mass design (see text: the roll-off it buys)
pm_max_controller_gain = 0.1   # effort weight 1/0.1 (command in m per m/s^2)
pm_amplitudes = [0.05, 2.0, 13.0]   # N, peak voice-coil-1 chirp: small, medium, large (7.2.4)
pm_stroke = 0.0127       # m, finite travel used with the large disturbance (assumption: +-1/2 inch)
pm_duration = 40.96      # s, chirp record of the nonlinear experiments (Figs. 7.5, 7.6)
pm_n_avg = 3             # averages of the Fig. 7.6 experiment
# --- docking in the time domain (beyond the thesis)
sim_t_dock = 8.0         # s, docking instant of the time-domain simulation
sim_duration = 40.96     # s
sim_band = (0.5, 8.0)    # Hz, band of the pseudo-random proof-mass-1 disturbance
sim_level = 1e-3         # m, RMS scale of the proof-mass-1 displacement disturbance

# %%
import json
import time
import warnings
from functools import partial

import control
import matplotlib.pyplot as plt
import numpy as np
from slycot.exceptions import SlycotResultWarning

from cfs_support import connection as cn
from cfs_support import control_design as cd
from cfs_support import docking as dkg
from cfs_support import docking_map as dmap
from cfs_support import docking_simulation as dsim
from cfs_support import modal_weights as mw
from cfs_support import synthesis as sp
from cfs_support.assembly import Port, add_mass, connect_lft, modal_properties
from cfs_support.dk import closed_loop_frd, to_mu_structure
from cfs_support.evaluation import least_damped_near, nearest_axis_poles, peak_reduction
from cfs_support.implementation import implement_controller
from cfs_support.experiment import exact_frf, pseudo_random, with_relative_noise
from cfs_support.identification import fit_modal
from cfs_support.mu import mu_bounds, mu_upper_bound
from cfs_support.plotting import (plot_frf_phase, plot_log_magnitude, plot_mu_curves, plot_time_series, rms_sum,
                                  show_table)
from cfs_support.results import Results, rel_norm_diff, thesis_values
from cfs_support.synthesis import synthesis_setup
from cfs_support.systems import subsystem
from cfs_support.uff import read_frf_uff
# truth side, evaluation only (the designs never see them): the CFS, Str2 and the nonlinear proof masses
from cfs_support.truth import cfs_truth, proofmass as pmod, str2

# %%
warnings.simplefilter("ignore", SlycotResultWarning)   # AB09MD notes non-minimal controllers (kept minimal)
res = Results("07_docked_control", profile)
VC, PM1 = [0, 1, 2], 3
ACC456 = [3, 4, 5]
ALL_ACC = list(range(6))
t_start = time.perf_counter()
rng = np.random.default_rng(seed)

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
G_nom = subsystem(G_id, ACC456)   # vc1-3 + pm1 -> acc 4-6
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
truth = cfs_truth()   # evaluation only: the designs never see it
w_eval = np.linspace(2.0, 60.0, n_eval)
loop_kw = dict(control_inputs=VC, measured_outputs=ACC456, disturbance_inputs=[PM1],
               performance_outputs=ALL_ACC, omega=w_eval, disturbance=disturbance_entry)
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
plot_log_magnitude(ax, w_eval, {"open loop (truth)": r_ol, "closed loop (truth, 200 Hz)": r_cl},
                   styles={"open loop (truth)": {"ls": "--"}}, ylabel="RMS sum, acc 4–6 / pm 1",
                   title="Fig. 7.1 — best voice-coil controller (truth CFS)")
plt.show()
res.figure_caption("voice_coil_rms")

# %%
show_table([[m + 1, pr_nom.mode_freqs[m], pr_nom.open_peak[m], pr_nom.closed_peak[m], pr_nom.ratio[m],
             pr_nom.ratio_db[m]] for m in range(n_modes)],
           ["mode", "ω identified (rad/s)", "open-loop peak", "closed-loop peak", "reduction (open:closed)", "dB"],
           caption="Peak reduction per mode (window ±10 % around each identified mode), truth, acc 4–6")

# %% [markdown]
# The claims: 10:1 on the first five modes (7.2.3), any reduction above them.

# %%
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
# The same implemented controller with the disturbance written through the
# D/A hold instead (see the top of the page): the loop and its stability are
# the same, the measured reductions are not.

# %%
other_entry = "held" if disturbance_entry == "analog" else "analog"
imp_other = cd.implement_and_evaluate(des_nom.K, truth, Kd=imp_nom.Kd, **{**loop_kw, "disturbance": other_entry})
pr_other = peak_reduction(w_eval, imp_other.loop.frd_open[:, 3:6], imp_other.loop.frd[:, 3:6], f_id)
show_table([[m + 1, pr_nom.mode_freqs[m], pr_nom.ratio[m], pr_other.ratio[m]] for m in range(n_modes)],
           ["mode", "ω identified (rad/s)", f"reduction, {disturbance_entry} disturbance",
            f"reduction, {other_entry} disturbance"], caption="Peak reduction, acc 4–6: the two disturbance entries")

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
# How far above that rigid-body line does each open-loop peak stand?  The
# ratio of the peak to the closed loop's line $c\,\omega^2$ at the peak
# (`control_design.rigid_body_headroom`) is the reduction that removing the
# resonance alone can buy; a larger reduction needs the loop to push the
# response below the rigid-body line as well.

# %%
headroom = cd.rigid_body_headroom(w_eval, r_ol, dd_cl.gain, f_id)
show_table([[m + 1, f_id[m], headroom[m], pr_nom.ratio[m], pr_nom.ratio[m] / headroom[m]] for m in range(n_modes)],
           ["mode", "ω (rad/s)", "open-loop peak / closed-loop line c ω²", "achieved reduction",
            "achieved / headroom"], caption="Peak reduction against the rigid-body line")
missed = [m for m in range(n_first) if pr_nom.ratio[m] < peak_target]
res.claim("sec_7_2_3.shortfall_within_rigid_body_line", bool(all(headroom[m] < peak_target for m in missed)),
          note=f"every first-{n_first} mode that misses {peak_target:g}:1 (modes {[m + 1 for m in missed]}) stands "
               f"less than {peak_target:g}x above the closed loop's rigid-body line (headroom "
               f"{[round(float(headroom[m]), 2) for m in missed]}): the target would need the loop to drive the "
               "response below the rigid-body line")

# %% [markdown]
# Can the weights buy the 14 rad/s pair?  The H∞ design flattens the
# *weighted* closed loop, so a mode whose weighted open-loop peak is low is
# left alone.  A band emphasis on the performance outputs at the pair
# (`synthesis.band_emphasis_weight`, centred between the identified modes 4
# and 5) lifts it, with the rest of the setup unchanged:

# %%
emph_center = float(np.mean(f_id[3:5]))
emph = []   # (gain, design, implemented loop)
for g_e in emphasis_gains:
    w_e = sp.band_emphasis_weight(emph_center, g_e, emphasis_width)
    des_e = cd.design_controller(G_nom, w_mu_grid, **design_kw, **{**setup_kw, "performance_weight": w_e})
    emph.append((g_e, des_e, cd.implement_and_evaluate(des_e.K, truth, fs=fs, hsv_threshold=hsv_threshold, **loop_kw)))

# %%
rows = [["none (the design above)", des_nom.mu_peak, *pr_nom.ratio[:n_first]]]
emph_ratios = []
for g_e, des_e, imp_e in emph:
    pr_e = peak_reduction(w_eval, imp_e.loop.frd_open[:, 3:6], imp_e.loop.frd[:, 3:6], f_id)
    emph_ratios.append(pr_e.ratio)
    rows.append([f"×{g_e:g} at {emph_center:.2f} rad/s" + ("" if imp_e.loop.stable else " (UNSTABLE)"), des_e.mu_peak,
                 *pr_e.ratio[:n_first]])
show_table(rows, ["band emphasis", "μ peak", *[f"mode {m + 1}" for m in range(n_first)]],
           caption="Peak reduction at acc 4–6 (truth, 200 Hz) with a band emphasis on the 14 rad/s pair")

# %%
strong = emph_ratios[-1]
res.claim("sec_7_2_3.band_emphasis_tradeoff",
          bool(np.min(strong[3:5]) > np.min(pr_nom.ratio[3:5]) and np.max(strong[:2]) < np.min(pr_nom.ratio[:2])),
          expected=True,
          note=f"the strongest emphasis raises modes 4-5 to {np.round(strong[3:5], 3).tolist()} (from "
               f"{np.round(pr_nom.ratio[3:5], 3).tolist()}) and lowers modes 1-2 to {np.round(strong[:2], 3).tolist()} "
               f"(from {np.round(pr_nom.ratio[:2], 3).tolist()}): the 14 rad/s pair is bought with the first pair")


# %% [markdown]
# ### Fig. 7.2 analogue: proof mass 1 to accelerometer 6
#
# The thesis notes that the controller seems to remove transmission zeros
# (near 18 rad/s) and that the phase becomes smooth.

# %%
fig, axs = plt.subplots(2, 1, figsize=(7.5, 6), sharex=True)
c62 = {"open loop (truth)": cl.frd_open[:, 5, 0], "closed loop (truth)": cl.frd[:, 5, 0]}
sty = {"open loop (truth)": {"ls": "--"}}
plot_log_magnitude(axs[0], w_eval, c62, styles=sty, title="Fig. 7.2 — proof mass 1 to accelerometer 6")
plot_frf_phase(axs[1], w_eval, c62, styles=sty)
plt.show()
res.figure_caption("voice_coil_pm1_acc6")

# %% [markdown]
# ### Fig. 7.3 analogue: all six accelerometers
#
# Energy removed from the modal peaks at the controlled sensors moves into
# the open-loop valleys and to the unsensed mid-bay accelerometers 1–3.

# %%
r_ol6, r_cl6 = rms_sum(cl.frd_open), rms_sum(cl.frd)
r_ol13, r_cl13 = rms_sum(cl.frd_open[:, :3]), rms_sum(cl.frd[:, :3])
fig, ax = plt.subplots(figsize=(7.5, 4.2))
plot_log_magnitude(ax, w_eval, {"open loop, all six": r_ol6, "closed loop, all six": r_cl6,
                                "closed loop, acc 1–3 only": r_cl13},
                   styles={"open loop, all six": {"ls": "--"}, "closed loop, acc 1–3 only": {"ls": ":"}},
                   ylabel="RMS sum / pm 1", title="Fig. 7.3 — response at all accelerometers (truth)")
plt.show()
res.figure_caption("voice_coil_all_sensors")

# %%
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
# ### Fig. 7.4 analogue: less performance, more uncertainty
#
# 7.2.3: "the best method to avoid this is to trade off performance with
# uncertainty ... Figure 7.4 presents behavior of the CFS with a controller
# where performance has been reduced and uncertainty has been increased.
# Performance at the lowest frequency modes is not as good ... but
# excitation of the middle bay is smaller."  The same setup with the
# disturbance weight lowered to `fig74_disturbance_gain` and both
# uncertainty levels raised to `fig74_uncertainty`.

# %%
des_74 = cd.design_controller(G_nom, w_mu_grid, **design_kw, **{**setup_kw, "disturbance_gain": fig74_disturbance_gain,
                                                                 "additive": fig74_uncertainty,
                                                                 "multiplicative": fig74_uncertainty})
imp_74 = cd.implement_and_evaluate(des_74.K, truth, fs=fs, hsv_threshold=hsv_threshold, **loop_kw)
cl74 = imp_74.loop
fig, ax = plt.subplots(figsize=(7.5, 4.2))
plot_log_magnitude(ax, w_eval, {"open loop, all six": r_ol6, "closed loop, all six": rms_sum(cl74.frd),
                                "closed loop, acc 1–3 only": rms_sum(cl74.frd[:, :3]),
                                "best controller, acc 1–3 only": r_cl13},
                   styles={"open loop, all six": {"ls": "--"}, "closed loop, acc 1–3 only": {"ls": ":"},
                           "best controller, acc 1–3 only": {"ls": "-.", "lw": 0.8}},
                   ylabel="RMS sum / pm 1", title="Fig. 7.4 — less performance specified (truth)")
plt.show()
res.figure_caption("voice_coil_less_performance")

# %%
pr74 = peak_reduction(w_eval, cl74.frd_open[:, 3:6], cl74.frd[:, 3:6], f_id)
amp_13_74 = float(np.max(rms_sum(cl74.frd[:, :3]) / r_ol13))
show_table([["best (Figs. 7.1–7.3)", des_nom.mu_peak, *pr_nom.ratio[:3], amp_13],
            ["less performance (Fig. 7.4)", des_74.mu_peak, *pr74.ratio[:3], amp_13_74]],
           ["controller", "μ peak", "mode 1", "mode 2", "mode 3", "largest closed/open at acc 1–3"],
           caption="Performance (peak reduction at acc 4–6) traded against the mid-bay increase")
res.claim("fig_7_4.stable", bool(cl74.stable), note="less-performance controller on the truth at 200 Hz")
res.claim("fig_7_4.lower_low_mode_performance", bool(np.all(pr74.ratio[:3] < pr_nom.ratio[:3])), expected=True,
          note=f"modes 1-3 reduced less than by the best controller: {np.round(pr74.ratio[:3], 3).tolist()} vs "
               f"{np.round(pr_nom.ratio[:3], 3).tolist()} ('performance at the lowest frequency modes is not as good')")
res.claim("fig_7_4.smaller_mid_bay_increase", bool(amp_13_74 < amp_13), expected=True,
          note=f"largest closed/open ratio at the mid-bay accelerometers 1-3: {amp_13_74:.3g} vs {amp_13:.3g} for the "
               "best controller ('excitation of the middle bay is smaller')")

# %% [markdown]
# ### What comes out for the voice-coil controller
#
# * **Stable on the truth** at 200 Hz with the delay; the controller is
#   reduced by the Hankel-singular-value rule to the number of states in the
#   claims (thesis: 45–60 down to about 30).
# * **Peak reduction** (tables above).  The first pair and the 10.3 rad/s
#   torsion mode come down by about the thesis's "at least 10:1" with the
#   analogue disturbance; the same loop measured with a held disturbance
#   shows much less, the feed-through floor explained at the top.  The
#   14 rad/s pair (modes 4–5) is reduced only a little: with proof mass 1
#   as the shaker these modes stand only a little above the rigid-body line
#   (headroom table), so removing their resonance cannot give 10:1 there;
#   the claims that encode 10:1 for them fail.  A band emphasis on the pair
#   raises it, at the expense of the first pair (emphasis table); no
#   setting in that study gives 10:1 on all five modes.  Exploratory designs
#   (disturbance gains 6–200, 1–6 % uncertainty, 0.1–1 % noise, effort limits
#   10–300, ρ bounds 0.45–0.9, one or two integrators in the disturbance
#   weight, even the truth itself as the design model) did not change this.
#   The close modal pairs have identical ratios because their ±10 % windows
#   overlap.
# * **Double differentiator.** The closed-loop RMS sum is closer to a pure
#   $c\,\omega^2$ than the open loop (smaller dB deviation, slope nearer 2),
#   the trend 7.2.3 describes.
# * **Energy moved elsewhere** (Fig. 7.3): the unsensed accelerometers 1–3
#   are amplified in places where the closed loop is above the open loop.

# %% [markdown]
# ## 7.3 Robust control of the docked structure
#
# ### The identified models of the two structures (5.3, 5.5)
#
# The docking uncertainty of 7.3.1 needs both structures' force-to-
# acceleration models at the connection point, from identification only.
#
# **CFS (primary, $P$).** The bottom-plate centre has no actuator and no
# sensor.  As in Chapter 5 (notebook 05b), accelerometers 4–6 sit on the
# rigid bottom plate, so the plate-centre translations follow from their
# readings and the known geometry (`modal_weights.sensor_map_at_point`), and the
# modal weights $\alpha^{(m)}$ of the synthesised attachment forces,
# $b_{\rm attach} = \alpha^{(m)} c_{\rm attach}$, are identified from the
# measured mass-modified set (`data/cfs_frf_massmod_0953.uff`, 0.953 kg at
# the centre), then re-expressed per kilogram (`mass_ratio_normalisation`),
# so that the port force is in newtons.  The port is the two in-plane
# translations (the twist is not identifiable from a point mass).
#
# **Str2 (secondary, $K$).** The thesis's own candidate would be the
# improved Case-2 model of Chapter 5 (notebook 05b, 5.6.3).  It is not
# used, for two reasons found there: the Case-2 fixture (threaded rod, displacement-
# tracking exciter at mass #1) holds mass #1 kinematically, so its data
# cannot see Str2's inertia at the bolt (05b's Case-2 prediction clamps the
# bottom plate and has unstable poles); and the improved model is a fit
# *to the docked experiment* (5.6.3), so a controller designed with it would
# have seen the docked structure before docking.  Str2's attachment model
# is identified instead from the ideal fixture of 5.7 (05b's "Case 3":
# measured force and torque at the top face of mass #1, colocated translation and rotation
# sensing).  Two honest caveats: (i) a time-domain chirp on that fixture
# gives FRFs that are off by ~70 % (the 0.08 rad/s suspension modes of the
# almost free body never decay within the record), so the fixture's
# *steady-state* FRFs are used, with 1 % complex noise; (ii) the bolt clamps
# the rotations of mass #1, so the clamped-rotation accelerance is formed from
# the measured 4×4 port matrix by the Schur complement
# $H_{tt} - H_{tr}H_{rr}^{-1}H_{rt}$ (`control_design.clamp_channels_frd`)
# and fitted with one mode (the direction-1 bending, the direction-2 mode
# is far above the band) plus the mass-line residual.

# %%
with open(cfs_geometry_file) as fh:
    sensors = json.load(fh)["sensors"]
S_bc = mw.sensor_map_at_point(sensors, platform=3, point=(0.0, 0.0), directions=("x", "y"))
w_m, H_m, _, _ = read_frf_uff(mass_mod_file)
sel_m = np.flatnonzero((w_m >= alpha_band[0]) & (w_m <= alpha_band[1]))[::alpha_stride]
t0 = time.perf_counter()
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    cfs_w = mw.identify_attachment_weights(model, w_m[sel_m], H_m[sel_m][:, :, VC + [PM1]],
                                           {"bottom_centre": S_bc}, "bottom_centre", 1.0, mass_unit=lss_mass)
cfs_w1 = mw.mass_ratio_normalisation(cfs_w, 1.0)          # port force in N
P_att, port_att = cn.attachment_model(model, cfs_w1, S_bc)  # inputs vc1-3, pm1, Fx, Fy; outputs acc1-6, ax, ay
print(f"CFS modal weights at the bottom centre: {time.perf_counter() - t0:.1f} s, converged {cfs_w.converged}, "
      f"relative error {cfs_w.relative_error:.3g}")

# %% [markdown]
# Str2's fixture measurement (truth side, labelled: only to simulate the
# experiment), the bolt's Schur complement and the one-mode fit:

# %%
w_s2 = np.linspace(str2_band[0], str2_band[1], str2_n_freq)
H_fix = with_relative_noise(exact_frf(str2.str2_case_truth(3, direction="both"), w_s2), str2_noise, rng)
# port: inputs force_d1, torque_r2, force_d2, torque_r1 ; colocated outputs acc_d1_m1, rotacc_r2_m1, acc_d2_m1, rotacc_r1_m1
H_bolt = cd.clamp_channels_frd(H_fix[:, [2, 3, 6, 7]][:, :, [0, 1, 2, 3]], keep=[0, 2], clamp=[1, 3])
fit_s2 = fit_modal(w_s2, H_bolt, 1, allow_unstable=True, max_nfev=100, progress=False)
K_str2 = fit_s2.model.to_statespace()
err_s2 = rel_norm_diff(fit_s2.model.frd(w_s2), H_bolt)
print(f"Str2 attachment model: mode {fit_s2.model.f[0]:.3f} rad/s, ζ {fit_s2.model.zeta[0]:.4f}, "
      f"mass line {np.round(np.diag(fit_s2.model.residual), 4)} (1/kg), relative fit error {err_s2:.3f}")
res.claim("sec_7_3.str2_model.fit_error", err_s2, tol=0.15,
          note="Str2 clamped-rotation attachment model (1 mode + residual) vs its fixture FRFs")

# %% [markdown]
# The two models joined by the connection of Fig. 4.13 (equal accelerations,
# opposite forces; `assembly.connect_lft`) predict the docked structure; the
# truth's modes are shown for reference (labelled: from the simulator):

# %%
PORT = Port((4, 5), (3, 4))          # Fx, Fy -> ax, ay in P below
P_cfs = subsystem(P_att, [3, 4, 5, 6, 7])
P_docked_id = connect_lft(P_cfs, K_str2, PORT)
f_dock_id = np.sort(modal_properties(P_docked_id)[0])
f_dock_id = f_dock_id[f_dock_id < id_w_max]
truth_docked_full = str2.str2_bolted_to_cfs()                    # evaluation only
f_dock_truth = np.sort(modal_properties(truth_docked_full)[0])
f_dock_truth = f_dock_truth[f_dock_truth < id_w_max]

# %%
nrow = max(f_dock_id.size, f_dock_truth.size)
pad = lambda a, k: a[k] if k < a.size else np.nan   # noqa: E731
show_table([[k + 1, pad(f_dock_id, k), pad(f_dock_truth, k)] for k in range(nrow)],
           ["mode", "predicted from identified models (rad/s)", "truth (rad/s)"],
           caption="Modes of the CFS with Str2 bolted on")
k_s2 = int(np.argmin(np.abs(f_dock_id - fit_s2.model.f[0] * 0.75)))   # the new mode between 10 and 14 rad/s
i_s2_truth = int(np.argmin(np.abs(f_dock_truth - f_dock_id[k_s2])))
res.claim("sec_7_3.docked_prediction.str2_mode_rel_err", abs(f_dock_id[k_s2] / f_dock_truth[i_s2_truth] - 1), tol=0.05,
          note=f"predicted Str2 mode {f_dock_id[k_s2]:.3f} rad/s vs truth {f_dock_truth[i_s2_truth]:.3f} rad/s "
               "(the mode the thesis saw at 11 rad/s)")

# %% [markdown]
# ### The docking uncertainty P̂ (Figs. 7.7–7.9) and which δ is which
#
# `docking.docking_uncertainty` builds $\hat P$ with
# $\mathcal F_l(\hat P, \delta I) = \mathcal F_l(P, -K^{-1}\hat\delta I)$,
# $\hat\delta = (1-\delta)/2$ (Fig. 7.7); the only inversion is
# $[K + \tfrac12 P_{22}]^{-1}$.  Section 7.3.1 says both "when $\delta = -1$,
# the resulting transfer function gives the original plant" and "$\delta = -1$
# generates the attached system".  Closing $\hat P$ numerically:

# %%
P_hat = dkg.docking_uncertainty(P_cfs, K_str2, p_port=PORT)
ext = dkg.docking_extremes(P_hat)
w_chk = np.linspace(2.0, 60.0, 400)
P11 = subsystem(P_cfs, range(3), range(4))
H11 = closed_loop_frd(P11, w_chk)
Hdock = closed_loop_frd(P_docked_id, w_chk)[:, :3, :4]
rows = []
for d in (+1.0, -1.0):
    Hd = closed_loop_frd(dkg.docked_family(P_hat, [d])[0], w_chk)
    rows.append([f"δ = {d:+g}", rel_norm_diff(Hd, H11), rel_norm_diff(Hd, Hdock)])
show_table(rows, ["closing P̂ with", "rel. difference from the original P₁₁", "rel. difference from the docked F_l(P, −K⁻¹)"],
           caption="The two ends of the docking family")

# %%
res.claim("sec_7_3_1.delta_plus1_is_original", rows[0][1], tol=1e-8,
          note="F_l(P_hat, +I) equals the undocked plant P11 (relative FRD difference); the thesis's first sentence "
               "('delta = -1 gives the original plant') has the sign of its printed Fig. 7.9, the map of Fig. 7.7 "
               "gives delta = +1")
res.claim("sec_7_3_1.delta_minus1_is_docked", rows[1][2], tol=1e-8,
          note="F_l(P_hat, -I) equals the docked structure F_l(P, -K^-1) (relative FRD difference); the thesis's "
               "second sentence is the right one")
print(f"docking_extremes: original at δ = {ext.delta_original:+g}, docked at δ = {ext.delta_docked:+g}; "
      f"P̂ has {P_hat.nstates} states = {P_cfs.nstates} (CFS) + {K_str2.nstates} (Str2), as 7.3.1 says")

# %% [markdown]
# So **δ = +1 is the original plant and δ = −1 the docked one** (with the map
# $\hat\delta = (1-\delta)/2$ of Fig. 7.7).  The first of the two sentences
# in 7.3.1 belongs to the printed Fig. 7.9, whose whole Δ-input column has
# the opposite sign — the same family with $\delta \to -\delta$.
#
# ### The three docking controllers (Figs. 7.11–7.13)
#
# * **(a)** the best nominal voice-coil controller of 7.2.3 (above);
# * **(b)** the same additive and multiplicative uncertainty plus the docking
#   block on $\hat P$, a full complex 2×2 block as in the thesis
#   ("a full complex Δ-block is used here");
# * **(c)** 10 % additive and 10 % multiplicative uncertainty, no
#   structural block, on the nominal model.
#
# Each is implemented as in 7.2.2 and run at 200 Hz on the truth CFS and on
# the truth CFS with Str2 bolted on (`str2.str2_bolted_to_cfs`).  The bolted
# truth has a 390 Hz mode (Str2 in its stiff direction), above the 100 Hz
# Nyquist frequency, which `closed_loop_discrete` refuses; it is residualised
# statically (`control_design.residualize_fast_modes`, DC-matched), far above
# any controller bandwidth.

# %%
spec_full = dkg.structural_spec(P_hat, kind="full")
hat_kw = {**setup_kw, "measured_outputs": [0, 1, 2], "performance_outputs": [0, 1, 2]}
t0 = time.perf_counter()
design_b_at = lambda level, n_it: cd.design_controller(   # noqa: E731
    P_hat, w_mu_grid, structural=spec_full, **{**design_kw, "n_iter": n_it},
    **{**hat_kw, "disturbance_gain": level * disturbance_gain})
level_search = cd.robust_performance_level(partial(design_b_at, n_it=level_n_iter), high=1.0, low=level_low,
                                           n_steps=level_steps)
des_rob = (level_search.design if level_n_iter == n_iter else design_b_at(level_search.level, n_iter))
t_b = time.perf_counter() - t0
t0 = time.perf_counter()
des_big = cd.design_controller(G_nom, w_mu_grid, **design_kw,
                               **{**setup_kw, "additive": robust_levels, "multiplicative": robust_levels})
t_c = time.perf_counter() - t0
print(f"designs: (b) {t_b:.1f} s, (c) {t_c:.1f} s")

# %% [markdown]
# ### Design (b) by the thesis's procedure: the performance level for μ ≤ 1
#
# The thesis designs (b) with "the same additive and multiplicative
# descriptions, but adding in the structural uncertainty", and scales the
# desired performance back where the uncertainty demands it (7.3.2).  Here the
# performance weight (the disturbance-weight gain of Fig. 6.4, times a
# *level*) is lowered from the nominal level 1 by bisection in log(level)
# until the μ peak of the D-K design on P̂ is at most 1
# (`control_design.robust_performance_level`; `level_n_iter` K-steps per
# level tried); (b) below is the design at the level found.

# %%
show_table([[lv, mu_lv, mu_lv <= 1.0] for lv, mu_lv in zip(level_search.levels, level_search.mu_peaks)],
           ["performance level (× disturbance gain)", "μ peak", "μ ≤ 1"],
           caption=f"Design (b): levels tried; kept level {level_search.level:.3g} "
                   f"({'μ ≤ 1 reached' if level_search.met else 'μ ≤ 1 NOT reached in the bracket'}), "
                   f"final design ({n_iter} K-steps) μ peak {des_rob.mu_peak:.3f}")
res.claim("fig_7_12.level_for_mu_1", bool(level_search.met), expected=True,
          note=f"the search found a performance level (x the nominal disturbance gain {disturbance_gain:g}) at which "
               f"design (b) on P_hat reaches mu <= 1 with {level_n_iter} K-steps: kept level {level_search.level:.3g} "
               f"({'reached' if level_search.met else 'NOT reached down to the lowest level tried'})")
res.claim("fig_7_12.nominal_level_robust", bool(level_search.met and level_search.level >= 1.0), expected=True,
          note="the thesis's (b) used the same weights as the nominal controller (7.3.2 mentions scaling back only for "
               f"(c)); here mu <= 1 needs level {level_search.level:.3g} (1 = the nominal level)")

# %% [markdown]
# Each controller implemented once and run on the truth CFS and on the
# (residualised) bolted truth:

# %%
truth_docked, removed_hz = cd.residualize_fast_modes(truth_docked_full, f_nyquist_keep)
print(f"bolted truth: residualised modes at {np.round(removed_hz, 1)} Hz")
loop46 = {**loop_kw, "performance_outputs": ACC456}
designs = {"a": ("(a) nominal", des_nom), "b": ("(b) docking block", des_rob), "c": ("(c) 10 % + 10 %", des_big)}
figno = {"a": "7.11", "b": "7.12", "c": "7.13"}
evals = {key: tuple(cd.implement_on_plants(des.K, [truth, truth_docked], fs=fs, hsv_threshold=hsv_threshold,
                                           **loop46)) for key, (_, des) in designs.items()}
ol_dock_poles = nearest_axis_poles(control.sample_system(truth_docked, 1 / fs), n=12)
i_ol = int(np.argmin(np.abs(ol_dock_poles.frequency - f_dock_truth[i_s2_truth])))
print(f"open-loop Str2 mode on the bolted truth: {ol_dock_poles.frequency[i_ol]:.3f} rad/s, "
      f"ζ = {ol_dock_poles.damping[i_ol]:.4f}")

# %% [markdown]
# Figs. 7.11–7.13 analogues: RMS sum at accelerometers 4–6 to proof mass 1,
# on the original CFS (left) and with Str2 docked (right), open loop dashed.

# %%
fig, axs = plt.subplots(3, 2, figsize=(11, 10), sharex=True)
for row, (key, (label, _)) in enumerate(designs.items()):
    for col, (name, imp) in enumerate((("original CFS", evals[key][0]), ("CFS + Str2", evals[key][1]))):
        lp = imp.loop
        plot_log_magnitude(axs[row, col], w_eval, {"open loop": rms_sum(lp.frd_open), "closed loop": rms_sum(lp.frd)},
                           styles={"open loop": {"ls": "--"}}, ylabel="RMS sum acc 4–6",
                           title=f"Fig. {figno[key]} {label}: {name}" + ("" if lp.stable else " — UNSTABLE"))
plt.tight_layout()
plt.show()
res.figure_caption("docking_controllers")

# %% [markdown]
# Per loop: stability, the poles nearest the imaginary axis and the peak
# reduction on the plant's own modes (identified CFS, predicted docked):

# %%
rows, summary, perf_db = [], {}, {}
for key, (label, des) in designs.items():
    for name, imp, fm in (("original", evals[key][0], f_id), ("docked", evals[key][1], f_dock_id)):
        lp = imp.loop
        ap = nearest_axis_poles(lp.poles, n=3, dt=1 / fs)
        pr = peak_reduction(w_eval, lp.frd_open, lp.frd, fm)
        summary[key, name] = (lp, ap, pr, fm)
        perf_db[key, name] = float(np.mean(pr.ratio_db[:n_first]))
        rows.append([label, name, lp.stable, float(np.max(ap.s.real)),
                     ", ".join(f"{z.real:.3f}{z.imag:+.2f}j" for z in ap.s), float(np.min(pr.ratio[:n_first])),
                     float(pr.ratio[0]), des.mu_peak, imp.n_states_before, imp.n_states_after])
show_table(rows, ["controller", "plant", "stable", "max Re s (1/s)", "3 poles nearest the axis (s = fs ln z)",
                  "min peak reduction, first 5 modes", "mode 1 reduction", "μ peak (design)", "states", "after reduction"],
           caption="The three docking controllers on the truth (200 Hz, one-sample delay)")

# %% [markdown]
# The claims: stability as the thesis found it (Fig. 7.11(b): the nominal
# controller on the docked structure "is unstable"), 10:1 for (a) on the CFS,
# any reduction elsewhere, and each design's μ peak.

# %%
for key, (label, des) in designs.items():
    fig_id = f"fig_{figno[key].replace('.', '_')}"
    for name in ("original", "docked"):
        lp, ap, pr, fm = summary[key, name]
        thesis_unstable = key == "a" and name == "docked"     # Fig. 7.11(b): "the closed loop performance is unstable"
        res.claim(f"{fig_id}.{name}.stable", bool(lp.stable), expected=not thesis_unstable,
                  note=f"{label} on the {name} truth at 200 Hz; expected = the thesis's outcome "
                       f"({'unstable' if thesis_unstable else 'stable'}); the value is what the simulation gives")
        if not thesis_unstable:
            res.claim(f"{fig_id}.{name}.max_real_pole", float(np.max(ap.s.real)), tol=0.0,
                      note="largest real part (1/s) of the equivalent s = fs ln z of the closed-loop poles; "
                           "passes if <= 0 (stable)")
        else:
            print(f"{label} on the docked truth: largest Re s = {np.max(ap.s.real):.4f} 1/s")
        for m in range(n_first):
            if key == "a" and name == "original":     # the best nominal controller on the CFS: 7.2.3's 10:1
                res.claim(f"{fig_id}.{name}.peak_reduction.mode_{m + 1}", peak_target / float(pr.ratio[m]), tol=1.0,
                          note=f"target/ratio, ratio {pr.ratio[m]:.3g}:1 at {fm[m]:.2f} rad/s; passes at >= 10:1")
            else:                                      # the thesis gives no number here: the peak must come down
                res.claim(f"{fig_id}.{name}.peak_reduction.mode_{m + 1}", 1.0 / float(pr.ratio[m]), tol=1.0,
                          note=f"closed:open peak, ratio {pr.ratio[m]:.3g}:1 at {fm[m]:.2f} rad/s; passes if the "
                               "controller reduces the peak at all (no 10:1 target for this configuration)")
    res.claim(f"{fig_id}.mu_peak", des.mu_peak, tol=1.0,
              note="mu upper-bound peak of the design's closed loop on its own setup (<= 1: robust performance)")

# %% [markdown]
# The thesis's statements about the three controllers are comparative, so
# they are scored on one number per loop: the mean peak reduction in dB
# over the first five modes of the plant it runs on.  "A small performance
# loss" for (b) on the original CFS is taken as less than 3 dB below (a).

# %%
show_table([[designs[k][0], perf_db[k, "original"], perf_db[k, "docked"]] for k in designs],
           ["controller", "original CFS (dB)", "CFS + Str2 (dB)"],
           caption=f"Mean peak reduction over the first {n_first} modes")
res.claim("fig_7_11.docked.loses_performance", bool(perf_db["a", "docked"] < perf_db["a", "original"]), expected=True,
          note=f"(a) {perf_db['a', 'docked']:.3g} dB docked vs {perf_db['a', 'original']:.3g} dB original "
               "(7.3.2: the nominal controller loses its damping once Str2 is docked)")
res.claim("fig_7_12.original.small_performance_loss", perf_db["a", "original"] - perf_db["b", "original"], tol=3.0,
          note="dB of mean reduction that (b) gives up against (a) on the original CFS; passes below 3 dB "
               "('a small performance loss')")
res.claim("fig_7_12.docked.better_than_nominal", bool(perf_db["b", "docked"] > perf_db["a", "docked"]), expected=True,
          note=f"(b) {perf_db['b', 'docked']:.3g} dB vs (a) {perf_db['a', 'docked']:.3g} dB on the docked truth")
res.claim("fig_7_13.docked.less_than_docking_block", bool(perf_db["c", "docked"] < perf_db["b", "docked"]),
          expected=True, note=f"(c) {perf_db['c', 'docked']:.3g} dB vs (b) {perf_db['b', 'docked']:.3g} dB on the "
                              "docked truth (7.3.2: (c) is stable, 'its performance is not as good')")

# %% [markdown]
# The Str2 mode in closed loop: its damping with each controller, against
# the open loop.  The thesis's nominal controller *destabilised* this mode
# ("the tail wagging the dog"); here the outcome is stated as it comes out.

# %%
rows = [["open loop", ol_dock_poles.frequency[i_ol], ol_dock_poles.damping[i_ol]]]
for key, (label, _) in designs.items():
    f_j, z_j = least_damped_near(evals[key][1].loop.poles, f_dock_truth[i_s2_truth], dt=1 / fs)
    rows.append([label, f_j, z_j])
    res.claim(f"fig_{figno[key].replace('.', '_')}.docked.str2_mode_unstable", bool(z_j < 0), expected=(key == "a"),
              note=f"least-damped closed-loop pole near the Str2 mode: ζ = {z_j:.4f} "
                   f"(open loop {ol_dock_poles.damping[i_ol]:.4f})")
show_table(rows, ["loop", "ω (rad/s)", "ζ"], caption="Least-damped pole near the Str2 mode (bolted truth)")

# %% [markdown]
# ### Beyond the thesis: the docking map
#
# Is that outcome an accident of the simulated Str2?  The thesis gives
# Str2's mass and modes but not its damping, and the orientation of its
# bending axes relative to the CFS axes (Fig. 5.5) is an assumption of the
# truth.  The implemented controllers — (a) at the thesis's weights, nominal
# designs at other performance levels, (b) and (c) — are run on a grid of
# bolted truths (`docking_map.docking_map`, through the one parallel map
# `cfs_support.sweep`): Str2's **orientation** (the angle of its direction 1
# from the CFS x axis, `str2_bolted_to_cfs(orientation=...)`), its
# **stiffness** (strip thickness, `str2.scaled_strips`: the flexible mode
# moves through the thesis's 11 rad/s), its **damping** (a factor on the
# strips' damping) and its **mass** (a factor on the two blocks).  Each point
# is the 200 Hz loop with the one-sample delay, judged by
# `cfs_support.stability`; the Str2 mode's closed-loop damping is that of the
# least-damped pole within 1.5 rad/s of the plant's own Str2 mode.  The
# plant factory below is the only truth-side code (labelled); the map module
# never sees the truth.

# %%
def docked_truth(orientation, thickness, damping, mass):
    """The bolted truth at one map point (truth side), residualised above f_nyquist_keep, and its Str2 mode."""
    p = str2.varied_parameters(thickness_factor=thickness, damping_factor=damping, mass_factor=mass)
    plant = cd.residualize_fast_modes(str2.str2_bolted_to_cfs(params=p, orientation=orientation), f_nyquist_keep)[0]
    return dmap.DockedPoint(plant, str2.bolted_flexible_mode(p)[0])


# %%
t0 = time.perf_counter()
level_designs = {lv: cd.design_controller(G_nom, w_mu_grid, **design_kw,
                                          **{**setup_kw, "disturbance_gain": lv * disturbance_gain})
                 for lv in map_levels}
ctrl = {"(a) nominal": evals["a"][0].Kd}
ctrl.update({f"nominal, level ×{lv:g}": implement_controller(d.K, fs=fs, hsv_threshold=hsv_threshold)[0]
             for lv, d in level_designs.items()})
ctrl.update({"(b) docking block": evals["b"][0].Kd, "(c) 10 % + 10 %": evals["c"][0].Kd})
print(f"nominal designs at levels {map_levels}: {time.perf_counter() - t0:.1f} s; μ peaks "
      f"{[round(d.mu_peak, 3) for d in level_designs.values()]}")
map_axes = {"orientation": np.deg2rad(map_orientations_deg), "thickness": map_thickness, "damping": map_damping,
            "mass": map_mass}
t0 = time.perf_counter()
dock_map = dmap.docking_map(docked_truth, map_axes, ctrl, **{**loop46, "omega": None})
print(f"docking map: {len(dock_map.points)} points x {len(ctrl)} controllers in {time.perf_counter() - t0:.1f} s")

# %%
plausible = (dock_map.open_frequency >= plausible_band[0]) & (dock_map.open_frequency <= plausible_band[1])
at_model_orientation = dock_map.values("orientation") == 0.0
rows = []
for name in dock_map.controllers:
    j = dock_map.controllers.index(name)
    worst = int(np.argmax(dock_map.mode_real[:, j]))
    rows.append([name, dock_map.fraction_unstable(name), dock_map.fraction_unstable(name, plausible),
                 dock_map.fraction_unstable(name, plausible & at_model_orientation),
                 float(np.min(dock_map.mode_damping[:, j])), float(np.max(dock_map.max_real[:, j])),
                 ", ".join(f"{k} {np.rad2deg(v) if k == 'orientation' else v:g}" for k, v in dock_map.points[worst].items())])
show_table(rows, ["controller", "unstable fraction (whole map)",
                  f"unstable, plausible points (Str2 mode {plausible_band[0]:g}–{plausible_band[1]:g} rad/s)",
                  "unstable, plausible at the modelled orientation 0°", "least ζ near the Str2 mode",
                  "largest Re s (1/s)", "point of least ζ (orientation in °)"],
           caption=f"Docking map: {len(dock_map.points)} bolted truths "
                   f"(Str2 mode {dock_map.open_frequency.min():.2f}–{dock_map.open_frequency.max():.2f} rad/s, "
                   f"open-loop ζ {dock_map.open_damping.min():.4f}–{dock_map.open_damping.max():.4f})")

# %%
nominal_names = [n for n in dock_map.controllers if n.startswith("(a)") or n.startswith("nominal")]
ori_deg = np.asarray(map_orientations_deg)
fig, axs = plt.subplots(1, 2, figsize=(12, 4.2), sharey=True)
for ax, name in zip(axs, ("(a) nominal", "(b) docking block")):
    zg = dock_map.grid(name, "mode_damping")                    # (orientation, thickness, damping, mass)
    w_g = dock_map.open_frequency.reshape(dock_map.shape)
    for i_t, fac in enumerate(map_thickness):
        i_d, i_m = list(map_damping).index(1.0) if 1.0 in map_damping else 0, len(map_mass) // 2
        ax.plot(ori_deg, zg[:, i_t, i_d, i_m], marker="o",
                label=f"strips ×{fac:g} (Str2 mode ≈ {np.mean(w_g[:, i_t, i_d, i_m]):.1f} rad/s)")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("Str2 orientation: direction 1 from the CFS x axis (°)")
    ax.set_title(f"{name}: ζ of the Str2 mode in closed loop")
axs[0].set_ylabel("closed-loop ζ near the Str2 mode (< 0: unstable)")
axs[0].legend(fontsize=8)
plt.tight_layout()
plt.show()
res.figure_caption("docking_map_orientation")

# %%
t56_experiment_str2 = thesis_values("table_5_6")["experiment"]["str2_flexible_mode"]   # target (5.6)
res.claim("fig_7_11.docked_sensitivity.covers_thesis_mode",
          bool(dock_map.open_frequency.min() <= t56_experiment_str2 <= dock_map.open_frequency.max()), expected=True,
          note=f"the map's bolted Str2 modes ({dock_map.open_frequency.min():.3f}-{dock_map.open_frequency.max():.3f} "
               f"rad/s) bracket the thesis's {t56_experiment_str2} rad/s (Str2's modes are calibration targets of the "
               "twin: this checks only that the map spans the calibrated value)")
frac_a = dock_map.fraction_unstable("(a) nominal")
res.claim("sec_7_3_2.docking_map.nominal_unstable_fraction", frac_a, tol=1.0,
          note=f"fraction of the {len(dock_map.points)} map points where the nominal controller (a) (thesis weights) is "
               "not stable on the bolted truth (informative; the thesis saw one point, unstable)")
res.claim("sec_7_3_2.docking_map.nominal_unstable_plausible", bool(dock_map.fraction_unstable("(a) nominal", plausible) > 0),
          expected=True,
          note=f"(a) is unstable at some physically plausible point (Str2 mode within {plausible_band} rad/s, the span "
               f"of the thesis's Str2 figures; orientations {map_orientations_deg} deg, damping x{min(map_damping):g}-"
               f"{max(map_damping):g}, block mass x{min(map_mass):g}-{max(map_mass):g}): the thesis's outcome. "
               "The band is the thesis's Str2 data, which the twin is calibrated to")
res.claim("sec_7_3_2.docking_map.any_nominal_level_unstable",
          bool(any(dock_map.fraction_unstable(n) > 0 for n in nominal_names)), expected=True,
          note=f"some nominal design (performance levels 1 and {map_levels} x the thesis's) is unstable somewhere on the map")
res.claim("sec_7_3_2.docking_map.robust_stable_at_modelled_orientation",
          bool(dock_map.fraction_unstable("(b) docking block", plausible & at_model_orientation) == 0), expected=True,
          note="(b) is stable at every plausible point with Str2 in the orientation its identified model has "
               "(direction 1 = CFS x, as the fixture of 5.7 measured it): robust to the docking it was designed for")
res.claim("sec_7_3_2.docking_map.robust_stable_everywhere",
          bool(dock_map.fraction_unstable("(b) docking block") == 0), expected=True,
          note=f"(b) stable over the whole map, orientation included (unstable fraction "
               f"{dock_map.fraction_unstable('(b) docking block'):.3g}); the docking block of P_hat contains only the "
               "identified Str2, in one orientation")

# %% [markdown]
# ### Why: the loop's gain and phase at the Str2 mode
#
# A root locus over the loop gain shows the mechanism ("the tail wagging the
# dog").  With the controller's output scaled, $u = k\,K y$, the Str2 pole
# starts at $k = 0$ at its open-loop place and moves as $k$ grows
# (`docking_map.gain_locus`).  Its departure $ds/dk$ at $k = 0$ — the *modal
# loop gain* — is exact (the delayed loop's matrix is affine in $k$): its
# magnitude is how strongly the loop acts on the mode, its phase where it
# pushes it (180°: pure damping; 0°: straight towards instability).  To
# first order the mode is unstable at $k = 1$ when $\mathrm{Re}(ds/dk)$
# exceeds the mode's own decay rate $\zeta\omega$: the loop's *gain* at the
# mode against Str2's *damping*, with the *phase* deciding the sign.  Shown:
# (a) at the default bolted truth, (a) at its least-damped map point and,
# for each controller unstable somewhere on the map, its least-damped point.

# %%
default_point = dict(orientation=0.0, thickness=1.0, damping=1.0, mass=1.0)
cases = [("(a) nominal", "default Str2", default_point)]
j_a = dock_map.controllers.index("(a) nominal")
cases.append(("(a) nominal", "least-damped map point", dock_map.points[int(np.argmax(dock_map.mode_real[:, j_a]))]))
for name in dock_map.controllers:
    j = dock_map.controllers.index(name)
    if not np.all(dock_map.stable[:, j]):
        cases.append((name, "least-damped map point", dock_map.points[int(np.argmax(dock_map.mode_real[:, j]))]))
gains = np.linspace(0.0, 2.0, 101)
loci = []
for name, where, pt in cases:
    dp = docked_truth(**pt)
    loci.append((name, where, pt, dmap.gain_locus(dp.plant, ctrl[name], dp.mode_frequency, gains, **loop46)))

# %%
fig, ax = plt.subplots(figsize=(7.5, 5))
for name, where, _pt, gl in loci:
    line, = ax.plot(gl.s.real, gl.s.imag, label=f"{name}, {where}")
    ax.plot(gl.s.real[0], gl.s.imag[0], "x", color=line.get_color())
    k1 = int(np.argmin(np.abs(gl.gains - 1.0)))
    ax.plot(gl.s.real[k1], gl.s.imag[k1], "o", color=line.get_color())
ax.axvline(0.0, color="k", lw=0.8)
ax.set_xlabel("Re s (1/s)")
ax.set_ylabel("Im s (rad/s)")
ax.set_title("Str2 pole as the loop gain k goes 0 (×) → 1 (●) → 2")
ax.legend(fontsize=8)
plt.show()
res.figure_caption("docking_root_locus")
rows = []
for name, where, pt, gl in loci:
    k1 = int(np.argmin(np.abs(gl.gains - 1.0)))
    rows.append([name, where, np.rad2deg(pt["orientation"]), pt["thickness"], pt["damping"], pt["mass"],
                 gl.s[0].real, gl.gain, gl.phase_deg, gl.predicted_real, gl.s[k1].real, gl.margin])
show_table(rows, ["controller", "point", "orientation (°)", "strips ×", "damping ×", "mass ×", "open-loop Re s",
                  "|ds/dk| (1/s)", "phase of ds/dk (°)", "Re s at k=1, first order", "Re s at k=1", "gain margin k"],
           caption="The Str2 mode under the loop: modal loop gain (gain and phase) and the gain margin of the mode")
# %% [markdown]
# The same modal loop gain over Str2's orientation (the other parameters at
# their defaults), for (a) and (b), drawn in the complex plane: each point is
# $ds/dk$ at one orientation, the dashed line the Str2 mode's own decay rate
# $\zeta\omega$.  A point to the right of the line destabilises the mode (to
# first order): the loop's phase at the mode decides the direction, its gain
# the distance.

# %%
def modal_loop_gain(name, orientation):
    """gain_locus of controller `name` at the default Str2 turned to `orientation` (k = 0 and 1 only)."""
    dp = docked_truth(**{**default_point, "orientation": float(orientation)})
    return dmap.gain_locus(dp.plant, ctrl[name], dp.mode_frequency, np.array([0.0, 1.0]), **loop46)


ori_loci = {name: [modal_loop_gain(name, o) for o in map_axes["orientation"]]
            for name in ("(a) nominal", "(b) docking block")}
fig, ax = plt.subplots(figsize=(7, 5))
for name, gls in ori_loci.items():
    sl = np.array([g.slope for g in gls])
    line, = ax.plot(sl.real, sl.imag, "o-", label=name)
    for o, z_ in zip(map_orientations_deg, sl):
        ax.annotate(f"{o:g}°", (z_.real, z_.imag), textcoords="offset points", xytext=(4, 4), fontsize=8,
                    color=line.get_color())
decay = -float(np.mean([g.s[0].real for g in ori_loci["(a) nominal"]]))
ax.axvline(decay, ls="--", color="k", lw=0.8, label=f"Str2's own decay rate ζω ≈ {decay:.3f} 1/s")
ax.axvline(0.0, color="k", lw=0.5)
ax.axhline(0.0, color="k", lw=0.5)
ax.set_xlabel("Re ds/dk (1/s): > ζω destabilises")
ax.set_ylabel("Im ds/dk (1/s)")
ax.set_title("Modal loop gain at the Str2 mode over Str2's orientation")
ax.legend(fontsize=8)
plt.show()
res.figure_caption("docking_modal_gain")

# %%
res.claim("sec_7_3_2.docking_mechanism.first_order_sign",
          all((r[9] < 0) == (r[10] < 0) for r in rows), expected=True,
          note="for every locus shown, the first-order prediction Re s0 + Re(ds/dk) has the sign of the computed "
               "Re s at k = 1: the modal loop gain (the loop's gain and phase at the Str2 mode against Str2's own "
               "damping) explains the stability of the docked loop")

# %% [markdown]
# ### What comes out for the docking controllers
#
# The outcomes are the claims above, computed on whatever truth is the
# default; how to read them:
#
# * **(a)** (`fig_7_11.docked.stable`, scored against the thesis's
#   *unstable*): the phase of the nominal controller's modal loop gain at
#   the Str2 mode (the loci table) says whether it adds damping to that mode
#   (phase above 90°) or removes it (below 90°), and its magnitude against
#   Str2's own decay rate whether removing it is enough to destabilise.  The
#   map (`sec_7_3_2.docking_map.*`) says whether the default truth's verdict
#   holds over Str2's orientation, stiffness, damping and mass and over the
#   performance level (`sec_7_3_2.docking_map.nominal_unstable_plausible`,
#   `...any_nominal_level_unstable`); the thesis's outcome is reproduced only
#   where those claims pass.  Whatever the stability, (a) loses
#   **performance** on the docked structure (`fig_7_11.docked.loses_performance`).
# * **(b)**, designed on P̂ with the docking block at the performance level
#   the μ ≤ 1 search found (`fig_7_12.level_for_mu_1`), is judged on both
#   plants and over the map.  Its docking block contains the *identified*
#   Str2 in one orientation: the map separates the points that the block
#   covers (orientation 0°) from those it does not.
# * **(c), 10 % additive and multiplicative**, is judged alike (7.3.2: "its
#   performance is not as good").
# * The 14 rad/s pair stays poorly reduced by all three (see the
#   rigid-body headroom of 7.2.3 above).

# %% [markdown]
# ## 7.3.2 The mass-modified CFS (Fig. 7.10)
#
# The thesis put 430 g and 953 g at the bottom bay of the controlled CFS,
# with a controller "designed with the 953 gram mass attached to the model of
# the CFS".  Here the 953 g is attached to the **identified** model through its
# synthesised bottom-centre port (the α-weighted attachment model above,
# `assembly.add_mass`, Fig. 4.6), the controller is designed on that model
# with the voice-coil setup of 7.2.3, and it is run at 200 Hz on the truth
# with 0, 430 and 953 g at the bottom-plate centre
# (`cfs_truth(mass_at_bottom_centre=...)`).

# %%
G_mass_full = add_mass(P_att, lss_mass, port_att)
G_mass = subsystem(G_mass_full, ACC456, range(4))
des_mass = cd.design_controller(G_mass, w_mu_grid, **design_kw, **setup_kw)
masses = (0.0, 0.430, lss_mass)
mass_truths = [cfs_truth(mass_at_bottom_centre=mkg) for mkg in masses]   # evaluation only
mass_eval = dict(zip(masses, cd.implement_on_plants(des_mass.K, mass_truths, fs=fs, hsv_threshold=hsv_threshold,
                                                    **loop46)))
fig, ax = plt.subplots(figsize=(7.5, 4.2))
curves = {"open loop, unmodified (truth)": rms_sum(mass_eval[0.0].loop.frd_open)}
curves.update({f"closed loop, {1000 * mkg:.0f} g": rms_sum(mass_eval[mkg].loop.frd) for mkg in masses})
plot_log_magnitude(ax, w_eval, curves, styles={"open loop, unmodified (truth)": {"ls": "--"}},
                   ylabel="RMS sum acc 4–6 / pm 1", title="Fig. 7.10 — controller designed with 953 g, mass-modified truth")
plt.show()
res.figure_caption("mass_modified_cfs")

# %%
band_hi = (w_eval >= 15.0) & (w_eval <= 45.0)
rows = []
for mkg, tm in zip(masses, mass_truths):
    lp = mass_eval[mkg].loop
    f_m = np.sort(modal_properties(tm)[0])[:n_first]   # truth modes: window centres
    pr = peak_reduction(w_eval, lp.frd_open, lp.frd, f_m)
    hi = float(np.sqrt(np.mean(rms_sum(lp.frd)[band_hi] ** 2)))
    rows.append([1000 * mkg, lp.stable, lp.spectral_radius, float(np.min(pr.ratio)), hi])
    res.claim(f"fig_7_10.mass_{1000 * mkg:.0f}g.stable", bool(lp.stable),
              note="controller designed on the identified model + 953 g, run on the mass-modified truth")
show_table(rows, ["mass (g)", "stable", "spectral radius", "min peak reduction, first 5 modes (own open loop)",
                  "closed-loop RMS 15–45 rad/s"], caption="Controller of Fig. 7.10 on the mass-modified truth")
res.claim("fig_7_10.mass_lowers_high_freq_response", bool(rows[2][4] < rows[0][4]),
          note=f"closed-loop RMS level 15-45 rad/s with 953 g ({rows[2][4]:.4g}) below the unmodified one "
               f"({rows[0][4]:.4g}); 7.3.2: 'addition of these masses slightly reduces the higher frequency responses'")

# %% [markdown]
# As in the thesis, the controller stays stable with either mass, and the
# added mass lowers the closed-loop response above 15 rad/s ("additional mass
# reduces the effect of disturbances on the system because the structure has
# a larger inertia").  Against each configuration's *own* open loop the
# smallest first-five-mode ratio is below 1 — again the 14 rad/s pair, where
# this design moves energy.

# %% [markdown]
# ## 7.2.4 Proof-mass control (Figs. 7.5–7.6)
#
# The second arrangement of 7.2.2: the three proof masses (displacement
# commands through their local loops, eq. 3.14) minimise the bottom-bay
# accelerations 4–6, the disturbance is voice coil 1.  The identified model
# gets the proof-mass columns 2 and 3 (stage 2 of the fit, started from the
# model above).  The proof-mass channels have a large feed-through
# (displacement in, acceleration out: $m_p s^2 G(s) \to m_p p_1 p_2$), so
# a controller that does not roll off is destabilised at the Nyquist
# frequency by the ZOH and the one-sample delay (every design with 1 % sensor
# noise tried for this page was unstable on the truth at $z=-1$); the
# sensor-noise weight is raised to `pm_noise_level`, which rolls the
# controller off.  The linear truth (`cfs_truth`) gives the designed loop;
# the nonlinear actuators of `cfs_support.proofmass` (stiction, bearing
# noise, force saturation) give what the hardware would do.

# %%
model_pm = cd.identify_cfs_model(w_data[sel], H_data[sel], n_modes, proof_mass_column=(3, 4, 5),
                                 max_nfev=pm_id_max_nfev, stage1=model)
Gp_id = model_pm.to_statespace()
G_pmc = subsystem(Gp_id, ACC456)   # vc1-3, pm1-3 -> acc 4-6

# %%
PMS = [3, 4, 5]
pm_setup_kw = dict(control_inputs=PMS, disturbance_inputs=[0], disturbance_integrators=0, disturbance_gain=1.0,
                   additive=additive_level, multiplicative=multiplicative_level, noise=pm_noise_level,
                   max_controller_gain=pm_max_controller_gain, delay=1.5 / fs)
des_pm = cd.design_controller(G_pmc, w_mu_grid, **design_kw, **pm_setup_kw)
imp_pm = cd.implement_and_evaluate(des_pm.K, truth, fs=fs, hsv_threshold=hsv_threshold, control_inputs=PMS,
                                   measured_outputs=ACC456, disturbance_inputs=[0], performance_outputs=ALL_ACC,
                                   omega=w_eval, disturbance=disturbance_entry)
pr_pm_lin = peak_reduction(w_eval, imp_pm.loop.frd_open, imp_pm.loop.frd, f_id)
print(f"proof-mass controller: μ {des_pm.mu_peak:.3f}, {imp_pm.n_states_before} -> {imp_pm.n_states_after} states; "
      f"linear truth loop stable = {imp_pm.loop.stable}")
res.claim("fig_7_5.linear.stable", bool(imp_pm.loop.stable), note="proof-mass controller on the linear truth, 200 Hz")

# %% [markdown]
# The same implemented controller through the nonlinear proof masses (truth
# side, evaluation only), one chirp record per disturbance level:

# %%
pm_model = pmod.proof_mass_model()
t0 = time.perf_counter()
pm_runs = {}
for amp in pm_amplitudes:
    extra = {"stroke": pm_stroke} if amp == max(pm_amplitudes) else {}
    pm_runs[amp] = pmod.disturbance_frf(imp_pm.Kd, amp, model=pm_model, rng=seed, duration=pm_duration, **extra)
print(f"nonlinear experiments: {time.perf_counter() - t0:.1f} s")

# %%
fig, axs = plt.subplots(1, 2, figsize=(12, 4.2))
plot_log_magnitude(axs[0], w_eval, {"open loop (linear truth)": rms_sum(imp_pm.loop.frd_open),
                                    "closed loop (linear truth)": rms_sum(imp_pm.loop.frd)},
                   styles={"open loop (linear truth)": {"ls": "--"}}, ylabel="RMS sum, all six acc / vc 1",
                   title="Fig. 7.5 — proof-mass controller, linear truth", xlim=(2.0, 60.0))
r_mid = pm_runs[pm_amplitudes[1]]
curves = {"open loop": r_mid.rms_open}
curves.update({f"closed, {a:g} N" + (" (stroke limit)" if a == max(pm_amplitudes) else ""): pm_runs[a].rms_closed
               for a in pm_amplitudes if not pm_runs[a].diverged})
plot_log_magnitude(axs[1], r_mid.omega, curves, styles={"open loop": {"ls": "--"}}, ylabel="RMS sum, all six acc / vc 1",
                   title="Fig. 7.5 — through the nonlinear proof masses (chirp)", xlim=(2.0, 60.0))
plt.show()
res.figure_caption("proof_mass_controller")

# %%
rows = [["linear truth", "—", "—", float(np.min(pr_pm_lin.ratio[:3])), float(pr_pm_lin.ratio[0]), False]]
for amp, r in pm_runs.items():
    if r.diverged:
        rows.append([f"nonlinear, {amp:g} N", "—", "—", np.nan, np.nan, True])
        continue
    pr = peak_reduction(r.omega, r.rms_open, r.rms_closed, f_id[:3])
    rows.append([f"nonlinear, {amp:g} N", np.round(r.stuck_fraction, 2).tolist(),
                 np.round(1000 * r.peak_command, 2).tolist(), float(np.min(pr.ratio)), float(pr.ratio[0]), False])
show_table(rows, ["loop", "fraction of time stuck (pm 1–3)", "peak command (mm)", "min reduction, modes 1–3",
                  "mode-1 reduction", "diverged"], caption="Proof-mass controller: linear and nonlinear actuators")

# %%
res.claim("fig_7_5.less_than_voice_coils", bool(pr_pm_lin.ratio[0] < pr_nom.ratio[0]),
          note=f"mode-1 reduction with proof masses ({pr_pm_lin.ratio[0]:.3g}:1, all six acc / vc1) below the voice "
               f"coils' ({pr_nom.ratio[0]:.3g}:1): 'performance here is much less' (7.2.4)")
small, mid = pm_runs[pm_amplitudes[0]], pm_runs[pm_amplitudes[1]]
res.claim("fig_7_5.stiction_small_disturbance", bool(np.mean(small.stuck_fraction) > np.mean(mid.stuck_fraction)),
          note="the masses are stuck more of the time at the small disturbance (stiction, 3.4.2)")

# %% [markdown]
# **What comes out.** With linear actuators the proof-mass controller reduces
# the first modes far less than the voice coils do (all six accelerometers,
# voice-coil-1 disturbance; claim `fig_7_5.less_than_voice_coils`):
# "performance here is much less".  Through the nonlinear actuators the picture depends on the level:
# at a small disturbance the masses are stuck most of the time and the
# controller does little (stiction, 3.4.2); at a medium level (2 N) most of
# the linear performance is recovered, though the commands (20–30 mm) would
# exceed a ±12.7 mm travel; at the large level with that stroke limit the
# commands saturate and the reduction falls again.  The simulated loop did
# **not** go unstable at the large disturbance (the thesis: "it becomes
# unstable at higher frequencies"): the stroke and force limits here only
# saturate, and the thesis's instability mechanism is not in this model.
# The thesis's "for small motions, performance can still be obtained" is the
# opposite of what the stiction model gives at very small motions.

# %% [markdown]
# ### Fig. 7.6: colocated proof mass 1 / accelerometer 4, model and experiment
#
# "It can be seen that structure dynamics are obscured by noise created by
# the actuator": a chirp on proof mass 1 through the nonlinear actuator (with
# bearing noise), three averages, against the identified model and the
# friction- and noise-free reference.

# %%
fr76 = pmod.measure_proof_mass_frf(5e-3, actuator=0, duration=pm_duration, n_avg=pm_n_avg, model=pm_model, rng=seed)
w76 = fr76.omega
H_mod76 = model_pm.frd(w76)[:, 3, 3]
fig, ax = plt.subplots(figsize=(7.5, 4.2))
plot_log_magnitude(ax, w76, {"experiment (nonlinear, bearing noise)": fr76.H[:, 3, 0],
                             "friction/noise-free reference": fr76.H_ref[:, 3, 0],
                             "identified model": H_mod76},
                   styles={"friction/noise-free reference": {"ls": ":"}, "identified model": {"ls": "--"}},
                   title="Fig. 7.6 — proof mass 1 to accelerometer 4 (colocated)", xlim=(1.0, 60.0))
plt.show()
res.figure_caption("colocated_pm_acc")
lo = (w76 >= 1.0) & (w76 <= 5.0)
dev = float(np.median(np.abs(fr76.H[lo, 3, 0] / fr76.H_ref[lo, 3, 0] - 1)))
print(f"median relative deviation of the measured colocated FRF from the reference, 1-5 rad/s: {dev:.2f}")
res.claim("fig_7_6.colocated_noise_deviation", dev, tol=10.0,
          note="median |H/H_ref - 1| at 1-5 rad/s, proof mass 1 -> acc 4 (informative: large = obscured by noise)")

# %% [markdown]
# ## Beyond the thesis: the docking block as a real repeated scalar
#
# "The precise Δ-block structure for mass modification is a scalar times
# identity block ... computation of the D-scales is not yet available for
# real scalar times identity blocks.  Instead, a full complex Δ-block is
# used" (7.3.2).  `cfs_support.mu` computes mixed real/complex μ (D-G upper
# bound), so the conservatism of that choice can be measured: the same
# closed loop of controller (b), analysed once with the full complex 2×2
# block, once with a complex repeated scalar $\delta I_2$ and once with
# $\delta I_2$, $\delta$ real (D-G upper bound and the mixed lower bound).
# Then a controller is designed with the real structure: the D-step fits
# per-channel D-scales, which commute with $\delta I$ (no G-scales: the
# K-step treats the block as complex); with a single K-step (the quick
# profile) it coincides with (b).

# %%
spec_rr = dkg.structural_spec(P_hat, kind="repeated_real")
setup_rr = synthesis_setup(P_hat, structural=spec_rr, **hat_kw)
M_b = des_rob.setup.P.lft(des_rob.K, ny=des_rob.setup.nmeas, nu=des_rob.setup.ncon)
M_b_frd = closed_loop_frd(M_b, w_mu_grid)
t0 = time.perf_counter()
mu_full = mu_upper_bound(M_b_frd, to_mu_structure(des_rob.setup.blocks), progress=False)
mu_rc = mu_upper_bound(M_b_frd, to_mu_structure(setup_rr.blocks), progress=False, mixed=False)
mu_rr = mu_bounds(M_b_frd, to_mu_structure(setup_rr.blocks), progress=False)
print(f"μ analyses: {time.perf_counter() - t0:.1f} s")

# %%
fig, ax = plt.subplots(figsize=(7.5, 4))
plot_mu_curves(ax, w_mu_grid, {"full complex 2×2 docking block (thesis)": mu_full.upper,
                               "complex repeated scalar δI": mu_rc.upper,
                               "real repeated scalar δI (mixed μ, upper)": mu_rr.upper,
                               "real repeated scalar δI (mixed μ, lower)": mu_rr.lower},
               styles={"complex repeated scalar δI": {"ls": "--"},
                       "real repeated scalar δI (mixed μ, upper)": {"ls": ":", "lw": 2},
                       "real repeated scalar δI (mixed μ, lower)": {"ls": "-.", "lw": 1}},
               title="Controller (b): μ with three docking-block structures")
plt.show()
res.figure_caption("docking_block_structures")
show_table([["full complex (thesis)", mu_full.upper.max()], ["complex repeated scalar", mu_rc.upper.max()],
            ["real repeated scalar (mixed)", mu_rr.upper.max()],
            ["real repeated scalar, lower bound", mu_rr.lower.max()]], ["docking block", "μ peak"],
           caption="Same closed loop, three structures of the docking block")

# %%
res.claim("sec_7_3_2.mixed_mu_not_above_complex",
          bool(mu_rr.upper.max() <= mu_rc.upper.max() * (1 + 1e-6) and mu_rc.upper.max() <= mu_full.upper.max() * (1 + 1e-6)),
          note="upper-bound peaks ordered real-repeated <= complex-repeated <= full complex: the thesis's full complex "
               "block is the most conservative ('a slight loss of performance and ... an increase in robustness')")
res.claim("sec_7_3_2.full_block_conservatism", float(mu_full.upper.max() / mu_rr.upper.max() - 1), tol=10.0,
          note="relative excess of the full-complex mu peak over the mixed-mu peak (informative)")
res.claim("sec_7_3_2.mixed_mu_gap", float((mu_rr.upper.max() - mu_rr.lower.max()) / mu_rr.upper.max()), tol=0.1,
          note="relative gap between the mixed-mu upper and lower bound peaks (thesis, 6.5.4: within 10 % on structures)")

# %% [markdown]
# The design with the real repeated docking block (needs a D-step, so more
# than one K-step), on the truth with and without Str2:

# %%
if n_iter > 1:
    t0 = time.perf_counter()
    des_rr = cd.design_controller(P_hat, w_mu_grid, structural=spec_rr, **design_kw,
                                  **{**hat_kw, "disturbance_gain": level_search.level * disturbance_gain})
    rows = []
    for name, plant in (("original", truth), ("docked", truth_docked)):
        imp = cd.implement_and_evaluate(des_rr.K, plant, fs=fs, hsv_threshold=hsv_threshold, **loop46)
        fm = f_id if name == "original" else f_dock_id
        ev_b = evals["b"][0 if name == "original" else 1].loop
        pr = peak_reduction(w_eval, imp.loop.frd_open, imp.loop.frd, fm)
        pr_b = peak_reduction(w_eval, ev_b.frd_open, ev_b.frd, fm)
        rows.append([name, imp.loop.stable, float(pr.ratio[0]), float(pr_b.ratio[0])])
        res.claim(f"sec_7_3_2.real_block_design.{name}.stable", bool(imp.loop.stable),
                  note="controller designed with the real repeated docking block, on the truth at 200 Hz")
    show_table(rows, ["plant", "stable", "mode-1 reduction (real-block design)", "mode-1 reduction, (b)"],
               caption=f"Design with the real repeated docking block: mixed-μ peak {des_rr.mu_peak:.3f} "
                       f"(complex-block design (b): {des_rob.mu_peak:.3f}); {time.perf_counter() - t0:.1f} s")
else:
    print("single K-step (n_iter = 1): the real-block design is the same H-inf synthesis as (b); skipped")

# %% [markdown]
# How much the full complex block of the thesis costs against the real
# repeated scalar is the claim `sec_7_3_2.full_block_conservatism` (the
# repeated complex scalar lies in between): a few per cent confirms the
# thesis's "slight loss of performance" as slight; the table above compares
# the controller designed with the real block with (b).

# %% [markdown]
# ## Beyond the thesis: docking in the time domain, controller on
#
# "Visually, Str2's motion in its main direction 1 mode increased with time
# when the controller is on ... A descriptive analogy is motions of the tail
# wagging the dog" (7.3.2).  `docking_simulation.docking_simulation` runs the 200 Hz loop
# (ZOH, one-sample delay) on the truth CFS with a resting Str2 appended, and
# switches at $t_0$ to the bolted truth, the state carried over by a
# perfectly inelastic impact (`mdk_switch_map` with the generalised momentum
# conserved, on the assembly's constraint basis `L`).  Disturbance: a
# pseudo-random proof-mass-1 command (band `sim_band`).  The bolted truth is
# used unreduced (its 390 Hz mode is integrated exactly by the ZOH
# discretisation, `alias_check="off"`).

# %%
bolt = str2.str2_bolted_mdk()                      # truth side: constraint basis and mass matrix (evaluation only)
ix2 = np.ix_(bolt["keep"], bolt["keep"])
str2_rest = dsim.resting_secondary(bolt["str2"]["M"][ix2], bolt["str2"]["D"][ix2], bolt["str2"]["K"][ix2],
                                   truth_docked_full.noutputs - truth.noutputs)
plant_free = dsim.append_secondary(truth, str2_rest)  # Str2 at rest before docking: its sensors read zero
nq = 9                                               # CFS truth DOFs; states [q, q', proof-mass loops]
switch = dsim.appended_switch_map(bolt["L"], bolt["M_full"], n_primary_dof=nq, primary_nstates=truth.nstates,
                                  n_secondary_dof=len(bolt["keep"]), n_docked=truth_docked_full.nstates)

# %% [markdown]
# Open loop, controller (a) and controller (b), the same disturbance record:

# %%
_, u_dist = pseudo_random(fs, sim_duration, sim_band, rng=seed)
n_sim = u_dist.size
dist = (sim_level * u_dist)[:, None]
Kzero = control.ss(np.zeros((1, 1)), np.zeros((1, 3)), np.zeros((3, 1)), np.zeros((3, 3)), 1 / fs)
sims = {}
for label, Kd_ in (("open loop", Kzero), ("(a) nominal", evals["a"][0].Kd), ("(b) docking block", evals["b"][0].Kd)):
    sims[label] = dsim.docking_simulation(plant_free, truth_docked_full, Kd_, fs, t0=sim_t_dock, t_end=(n_sim - 1) / fs,
                                         disturbance=dist, disturbance_inputs=[PM1], control_inputs=VC,
                                         measured_outputs=ACC456, switch_map=switch, alias_check="off")

# %%
i_s2 = list(truth_docked_full.output_labels).index("str2_acc2_d1")
fig, axs = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
plot_time_series(axs, {label: (sm.t, sm.y[:, [i_s2, 4]]) for label, sm in sims.items()},
                 ("Str2 accelerometer 2, direction 1 (m/s²)", "CFS accelerometer 5 (m/s²)"),
                 title="Str2 docks at the dashed line; 200 Hz loop on the truth", event_time=sims["open loop"].t_switch)
plt.show()
res.figure_caption("docking_time_domain")

# %%
rows = []
for label, sm in sims.items():
    s2 = float(np.sqrt(np.mean(sm.rms(t_start=sim_t_dock + 5.0, channels=[i_s2]) ** 2)))
    s2_late = float(sm.rms(t_start=0.5 * (sim_t_dock + sim_duration), channels=[i_s2])[0])
    bay = float(np.sqrt(np.mean(sm.rms(t_start=sim_t_dock + 5.0, channels=ACC456) ** 2)))
    rows.append([label, sm.stable_docked, s2, s2_late, bay, sm.stability_free.kind.value, sm.stability_docked.kind.value])
show_table(rows, ["loop", "docked loop stable", "Str2 acc RMS, t0+5 s … end", "Str2 acc RMS, last part",
                  "RMS acc 4–6 after docking", "free loop (before docking)", "docked loop"],
           caption="Docking with the controller on (time domain)")

# %%
res.claim("sec_7_3_2.docking_sim.free_loop_marginal",
          all(sm.stability_free.is_marginal and sm.stability_free.rigid_body_modes > 0 for sm in sims.values()),
          note="before the docking Str2 floats free: its rigid-body modes (Jordan pairs at z = 1) make every free "
               "loop marginally stable, not stable (cfs_support.stability; tolerance from the eigenvalue "
               "conditioning), whatever the round-off makes of |z| - 1")
res.claim("sec_7_3_2.docking_sim.nominal_str2_grows", bool(rows[1][3] > 2.0 * rows[0][3]), expected=True,
          note=f"thesis: with the nominal controller Str2's motion grows ('tail wagging the dog'); here Str2 acc RMS "
               f"late {rows[1][3]:.3g} vs open loop {rows[0][3]:.3g} (value = grows by more than 2x)")
res.claim("sec_7_3_2.docking_sim.robust_calm", bool(rows[2][1] and rows[2][3] <= 1.5 * rows[0][3]),
          note="robust controller (b): docked loop stable and Str2 no livelier than in open loop (within 50 %)")
res.claim("sec_7_3_2.docking_sim.agrees_with_frequency_domain",
          bool(sims["(a) nominal"].stable_docked == evals["a"][1].loop.stable
               and sims["(b) docking block"].stable_docked == evals["b"][1].loop.stable), expected=True,
          note="the docked loop of the time-domain simulation is stable exactly when the frequency-domain evaluation "
               "of the same implemented controller on the (residualised) bolted truth is (Figs. 7.11-7.12)")

# %% [markdown]
# Before the docking Str2 floats free, so each free loop has Str2's
# rigid-body modes, Jordan pairs at $z = 1$: it is *marginally stable*
# (`cfs_support.stability`, claim `sec_7_3_2.docking_sim.free_loop_marginal`),
# a class that a test like $\max|z| < 1$ would decide by round-off.
#
# Whether the nominal controller (a) lets Str2's motion grow after the
# docking ("tail wagging the dog", claim
# `sec_7_3_2.docking_sim.nominal_str2_grows`, scored against the thesis's
# observation) and whether the robust controller (b) keeps it calm
# (`sec_7_3_2.docking_sim.robust_calm`) is read off the table above; the
# controllers are the same implemented (a) and (b) as in the docking map and
# in Figs. 7.11–7.12, and the time-domain verdict on the docked loop agrees
# with theirs (claim `sec_7_3_2.docking_sim.agrees_with_frequency_domain`).

# %% [markdown]
# ## Claims of this chapter

# %%
print(f"total run time {time.perf_counter() - t_start:.1f} s")
show_table([[c.id, c.value, c.tol, c.passed] for c in res.claims], ["claim", "computed", "tol", "pass"])
res.write(results_dir);
