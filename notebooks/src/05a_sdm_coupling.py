# %% [markdown]
# # Chapter 5.4 — Two spring–damper–mass structures: modification and coupling
#
# Section 5.4 of the thesis tries the whole procedure on a numerical example:
# two two-mass spring–damper–mass (SDM) chains (Table 5.1), each modified by a
# mass of 0.3 at its mass 2 (Table 5.2), and the two joined at their mass 2
# (Table 5.4).  The first part of this page is the **exact half** of that
# example: the LFT operations applied to the exact models, compared with the
# equations of motion.  The **identified half** (Sections 5.2–5.3 and 5.7 of
# the thesis; Figs. 5.2–5.3, Table 5.3 and the "from combined systems" column
# of Table 5.4) follows it: models are fitted to simulated FRF measurements of
# the structures, and only those models are used for the prediction.
#
# Each structure is a grounded chain: spring $k_1$ and damper $d_1$ from
# ground to $m_1$, and $k_2$, $d_2$ between $m_1$ and $m_2$ (eq. 4.2).

# %% parameters
# -- run control (injected by the book pipeline)
profile = "full"
results_dir = "../results"
# -- exact half: frequency grid, modification, realisations
n_freq = 4000          # frequency points of the FRF comparisons and plots
w_min, w_max = 0.2, 4.0  # rad/s
added_mass = 0.3       # Table 5.2's modification, at mass 2
seed = 0               # for the random similarity transform
# -- tolerances
machine_tol = 1e-9     # relative tolerance for "equal to machine precision"
print_tol = 6e-4       # the thesis prints 4 significant digits
# -- identified half: the simulated stepped-sine experiment
n_survey = 400         # log-spaced survey frequencies over [w_min, w_max]
points_per_bandwidth = 8   # samples required inside each half-power band
zoom_bandwidths = 4.0  # width of each zoom band, in half-power bandwidths
noise = 1e-3           # measurement noise: relative complex Gaussian, std per FRF value
noise_seed = 1         # seed of the measurement noise
# -- identified half: the full identification
fit_residual = "none"  # quasi-static residual of the full identification ('none', 'full', 'rank1')

# %%
import time

import numpy as np
import matplotlib.pyplot as plt
import control

from cfs_support import assembly as asm
from cfs_support.complex_modes import ComplexModeModel, MassTestPoles, fit_modal_damping, nonproportionality_index
from cfs_support.connection import residual_spurious_pole, static_port_compliance
from cfs_support.experiment import stepped_sine_measurement
from cfs_support.frf_model import relative_misfit
from cfs_support.identification import fit_modal
from cfs_support.initial_estimation import refine_resonance_grid
from cfs_support.lft import frd
from cfs_support.modal import (classical_damping_matrix, complex_mode_shapes, real_mode_model,
                               synthesised_attachment_model, undamped_frequencies)
from cfs_support.modal_weights import (attach_mass_frd, exact_modal_weights, identify_modal_weights,
                                       inverse_modal_masses)
from cfs_support.plotting import plot_frf_magnitude, show_table
from cfs_support.results import (Results, is_thesis_typo, max_rel_diff, pole_distance, rel_norm_diff,
                                 thesis_values)
from cfs_support.systems import smallest_poles

# %%
res = Results("05a_sdm_coupling", profile)
w = np.geomspace(w_min, w_max, n_freq)
t51, t52, t54 = thesis_values("table_5_1"), thesis_values("table_5_2"), thesis_values("table_5_4")
TYPO_NOTE = ("printed value disagrees with both the LFT and the rebuilt chain, which agree with the "
             "undamped eigenvalues to 1e-6 while zeta matches the print: a thesis typo")
structures = {name: (t51[name]["m"], t51[name]["d"], t51[name]["k"]) for name in ("I", "II")}

# %% [markdown]
# ## Table 5.1 — basic properties
#
# Natural frequencies (rad/s) and damping ratios from the eigenvalues of each
# chain, beside the values printed in the thesis (targets).

# %%
rows = []
models = {}
for name, (m, d, k) in structures.items():
    models[name] = asm.sdm_chain(m, d, k, outputs=("acceleration",))
    omega, zeta = asm.modal_properties(models[name])
    for i in range(2):
        res.claim(f"table_5_1.{name}.omega_{i + 1}", omega[i], thesis=t51[name]["omega"][i], tol=print_tol)
        res.claim(f"table_5_1.{name}.zeta_{i + 1}", zeta[i], thesis=t51[name]["zeta"][i], tol=print_tol)
        rows.append([name, f"mode {i + 1}", omega[i], t51[name]["omega"][i], zeta[i], t51[name]["zeta"][i]])
show_table(rows, ["structure", "mode", "ω computed", "ω thesis", "ζ computed", "ζ thesis"],
           caption="Table 5.1 (thesis values are targets)")

# %% [markdown]
# ## Table 5.2 — mass 0.3 added at $m_2$: theory and LFT
#
# *Theory* is the chain rebuilt with $m_2 + 0.3$.  *LFT* adds the mass to the
# input/output model through the static block $-0.3$ between the acceleration
# output and the force input at mass 2 (Figs. 4.6–4.7).  The thesis stresses
# that the LFT does not depend on the internal realisation: the LFT is applied
# to the original realisation, to its block-modal form (the real form of the
# diagonal realisation: python-control holds real realisations, and a complex
# diagonal one would be silently cast to real), to a balanced realisation, and
# to a random similarity transform $[S^{-1}AS, S^{-1}B, CS, D]$.
#
# **A typo in the thesis.**  The printed second frequencies of the modified
# structures, 2.2436 (I) and 1.7995 (II), disagree with the theory they are
# said to equal, while every damping ratio agrees to all four printed digits.
# Rebuilding Structure I with $m_2 = 2.3$ gives $\omega^2 = 5.0459$, i.e.
# $\omega_2 = 2.2463$ (the printed value has two digits transposed); Structure
# II gives 1.7955.  The table below shows each such entry with the value
# computed here and an independent check (the undamped eigenvalues of
# $K v = \omega^2 M v$); the scorecard marks them "thesis typo".

# %%
port = asm.Port(inputs=(1,), outputs=(1,))   # mass 2: force input 1, acceleration output 1
theory, lft = {}, {}
for name, (m, d, k) in structures.items():
    m_mod = [m[0], m[1] + added_mass]
    theory[name] = asm.sdm_chain(m_mod, d, k, outputs=("acceleration",))
    lft[name] = {rname: asm.add_mass(real, added_mass, port)
                 for rname, real in asm.similar_realisations(models[name], seed=seed).items()}

