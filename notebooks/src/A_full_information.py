# %% [markdown]
# # Appendix i — A variational, incomplete proof of the H∞-optimal controller
#
# Section 6.3.1 of the thesis states the H∞ problem only briefly: find the
# controller $u = Ky$ that achieves
#
# $$
# \min_K \max_{\|w\|_2 < 1} \|T_{zw}\|_\infty \qquad (6.3)
# $$
#
# for the generalized plant
#
# $$
# \begin{aligned}
# \dot x &= Ax + B_1 w + B_2 u\\
# z &= C_1 x + D_{12} u\\
# y &= C_2 x + D_{21} w
# \end{aligned}
# \qquad (6.1,\ \text{i.1})
# $$
#
# and refers to Appendix i for "a constructive partial motivation for the
# formulas" of Doyle, Glover, Khargonekar and Francis [DGK].  The appendix
# derives the full-information (FI) Riccati equation by calculus of
# variations (Fig. i.1, eq. i.11), then tries the same for the output
# estimator, arriving at the Hamiltonian of Fig. i.3 only after noting that
# a term is *missing* from its derivation.  It calls itself incomplete.
#
# This page takes the appendix's equations literally and checks them, with
# numbers, against the complete [DGK] solution as implemented in SLICOT
# (SB10AD, via `cfs_support.hinf.hinfsyn_checked`) and against
# independent Riccati solvers:
#
# * the FI Riccati equation (i.11) from the Hamiltonian of Fig. i.1, three ways;
# * how $X_\infty$ behaves as $\gamma$ decreases, and the FI bound $\gamma_{FI}$;
# * the output-estimation Hamiltonian of Fig. i.3 and its relation to
#   [DGK]'s $Y_\infty$;
# * what the missing term does, and why a correct $X_\infty$ and $Y_\infty$
#   are still not enough: the coupling condition
#   $\rho(X_\infty Y_\infty) < \gamma^2$, which a derivation that treats the
#   two problems separately cannot see.
#
# The computations are in `cfs_support.fullinfo` (tested against scipy and
# SLICOT in `tests/test_fullinfo.py`).

# %% parameters
# -- run control (injected by the book pipeline)
profile = "full"
results_dir = "../results"
# -- gamma grids
n_gamma = 300          # gamma values of the X_inf scan (Fig. i.1)
n_gamma_cl = 80        # gamma values of the closed-loop comparison
gamma_factor = 1.2     # the "design" gamma of the comparisons, in units of gamma_opt
# -- the example plant (eq. i.1): a three-mass chain
masses = (1.0, 1.0, 1.0)
dampers = (0.02, 0.02, 0.02)
springs = (1.0, 1.0, 1.0)
noise_level = 0.5      # sensor noise weight
# -- tolerances
machine_tol = 1e-9     # relative tolerance for "equal to machine precision"

# %%
import numpy as np
import matplotlib.pyplot as plt

from cfs_support import fullinfo as fi
from cfs_support import hinf
from cfs_support import riccati
from cfs_support.plotting import plot_compensator_sweep, plot_fi_gamma_scans, show_table
from cfs_support.results import Results, max_rel_diff, rel_norm_diff as rel

# %%
res = Results("A_full_information", profile)

# %% [markdown]
# ## The example plant (eq. i.1)
#
# A three-mass spring–damper–mass chain (eq. 4.2, `cfs_support.assembly`),
# grounded at mass 1: a disturbance force $w_d$ acts on mass 1, the control
# force $u$ on mass 3, the displacement of mass 3 is measured with noise
# $0.5\,w_n$, and the errors are the displacement of mass 2 and the control
# effort,
#
# $$
# z = \begin{pmatrix} x_2 \\ u \end{pmatrix},\qquad
# y = \frac{x_3 + 0.5\,w_n}{0.5}.
# $$
#
# The measurement is scaled so that the appendix's assumptions hold exactly:
# $D_{11} = D_{22} = 0$, $D_{12}^T D_{12} = I$, $D_{21} D_{21}^T = I$ (and here
# also $D_{12}^T C_1 = 0$, $B_1 D_{21}^T = 0$).  The optimal level
# $\gamma_{opt}$ of the output-feedback problem comes from bisection on the
# [DGK] conditions (`hinf_gamma_opt`); the comparisons below are made at
# $\gamma = 1.2\,\gamma_{opt}$.

# %%
ap = fi.appendix_plant(masses, dampers, springs, disturbance_mass=0, actuator_mass=2,
                       performance_mass=1, sensor_mass=2, noise_level=noise_level)
P = ap.P
A, B1, B2, C1, C2, D12, D21 = fi.appendix_partition(P, 1, 1)
hinf.check_hinf_assumptions(P, 1, 1)
gamma_opt, _ = hinf.hinf_gamma_opt(P, 1, 1, rtol=1e-10)
gamma = gamma_factor * gamma_opt
n = A.shape[0]
print(f"{n} states; gamma_opt = {gamma_opt:.6f}; design gamma = {gamma:.6f}")

