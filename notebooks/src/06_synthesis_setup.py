# %% [markdown]
# # Chapter 6 — The H∞/μ-synthesis setup for the CFS
#
# Chapter 6 of the thesis explains how a robust controller for the Caltech
# Flexible Structure (CFS) is specified: a nominal model, performance weights,
# uncertainty weights and implementation effects (computer delay, controller
# effort) are assembled into one *synthesis setup*, and H∞-synthesis,
# μ-analysis and D-scaling are nested in the D-K iteration (μ-synthesis).
# Section 7.2.2 then describes how the resulting controller was put on the
# 200 Hz real-time computer: Hankel-singular-value reduction, zero-order hold.
#
# This page rebuilds that chain on the simulated CFS:
#
# 1. the sensing-type and weighting examples of Figs. 6.2, 6.4 and 6.6;
# 2. the nominal model **identified from the measured FRFs**
#    (`data/cfs_frf_full.uff`, Chapter 3) — the controller never sees the
#    truth simulator;
# 3. the synthesis setup of Figs. 6.9–6.10 for the voice-coil experiment of
#    7.2.2 (three voice coils, accelerometers 4–6, disturbance at proof mass 1);
# 4. a D-K iteration on it, with μ bounds, D-scales and
#    $\rho(X_\infty Y_\infty)$ per iteration, and the effect of the frequency
#    grid on the μ peak (6.5.4);
# 5. the implementation chain of 7.2.2, evaluated in discrete time on the
#    truth simulator (the only place the truth is used, clearly labelled).
#
# The generalized plant of eq. (6.1)–(6.2) is
#
# $$\begin{pmatrix} z \\ y \end{pmatrix} = \begin{bmatrix} P_{11} & P_{12} \\ P_{21} & P_{22} \end{bmatrix}\begin{pmatrix} w \\ u \end{pmatrix},
# \qquad M = \mathcal{F}_l(P, K) = P_{11} + P_{12}K(I - P_{22}K)^{-1}P_{21},$$
#
# and μ of the closed loop $M$ is bounded as in eq. (6.5),
# $\max_{Q} \rho(QM) \le \mu_\Delta(M) \le \inf_{D} \bar\sigma(DMD^{-1})$.

# %% parameters
# -- run control (injected by the book pipeline)
profile = "full"
results_dir = "../results"
# -- identification of the nominal model (6.4, Chapter 3)
id_w_max = 60.0          # rad/s: identification band (modes up to 40 rad/s; the chirp ends at 125.7)
id_step = 1              # use every id_step-th measured frequency
id_max_nfev = 200        # function evaluations per identification stage
n_modes = 9              # Table 3.3
# -- weights of the synthesis setup (6.4.2-6.4.4)
disturbance_gain = 6.0   # Fig. 6.4 weight gain (design knob: sets the performance level)
additive_level = 0.06    # eq. 6.7: 6 % low-frequency additive uncertainty
multiplicative_level = 0.06   # 6.4.4: 6 % output multiplicative uncertainty
noise_level = 0.01       # sensor-noise weight
max_controller_gain = 10.0    # 6.4.3: effort weight 0.1
# -- D-K iteration (6.3.4, 6.5.3-6.5.5)
rho_max = 0.45           # 6.5.3 rule of thumb for rho(X_inf Y_inf)
n_freq_mu = 1000         # mu / D-scale grid of the D-K iteration
w_mu = (1.0, 300.0)      # rad/s
n_iter = 4               # K-steps of the D-K iteration
dscale_order = 1         # order of the D-scale fits (thesis: below 2)
corner_range = 3.0       # D-fit poles/zeros within [w_min/3, 3 w_max]
gap_tol = 0.05           # target for the relative gap between the mu bounds
# -- frequency-grid study (6.5.4)
n_coarse = 40            # 6.5.4 grid study: coarse grid ...
n_fine = 2000            # ... and fine grid
# -- implementation and evaluation on the truth (7.2.2)
hsv_threshold = 1e-4     # 7.2.2
fs = 200.0               # Hz, CFS real-time computer
n_eval = 4000            # frequencies of the discrete closed-loop evaluation

# %%
import time
import warnings

import numpy as np
import matplotlib.pyplot as plt
from slycot.exceptions import SlycotResultWarning

from cfs_support import synthesis as syn
from cfs_support.control_design import implement_and_evaluate
from cfs_support.dk import closed_loop_frd, dk_iteration, to_mu_structure
from cfs_support.evaluation import nearest_axis_poles, response_peaks
from cfs_support.frf_model import input_relative_errors, inverse_rms_weight
from cfs_support.identification import fit_modal
from cfs_support.modal import residue_norms, with_actuator_input
from cfs_support.mu import mu_bounds, nested_log_grids
from cfs_support.plotting import log_frequency_axis, plot_frf_magnitude, rms_sum, show_table
from cfs_support.results import Results, thesis_values
from cfs_support.systems import gain_at, subsystem
from cfs_support.truth import cfs_truth   # evaluation only (7.2.2): the design never sees it
from cfs_support.uff import read_frf_uff