# %% [markdown]
# The LFT on every realisation against the rebuilt chain (all 2×2 FRFs and all
# poles):

# %%
rows = []
for name in structures:
    H_theory = frd(theory[name], w)
    for rname, model in lft[name].items():
        e_f = max_rel_diff(frd(model, w), H_theory)
        e_p = pole_distance(control.poles(model), control.poles(theory[name]))
        key = "lft" if rname == "original" else "lft_" + rname.replace(" ", "_").replace("-", "_")
        res.claim(f"table_5_2.{name}.{key}.frf_max_rel_err", e_f, tol=machine_tol,
                  note=f"LFT on the {rname} realisation vs the rebuilt chain, all 2x2 FRFs")
        rows.append([name, rname, e_f, e_p])
show_table(rows, ["structure", "realisation", "max rel. FRF difference", "max rel. pole difference"],
           caption="Realisation invariance of the LFT mass addition")

# %% [markdown]
# Table 5.2 itself.  An independent check of each frequency comes from the
# undamped eigenproblem $K v = \omega^2 M v$ of the rebuilt chain.

# %%
rows, typos = [], []
for name, (m, d, k) in structures.items():
    M_mod, _, K_mod = asm.chain_mdk([m[0], m[1] + added_mass], d, k)
    om_ref = undamped_frequencies(M_mod, K_mod)
    props = {"theory": asm.modal_properties(theory[name]), "lft": asm.modal_properties(lft[name]["original"])}
    for i in range(2):
        for kind, (om, ze) in props.items():
            th = t52[name][kind]["omega"][i]
            typo = is_thesis_typo(th, om[i], om_ref[i], print_tol)
            if typo:
                typos.append([name, i + 1, kind, th, om[i], om_ref[i]])
            res.claim(f"table_5_2.{name}.{kind}.omega_{i + 1}", om[i], thesis=th, tol=print_tol,
                      reference=om_ref[i] if typo else None, thesis_typo=typo,
                      note=TYPO_NOTE if typo else "")
            res.claim(f"table_5_2.{name}.{kind}.zeta_{i + 1}", ze[i], thesis=t52[name][kind]["zeta"][i], tol=print_tol)
        rows.append([name, i + 1, props["theory"][0][i], props["lft"][0][i], t52[name]["theory"]["omega"][i],
                     props["theory"][1][i], props["lft"][1][i], t52[name]["theory"]["zeta"][i]])

# %%
show_table(rows, ["structure", "mode", "ω theory", "ω LFT", "ω thesis", "ζ theory", "ζ LFT", "ζ thesis"],
           caption="Table 5.2 (thesis values are targets)")
show_table(typos, ["structure", "mode", "column", "ω printed", "ω computed", "ω from eig(K, M)"],
           caption="Table 5.2 entries judged to be thesis typos")

# %% [markdown]
# ## Table 5.4 — the two structures joined at $m_2$ (exact column)
#
# The "exact theoretical" joined system is assembled from the equations of
# motion: mass 2 of Structure I and mass 2 of Structure II become one body.
# The LFT connection (Fig. 4.13) of the two *exact* input/output models must
# give the same three modes once the mode that drops out of the constraint is
# removed.

# %%
(mI, dI, kI), (mII, dII, kII) = structures["I"], structures["II"]
Mj, Dj, Kj, L2 = asm.join_mdk(*asm.chain_mdk(mI, dI, kI), *asm.chain_mdk(mII, dII, kII),
                              dofs1=[1], dofs2=[1])
exact = asm.mdk_statespace(Mj, Dj, Kj, outputs=("acceleration",))
om_x, ze_x = asm.modal_properties(exact)
joined = asm.remove_dropped_modes(asm.connect(models["I"], models["II"], port, port), n_dof=1)
om_c, ze_c = asm.modal_properties(joined)

# %%
rows = []
for i in range(3):
    res.claim(f"table_5_4.exact.omega_{i + 1}", om_x[i], thesis=t54["exact"]["omega"][i], tol=print_tol)
    res.claim(f"table_5_4.exact.zeta_{i + 1}", ze_x[i], thesis=t54["exact"]["zeta"][i], tol=print_tol)
    res.claim(f"table_5_4.lft_exact.omega_{i + 1}", abs(om_c[i] - om_x[i]) / om_x[i], tol=machine_tol,
              note="LFT connection of the exact models vs direct assembly (relative difference)")
    res.claim(f"table_5_4.lft_exact.zeta_{i + 1}", abs(ze_c[i] - ze_x[i]) / ze_x[i], tol=1e-7,
              note="LFT connection of the exact models vs direct assembly (relative difference)")
    rows.append([i + 1, om_x[i], om_c[i], t54["exact"]["omega"][i], ze_x[i], ze_c[i], t54["exact"]["zeta"][i]])
show_table(rows, ["mode", "ω direct", "ω LFT connection", "ω thesis (exact)",
                  "ζ direct", "ζ LFT connection", "ζ thesis (exact)"],
           caption="Table 5.4, exact column (thesis values are targets)")

# %% [markdown]
# ## Fig. 5.4 — exact coupled responses
#
# The response from $f_1$ to $\ddot x_1$ in each structure, alone and joined:
# once joined, modes of each structure appear in the other's responses.
# The dashed curves are the LFT connection of the exact models; they lie on
# the directly assembled ones.  (The curves of the model connected from
# *identified* structures come with the identified half.)

# %%
full = asm.connect(models["I"], models["II"], port, port)
H_full = frd(full, w)
H_exact = frd(exact, w)
e1 = max_rel_diff(H_full[:, 0, 0], H_exact[:, 0, 0])
e2 = max_rel_diff(H_full[:, -1, -1], H_exact[:, 2, 2])
res.claim("fig_5_4.exact.frf_max_rel_err", max(e1, e2), tol=machine_tol,
          note="LFT connection of exact models vs direct assembly, f1 to x1'' of both structures")

# %%
# joined DOFs: (x1_I, x2_I = x2_II, x1_II); channels of `full`: z1=(x1_I), z2, z3, z4=(x1_II)
fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
plot_frf_magnitude(axes[0], w, {"Structure I alone": frd(models["I"], w)[:, 0, 0],
                                "joined, exact": H_exact[:, 0, 0], "joined, LFT": H_full[:, 0, 0]},
                   styles={"joined, LFT": {"ls": "--"}}, title="Structure I: $f_1 \\to \\ddot x_1$")