# %% [markdown]
# ## i.2 Full information: Fig. i.1 and eq. (i.11)
#
# With the state and the disturbance both measured, the appendix seeks the
# saddle point of $\tfrac12(\|z\|_2^2 - \|w\|_2^2)$ (eq. i.2) subject to the
# state equation.  Stationarity of the Lagrangian (i.3)–(i.7) gives
# $u = -(D_{12}^T C_1 x + B_2^T\varrho)$ and $w = B_1^T\varrho$, and with
# $\varrho = X_\infty x$ the state and co-state equations become the
# Hamiltonian system of Fig. i.1.  The appendix works at $\gamma = 1$; at a
# general level $\gamma$ the disturbance term carries $\gamma^{-2}$:
#
# $$
# H_X = \begin{bmatrix} \tilde A & \gamma^{-2} B_1 B_1^T - B_2 B_2^T \\
# -C_1^T (I - D_{12} D_{12}^T)^T (I - D_{12} D_{12}^T) C_1 & -\tilde A^T
# \end{bmatrix},\qquad \tilde A = A - B_2 D_{12}^T C_1,
# $$
#
# and $\begin{pmatrix} I \\ X_\infty \end{pmatrix}\dot x = H_X \begin{pmatrix} I \\ X_\infty \end{pmatrix} x$
# (Fig. i.1): the columns of $[I;\,X_\infty]$ span an invariant subspace of
# $H_X$, the stable one if the closed loop is to be stable.
#
# Premultiplying by $[X_\infty\ \ -I]$ gives the Riccati equation (i.11),
#
# $$
# \begin{aligned}
# 0 = {} & X_\infty \tilde A + \tilde A^T X_\infty + C_1^T (I - D_{12}D_{12}^T)^T(I - D_{12}D_{12}^T) C_1 \\
#   & + X_\infty(\gamma^{-2} B_1 B_1^T - B_2 B_2^T) X_\infty .
# \end{aligned}
# $$
#
# $X_\infty$ is computed four ways:
#
# 1. from the stable invariant subspace of Fig. i.1's Hamiltonian, by the
#    ordered real Schur form (`fi_hamiltonian`, `riccati_from_hamiltonian`);
# 2. the $X_\infty$ that `hinfsyn_checked` reports with its SLICOT controller:
#    the Glover–Doyle Hamiltonian in its general, un-normalised form
#    (`hinf_hamiltonians`), the one whose feasibility is tested before SB10AD
#    is called;
# 3. independently, `scipy.linalg.solve_continuous_are` on the equivalent
#    "LQ" problem of the stacked input $[w; u]$ with the *indefinite* weight
#    $R = \mathrm{diag}(-\gamma^2 I, I)$ (extended-pencil QZ, a different
#    algorithm);
# 4. SLICOT's own Riccati solver SB02MD (via slycot) on the blocks of
#    Fig. i.1: the Fortran Schur method of the SLICOT library whose H∞
#    routines SB10AD relies on.
#
# For this normalised plant the general formula of (2) reduces to Fig. i.1
# term by term, so (1) and (2) decompose the same matrix and agree
# bitwise; the independent checks are (3), (4) and, in i.4 below, the
# controller SLICOT computes from its own Riccati solutions.

# %%
H_X = fi.fi_hamiltonian(A, B1, B2, C1, D12, gamma)
X_fig = riccati.riccati_from_hamiltonian(H_X)
hs = hinf.hinfsyn_checked(P, 1, 1, gamma=gamma)
X_scipy = fi.fi_riccati_scipy(A, B1, B2, C1, D12, gamma)
X_slicot = fi.fi_riccati_slicot(A, B1, B2, C1, D12, gamma)
e_hinfsyn, e_scipy, e_slicot = rel(X_fig, hs.X), rel(X_fig, X_scipy), rel(X_fig, X_slicot)
resid = fi.fi_riccati_residual(X_fig, A, B1, B2, C1, D12, gamma)
lam_X = np.linalg.eigvalsh(X_fig)

# %%
res.claim("fig_i_1.X_inf.rel_err_vs_hinfsyn", e_hinfsyn, tol=machine_tol,
          note="X_inf from the Fig. i.1 Hamiltonian (Schur) vs the X_inf of hinfsyn_checked (general H_X)")
res.claim("fig_i_1.X_inf.rel_err_vs_scipy", e_scipy, tol=machine_tol,
          note="vs scipy.linalg.solve_continuous_are with R = diag(-gamma^2 I, I) (independent)")
res.claim("fig_i_1.X_inf.rel_err_vs_slicot_sb02md", e_slicot, tol=machine_tol,
          note="vs SLICOT SB02MD (slycot) on the Fig. i.1 blocks")