# %%
# SLICOT AB09MD notes when a controller is not minimal (it then keeps the minimal order); reported in the text
warnings.simplefilter("ignore", SlycotResultWarning)
res = Results("06_synthesis_setup", profile)
t33 = thesis_values("table_3_3")["experimental"]
VC, PM1 = [0, 1, 2], 3          # plant inputs: voice coils 1-3, proof mass 1
ACC456 = [3, 4, 5]              # bottom-bay accelerometers 4-6
t_start = time.perf_counter()

# %% [markdown]
# ## 6.4.2 Sensing type and inherent roll-off (Fig. 6.2)
#
# With force input and acceleration output a structure's transfer function is
# proper and flat: every mode peaks at a comparable level.  Displacement
# sensing divides by $-\omega^2$ and rolls off at 40 dB/decade, so an H∞
# objective built from it is dominated by the lowest mode.  The artificial
# two-mode system of Fig. 6.2 (modes at 3 and 12 rad/s), with the displacement
# signal scaled to match the acceleration at the first mode:

# %%
G_acc, G_disp = syn.sensing_comparison_example()
w62 = np.geomspace(0.5, 60.0, 800)
h_acc = closed_loop_frd(G_acc, w62)[:, 0, 0]
h_disp = closed_loop_frd(G_disp, w62)[:, 0, 0]
k1 = np.argmin(np.abs(w62 - 3.0))
scale = abs(h_acc[k1]) / abs(h_disp[k1])
fig, ax = plt.subplots(figsize=(7, 4))
plot_frf_magnitude(ax, w62, {"acceleration sensed": h_acc, f"displacement sensed × {scale:.3g}": scale * h_disp},
                   title="Fig. 6.2 — comparison of sensing types (two-mode example)",
                   styles={f"displacement sensed × {scale:.3g}": {"ls": "--"}})
plt.show()
res.figure_caption("sensing_rolloff")

# %% [markdown]
# The two sensing types differ by exactly two zeros at the origin:

# %%
identity_err = float(np.max(np.abs(h_acc / (-(w62 ** 2) * h_disp) - 1.0)))
print(f"acceleration = (jω)² × displacement on the whole grid: max relative deviation {identity_err:.2e}; "
      f"so mode 2 (12 rad/s) is weighted (12/3)² = 16 times more, relative to mode 1, by acceleration sensing")
res.claim("fig_6_2.acc_is_s2_disp_error", identity_err, tol=1e-9,
          note="H_acc(jw) = (jw)^2 H_disp(jw): the two-zero difference between the sensing types")

# %% [markdown]
# ## The nominal model: identified from the measured FRFs (6.4, Chapter 3)
#
# "The most important component in the synthesis setup is the basic model of
# the (open loop) system" (6.4).  It is identified here from the simulated
# experiment of Chapter 3 (`data/cfs_frf_full.uff`: chirp excitation, 1 %
# sensor noise, three averages).  Only the channels of the voice-coil
# experiment are needed: voice coils 1–3 (control) and proof mass 1
# (disturbance) to all six accelerometers.  Two stages of
# `cfs_support.identification.fit_modal` (variable projection +
# Levenberg–Marquardt): the voice-coil columns first (inertance form, nine
# modes), then the proof-mass column is added with its actuator dynamics
# $m s^2/(s^2 + (p_1+p_2)s + p_1p_2)$ (eq. 5.2; the local displacement loop),
# starting from the first model, columns weighted by their RMS so that the
# large proof-mass numbers (displacement input) do not swamp the voice coils.
# The band is limited to the modes (the record's chirp ends at 20 Hz, where
# the data are poor).

# %%
w_data, H_data, in_names, out_names = read_frf_uff("../data/cfs_frf_full.uff")
sel = np.where(w_data <= id_w_max)[0][::id_step]
w_id, H_id = w_data[sel], H_data[sel][:, :, VC + [PM1]]
t0 = time.perf_counter()
fit_vc = fit_modal(w_id, H_id[:, :, :3], n_modes, allow_unstable=True, max_nfev=id_max_nfev, progress=False)
start = with_actuator_input(fit_vc.model, (2.0 * w_id[-1], 4.0 * w_id[-1]))   # + pm1, eq. 5.2
fit_all = fit_modal(w_id, H_id, initial=start, weight=inverse_rms_weight(H_id), fit_actuator_poles=True,
                    max_nfev=id_max_nfev, progress=False)
model = fit_all.model
print(f"identification: {time.perf_counter() - t0:.1f} s, {w_id.size} frequencies, "
      f"identified proof-mass-1 actuator poles {np.round(np.sort(np.real(model.actuator_poles[0])), 2)} rad/s")