plot_frf_magnitude(axes[1], w, {"Structure II alone": frd(models["II"], w)[:, 0, 0],
                                "joined, exact": H_exact[:, 2, 2], "joined, LFT": H_full[:, -1, -1]},
                   styles={"joined, LFT": {"ls": "--"}}, title="Structure II: $f_1 \\to \\ddot x_1$")
plt.tight_layout(); plt.show()
res.figure_caption("sdm_exact_coupling")

# %% [markdown]
# ## The identified half: what must be identified (5.2–5.3)
#
# Section 5.2 of the thesis lists what the connection needs besides an
# input/output model: the transfer functions *at the attachment points*,
# normalised consistently on both structures.  If the same calibrated sensors
# and actuators sit at the attachment points this is immediate; otherwise
# (5.3) two experiments per structure provide it.  The **full
# identification** fits the force-to-acceleration modal model (eq. 5.1)
#
# $$T_{ij}(\omega_k) = \sum_{m=1}^{M} \frac{c_i^{(m)} b_j^{(m)} (-\omega_k^2)}
#   {(f_m^2 - \omega_k^2) + 2\sqrt{-1}\, f_m \zeta_m \omega_k} + b_j^{(r)} c_i^{(r)},$$
#
# which is unique only up to one factor per mode (5.3.1):
# $[\alpha^{(m)} c_i^{(m)}][b_j^{(m)}/\alpha^{(m)}] = \hat c_i^{(m)} \hat b_j^{(m)}$.
# The **partial identification** removes this freedom: a known mass
# $\hat m$ is attached at the connection point, and, with the modal
# assumption of 5.3.3 (input and output shapes are the same,
# $b^{(m)}_{\rm attach} = \alpha^{(m)} c^{(m)}_{\rm attach}$), the *modal
# weights* $\alpha^{(m)}$ are fitted so that the mass-modified LFT of
# Fig. 5.1 reproduces the measured response of the modified structure,
#
# $$T^{\rm (mod)}_{ij} = T_{ij} + T_{ix}(-\hat m)\,\bigl(1 - T_{xx}(-\hat m)\bigr)^{-1} T_{xj},\qquad
#   T_{ix} = \sum_m c_i^{(m)} c_x^{(m)} \alpha^{(m)} Q(m,k),\quad
#   T_{xx} = \sum_m c_x^{(m)} c_x^{(m)} \alpha^{(m)} Q(m,k).$$
#
# ### The simulated experiment
#
# The "experiment" gives frequency-response data only: force inputs at $m_1$
# and $m_2$, acceleration outputs at $m_1$ and $m_2$, each value multiplied by
# $1 + \varepsilon$ with complex Gaussian $\varepsilon$ of standard deviation
# `noise` (seeded).  With $\zeta \approx 10^{-4}$ the half-power bandwidths
# $2\zeta f$ are about $10^{-4}$ rad/s, far below any affordable uniform
# spacing over 0.2–4 rad/s, and the damping is determined only by data
# inside them.  So the experiment is run like a stepped-sine test: a
# log-spaced survey, then zoom bands around every resonance peak of the
# survey, refined until each half-power band holds at least
# `points_per_bandwidth` samples
# (`cfs_support.initial_estimation.refine_resonance_grid`; it only calls the
# measurement).  Every experiment (original, and mass at $m_2$ or $m_1$)
# zooms on its own peaks.  The structures are simulated here (the chain
# models of the exact half, through `cfs_support.experiment.stepped_sine_measurement`); the
# identification below never sees them.

# %%
rng = np.random.default_rng(noise_seed)
w_survey = np.geomspace(w_min, w_max, n_survey)


def run_experiment(m, d, k):
    """Survey and zoom on the chain (m, d, k); every experiment draws from the one seeded `rng`."""
    sys = asm.sdm_chain(m, d, k, outputs=("acceleration",))
    return refine_resonance_grid(stepped_sine_measurement(sys, noise, rng), w_survey, 2,
                                 points_per_bandwidth=points_per_bandwidth, bandwidths=zoom_bandwidths)


# %%
t_start = time.perf_counter()
data = {name: run_experiment(m, d, k) for name, (m, d, k) in structures.items()}
show_table([[name, wk.size, info["rounds"], *info["samples_in_band"]] for name, (wk, H, info) in data.items()],
           ["structure", "frequencies measured", "zoom rounds", "samples in band, mode 1", "samples in band, mode 2"],
           caption="The stepped-sine experiments of the unmodified structures")

# %% [markdown]
# ## Fig. 5.2 — full identification of both structures
#
# Each structure's 2×2 FRF is fitted with the recommended engine of
# Chapter 3 (`fit_modal`: automatic LSCF initial estimates, variable
# projection on the poles, Levenberg–Marquardt polish of all parameters),
# two modes each.  Chapter 3 also fits a quasi-static residual (eq. 5.1's
# $b^{(r)} c^{(r)}$, for the modes above the band).  Here the data say it is
# not wanted: each structure shows as many modes as it has masses, and its
# accelerations vanish like $\omega^2$ at low frequency.  A fitted residual
# then only trades against the modal weights (the fit's cost is dominated by
# the large values near the peaks) and distorts the small values at the
# anti-resonance — the thesis's "only error visible is in structure II at
# the zero between modes".  The table compares the two fits with the data;
# the fits used below have `fit_residual` = "none".

# %%
fits = {name: fit_modal(wk, H, 2, residual=fit_residual, progress=False) for name, (wk, H, info) in data.items()}
fits_res = {name: fit_modal(wk, H, 2, residual="full", progress=False) for name, (wk, H, info) in data.items()}
rows = []
for name, (wk, H, _) in data.items():
    for lab, r in (("full residual", fits_res[name]), (f"residual: {fit_residual}", fits[name])):
        mis = relative_misfit(r.model, wk, H)
        rows.append([name, lab, np.median(mis), np.max(mis), np.max(np.abs(r.model.residual))])
show_table(rows, ["structure", "fit", "median rel. misfit to data", "max rel. misfit to data", "largest |residual|"],
           caption=f"Full identification with and without a quasi-static residual (data noise {noise:g})")

# %% [markdown]
# The identified frequencies and dampings of the fits used below, against the
# exact eigenvalues:

# %%
rows = []
for name, r in fits.items():
    om, ze = asm.modal_properties(models[name])
    for i in range(2):
        e_om, e_ze = abs(r.model.f[i] / om[i] - 1), abs(r.model.zeta[i] / ze[i] - 1)
        res.claim(f"fig_5_2.{name}.omega_{i + 1}_err", e_om, tol=1e-5,
                  note="identified natural frequency vs the exact eigenvalue (relative)")
        res.claim(f"fig_5_2.{name}.zeta_{i + 1}_err", e_ze, tol=5e-3,
                  note="identified damping ratio vs the exact eigenvalue (relative)")
        rows.append([name, i + 1, r.model.f[i], om[i], e_om, r.model.zeta[i], ze[i], e_ze])
    res.claim(f"fig_5_2.{name}.converged", bool(r.converged), note=r.message)
show_table(rows, ["structure", "mode", "ω identified", "ω exact", "rel. err", "ζ identified", "ζ exact", "rel. err"],
           caption="Full identification: identified modal frequencies and dampings vs exact")

# %%
fig, axes = plt.subplots(2, 2, figsize=(11, 7))
for col, name in enumerate(structures):
    wk, H, info = data[name]
    model = fits[name].model
    curves = {"data": H[:, 0, 0], "identified model": model.frd(wk)[:, 0, 0]}
    sty = {"data": {"ls": "none", "marker": ".", "ms": 3, "color": "0.5"}}
    plot_frf_magnitude(axes[0, col], wk, curves, styles=sty, title=f"Structure {name}: $f_1 \\to \\ddot x_1$")
    f1 = model.f[0]
    sel = np.abs(wk / f1 - 1) < 15 * model.zeta[0]
    plot_frf_magnitude(axes[1, col], wk[sel], {kk: v[sel] for kk, v in curves.items()}, styles=sty,
                       title=f"Structure {name}: zoom on mode 1 (±15 ζ₁ f₁)")
plt.tight_layout(); plt.show()
res.figure_caption("sdm_identified_fits")

# %% [markdown]
# *Fig. 5.2 analogue.* Data (dots, on the measured stepped-sine grid) and the
# identified models, $f_1 \to \ddot x_1$; the lower row zooms on the first
# resonance, where the damping is decided.  (The thesis left a visible error
# at the zero of Structure II "to check robustness"; without the residual
# none is visible here.)
#
# ### Which normalisation the identified weights carry
#
# For a structure with mass matrix $M$ and (lightly, classically damped)
# mass-normalised mode shapes $\phi^{(m)}$ ($\phi^{(m)T} M \phi^{(m)} = 1$),
# the force-to-acceleration FRF is
# $T_{ij} = \sum_m \phi_i^{(m)} \phi_j^{(m)} Q(m,k)$, so any fit has
# $c_i^{(m)} b_j^{(m)} = \phi_i^{(m)} \phi_j^{(m)}$, i.e.
# $c^{(m)} = s_m \phi^{(m)}$, $b^{(m)} = \phi^{(m)}/s_m$ with an unknown
# $s_m$.  The physical input weight at the attachment point $x$ is
# $b_x^{(m)} = \phi_x^{(m)}/s_m = \alpha^{(m)} c_x^{(m)}$, hence
#
# $$\alpha^{(m)} = \frac{1}{s_m^2} = \frac{1}{c^{(m)T} M\, c^{(m)}},$$
#
# the inverse of the modal mass of the mode shape carried by the output
# weights $c^{(m)}$ (the "inverses of the modal masses" of 5.7), and the
# same for every attachment point $x$ (the invariance of Table 5.3).
# **We fix the gauge** as in Table 3.2: the identified models are
# normalised to $b_1^{(m)} = 1$ (unit input weight of the force at $m_1$,
# `ModalModel.normalized(input=0)`).  Then $s_m = \phi_1^{(m)}$ and
#
# $$\alpha^{(m)} = 1 / \bigl(\phi_1^{(m)}\bigr)^2 ,$$
#
# equivalently the modal mass of the shape scaled to 1 at $m_1$.  This is
# the exact reference used below (from the true $M$, $K$: a truth value for
# comparison only).  The thesis's Table 5.3 values lie within its
# identification errors of $1/(\phi_1^{(m)})^2$, so the thesis evidently
# used the same normalisation.

# %%
bases = {name: r.model.normalized(input=0)[0] for name, r in fits.items()}
# truth reference for the b_1 = 1 gauge: 1/phi_1^2 of the true mass-normalised shapes
alpha_exact = {name: exact_modal_weights(*asm.chain_mdk(m, d, k)[::2], gauge_dof=0)
               for name, (m, d, k) in structures.items()}

# %% [markdown]
# ## Table 5.3 and Fig. 5.3 — partial identification of the modal weights
#
# The modification test: 0.3 is added at $m_2$ (the connection point) and,
# as the thesis's check, separately at $m_1$; each modified structure is
# measured by the same stepped-sine experiment.  `identify_modal_weights`
# fits $\alpha^{(1)}, \alpha^{(2)}$ with the identified base model held,
# $c_{\rm attach}$ = the identified output weights at the mass carrying the
# modification.

# %%
mod_data, weights = {}, {}
for name, (m, d, k) in structures.items():
    for at in (1, 0):                          # mass 2 (the connection point), then mass 1
        m_mod = list(m)
        m_mod[at] += added_mass
        mod_data[name, f"mass{at + 1}"] = wk, Hm, _ = run_experiment(m_mod, d, k)
        weights[name, f"mass{at + 1}"] = identify_modal_weights(bases[name], wk, Hm, bases[name].c[[at]],
                                                                added_mass, progress=False)
alphas = {key: r.alpha for key, r in weights.items()}

# %% [markdown]
# The identified weights against the exact $1/(\phi_1^{(m)})^2$ and the
# thesis's values:

# %%
t53 = thesis_values("table_5_3")
rows = []
for (name, loc), r in weights.items():
    at = int(loc[-1]) - 1
    res.claim(f"table_5_3.{name}.{loc}.converged", bool(r.converged), note=r.message)
    for i in range(2):
        a, ax_, th = r.alpha[i], alpha_exact[name][i], t53[name][f"alpha_{i + 1}"][loc]
        res.claim(f"table_5_3.{name}.alpha_{i + 1}.{loc}", a, thesis=th, tol=2.5e-2, reference=ax_,
                  note="normalisation b_1 = 1 (force at m1), as the thesis's values imply; the thesis's "
                       "values carry its identification errors (up to 2.1 % from the exact 1/phi_1^2, "
                       "Structure II mode 2), hence the 2.5 % tolerance against them")
        res.claim(f"table_5_3.{name}.alpha_{i + 1}.{loc}_err", abs(a / ax_ - 1), tol=2e-3,
                  note="identified alpha vs the exact 1/phi_1^2 of the true mass-normalised shapes (relative)")
        rows.append([name, i + 1, at + 1, a, ax_, abs(a / ax_ - 1), th])