res.claim("fig_i_1.X_inf.riccati_residual", resid, tol=1e-12,
          note="relative residual of eq. (i.11)")
res.claim("fig_i_1.X_inf.positive_definite", bool(lam_X.min() > 0),
          note="the stabilising solution is the positive definite one (after eq. i.11)")

# %%
show_table([["Fig. i.1 Schur vs hinfsyn_checked", e_hinfsyn],
            ["Fig. i.1 Schur vs scipy solve_continuous_are", e_scipy],
            ["Fig. i.1 Schur vs SLICOT SB02MD", e_slicot],
            ["residual of (i.11)", resid],
            ["smallest eigenvalue of X_inf", lam_X.min()]],
           ["comparison", "relative difference / value"],
           caption=f"X_inf at gamma = {gamma:.4f} (= {gamma_factor} gamma_opt)")

# %% [markdown]
# "There are two optimal solutions for $X_\infty$: one of which is positive
# definite and the other which is negative definite.  For stability, the
# positive definite solution is used" (after eq. i.11).  The two are the
# graphs of the stable and of the anti-stable invariant subspace of the
# Hamiltonian; both solve (i.11):

# %%
X_anti = riccati.riccati_from_hamiltonian(H_X, "antistable")
lam_anti = np.linalg.eigvalsh(X_anti)
resid_anti = fi.fi_riccati_residual(X_anti, A, B1, B2, C1, D12, gamma)
cl_re = {k: riccati.hamiltonian_closed_loop_eigenvalues(H_X, Xk).real for k, Xk in (("stable", X_fig),
                                                                                       ("anti", X_anti))}
res.claim("fig_i_1.antistabilising_solution.negative_definite", bool(lam_anti.max() < 0 and resid_anti < 1e-12),
          note="the anti-stable subspace of Fig. i.1 gives the negative definite solution of (i.11)")
show_table([["stable subspace (X_inf)", lam_X.min(), lam_X.max(), resid, cl_re["stable"].min(), cl_re["stable"].max()],
            ["anti-stable subspace", lam_anti.min(), lam_anti.max(), resid_anti, cl_re["anti"].min(),
             cl_re["anti"].max()]],
           ["solution of (i.11)", "λ_min(X)", "λ_max(X)", "residual", "min Re λ(Ã + R X)", "max Re λ(Ã + R X)"],
           caption="The two extreme solutions of (i.11); R = B1 B1'/γ² - B2 B2'")

# %% [markdown]
# The FI feedback and the worst-case disturbance follow from $X_\infty$
# (eq. i.12):
#
# $$
# u = -(D_{12}^T C_1 + B_2^T X_\infty)\,x = K_{FI}\, x,\qquad
# w_{wc} = \gamma^{-2} B_1^T X_\infty\, x .
# $$
#
# ## How $X_\infty$ depends on $\gamma$
#
# The appendix notes that $X_\infty$ exists if the Hamiltonian has no
# eigenvalues on the imaginary axis.  Two more things are needed: the stable
# invariant subspace must be a graph $[I;\,X_\infty]$ (its top block
# invertible), and $X_\infty \succeq 0$.  The FI bound $\gamma_{FI}$ is the
# smallest $\gamma$ at which all three hold; it is found by bisection
# (`fi_gamma_bound`) and checked independently: the state feedback
# $K_{FI}$ computed just above the bound must achieve a closed-loop norm
# between $\gamma_{FI}$ (no FI controller can do better) and $\gamma$.

# %%
gamma_fi = fi.fi_gamma_bound(A, B1, B2, C1, D12, rtol=1e-10)
g_test = gamma_fi * (1 + 1e-3)
sf_norm = fi.fi_state_feedback_norm(A, B1, B2, C1, D12, fi.fi_riccati_scipy(A, B1, B2, C1, D12, g_test))
bracketed = bool(gamma_fi * (1 - 1e-6) <= sf_norm <= g_test)
res.claim("fig_i_1.gamma_fi.state_feedback_brackets", bracketed,
          note="||T_zw|| of u = K_FI x at gamma_FI(1+1e-3) lies in [gamma_FI, gamma]: the bound is tight")
print(f"gamma_FI = {gamma_fi:.6f}")
print(f"state feedback K_FI computed at gamma = {g_test:.6f} achieves ||T_zw|| = {sf_norm:.6f}")

# %% [markdown]
# How the FI problem fails at $\gamma_{FI}$ depends on the structure.  Beside
# the grounded chain above, the same three masses are taken **free-floating**
# (no spring or damper to the ground, as a structure in orbit: a rigid-body
# mode at $s = 0$), with the error now the displacement of the disturbed
# mass 1.  Both FI problems are scanned over $\gamma$ (`fi_gamma_scan`).