# %% [markdown]
# The identified modes against the thesis's Table 3.3, and the fit error of
# each input column:

# %%
col_err = input_relative_errors(model, w_id, H_id)
rows = [[m + 1, model.f[m], t33["freq"][m], model.zeta[m], t33["zeta"][m]] for m in range(n_modes)]
show_table(rows, ["mode", "ω identified (rad/s)", "ω Table 3.3", "ζ identified", "ζ Table 3.3"],
           caption="Identified CFS modes against the thesis's identified (\"Experimental\") column of Table 3.3 (targets)")
for m in range(n_modes):
    res.claim(f"table_3_3.nominal_model.freq_{m + 1}", model.f[m], thesis=t33["freq"][m], tol=0.01,
              note="nominal model of notebook 06, identified from cfs_frf_full.uff")
show_table([[nm, e] for nm, e in zip(["vc1", "vc2", "vc3", "pm1"], col_err)], ["input column", "relative fit error"],
           caption="Relative error of the identified model per input column (all six accelerometers, identification band)")
res.claim("sec_6_4.nominal_model.fit_error_max", float(col_err.max()), tol=0.15,
          note="largest relative FRF error per input column of the identified nominal model")
G_nom = subsystem(model.to_statespace(), outputs=ACC456)   # 4 inputs -> acc 4-6
print(f"nominal model: {G_nom.nstates} states, inputs vc1-3 + pm1, outputs acc4-6")

# %% [markdown]
# ## 6.4.2 Performance specification (Fig. 6.4)
#
# The disturbance enters at proof mass 1.  Its transfer function to a bottom
# bay accelerometer rolls *up* with frequency (two zeros of the proof-mass
# dynamics), so an unscaled objective would spend the controller on the
# highest modes.  The thesis scales the disturbance by a double integration;
# here $W_d(s) = g/(s+1)^2$ (the corner at 1 rad/s keeps the weight stable,
# below the first mode at 5.6 rad/s), with $g$ the design knob
# `disturbance_gain`.

# %%
w_plot = np.geomspace(1.0, 300.0, 1500)
Wd = syn.disturbance_weight(2, disturbance_gain, 1.0)
Wd_f = closed_loop_frd(Wd, w_plot)[:, 0, 0]
H_model_pm = closed_loop_frd(G_nom, w_plot)[:, :, PM1]
k_acc4 = 0
sel_d = w_data <= 125.0

# %%
fig, ax = plt.subplots(figsize=(7, 4))
plot_frf_magnitude(ax, w_data[sel_d], {"measured pm1 → acc4": H_data[sel_d, 3, PM1]},
                   styles={"measured pm1 → acc4": {"color": "0.75", "lw": 0.8}})
plot_frf_magnitude(ax, w_plot, {"identified model, unscaled": H_model_pm[:, k_acc4],
                                "scaled by $W_d$ (objective)": Wd_f * H_model_pm[:, k_acc4],
                                "$W_d(s) = g/(s+1)^2$": Wd_f},
                   styles={"identified model, unscaled": {"ls": "--"},
                           "scaled by $W_d$ (objective)": {"ls": ":", "lw": 2}, "$W_d(s) = g/(s+1)^2$": {"ls": "-."}},
                   title="Fig. 6.4 — performance specification: proof mass 1 to accelerometer 4")
log_frequency_axis(ax)
plt.show()
res.figure_caption("performance_spec")

# %% [markdown]
# ## 6.4.4 Additive uncertainty (Fig. 6.6)
#
# The additive uncertainty is split between the block's input and output,
# each weighted by eq. (6.7), so that the block itself sees eq. (6.8):
#
# $$W_a(s) = \frac{\sqrt{0.06}\,(s+50)}{s+250}, \qquad W_a(s)^2 = \frac{0.06\,(s+50)^2}{(s+250)^2}.$$
#
# Over a CFS channel (voice coil 1 to accelerometer 4, identified model and
# measurement) it is small below 50 rad/s except at the transmission zeros,
# and large above 100 rad/s, where it forces the controller to roll off.

# %%
Wa2 = syn.additive_weight(additive_level, split=False)
Wa2_f = closed_loop_frd(Wa2, w_plot)[:, 0, 0]
H_model_vc = closed_loop_frd(G_nom, w_plot)[:, 0, 0]
fig, ax = plt.subplots(figsize=(7, 4))
plot_frf_magnitude(ax, w_data[sel_d], {"measured vc1 → acc4": H_data[sel_d, 3, 0]},
                   styles={"measured vc1 → acc4": {"color": "0.75", "lw": 0.8}})
plot_frf_magnitude(ax, w_plot, {"identified model vc1 → acc4": H_model_vc,
                                "additive weight $0.06(s+50)^2/(s+250)^2$ (eq. 6.8)": Wa2_f},
                   styles={"additive weight $0.06(s+50)^2/(s+250)^2$ (eq. 6.8)": {"ls": "--", "lw": 2}},
                   title="Fig. 6.6 — additive uncertainty for the CFS")