# %% [markdown]
# The invariance of the weights to the modification location (5.4), and
# Table 5.3:

# %%
for name in structures:
    for i in range(2):
        a2, a1 = alphas[name, "mass2"][i], alphas[name, "mass1"][i]
        res.claim(f"table_5_3.{name}.alpha_{i + 1}.location_diff", abs(a1 - a2) / abs(a2), tol=2e-3,
                  note="invariance of alpha to the modification location: |alpha(mass1) - alpha(mass2)| / alpha(mass2)")
show_table(rows, ["structure", "mode", "attachment mass #", "α identified", "α exact 1/φ₁²", "rel. err",
                  "α thesis"], caption="Table 5.3: identified modal weights (thesis values are targets; "
                                       "normalisation b₁ = 1)")

# %% [markdown]
# Our experiment also has a calibrated force input at $m_2$, which the
# thesis's procedure does not need: it gives an independent check,
# $\alpha^{(m)} = b_2^{(m)} / c_2^{(m)}$ from the full identification.

# %%
show_table([[name, i + 1, bases[name].b[i, 1] / bases[name].c[1, i], alphas[name, "mass2"][i], alpha_exact[name][i]]
            for name in structures for i in range(2)],
           ["structure", "mode", "b₂/c₂ (calibrated force at m₂)", "α from the mass test at m₂", "α exact"],
           caption="Modal weights: mass test vs calibrated actuator")

# %%
fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
for col, name in enumerate(structures):
    wk, Hm, _ = mod_data[name, "mass2"]
    lft_id = attach_mass_frd(bases[name], wk, bases[name].c[[1]], alphas[name, "mass2"], added_mass)
    plot_frf_magnitude(axes[col], wk, {"modified, data": Hm[:, 0, 0], "modified, LFT of identified model": lft_id[:, 0, 0],
                                       "original (identified)": bases[name].frd(wk)[:, 0, 0]},
                       styles={"modified, data": {"ls": "none", "marker": ".", "ms": 3, "color": "0.5"},
                               "original (identified)": {"ls": "--"}},
                       title=f"Structure {name} + 0.3 at $m_2$: $f_1 \\to \\ddot x_1$")
    res.claim(f"fig_5_3.{name}.frf_rel_err", rel_norm_diff(lft_id, Hm), tol=1e-2,
              note="identified base + identified alpha through the Fig. 5.1 LFT vs the modified-structure data "
                   "(relative 2-norm over all channels and frequencies; the data carry the measurement noise)")
plt.tight_layout(); plt.show()
res.figure_caption("sdm_mass_modified")

# %% [markdown]
# *Fig. 5.3 analogue.* The mass-modified structures (0.3 at $m_2$): data
# (dots), the Fig. 5.1 LFT of the identified base model with the identified
# $\alpha$, and the original response (dashed).  One number per mode
# explains the shift of the resonances by many half-power bandwidths.
#
# ## Table 5.4 and Fig. 5.4 — the joined system predicted from identified models
#
# The attachment model of each structure is built from its identified
# `ModalModel` alone: the outputs $c$ (accelerations at $m_1$, $m_2$), the
# input weights of the force at $m_1$ as identified, and, for the force at
# the connection point $m_2$, the *synthesised* input weights
# $b_{\rm attach} = \alpha\, c_{\rm attach}$ from the mass test (the
# calibrated actuator at $m_2$ is not used).  The models have no
# quasi-static residual (and the synthesised column could not have one: no
# residual modal weight $\alpha^{(r)}$ is identified, 5.7); Section 5.7
# below shows what a residual in the connection does.  The two state-space
# models
# (`ModalModel.to_statespace`) are connected at $m_2$ by the Fig. 4.13
# constraint (`assembly.connect`), and the pair that drops out of the
# constraint is removed.

# %%
# force at m1 (input 0, as identified) and at the attachment m2 (output 1: b = alpha c_2)
att = {name: synthesised_attachment_model(bases[name], alphas[name, "mass2"], drive_input=0, attach_output=1)
       for name in structures}
full_pred = asm.connect(att["I"].to_statespace(), att["II"].to_statespace(), port, port)
joined_pred = asm.remove_dropped_modes(full_pred, n_dof=1)
om_p, ze_p = asm.modal_properties(joined_pred)

# %% [markdown]
# **Why the dampings cannot be exact.**  The two structures of Table 5.1 are
# not proportionally damped ($d_1/k_1 \neq d_2/k_2$): in each structure's
# modal coordinates the damping matrix $\Phi^T D \Phi$ has off-diagonal
# terms, which the real-mode model of eq. 5.1 (one $\zeta_m$ per mode)
# cannot carry; in the joined modes, which mix the modes of both structures,
# they contribute to the damping at first order.  To separate this
# *model-form* error from the identification error, the same connection is
# made from the **exact real-mode models** ($c = \Phi$, $b = \Phi^T$,
# $2\zeta_m f_m = (\Phi^T D \Phi)_{mm}$, from the true $M, D, K$: a truth
# reference; checked against a direct assembly of the chains with their
# damping matrices replaced by $M\Phi\,{\rm diag}(\Phi^T D \Phi)\,\Phi^T M$).
# The off-diagonal terms make each structure's true mode shapes complex,
# but only by parts of order $10^{-5}$: far below the measurement noise, so
# no FRF fit of a single structure can see them.

# %%
real_mode, mdk_classical = {}, []
for name, (m, d, k) in structures.items():
    M_, D_, K_ = asm.chain_mdk(m, d, k)
    real_mode[name] = real_mode_model(M_, D_, K_).to_statespace()
    mdk_classical += [M_, classical_damping_matrix(M_, D_, K_), K_]   # D with the off-diagonal terms dropped
om_r, ze_r = asm.modal_properties(asm.remove_dropped_modes(asm.connect(real_mode["I"], real_mode["II"], port, port), 1))
# independent check of this reference: direct M, D, K assembly with the classical damping matrices
Mc, Dc, Kc, _ = asm.join_mdk(*mdk_classical, dofs1=[1], dofs2=[1])
om_rd, ze_rd = asm.modal_properties(asm.mdk_statespace(Mc, Dc, Kc, outputs=("acceleration",)))
res.claim("table_5_4.real_mode.lft_vs_direct", max(np.max(np.abs(ze_r / ze_rd - 1)), np.max(np.abs(om_r / om_rd - 1))),
          tol=1e-7, note="real-mode reference: LFT connection vs direct assembly with M Phi diag(Phi^T D Phi) Phi^T M")