# %%
ap_free = fi.appendix_plant(masses, (0.0,) + tuple(dampers[1:]), (0.0,) + tuple(springs[1:]),
                            disturbance_mass=0, actuator_mass=2, performance_mass=0, sensor_mass=2,
                            noise_level=noise_level)
fi_cases = {"grounded chain": (A, B1, B2, C1, D12),
            "free-floating chain": (ap_free.A, ap_free.B1, ap_free.B2, ap_free.C1, ap_free.D12)}
ratio = np.geomspace(0.6, 3.0, n_gamma)          # gamma / gamma_FI
above = np.geomspace(1e-6, 2.0, n_gamma)         # gamma / gamma_FI - 1
scans, rows = {}, []
for name, args in fi_cases.items():
    g_b = fi.fi_gamma_bound(*args, rtol=1e-12)
    scans[name] = (g_b, fi.fi_gamma_scan(*args, g_b * ratio), fi.fi_gamma_scan(*args, g_b * (1 + above)))
    near, far = scans[name][2], scans[name][1]
    axis = near.axis_distance[0] / near.axis_distance[-1]
    mech = "eigenvalues reach the imaginary axis" if axis < 1e-2 else "X_inf blows up"
    rows.append([name, g_b, near.axis_distance[0], near.x_norm[0], near.x_min_eig[0], mech])

# %% [markdown]
# What the scans show at the bound:

# %%
res.claim("fig_i_1.free.x_inf_blows_up",
          bool(scans["free-floating chain"][2].x_norm[0] > 1e3 * scans["free-floating chain"][2].x_norm[-1]),
          note="free-floating chain: ||X_inf|| grows by > 1e3 between 3 gamma_FI and gamma_FI(1+1e-6)")
free_below = scans["free-floating chain"][1]
sel = ratio < 0.999
res.claim("fig_i_1.free.axis_condition_not_sufficient",
          bool(np.all(free_below.axis_distance[sel] > 1e-6) and not np.any(free_below.admissible[sel])),
          note="free-floating chain below gamma_FI: no imaginary-axis eigenvalues, yet no X_inf >= 0 "
               "(the appendix's stated condition alone does not suffice)")
res.claim("fig_i_1.grounded.eigenvalues_reach_axis",
          bool(scans["grounded chain"][2].axis_distance[0] < 1e-2 * scans["grounded chain"][2].axis_distance[-1]),
          note="grounded chain: min|Re lambda(H_X)| drops by > 100x at gamma_FI while X_inf stays bounded")
show_table(rows, ["structure", "gamma_FI", "distance of λ(H_X) from the axis at γ_FI(1+1e-6)", "‖X_inf‖ there",
                  "λ_min(X_inf) there", "how the FI problem fails"],
           caption="The full-information bound of the two structures")

# %%
fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
plot_fi_gamma_scans(axes, scans, ratio, above)
fig.suptitle("Fig. i.1 Hamiltonian and its Riccati solution $X_\\infty$ versus $\\gamma$")
plt.tight_layout(); plt.show()
res.figure_caption("fi_gamma_scans")

# %% [markdown]
# *Figure: the Hamiltonian of Fig. i.1 as $\gamma$ decreases to the FI bound
# $\gamma_{FI}$.  Left: distance of its eigenvalues from the imaginary axis
# against $\gamma/\gamma_{FI}$; below the bound (dashed) the grounded chain's
# Hamiltonian has imaginary-axis eigenvalues (plotted at round-off level) and
# eq. (i.11) has no stabilising solution.  Middle and right: $\|X_\infty\|$ and its smallest
# eigenvalue against the distance $\gamma/\gamma_{FI} - 1$ from the bound.
# For the grounded chain the eigenvalues reach the axis while $X_\infty$
# stays bounded and positive definite; for the free-floating chain the
# eigenvalues stay away from the axis, but the stable subspace stops being a
# graph $[I; X_\infty]$: $\|X_\infty\| \propto (\gamma - \gamma_{FI})^{-1}$ blows
# up, and just below the bound the Riccati solution comes back from
# $-\infty$ with a large negative eigenvalue (indefinite).  Either way
# the positive definite $X_\infty$ that the appendix picks "for stability"
# exists only for $\gamma > \gamma_{FI}$.*
#
# For $\gamma \to \infty$ the disturbance term vanishes and (i.11) becomes
# the LQR Riccati equation: the H∞ FI controller is a "pessimistic" LQR
# (the appendix's remark that $w = w_0\delta(t)$ gives the $H_2$ problem).
# For the grounded chain, the output-feedback optimum $\gamma_{opt}$ lies
# above $\gamma_{FI}$: measuring only $y$ costs performance.