log_frequency_axis(ax)
plt.show()
res.figure_caption("additive_uncertainty")

# %%
wa_dc, wa_inf = abs(closed_loop_frd(Wa2, np.array([1e-6]))[0, 0, 0]), abs(closed_loop_frd(Wa2, np.array([1e6]))[0, 0, 0])
print(f"|W_a^2| at DC {wa_dc:.4g} (= 0.06·(50/250)^2 = {additive_level * (50 / 250) ** 2:.4g}), at high frequency {wa_inf:.4g}")
res.claim("fig_6_6.weight_dc_error", abs(wa_dc / (additive_level * 0.04) - 1), tol=1e-6,
          note="eq. 6.8 at s=0 equals 0.06 (50/250)^2")

# %% [markdown]
# ## 6.5.6 The assembled synthesis setup (Figs. 6.9–6.10)
#
# `cfs_support.synthesis.synthesis_setup` assembles the generalized plant from
# the identified model, the weights above, the 6 % output multiplicative
# uncertainty, sensor noise, the effort weight $1/10$ and a second-order Padé
# model of the 1.5-sample computer delay (6.5.1).  The Δ structure comes from
# the same bookkeeping.  As in Fig. 6.10, the first three inputs/outputs are
# the additive block, the next three the multiplicative block, then
# disturbance/noise and performance/effort, and last the nominal model's
# control channels:

# %%
setup_kw = dict(control_inputs=VC, disturbance_inputs=[PM1], disturbance_integrators=2,
                disturbance_gain=disturbance_gain, additive=additive_level,
                multiplicative=multiplicative_level, noise=noise_level,
                max_controller_gain=max_controller_gain, delay=1.5 / fs)
setup = syn.synthesis_setup(G_nom, **setup_kw)
meaning = {"w_add": "additive Δ output → plant output (× W_a)", "w_mult": "multiplicative Δ output → plant output (× √0.06)",
           "d": "disturbance at proof mass 1 (× W_d)", "n": "sensor noise at acc 4–6 (× 0.01)",
           "u": "control: voice coils 1–3 (through the Padé delay)",
           "z_add": "additive Δ input: W_a u", "z_mult": "multiplicative Δ input: √0.06 × plant output",
           "e": "performance: accelerations 4–6", "z_u": "controller effort u/10", "y": "measurements: acc 4–6 + noise"}
rows = [["input w/u", g, sl.stop - sl.start, meaning[g]] for g, sl in setup.input_groups.items()]
rows += [["output z/y", g, sl.stop - sl.start, meaning[g]] for g, sl in setup.output_groups.items()]
show_table(rows, ["side", "channel group", "size", "what it is"], caption="Channels of the CFS synthesis setup (Fig. 6.10)")
show_table([[b.name, f"{b.n_out} × {b.n_in}", b.kind] for b in setup.blocks], ["Δ block", "size", "kind"],
           caption="Δ structure (the performance block is the last one)")

# %% [markdown]
# The generalized plant meets the assumptions of the H∞ formulas:

# %%
syn.check_hinf_assumptions(setup.P, setup.nmeas, setup.ncon)
print(f"generalized plant: {setup.P.nstates} states (thesis: about 39), {setup.P.ninputs} inputs, "
      f"{setup.P.noutputs} outputs; assumptions (A1)-(A4) hold")

# %% [markdown]
# ## 6.3.4 D-K iteration on the voice-coil problem
#
# Iteration 1 uses $D = I$ (eq. 6.6); each later K-step is an H∞ synthesis on
# the plant scaled by the fitted D-scales of the previous μ-analysis.  Each
# K-step is backed off from the optimum until $\rho(X_\infty Y_\infty)/\gamma^2
# \le 0.45$, the thesis's rule of thumb (6.5.3).  D-scales are fitted with
# stable minimum-phase functions of order `dscale_order`, their corners kept
# within a factor `corner_range` of the grid (a corner far above the grid is
# meaningless for μ and makes the scaled plant numerically stiff).  The
# controller with the smallest μ peak is kept.

# %%
w_mu_grid = np.geomspace(w_mu[0], w_mu[1], n_freq_mu)
t0 = time.perf_counter()
dk = dk_iteration(setup, w_mu_grid, n_iter=n_iter, order=dscale_order, hinf_options={"rho_max": rho_max},
                  fit_options={"corner_range": corner_range}, progress=False)
print(f"D-K iteration: {time.perf_counter() - t0:.1f} s; best iteration {dk.best + 1}"
      + (f"; stopped early: {dk.stopped_reason}" if dk.stopped_reason else ""))
