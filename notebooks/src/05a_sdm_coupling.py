# %% [markdown]
# # Chapter 5.4 — Two spring–damper–mass structures: modification and coupling
#
# Section 5.4 of the thesis tries the whole procedure on a numerical example:
# two two-mass spring–damper–mass (SDM) chains (Table 5.1), each modified by a
# mass of 0.3 at its mass 2 (Table 5.2), and the two joined at their mass 2
# (Table 5.4).  This page is the **exact half** of that example: the LFT
# operations applied to the exact models, compared with the equations of
# motion.  The **identified half** (Figs. 5.2–5.3, Table 5.3 and the "from
# combined systems" column of Table 5.4) fits models to the structures' FRFs
# first; it is marked below and belongs to the identification work.
#
# Each structure is a grounded chain: spring $k_1$ and damper $d_1$ from
# ground to $m_1$, and $k_2$, $d_2$ between $m_1$ and $m_2$ (eq. 4.2).

# %% parameters
profile = "full"
results_dir = "../results"
n_freq = 4000          # frequency points of the FRF comparisons and plots
w_min, w_max = 0.2, 4.0  # rad/s
added_mass = 0.3       # Table 5.2's modification, at mass 2
seed = 0               # for the random similarity transform
machine_tol = 1e-9
print_tol = 6e-4       # the thesis prints 4 significant digits

# %%
import numpy as np
import matplotlib.pyplot as plt
import control
from scipy.linalg import eigh

from cfs_support import assembly as asm
from cfs_support.lft import frd
from cfs_support.plotting import plot_frf_magnitude, show_table
from cfs_support.results import Results, max_rel_diff, pole_distance, thesis_values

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
    om_ref = np.sqrt(eigh(K_mod, M_mod, eigvals_only=True))
    props = {"theory": asm.modal_properties(theory[name]), "lft": asm.modal_properties(lft[name]["original"])}
    for i in range(2):
        for kind, (om, ze) in props.items():
            th = t52[name][kind]["omega"][i]
            typo = abs(th - om[i]) / th > print_tol and abs(om[i] - om_ref[i]) / om_ref[i] < 1e-6
            if typo:
                typos.append([name, i + 1, kind, th, om[i], om_ref[i]])
            res.claim(f"table_5_2.{name}.{kind}.omega_{i + 1}", om[i], thesis=th, tol=print_tol,
                      reference=om_ref[i] if typo else None, thesis_typo=typo,
                      note=TYPO_NOTE if typo else "")
            res.claim(f"table_5_2.{name}.{kind}.zeta_{i + 1}", ze[i], thesis=t52[name][kind]["zeta"][i], tol=print_tol)
        rows.append([name, i + 1, props["theory"][0][i], props["lft"][0][i], t52[name]["theory"]["omega"][i],
                     props["theory"][1][i], props["lft"][1][i], t52[name]["theory"]["zeta"][i]])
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
# joined DOFs: (x1_I, x2_I = x2_II, x1_II); channels of `full`: z1=(x1_I), z2, z3, z4=(x1_II)
fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
plot_frf_magnitude(axes[0], w, {"Structure I alone": frd(models["I"], w)[:, 0, 0],
                                "joined, exact": H_exact[:, 0, 0], "joined, LFT": H_full[:, 0, 0]},
                   styles={"joined, LFT": {"ls": "--"}}, title="Structure I: $f_1 \\to \\ddot x_1$")
plot_frf_magnitude(axes[1], w, {"Structure II alone": frd(models["II"], w)[:, 0, 0],
                                "joined, exact": H_exact[:, 2, 2], "joined, LFT": H_full[:, -1, -1]},
                   styles={"joined, LFT": {"ls": "--"}}, title="Structure II: $f_1 \\to \\ddot x_1$")
plt.tight_layout(); plt.show()
e1 = max_rel_diff(H_full[:, 0, 0], H_exact[:, 0, 0])
e2 = max_rel_diff(H_full[:, -1, -1], H_exact[:, 2, 2])
res.claim("fig_5_4.exact.frf_max_rel_err", max(e1, e2), tol=machine_tol,
          note="LFT connection of exact models vs direct assembly, f1 to x1'' of both structures")

# %% [markdown]
# ## The identified half (placeholder)
#
# ```{note}
# **Not yet computed here.**  Fig. 5.2 (full identification of both structures
# from their FRFs), Fig. 5.3 and Table 5.3 (the modal weights $\alpha$ from the
# mass-modification test, at mass 1 and at mass 2) and the "from combined
# systems" column of Table 5.4 / the identified curves of Fig. 5.4 use the
# modal identification engine of Chapter 3.  They are added to this notebook by
# the identification work; until then this page carries no number for them.
# ```

# %% [markdown]
# ## Claims of this page

# %%
show_table([[c.id, c.thesis, c.value, c.rel_diff, c.passed] for c in res.claims],
           ["claim", "thesis", "computed", "rel. diff", "pass"])
res.write(results_dir);