# %% [markdown]
# ## i.3 The output-estimation problem: Fig. i.3
#
# For the estimator the appendix works in the error coordinates
# $e = x - \hat x$ with a co-state $\lambda = Y_{tmp}\, e$ (Fig. i.2) and,
# after substituting (i.20), reaches eq. (i.21).  Writing
# $Y_\infty^{(i)} = X_\infty + Y_{tmp}$ for the appendix's unknown (the
# superscript distinguishes it from [DGK]'s $Y_\infty$) and
# $\hat A = A - B_1 D_{21}^T C_2$, $R = B_1 (I - D_{21}^T D_{21})^2 B_1^T$,
#
# $$
# \begin{aligned}
# 0 = {} & \gamma^{-2}C_1^T C_1 - C_2^T C_2 + Y^{(i)}_\infty \hat A + \hat A^T Y^{(i)}_\infty \\
#     & + Y^{(i)}_\infty R\, \gamma^{-2} X_\infty . \qquad (\text{i.21})
# \end{aligned}
# $$
#
# Replacing the last $\gamma^{-2}X_\infty$ by $Y^{(i)}_\infty$ turns it into a
# Riccati equation whose Hamiltonian is Fig. i.3:
#
# $$
# H_{i.3} = \begin{bmatrix} \hat A & B_1 (I - D_{21}^T D_{21})(I - D_{21}^T D_{21}) B_1^T \\
# -(\gamma^{-2} C_1^T C_1 - C_2^T C_2) & -\hat A^T \end{bmatrix}.
# $$
#
# Two remarks make this match [DGK]:
#
# * **Sign.** With the convention of Fig. i.1 (lower-left block = minus the
#   constant term of the Riccati equation), eq. (i.21) needs the lower-left
#   block $-(C_1^TC_1 - C_2^TC_2)$; Fig. i.3 is printed with
#   $+(C_1^TC_1 - C_2^TC_2)$.  We use the sign that follows from (i.21) and
#   show below that the printed one does not give $Y_\infty$.
# * **Primal versus dual.** (i.21) is an equation for the *inverse* of
#   [DGK]'s $Y_\infty$: multiplying [DGK]'s filter Riccati equation
#   $\hat A Y_\infty + Y_\infty \hat A^T + Y_\infty(\gamma^{-2}C_1^TC_1 - C_2^TC_2)Y_\infty + R = 0$
#   by $Y_\infty^{-1}$ on both sides gives (i.21) with the missing term, so
#   $Y^{(i)}_\infty = Y_\infty^{-1}$.  Equivalently
#   $H_{i.3} = -\Pi J_Y \Pi$, $\Pi = \left[\begin{smallmatrix}0 & I\\ I & 0\end{smallmatrix}\right]$,
#   with $J_Y$ the [DGK] Hamiltonian, so $Y_\infty$ spans the **anti-stable**
#   invariant subspace of $H_{i.3}$ in the form $[Y_\infty;\ I]$ — the
#   $(Y;\,I)$ ordering the appendix itself uses in Fig. i.2.

# %%
oe = fi.oe_riccati(A, B1, C1, C2, D21, gamma)
ric = hinf.hinf_riccati(P, 1, 1, gamma)
e_Y = rel(oe.Y, ric.Y)
Pi = np.block([[np.zeros((n, n)), np.eye(n)], [np.eye(n), np.zeros((n, n))]])
e_sim = rel(oe.H, -Pi @ ric.J_Y @ Pi)
e_W = rel(oe.W @ ric.Y, np.eye(n))

# %%
res.claim("fig_i_3.Y_inf.rel_err", e_Y, tol=machine_tol,
          note="Y_inf from the anti-stable subspace [Y; I] of the Fig. i.3 Hamiltonian (sign per eq. i.21) "
               "vs Y_inf of hinf_riccati (DGK J_Y)")
res.claim("fig_i_3.hamiltonian_equals_minus_Pi_J_Pi", e_sim, tol=1e-14,
          note="H_i.3 = -Pi J_Y Pi exactly")

# %% [markdown]
# Fig. i.3 as printed (lower-left block with the other sign), and the
# output-estimation bound $\gamma_{OE}$:

# %%
try:
    U1, U2, _ = riccati.invariant_subspace(fi.oe_hamiltonian(A, B1, C1, C2, D21, gamma, as_printed=True),
                                           "antistable")
    Y_printed = np.linalg.solve(U2.T, U1.T).T
    printed_msg = f"relative difference from Y_inf: {rel(Y_printed, ric.Y):.3g}"
    printed_fails = bool(rel(Y_printed, ric.Y) > 1e-3)
except ValueError as err:
    printed_msg, printed_fails = f"no solution: {err}", True
res.claim("fig_i_3.as_printed.fails", printed_fails,
          note="with the printed sign of the lower-left block, Fig. i.3 does not give Y_inf at the design gamma")
gamma_oe = fi.oe_gamma_bound(A, B1, C1, C2, D21, rtol=1e-10)