gaps = [float(np.max((it.mu_upper - it.mu_lower) / it.mu_upper)) for it in dk.iterations]
rows = [[it.iteration + 1, it.gamma, it.gamma_opt, it.rho, it.mu_peak, it.mu_peak_omega, float(np.max(it.mu_lower)),
         g, it.n_states_plant, it.n_states_K] for it, g in zip(dk.iterations, gaps)]
show_table(rows, ["iteration", "γ used", "γ optimal", "ρ(X∞Y∞)/γ²", "μ peak (upper)", "at ω (rad/s)",
                  "μ lower peak", "max rel. gap", "plant states", "K states"],
           caption="D-K iteration record")

# %% [markdown]
# ### μ bounds per iteration
#
# Upper (solid) and lower (dashed) bounds of eq. (6.5) on the closed loop of
# each iteration's controller:

# %%
fig, ax = plt.subplots(figsize=(8, 4.5))
for it in dk.iterations:
    line, = ax.semilogx(w_mu_grid, it.mu_upper, label=f"iteration {it.iteration + 1} upper")
    ax.semilogx(w_mu_grid, it.mu_lower, "--", color=line.get_color(), lw=0.8)
ax.axhline(1.0, color="k", lw=0.6)
ax.set_xlabel("frequency (rad/s)"); ax.set_ylabel("μ")
ax.set_title("μ upper (solid) and lower (dashed) bounds per D-K iteration")
ax.grid(True, which="both", alpha=0.3); ax.legend(fontsize="small")
plt.show()
res.figure_caption("dk_mu_bounds")

# %% [markdown]
# ### D-scales: data and fits (6.3.3, 6.5.5)
#
# For the two uncertainty blocks, the optimal D-scale magnitudes from the
# μ upper bound of each iteration (thin) and the rational fits that scale the
# next K-step (thick).  The performance block's scale is 1 by normalisation.

# %%
fig, axs = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
for k, ax in enumerate(axs):
    for i, it in enumerate(dk.iterations):
        line, = ax.loglog(w_mu_grid, it.d_data[k], lw=0.8, label=f"data, iteration {i + 1}")
        fits = dk.fits_from(i)
        if fits is not None:
            ax.loglog(w_mu_grid, fits[k].magnitude(w_mu_grid), lw=2, color=line.get_color(), alpha=0.6,
                      label=f"order-{fits[k].order} fit → iteration {i + 2}")
    ax.set_title(f"D-scale of the {setup.blocks[k].name} block")
    ax.set_xlabel("frequency (rad/s)"); ax.grid(True, which="both", alpha=0.3); ax.legend(fontsize="x-small")
axs[0].set_ylabel("|d(jω)|")
plt.show()
res.figure_caption("dk_dscales")

# %% [markdown]
# ### What the record says
#
# * **Gap between the bounds.**  The thesis found the bounds within 10 % on
#   structures (6.5.4).  This setup has three full complex blocks, and for
#   three or fewer full blocks the D-scaled upper bound *equals* μ (Doyle,
#   1982; Packard & Doyle, 1993), so the lower-bound power iteration should
#   meet the upper bound — a check of both computations.
# * **Optimality.**  Every K-step is at $\rho/\gamma^2 \le 0.45$.
# * **Best μ.**  D-K is not guaranteed to converge (6.3.4); the best-so-far μ
#   peak is non-increasing by construction and the controller kept is the one
#   with the smallest peak.

# %%
best = dk.iterations[dk.best]
for it in dk.iterations:
    res.claim(f"sec_6_3_4.iter_{it.iteration + 1}.mu_peak", it.mu_peak, tol=1.0,
              note="mu upper-bound peak of this iteration's closed loop; <= 1 means robust performance (6.3.2)")
res.claim("sec_6_5.bounds_gap_max", max(gaps), tol=gap_tol,
          note="largest relative gap (upper-lower)/upper over all iterations and frequencies; thesis: under 10 % "
               "on structures; three full blocks make the upper bound exact")
res.claim("sec_6_5_3.rho", best.rho, tol=rho_max,
          note="rho(X_inf Y_inf)/gamma^2 of the kept controller; the tol is the thesis's rule of thumb 0.45")
running_best = np.minimum.accumulate([it.mu_peak for it in dk.iterations])

# %%
res.claim("sec_6_3_4.best_mu_not_increasing",
          bool(np.all(np.diff(running_best) <= 0) and dk.mu_peak == running_best[-1]),
          note="best-so-far mu peak never increases and the kept controller has the smallest peak")
if len(dk.iterations) > 1:
    added = dk.iterations[1].n_states_plant - dk.iterations[0].n_states_plant
    res.claim("sec_6_5_5.dscale_states_added", bool(added == 2 * 6 * dscale_order),
              note=f"scaled plant grows by {added} states: 6 per D-fit order per 3x3 block (3 for D, 3 for D^-1), "
                   "two fitted blocks, as 6.5.5 counts")
res.claim("sec_6_3_4.dk_improves_on_iteration_1", bool(dk.mu_peak < dk.iterations[0].mu_peak),
          note="the D-scaled K-steps find a controller with a smaller mu peak than the unscaled (D = I) one")