# %% [markdown]
# How complex are the true mode shapes?  (The first-order form of
# $M\ddot q + D\dot q + Kq = 0$, shapes scaled to 1 at their largest entry.)

# %%
shapes = {name: complex_mode_shapes(*asm.chain_mdk(m, d, k))[1] for name, (m, d, k) in structures.items()}
show_table([[name, np.max(np.abs(V.imag)), noise] for name, V in shapes.items()],
           ["structure", "largest imaginary part of the true mode shapes (max 1)", "measurement noise"],
           caption="Non-proportional damping is invisible in the FRFs of each structure")

# %% [markdown]
# ## Table 5.4 with complex modes: the damping matrix from the mass tests
#
# The real-mode model cannot carry the off-diagonal modal damping; the
# first-order (state-space) model can, and the thesis's own review says
# where it enters: the state-space connection "can easily handle
# non-proportional damping" (2.2.5).  What it needs is the damping matrix
# $C$ of each structure in its mass-normalised modal coordinates,
#
# $$\ddot q + C \dot q + \Omega^2 q = \Phi^T f, \qquad y = \Phi \ddot q,
#   \qquad \Phi = c\, {\rm diag}\bigl(\sqrt{\alpha}\bigr),$$
#
# a **complex-mode model** (`cfs_support.complex_modes.ComplexModeModel`):
# with a full $C$ its eigenvectors and residues are complex.  The shapes
# $\Phi$ are those the real-mode identification and the modal weights
# already give (5.3.3, 5.7: $\alpha^{(m)} = 1/(c^{(m)T} M c^{(m)})$).  The
# off-diagonal terms of $C$ are invisible in each structure's own FRFs (the
# table above), but the **mass-modification tests see them at first
# order**: a mass $\hat m$ at a point with shape row $\phi_x$ mixes the modes
# of $(I + \hat m \phi_x^T\phi_x)\ddot q + C\dot q + \Omega^2 q = 0$, and the
# decay rate of a mixed mode $\psi$ is
# $\psi^T C \psi / (2\psi^T(I + \hat m\phi_x^T\phi_x)\psi)$, which contains
# $2\psi_1\psi_2 C_{12}$ exactly as the joined modes do.  So the modified
# structures' data, which the thesis already measures for $\alpha$, are
# fitted by an ordinary modal fit (`fit_modal`, two modes), and
# `fit_modal_damping` fits $\Omega$ and the whole symmetric $C$ to the
# identified poles of the original structure and to the decay rates of the
# modified ones (mass at $m_2$ and at $m_1$; misfits in units of each
# pole's decay rate).  The structures' matrices are not used.

# %%
mod_fits = {key: fit_modal(wk, Hm, 2, residual="none", progress=False) for key, (wk, Hm, _) in mod_data.items()}
damping_fits, cm_att = {}, {}
for name in structures:
    start = ComplexModeModel.from_modal_model(att[name], alphas[name, "mass2"])   # real-mode start: C diagonal
    tests = [MassTestPoles(start.phi[int(loc[-1]) - 1], added_mass, mod_fits[name, loc].model.poles()[:2])
             for loc in ("mass2", "mass1")]
    damping_fits[name] = fit_modal_damping(start, bases[name].poles()[:2], tests)
    cm_att[name] = damping_fits[name].model
    res.claim(f"table_5_4.complex_mode.{name}.damping_fit_converged", bool(damping_fits[name].converged),
              note=damping_fits[name].message)
full_cm = asm.connect(cm_att["I"].to_statespace(), cm_att["II"].to_statespace(), port, port)
om_cm, ze_cm = asm.modal_properties(asm.remove_dropped_modes(full_cm, n_dof=1))
# the same identified models with C's off-diagonal terms dropped: the real-mode model of each
om_cr, ze_cr = asm.modal_properties(asm.remove_dropped_modes(asm.connect(
    cm_att["I"].real_mode_part().to_statespace(), cm_att["II"].real_mode_part().to_statespace(), port, port), 1))
model_form = np.abs(ze_cr / ze_cm - 1)      # the model-form error of eq. 5.1, measured on the identified models

# %% [markdown]
# The identified damping matrices against the true $\Phi^T D \Phi$ (truth
# reference; the true shapes signed as the identified ones, positive at
# $m_1$), and the non-proportionality index
# $\max_{m\neq n}|C_{mn}|/\sqrt{C_{mm}C_{nn}}$ (zero for the real-mode
# model, independent of the modal gauge).  The last column is the size of
# the imaginary parts of the identified model's complex mode shapes, to set
# beside the true ones of the table above: what no single FRF fit could
# resolve, the mass tests have.  The exact complex-mode models
# (`ComplexModeModel.from_mdk`, the true $M, D, K$) connected in the same way
# reproduce the directly assembled joined system: the check of the
# complex-mode connection itself.

# %%
rows, exact_cm = [], {}
c12_tol = 1e-2 / np.max(model_form)     # dropping C_12 (e = 1) costs the model-form error
for name, (m, d, k) in structures.items():
    exact_cm[name] = ComplexModeModel.from_mdk(*asm.chain_mdk(m, d, k))      # truth reference
    S = np.diag(np.sign(exact_cm[name].phi[0]))
    C_true, C_id = S @ exact_cm[name].damping @ S, cm_att[name].damping
    npi, npi_true = nonproportionality_index(C_id), nonproportionality_index(C_true)
    res.claim(f"table_5_4.complex_mode.{name}.nonproportionality_err", abs(npi / npi_true - 1), tol=c12_tol,
              note="identified non-proportionality index max|C_mn|/sqrt(C_mm C_nn) vs the true Phi^T D Phi's "
                   "(relative); tolerance: the accuracy of C_12 the 1 % target needs, 1 % over the measured "
                   "model-form error (a relative error e of C_12 moves the joined dampings by about e times it)")
    rows.append([name, C_id[0, 0], C_true[0, 0], C_id[1, 1], C_true[1, 1], C_id[0, 1], C_true[0, 1], npi, npi_true,
                 np.max(np.abs(cm_att[name].complex_modes()[1].imag))])
om_ce, ze_ce = asm.modal_properties(asm.remove_dropped_modes(
    asm.connect(exact_cm["I"].to_statespace(), exact_cm["II"].to_statespace(), port, port), 1))