# %%
show_table([["Y_inf (Fig. i.3, anti-stable subspace) vs hinf_riccati", e_Y],
            ["H_i.3 vs -Pi J_Y Pi", e_sim],
            ["Y_inf^(i) Y_inf - I", e_W]],
           ["comparison", "relative difference"], caption=f"Output estimation at gamma = {gamma:.4f}")
print("Fig. i.3 as printed at the design gamma:\n ", printed_msg.replace(": ", ":\n  ", 1))
print(f"output-estimation bound gamma_OE = {gamma_oe:.6f}")

# %% [markdown]
# ## The missing term
#
# The appendix observes that the term
#
# $$
# (X_\infty + Y_{tmp})\, B_1 (I - D_{21}^T D_{21}) B_1^T\, Y_{tmp}
# $$
#
# is missing from its derivation, so eq. (i.21) is not the Riccati equation
# of Fig. i.3.  Two numerical consequences:
#
# * at the correct $Y^{(i)}_\infty = Y_\infty^{-1}$ the right-hand side of
#   (i.21) as derived is not zero but exactly minus the missing term;
# * (i.21) as derived is *linear* in $Y^{(i)}_\infty$ (a Sylvester equation).
#   Its solution, put into the observer gain (i.18), gives a compensator that
#   does not achieve $\gamma$ (at the design $\gamma$ it does not even
#   stabilise the plant).

# %%
r21 = fi.i21_residual(oe.W, hs.X, A, B1, C1, C2, D21, gamma)
missing = fi.i21_missing_term(oe.W, hs.X, A, B1, C1, C2, D21, gamma)
e_identity = rel(r21, -missing)
res.claim("sec_i_3.missing_term.identity_rel_err", e_identity, tol=machine_tol,
          note="(i.21) as derived, evaluated at Y^(i) = inv(Y_inf), equals minus the missing term")
W_var = fi.i21_variational_solution(hs.X, A, B1, C1, C2, D21, gamma)
H_var = fi.observer_gain_i18(W_var, hs.X, B1, C2, D21, gamma)
K_var = fi.appendix_compensator(A, B1, B2, C1, C2, D12, D21, hs.X, H_var, gamma)
n_var, a_var = fi.closed_loop_norm(P, K_var)

# %%
res.claim("sec_i_3.variational_compensator.fails", bool(not n_var < gamma),
          note="compensator (i.13) with H from (i.18) and Y from (i.21) without the missing term "
               "does not achieve gamma")
print(f"||missing term|| = {np.linalg.norm(missing):.4g}")
print(f"(i.21) as derived: its solution differs from inv(Y_inf) by {rel(W_var, oe.W):.3g} (relative)")
print(f"its compensator: closed-loop max Re(pole) = {a_var:.4g}, ||T_zw|| = {n_var}")
print(f"(design gamma = {gamma:.4f})")

# %% [markdown]
# ## i.4 The complete solution: the observer gain and the coupling condition
#
# The appendix ends by saying that in [DGK] "the relation for $H$ is
# different from the one generated here algebraically".  With the
# identification $Y^{(i)}_\infty = Y_\infty^{-1}$ it is in fact the same: the
# gain of eq. (i.18),
#
# $$
# H = -Y_{tmp}^{-1}\left[C_2^T + Y^{(i)}_\infty B_1 D_{21}^T\right],\qquad
# Y_{tmp} = Y_\infty^{-1} - \gamma^{-2}X_\infty ,
# $$
#
# equals [DGK]'s $Z_\infty L_\infty$ with
# $L_\infty = -(Y_\infty C_2^T + B_1 D_{21}^T)$ and
#
# $$
# Z_\infty = (I - \gamma^{-2} Y_\infty X_\infty)^{-1},
# $$
#
# because $Y_{tmp}^{-1} = (I - \gamma^{-2}Y_\infty X_\infty)^{-1}Y_\infty$.  The
# compensator (i.13) with this gain is [DGK]'s central controller; below it
# is compared, as a transfer function, with the controller SLICOT SB10AD
# returns.

# %%
H_i18 = fi.observer_gain_i18(oe.W, hs.X, B1, C2, D21, gamma)
ZL = fi.dgk_observer_gain(hs.X, oe.Y, B1, C2, D21, gamma)
e_H = rel(H_i18, ZL)
K_i = fi.appendix_compensator(A, B1, B2, C1, C2, D12, D21, X_fig, H_i18, gamma)
w = np.logspace(-2, 2, 400)
K_ref = hs.K(1j * w)
e_K = max_rel_diff(K_i(1j * w), K_ref)
n_i, _ = fi.closed_loop_norm(P, K_i)
res.claim("sec_i_4.H_eq_i_18.rel_err_vs_dgk", e_H, tol=machine_tol,
          note="gain (i.18) with Y^(i) = inv(Y_inf) vs DGK Z_inf L_inf")