# %% [markdown]
# ## 6.5.4 Frequency-grid resolution and the μ peak
#
# μ is only computed at the chosen frequencies, so a coarse grid can step over
# a narrow peak and report a μ that is too small (optimistic): "frequencies
# where μ > 1 can be missed".  The kept controller's closed loop is analysed
# on a coarse grid and on a fine grid that contains the coarse points, for two
# measures: robust performance (all three blocks, what D-K minimises) and
# robust stability (the two uncertainty blocks only, 6.5.6: "Robust stability
# of the system is measured by calculating μ only with respect to the
# uncertainty Δ-blocks").  For contrast, the same is done for the
# *uncontrolled* setup ($K = 0$, $M = P_{11}$), whose performance μ has peaks
# as narrow as the lightly damped modes (its robust-stability μ is zero: with
# $K = 0$ nothing drives the additive block, and the multiplicative block only
# sees the plant output, which does not feed back).

# %%
M_best = setup.P.lft(dk.K, ny=setup.nmeas, nu=setup.ncon)
structure = to_mu_structure(setup.blocks)
structure_rs = to_mu_structure(setup.blocks[:-1])
z_rs = slice(0, setup.block_slices()[-1][0].start)
w_rs = slice(0, setup.block_slices()[-1][1].start)
coarse, fine = nested_log_grids(w_mu[0], w_mu[1], n_coarse, n_fine)   # the fine grid contains the coarse one
grids = {"coarse": coarse, "fine": fine}
n_fine_nested = fine.size
P11 = subsystem(setup.P, outputs=range(setup.n_z), inputs=range(setup.n_w))   # K = 0: M = P11

# %%
study, curves = [], {}
for sysname, Msys in (("kept controller", M_best), ("uncontrolled, K = 0", P11)):
    for gname, wg in grids.items():
        Mf = closed_loop_frd(Msys, wg)
        t0 = time.perf_counter()
        rp = mu_bounds(Mf, structure, progress=False).upper
        # with K = 0 the uncertainty inputs z_add = W_a u vanish: robust stability is trivial there
        rs = mu_bounds(Mf[:, z_rs, w_rs], structure_rs, progress=False).upper if Msys is M_best else None
        curves[(sysname, gname)] = (wg, rp, rs)
        study.append([sysname, gname, wg.size, float(rp.max()), float(wg[np.argmax(rp)]),
                      None if rs is None else float(rs.max()), None if rs is None else float(wg[np.argmax(rs)]),
                      f"{time.perf_counter() - t0:.2f}"])
show_table(study, ["loop", "grid", "frequencies", "robust-performance μ peak", "at ω (rad/s)",
                   "robust-stability μ peak", "at ω (rad/s)", "seconds"],
           caption="μ peaks against grid resolution (6.5.4)")

# %%
fig, axs = plt.subplots(1, 2, figsize=(11, 4))
for ax, k, title in ((axs[0], 1, "robust performance μ"), (axs[1], 2, "robust stability μ")):
    for (sysname, gname), c in curves.items():
        if c[k] is None:
            continue
        ax.loglog(c[0], c[k], "o" if gname == "coarse" else "-", ms=3, lw=0.9,
                  label=f"{sysname}, {gname} ({c[0].size} points)")
    ax.set_xlabel("frequency (rad/s)"); ax.set_title(title); ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="x-small")
axs[0].set_ylabel("μ upper bound")
plt.show()
res.figure_caption("mu_grid_resolution")

# %% [markdown]
# How much the coarse grid misses, per loop and measure:

# %%
change = {(r[0], q): (study[i + 1][c] - r[c]) / study[i + 1][c] for i, r in enumerate(study) if r[1] == "coarse"
          for q, c in (("rp", 3), ("rs", 5)) if r[c] is not None}
for (sysname, q), v in change.items():
    print(f"{sysname}: the coarse grid underestimates the {'robust-performance' if q == 'rp' else 'robust-stability'} "
          f"peak by {100 * v:.2f} %")
rp_change, rs_change = change[("kept controller", "rp")], change[("kept controller", "rs")]

# %%
res.claim("sec_6_5_4.coarse_grid_peak_rel_change", rp_change, tol=0.5,
          note=f"(fine - coarse)/fine robust-performance mu peak of the kept controller, {n_coarse} vs "
               f"{n_fine_nested} log-spaced points; informative")
res.claim("sec_6_5_4.rs_coarse_grid_peak_rel_change", rs_change, tol=0.5,
          note="(fine - coarse)/fine robust-stability mu peak of the kept controller; informative")
res.claim("sec_6_5_4.open_loop_coarse_grid_peak_rel_change", change[("uncontrolled, K = 0", "rp")], tol=0.95,
          note="(fine - coarse)/fine robust-performance mu peak of the uncontrolled setup, whose peaks are as "
               "narrow as the modes; informative")