res.claim("table_5_4.complex_mode.lft_vs_direct", max(np.max(np.abs(ze_ce / ze_x - 1)), np.max(np.abs(om_ce / om_x - 1))),
          tol=1e-7, note="exact complex-mode models (true Phi, Phi^T D Phi with its off-diagonal terms) connected "
                         "at m2 vs the directly assembled M, D, K system")
show_table(rows, ["structure", "C₁₁ identified", "C₁₁ true", "C₂₂ identified", "C₂₂ true", "C₁₂ identified",
                  "C₁₂ true", "non-prop. index identified", "non-prop. index true",
                  "largest imag. part of the identified complex shapes"],
           caption="Modal damping matrices identified from the original and mass-modified structures' poles",
           digits=6)

# %% [markdown]
# The two predictions from the identified models, side by side, against the
# exact joined system.  Each is scored against what its model can do:
#
# * the **complex-mode** prediction against the 1 % target on every
#   damping (and the thesis's exact column);
# * the **real-mode** prediction (the thesis's method, its "from combined
#   systems" column) against the 1 % target *plus its model-form error*,
#   which is measured on the identified models: the connection of the
#   identified complex-mode models with $C$'s off-diagonal terms dropped
#   against the same connection with them.  It is checked against the true
#   model-form error (the exact real-mode models against the exact joined
#   system), and the real-mode prediction against the connection of the
#   exact real-mode models (the identification error alone).

# %%
t54p = t54["predicted"]
rows = []
for i in range(3):
    e_om, e_ze = abs(om_p[i] / om_x[i] - 1), abs(ze_p[i] / ze_x[i] - 1)
    e_om_cm, e_ze_cm = abs(om_cm[i] / om_x[i] - 1), abs(ze_cm[i] / ze_x[i] - 1)
    res.claim(f"table_5_4.predicted.omega_{i + 1}", om_p[i], thesis=t54p["omega"][i], tol=1e-3,
              reference=om_x[i], note="thesis's 'from combined systems' (itself up to 0.09 % from exact)")
    res.claim(f"table_5_4.predicted.zeta_{i + 1}", ze_p[i], thesis=t54p["zeta"][i], tol=2.5e-2,
              reference=ze_x[i], note="thesis's 'from combined systems' (itself up to 2.2 % from exact)")
    res.claim(f"table_5_4.predicted.omega_{i + 1}_err", e_om, tol=1e-4,
              note="real-mode prediction from identified models vs the exact joined system (relative)")
    res.claim(f"table_5_4.predicted.zeta_{i + 1}_err", e_ze, tol=1e-2 + model_form[i],
              note="real-mode prediction from identified models vs the exact joined system (relative), scored "
                   "against what a real-mode model can do: the 1 % target plus its model-form error measured on "
                   "the identified models (table_5_4.model_form; non-proportional damping, see "
                   "table_5_4.complex_mode.*.nonproportionality_err)")
    res.claim(f"table_5_4.predicted_vs_real_mode.zeta_{i + 1}_err", abs(ze_p[i] / ze_r[i] - 1), tol=2e-3,
              note="prediction from identified models vs the connection of the EXACT real-mode (classically "
                   "damped) models: the identification error, with the model-form error of eq. 5.1 removed")
    res.claim(f"table_5_4.model_form.zeta_{i + 1}_err", abs(model_form[i] - abs(ze_r[i] / ze_x[i] - 1)), tol=2e-3,
              note="model-form error of the real-mode model measured on the identified complex-mode models "
                   "(off-diagonal C dropped vs kept) minus the true one (exact real-mode models vs exact)")
    res.claim(f"table_5_4.complex_mode.omega_{i + 1}_err", e_om_cm, tol=1e-4,
              note="complex-mode prediction from identified models vs the exact joined system (relative)")
    res.claim(f"table_5_4.complex_mode.zeta_{i + 1}_err", e_ze_cm, tol=1e-2,
              note="complex-mode prediction from identified models vs the exact joined system (relative): "
                   "the 1 % target")
    res.claim(f"table_5_4.complex_mode.zeta_{i + 1}", ze_cm[i], thesis=t54["exact"]["zeta"][i], tol=1e-2,
              reference=ze_x[i], note="complex-mode prediction vs the thesis's exact column (target), 1 %")
    rows.append([i + 1, om_x[i], om_p[i], om_cm[i], t54p["omega"][i], ze_x[i], ze_p[i], e_ze, ze_cm[i], e_ze_cm,
                 model_form[i], t54p["zeta"][i]])

# %%
show_table(rows, ["mode", "ω exact", "ω real-mode", "ω complex-mode", "ω thesis (pred.)", "ζ exact",
                  "ζ real-mode", "rel. err", "ζ complex-mode", "rel. err", "model-form err. (measured)",
                  "ζ thesis (pred.)"],
           caption="Table 5.4: joined system from identified models, real-mode (thesis) and complex-mode, vs exact "
                   "(thesis values are targets)", digits=6)

# %% [markdown]
# The predicted frequencies of both agree with the exact joined system to
# better than $10^{-6}$.  The real-mode dampings of modes 2 and 3 are about
# 2–3 % low, and the measured model-form error accounts for it: with the
# off-diagonal modal damping of the identified complex-mode models dropped,
# their connection misses by the same amount, and so does the connection of
# the *exact* real-mode models.  The thesis's own prediction shows the same
# pattern (its $\zeta_3$ is 2.2 % low); the thesis attributes the
# differences to identification errors that "can be removed through further
# iterations", but for the damping they are mostly this model-form error,
# which no iteration of a real-mode fit removes.  The complex-mode models,
# identified from the same experiments (the mass tests the thesis already
# runs for $\alpha$), carry the non-proportional damping and predict every
# damping of the joined system within the identification accuracy, well
# inside 1 %.

# %%
H_pred = frd(full_pred, w)
fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
plot_frf_magnitude(axes[0], w, {"Structure I alone": frd(models["I"], w)[:, 0, 0], "joined, exact": H_exact[:, 0, 0],
                                "joined, predicted from identified": H_pred[:, 0, 0]},
                   styles={"joined, predicted from identified": {"ls": "--"}}, title="Structure I: $f_1 \\to \\ddot x_1$")
plot_frf_magnitude(axes[1], w, {"Structure II alone": frd(models["II"], w)[:, 0, 0], "joined, exact": H_exact[:, 2, 2],
                                "joined, predicted from identified": H_pred[:, -1, -1]},
                   styles={"joined, predicted from identified": {"ls": "--"}}, title="Structure II: $f_1 \\to \\ddot x_1$")