res.claim("sec_i_4.K_central.rel_err_vs_slicot", e_K, tol=1e-8,
          note="compensator (i.13) from Fig. i.1/i.3 solutions vs SLICOT SB10AD controller, "
               "max over 400 frequencies of |K - K_slicot| / max|K_slicot|")
res.claim("sec_i_4.K_central.achieves_gamma", bool(n_i < gamma),
          note="||F_l(P, K)||_inf < gamma for the compensator (i.13) with the (i.18) gain")

# %%
show_table([["gain (i.18) vs Z_inf L_inf", e_H],
            ["compensator (i.13) vs SLICOT SB10AD (transfer function)", e_K],
            ["closed-loop norm / gamma", n_i / gamma],
            ["SLICOT closed-loop norm / gamma", hs.clnorm / gamma]],
           ["comparison", "value"], caption=f"The complete compensator at gamma = {gamma:.4f}")

# %% [markdown]
# ### Where the coupling condition decides
#
# Solving the FI and the OE problems separately, as the variational
# argument does, yields the conditions "$X_\infty$ exists and
# $X_\infty \succeq 0$" ($\gamma > \gamma_{FI}$) and "$Y_\infty$ exists and
# $Y_\infty \succeq 0$" ($\gamma > \gamma_{OE}$).  [DGK]'s theorem needs a
# third one, invisible to either problem alone:
#
# $$
# \rho(X_\infty Y_\infty) < \gamma^2 .
# $$
#
# It is exactly the condition that $Z_\infty$ — equivalently
# $Y_{tmp} = Y_\infty^{-1} - \gamma^{-2}X_\infty$, which the appendix notes
# "must be sign definite" — exists with the right sign.  For this plant
# $\gamma_{opt} > \max(\gamma_{FI}, \gamma_{OE})$, so there is a window of
# $\gamma$ where both Riccati equations have positive semidefinite solutions
# and yet no controller achieves $\gamma$.  Inside the window the central
# controller formula can still be evaluated ($Z_\infty$ exists but is
# indefinite) and gives a closed loop that fails; `hinfsyn_checked` refuses
# the value.  These are the three failure modes that Section 6.5.3 of the
# thesis lists for the $\gamma$ search: the FI Riccati equation, the OE
# Riccati equation, and "the combination of the FI and the OE results",
# with $\rho(X_\infty Y_\infty)$ "just slightly smaller than 1.0" (for a problem
# scaled to $\gamma \approx 1$) at the optimum.

# %%
gamma_lo = max(gamma_fi, gamma_oe)
gamma_w = 0.5 * (gamma_lo + gamma_opt)
ric_w = hinf.hinf_riccati(P, 1, 1, gamma_w)
x_psd = bool(np.linalg.eigvalsh(ric_w.X).min() >= 0)
y_psd = bool(np.linalg.eigvalsh(ric_w.Y).min() >= 0)
K_w = fi.central_controller(A, B1, B2, C1, C2, D12, D21, ric_w.X, ric_w.Y, gamma_w)
n_w, a_w = fi.closed_loop_norm(P, K_w)
K_sep = fi.central_controller(A, B1, B2, C1, C2, D12, D21, ric_w.X, ric_w.Y, gamma_w, coupling=False)
n_sep, _ = fi.closed_loop_norm(P, K_sep)
try:
    hinf.hinfsyn_checked(P, 1, 1, gamma=gamma_w)
    refusal = "accepted"
except ValueError as err:
    refusal = str(err)

# %%
matters = bool(x_psd and y_psd and ric_w.rho >= 1 and not n_w < gamma_w and not n_sep < gamma_w)
res.claim("sec_i_4.coupling_condition_matters", matters,
          note="at a gamma between max(gamma_FI, gamma_OE) and gamma_opt: X_inf, Y_inf >= 0 but "
               "rho(XY) >= gamma^2, and neither the central formula nor Z = I achieves gamma")
res.claim("sec_i_4.gamma_opt_above_separate_bounds", bool(gamma_opt > 1.01 * gamma_lo),
          note="gamma_opt exceeds both the FI and the OE bounds: the coupling condition is the active one")
show_table([["gamma_FI (Fig. i.1)", gamma_fi], ["gamma_OE (Fig. i.3)", gamma_oe],
            ["gamma_opt (DGK)", gamma_opt], ["window gamma", gamma_w],
            ["X_inf >= 0, Y_inf >= 0 at window gamma", x_psd and y_psd],
            ["rho(X_inf Y_inf) / gamma^2", ric_w.rho],
            ["central formula: closed-loop max Re(pole)", a_w],
            ["central formula: ||T_zw|| / gamma", n_w / gamma_w],
            ["Z = I (separation): ||T_zw|| / gamma", n_sep / gamma_w]],
           ["quantity", "value"], caption="Inside the coupling window")