res.claim("sec_6_5_4.coarse_not_above_fine",
          bool(all(r[c] <= study[i + 1][c] * (1 + 1e-6) for i, r in enumerate(study) if r[1] == "coarse"
                   for c in (3, 5) if r[c] is not None)),
          note="the coarse grid is a subset of the fine one, so it cannot find a larger peak")
res.claim("sec_6_5_6.robust_stability_mu_peak", study[1][5], tol=1.0,
          note="mu with respect to the uncertainty blocks only, fine grid; < 1: robustly stable for the modelled "
               "uncertainty (nominal model)")

# %% [markdown]
# ## 7.2.2 Implementation: reduction, ZOH and the truth in discrete time
#
# The kept controller is reduced by balanced truncation keeping the Hankel
# singular values above $10^{-4}$, put in block-diagonal real form and
# discretised with a zero-order hold at 200 Hz
# (`cfs_support.implementation.implement_controller`).  It is then closed
# around the **truth simulator** (`cfs_support.truth.cfs_truth`, used here
# only for evaluation), discretised exactly at 200 Hz, with a one-sample
# computation delay on the controller output
# (`closed_loop_discrete`): the loop the real computer would run.

# %%
truth = cfs_truth()   # evaluation only: the design above never saw it
w_eval = np.linspace(2.0, 60.0, n_eval)
loop_kw = dict(control_inputs=VC, measured_outputs=ACC456, disturbance_inputs=[PM1], performance_outputs=ACC456,
               omega=w_eval)
impl_kw = dict(fs=fs, hsv_threshold=hsv_threshold)

K_impl = dk.K
imp = implement_and_evaluate(K_impl, truth, **impl_kw, **loop_kw)
Kd, red, cl = imp.Kd, imp.reduction, imp.loop

# %%
fig, ax = plt.subplots(figsize=(7, 4))
ax.semilogy(np.arange(1, red.hsv.size + 1), red.hsv, "o", ms=4)
ax.axhline(hsv_threshold, color="r", ls="--", label="threshold $10^{-4}$")
ax.set_xlabel("state"); ax.set_ylabel("Hankel singular value"); ax.grid(True, which="both", alpha=0.3)
ax.set_title("Hankel singular values of the kept controller (7.2.2)"); ax.legend()
plt.show()
res.figure_caption("controller_hankel")
print(f"controller states: {K_impl.nstates} before, {red.K.nstates} after reduction "
      f"({red.n_unstable} unstable states kept exactly; {int(np.sum(red.hsv < 1e-10))} HSVs below 1e-10, "
      f"i.e. non-minimal states); H∞ error bound {red.error_bound:.3g}")

# %% [markdown]
# Stability of the implemented loop, and the closed-loop poles nearest the
# unit circle (with their continuous-time equivalents $s = f_s \ln z$).  The
# module's author warned that accelerometer plants (feedthrough) can give
# controllers with large high-frequency gain that the one-sample delay
# destabilises at 200 Hz; the cell below reports the controller's gain at the
# Nyquist frequency and, if the loop were unstable, would try the documented
# remedies (more sensor noise, a lower $\rho$ bound) and report what comes out.

# %%
def nearest_poles(poles, n=6):
    """Table rows (|z|, |s|, zeta) of the z-plane poles nearest the unit circle (`evaluation.nearest_axis_poles`)."""
    ap = nearest_axis_poles(poles, n=n, dt=1 / fs)
    return [[abs(z), fr, zt] for z, fr, zt in zip(ap.poles, ap.frequency, ap.damping)]


k_nyq = gain_at(Kd, np.exp(1j * np.pi))
k_dc = gain_at(Kd, 1.0)
print(f"implemented controller gain: |K| = {k_dc:.3g} at DC, {k_nyq:.3g} at the Nyquist frequency ({fs / 2:g} Hz); "
      "the effort weight 1/10 bounds the closed-loop map to u, not K itself")

# %%
remedy_log = [["as designed", cl.stable, cl.spectral_radius]]
if not cl.stable:
    print("The implemented loop is UNSTABLE: trying the documented remedies.")
    for label, kw, hopt in (("noise weight × 10", dict(noise=10 * noise_level), {"rho_max": rho_max}),
                            ("ρ ≤ 0.3 (more sub-optimal)", {}, {"rho_max": 0.3})):
        s2 = syn.synthesis_setup(G_nom, **{**setup_kw, **kw})
        dk2 = dk_iteration(s2, w_mu_grid, n_iter=n_iter, order=dscale_order, hinf_options=hopt,
                           fit_options={"corner_range": corner_range}, progress=False)
        imp2 = implement_and_evaluate(dk2.K, truth, **impl_kw, **loop_kw)
        Kd2, red2, cl2 = imp2.Kd, imp2.reduction, imp2.loop
        remedy_log.append([label, cl2.stable, cl2.spectral_radius])
        if cl2.stable:
            K_impl, Kd, red, cl = dk2.K, Kd2, red2, cl2
            break