plt.tight_layout(); plt.show()
res.figure_caption("sdm_predicted_coupling")

# %%
e_low = max(abs(H_pred[0, 0, 0] / H_exact[0, 0, 0] - 1), abs(H_pred[0, -1, -1] / H_exact[0, 2, 2] - 1))
res.claim("fig_5_4.predicted.low_freq_rel_err", e_low, tol=1e-3,
          note="predicted vs exact joined f1 to x1'' of both structures at w_min (relative)")

# %% [markdown]
# *Fig. 5.4 with the prediction.* The joined system predicted from the
# identified models (dashed) on the exact joined responses.  At the peaks the
# prediction differs only through the 2–3 % damping error of modes 2 and 3.
#
# ## Section 5.7 — residuals, $\alpha^{(r)}$ and unstable predictions
#
# The thesis observed that the quasi-static residual matters, and that a
# *negative* residual modal weight $\alpha^{(r)}$ made the method predict
# unstable poles of a passive system.  The connection shows why.  With a
# constant residual $r_x$ in the attachment channels, $P_{22}(s) + K_{11}(s)
# \approx r + s^2 G$ near $s = 0$, with $r$ the sum of both structures'
# attachment residuals and $G = \sum \alpha^{(m)} (c_x^{(m)})^2 / f_m^2$ the
# summed static compliances at the joint.  The pair that drops out of the
# constraint (a double pole at $s = 0$ without residual) moves to the zeros
# $s^2 = -r/G$: a spurious undamped mode $s = \pm j\sqrt{r/G}$ for $r > 0$,
# and a **real unstable pole** $s = +\sqrt{|r|/G}$ for $r < 0$.  Below, a
# residual of $\pm$`r_demo` (small against the high-frequency
# driving-point inertance $1/m_2 = 0.5$ of Structure I) is put into
# Structure I's attachment channel.

# %%
r_demo = 1e-3
G = sum(static_port_compliance(a, port_input=1, port_output=1) for a in att.values())   # at the joint, m2
rows = []
for sign, label in ((1, "positive"), (-1, "negative")):
    a_r = att["I"].copy()
    a_r.residual[1, 1] = sign * r_demo
    sysr = asm.connect(a_r.to_statespace(), att["II"].to_statespace(), port, port)
    low = smallest_poles(sysr, 2)                       # the pair that drops out without residual
    s_formula = residual_spurious_pole(sign * r_demo, G)
    res.claim(f"sec_5_7.{label}_residual.spurious_pole_err", abs(np.max(np.abs(low)) / abs(s_formula) - 1), tol=1e-2,
              note="|spurious pole| vs the small-s formula sqrt(|r|/G)")
    res.claim(f"sec_5_7.{label}_residual.unstable", bool(np.max(low.real) > 0), expected=(sign < 0),
              note="a negative residual makes the predicted passive system unstable (5.7)")
    om_nz, ze_nz = asm.modal_properties(asm.remove_dropped_modes(sysr, n_dof=1, method="nearest_zero"))
    rows.append([label, *[f"{z.real:.4g} {z.imag:+.4g}j" for z in np.sort_complex(low)],
                 np.max(np.abs(om_nz / om_p - 1)), np.max(np.abs(ze_nz / ze_p - 1))])

# %%
show_table(rows, ["attachment residual", "spurious pole a", "spurious pole b",
                  "max rel. Δω after nearest-zero removal", "max rel. Δζ after nearest-zero removal"],
           caption="Sec. 5.7: a residual in the attachment channel turns the dropped pair into a spurious mode")
print(f"identified half: {time.perf_counter() - t_start:.1f} s wall time")

# %% [markdown]
# `assembly.remove_dropped_modes(..., method="nearest_zero")` truncates the
# spurious pair (a model reduction, not an exact removal); the three
# physical modes barely move.  A residual elsewhere matters too: giving the
# *measured* column (force at $m_1$) the small residual of the full-residual
# fits above, while the synthesised attachment column has none, makes the
# attachment models inconsistent at $s \to 0$; the constraint then turns the
# residual into a constant error of the joined responses, large where the
# accelerations are small (low frequency):

# %%
att_r = {name: synthesised_attachment_model(bases[name], alphas[name, "mass2"], drive_input=0, attach_output=1,
                                           drive_residual=fits_res[name].model.residual[:, 0])
         for name in structures}
H_r = frd(asm.connect(att_r["I"].to_statespace(), att_r["II"].to_statespace(), port, port), w)
show_table([[lab, abs(Hx[0, 0, 0] / H_exact[0, 0, 0] - 1), abs(Hx[0, -1, -1] / H_exact[0, 2, 2] - 1)]
            for lab, Hx in (("no residuals (used above)", H_pred), ("residual of the full-residual fit at f₁", H_r))],
           ["attachment models", "rel. err I: f₁→ẍ₁ at w_min", "rel. err II: f₁→ẍ₁ at w_min"],
           caption="Sec. 5.7: quasi-static residuals in the connection")

# %% [markdown]
# This is the thesis's lesson of 5.7: "it was very important to properly
# identify the quasi-static components".
#
# The other observation of 5.7, that the $\alpha^{(m)}$ "are really like
# inverses of the modal masses", is the relation derived above,
# $\alpha^{(m)} = 1/(c^{(m)T} M c^{(m)})$, checked here with the true mass
# matrix (truth reference) against the identified output weights:

# %%
rows = []
for name, (m, d, k) in structures.items():
    inv_mm = inverse_modal_masses(bases[name].c, asm.chain_mdk(m, d, k)[0])
    e = np.max(np.abs(alphas[name, "mass2"] / inv_mm - 1))
    res.claim(f"sec_5_7.{name}.alpha_inverse_modal_mass_err", e, tol=2e-3,
              note="identified alpha vs 1/(c^T M c) of the identified output weights (true M)")
    rows.append([name, *alphas[name, "mass2"], *inv_mm, e])
show_table(rows, ["structure", "α₁", "α₂", "1/(c⁽¹⁾ᵀMc⁽¹⁾)", "1/(c⁽²⁾ᵀMc⁽²⁾)", "max rel. diff"],
           caption="Modal weights as inverse modal masses of the identified output weights")

# %% [markdown]
# ## Claims of this page

# %%
show_table([[c.id, c.thesis, c.value, c.rel_diff, c.passed] for c in res.claims],
           ["claim", "thesis", "computed", "rel. diff", "pass"])
res.write(results_dir);