print("hinfsyn_checked at the window gamma:\n ", refusal.replace(": ", ":\n  ", 1))

# %% [markdown]
# At the optimum itself, and where the thesis's rule of thumb of 6.5.3 puts
# the design:

# %%
ric_opt = hinf.hinf_riccati(P, 1, 1, gamma_opt * (1 + 1e-6))
res.claim("sec_6_5_3.rho_just_below_one_at_optimum", bool(ric_opt.feasible and 0.99 < ric_opt.rho < 1.0),
          note="Section 6.5.3: at the optimum rho(X_inf Y_inf)/gamma^2 is just below 1")
hs45 = hinf.hinfsyn_checked(P, 1, 1, rho_max=0.45, check=False)
print(f"rho(X_inf Y_inf)/gamma^2 at gamma_opt(1+1e-6): {ric_opt.rho:.6f}")
print(f"the thesis's rule of thumb rho <= 0.45 (6.5.3) is met from gamma = {hs45.gamma / gamma_opt:.4f} gamma_opt "
      f"(closed-loop norm {hs45.clnorm:.4f})")

# %% [markdown]
# The same comparison over a range of $\gamma$: the closed-loop norm of the
# complete central controller (with $Z_\infty$), of the "separated"
# compensator that uses the FI gain and the OE filter gain
# $L_\infty$ without $Z_\infty$, and of the compensator built from eq. (i.21)
# as the variational argument derives it.  A compensator achieves $\gamma$
# when $\|T_{zw}\|_\infty < \gamma$.

# %%
gammas_cl = np.unique(np.concatenate([np.linspace(gamma_lo * 1.001, 1.2 * gamma_opt, n_gamma_cl // 2),
                                       np.geomspace(1.2 * gamma_opt, 2.5 * gamma_opt, n_gamma_cl - n_gamma_cl // 2)]))
sweep = fi.compensator_sweep(P, 1, 1, gammas_cl, progress=False)
fig, axes = plt.subplots(1, 2, figsize=(12, 4))
plot_compensator_sweep(axes, sweep, gamma_opt, gamma_lo)
fig.suptitle("Appendix i.4: what the separate FI and OE derivations miss")
plt.tight_layout(); plt.show()
res.figure_caption("compensator_sweep")

# %%
above = sweep.gamma > gamma_opt * (1 + 1e-6)
res.claim("sec_i_4.central_achieves_gamma_above_opt", bool(np.all(sweep.central[above] < sweep.gamma[above])),
          note="every gamma of the sweep above gamma_opt: the central controller achieves gamma")
res.claim("sec_i_4.variational_never_achieves_gamma", bool(np.all(~(sweep.variational < sweep.gamma))),
          note="the compensator from (i.21) without the missing term fails at every gamma of the sweep")

# %% [markdown]
# *Figure: left, closed-loop H∞ norm divided by the design level $\gamma$
# (a compensator achieves $\gamma$ below the line at 1), against
# $\gamma/\gamma_{opt}$.  The complete central controller achieves $\gamma$
# exactly for $\gamma > \gamma_{opt}$; in the shaded coupling window, where
# both Riccati solutions are still positive semidefinite, it destabilises
# the plant.  Without $Z_\infty$ the compensator is worse and fails already
# above $\gamma_{opt}$; the compensator from (i.21) as derived is unstable
# or several times worse than $\gamma$ throughout.  Right: the
# coupling indicator $\rho(X_\infty Y_\infty)/\gamma^2$ crosses 1 at
# $\gamma_{opt}$ — in this example it, not either Riccati equation alone,
# sets the achievable performance.  (The thesis's Section 6.5.3 keeps
# $\rho/\gamma^2 \le 0.45$ as a rule of thumb for well-conditioned
# controllers.)*
#
# ## Summary
#
# The variational argument of Appendix i reproduces the full-information
# Riccati equation (i.11) exactly: its Hamiltonian (Fig. i.1) gives the same
# $X_\infty$ as the [DGK] solution and as an independent solver, to machine
# precision.  For the estimator it reaches the right Hamiltonian (Fig. i.3)
# only by adding the missing term by hand; read with the sign that follows
# from (i.21) and in the appendix's own $(Y;\,I)$ form, Fig. i.3 gives
# [DGK]'s $Y_\infty$, and the gain (i.18) is [DGK]'s $Z_\infty L_\infty$.  What
# the separated derivation cannot provide is the coupling condition
# $\rho(X_\infty Y_\infty) < \gamma^2$, which here is the condition that
# decides $\gamma_{opt}$.
#
# ## Claims of this chapter

# %%
show_table([[c.id, c.value, c.tol, c.passed] for c in res.claims], ["claim", "computed", "tol", "pass"])
res.write(results_dir);