show_table(remedy_log, ["controller", "stable on truth (200 Hz, 1-sample delay)", "largest pole modulus"],
           caption="Implemented loop on the truth")

# %%
ol_poles = np.linalg.eigvals(np.asarray(cl.open_loop.A))
show_table(nearest_poles(cl.poles), ["pole modulus", "ω equivalent (rad/s)", "ζ equivalent"],
           caption="Closed-loop poles nearest the unit circle (truth, discrete)")
show_table(nearest_poles(ol_poles), ["pole modulus", "ω equivalent (rad/s)", "ζ equivalent"],
           caption="Open-loop poles nearest the unit circle (truth, discrete), for comparison")

# %% [markdown]
# Every iteration's controller through the same chain (evaluation on the truth):

# %%
rows = []
for it in dk.iterations:
    imp_i = implement_and_evaluate(it.K, truth, **impl_kw, **{**loop_kw, "omega": None})
    rows.append([it.iteration + 1, it.mu_peak, it.K.nstates, imp_i.reduction.K.nstates, imp_i.loop.stable,
                 imp_i.loop.spectral_radius])
show_table(rows, ["iteration", "μ peak (design)", "states", "states after HSV > 1e-4", "stable on truth",
                  "largest pole modulus"], caption="Every D-K iteration's controller, implemented (7.2.2)")

# %%
res.claim("sec_7_2_2.all_iterations_stable", bool(all(r[4] for r in rows)),
          note="each iteration's controller, reduced and ZOH-discretised, is stable on the truth at 200 Hz")
res.claim("sec_7_2_2.states_before", K_impl.nstates, tol=60,
          note="continuous controller states (thesis: 45 to 60); passes if <= 60")
res.claim("sec_7_2_2.states_after", red.K.nstates, tol=35,
          note="states after HSV > 1e-4 truncation (thesis: around 30); passes if <= 35")
res.claim("sec_7_2_2.implemented_stable", bool(cl.stable),
          note="reduced, ZOH-discretised controller at 200 Hz with one-sample computation delay on the truth "
               "simulator (evaluation only)")
res.claim("sec_7_2_2.spectral_radius", cl.spectral_radius, tol=1.0,
          note="largest closed-loop pole modulus of the implemented loop (< 1: stable)")

# %% [markdown]
# Finally, the disturbance response the thesis plots in Fig. 7.1: the RMS sum
# of the responses at accelerometers 4–6 to proof mass 1, open and closed
# loop, on the truth.  The modal peaks are reduced; the rise with frequency is
# the proof-mass dynamics.  The pole tables above show that one member of each
# close pair (about 5.6, 14.5 and 24.9 rad/s) keeps its open-loop damping.
# The objective is the *disturbance response*, not the modes: the table after
# the figure lists, from the identified model, how strongly proof mass 1
# drives each mode into accelerometers 4–6 (the gauge-free residue norm
# $\|c^{(m)}_{4:6}\|\,|b^{(m)}_{pm1}|$); the untouched members are the weakly
# excited ones.

# %%
r_ol, r_cl = rms_sum(cl.frd_open), rms_sum(cl.frd)
fig, ax = plt.subplots(figsize=(7, 4))
plot_frf_magnitude(ax, w_eval, {"open loop (truth)": r_ol, "closed loop, implemented controller (truth)": r_cl},
                   styles={"open loop (truth)": {"ls": "--"}}, ylabel="RMS sum, acc 4–6 / pm 1",
                   title="Voice-coil controller on the truth (cf. Fig. 7.1)")
log_frequency_axis(ax)
plt.show()
res.figure_caption("synthesis_closed_loop")

# %%
pk = response_peaks(r_ol, prominence=0.3)
show_table([[w_eval[k], r_ol[k] / r_cl[k]] for k in pk], ["open-loop peak ω (rad/s)", "open/closed-loop ratio"],
           caption="Modal peak reduction on the truth")
resid = residue_norms(model, ACC456, PM1)
show_table([[m + 1, model.f[m], resid[m]] for m in range(n_modes)],
           ["mode", "ω identified (rad/s)", "residue norm pm1 → acc 4–6"],
           caption="How strongly the disturbance drives each mode (identified model)")
res.claim("sec_7_2_3.first_peak_reduced", bool(r_ol[pk[0]] / r_cl[pk[0]] > 1.0),
          note="the first modal peak of the RMS sum is lower in closed loop (truth, implemented controller)")
print(f"total run time {time.perf_counter() - t_start:.1f} s")

# %% [markdown]
# ## Claims of this chapter

# %%
show_table([[c.id, c.value, c.tol, c.passed] for c in res.claims], ["claim", "computed", "tol", "pass"])
res.write(results_dir);
