# %% [markdown]
# # Chapter 4 — Response mode synthesis with LFTs
#
# Chapter 4 of the thesis shows that identified input/output models of
# structures can be *modified* (a mass, spring or damper added) and *connected*
# to each other with linear fractional transformations, without ever going back
# to physical mass and stiffness matrices.  The lower LFT of eq. (4.1) is
#
# $$
# \mathcal{F}_l(G,K) = G_{11} + G_{12}K\,(I - G_{22}K)^{-1}G_{21}.
# $$
#
# This chapter checks each construction against the equations of motion it
# claims to reproduce: the thesis says they are *equal*, so every comparison
# below should come out at machine precision.  All models are python-control
# `StateSpace` objects built by `cfs_support.assembly`; the comparisons are
# recorded as claims in the [scorecard](../scorecard).

# %% parameters
# -- run control (injected by the book pipeline)
profile = "full"
results_dir = "../results"
# -- frequency grid of every FRF comparison
n_freq = 2000          # frequency points of every FRF comparison
w_min, w_max = 0.05, 5.0  # rad/s
# -- tolerances
machine_tol = 1e-9     # relative tolerance for "equal to machine precision"

# %%
import numpy as np
import matplotlib.pyplot as plt
import control

from cfs_support import assembly as asm
from cfs_support.lft import frd
from cfs_support.plotting import plot_frf_magnitude, show_table
from cfs_support.results import Results, max_rel_diff, pole_distance
from cfs_support.systems import subsystem

# %%
res = Results("04_lft_modification", profile)
w = np.geomspace(w_min, w_max, n_freq)

# %% [markdown]
# ## 4.3 Spring–damper–mass systems
#
# A single SDM system $m\ddot x + d\dot x + kx = f$ in the state-space form of
# Fig. 4.2, with displacement, velocity and acceleration outputs:

# %%
block = asm.sdm_block(1.0, 0.001, 1.0)
block

# %% [markdown]
# ### Series assembly by LFT (Figs. 4.4–4.5, eqs. 4.2–4.3)
#
# Three SDM blocks, each identified on its own, are joined into a chain by
# feeding displacements and velocities back as forces (eq. 4.3).  The chain
# must equal the one built directly from the equations of motion (4.2).

# %%
m, d, k = (1.0, 2.0, 1.5), (0.001, 0.002, 0.0015), (1.0, 3.0, 2.0)
chain_eom = asm.sdm_chain(m, d, k)
chain_lft = asm.series_sdm_lft(list(zip(m, d, k)))
H_eom, H_lft = frd(chain_eom, w), frd(chain_lft, w)
err_frf = max_rel_diff(H_lft, H_eom)
err_pole = pole_distance(control.poles(chain_lft), control.poles(chain_eom))
res.claim("fig_4_5.series_lft.frf_max_rel_err", err_frf, tol=machine_tol,
          note="three-block chain by LFT (Fig. 4.5) vs eq. 4.2, all 9x3 FRFs")
res.claim("fig_4_5.series_lft.pole_max_rel_err", err_pole, tol=machine_tol,
          note="eigenvalues of the LFT chain vs the equations of motion")
print(f"largest FRF difference {err_frf:.2e}, largest pole difference {err_pole:.2e}")

# %%
fig, ax = plt.subplots(figsize=(7, 3.5))
n = len(m)
plot_frf_magnitude(ax, w, {"equations of motion": H_eom[:, 2 * n, 0],
                           "LFT series assembly": H_lft[:, 2 * n, 0]},
                   styles={"LFT series assembly": {"ls": "--"}},
                   title="Fig. 4.5 analogue: $f_1 \\to \\ddot x_1$ of a three-mass chain")
plt.show()
res.figure_caption("series_chain_lft")

# %% [markdown]
# ### Adding mass, stiffness or damping (Figs. 4.6–4.7, eqs. 4.4–4.5)
#
# $(m+m_2)\ddot x + d\dot x + kx = f$ is rewritten as
# $m\ddot x + d\dot x + kx = f - m_2\ddot x$: the added mass is the static
# block $-m_2$ closing the loop from the acceleration output to the force
# input at the attachment point.  Stiffness and damping are added the same
# way from displacement and velocity.  Below, each element is added at mass 2
# of Structure I of Table 5.1 and compared with the directly built structure.

# %%
mI, dI, kI = (1.0, 2.0), (0.001, 0.002), (1.0, 3.0)
P = asm.sdm_chain(mI, dI, kI)
nI = len(mI)
# ports at mass 2: force input 1; displacement, velocity, acceleration outputs
port_acc = asm.Port(inputs=(1,), outputs=(2 * nI + 1,))
port_disp = asm.Port(inputs=(1,), outputs=(1,))
port_vel = asm.Port(inputs=(1,), outputs=(nI + 1,))

M0, D0, K0 = asm.chain_mdk(mI, dI, kI)
e2 = np.zeros((nI, nI)); e2[1, 1] = 1.0
cases = {
    "mass 0.3": (asm.add_mass(P, 0.3, port_acc), (M0 + 0.3 * e2, D0, K0)),
    "stiffness 0.5": (asm.add_stiffness(P, 0.5, port_disp), (M0, D0, K0 + 0.5 * e2)),
    "damping 0.01": (asm.add_damping(P, 0.01, port_vel), (M0, D0 + 0.01 * e2, K0)),
}

# %% [markdown]
# Each LFT-modified model against the structure rebuilt from its modified
# mass, damping and stiffness matrices:

# %%
rows = []
for name, (lft_model, (M, D, K)) in cases.items():
    direct = asm.mdk_statespace(M, D, K)
    e_f = max_rel_diff(frd(lft_model, w), frd(direct, w))
    e_p = pole_distance(control.poles(lft_model), control.poles(direct))
    key = name.split()[0]
    res.claim(f"fig_4_7.add_{key}.frf_max_rel_err", e_f, tol=machine_tol,
              note=f"{name} added at m2 of Structure I by LFT vs equations of motion")
    res.claim(f"fig_4_7.add_{key}.pole_max_rel_err", e_p, tol=machine_tol)
    rows.append([name, e_f, e_p])
show_table(rows, ["element added at $m_2$", "max rel. FRF difference", "max rel. pole difference"],
           caption="LFT modification vs equations of motion")

# %% [markdown]
# ## 4.4.1 A plate attached to a beam (eqs. 4.6–4.10, Fig. 4.9)
#
# A plate of mass $M$ and inertia $\mathcal{I}_r$ on a massless beam, sensed by
# single-axis accelerometers off the centre of gravity.  The accelerometer
# reading (4.7) contains the radial term $-r_i\dot\phi^2\cos(\theta_i-\phi_i)$,
# which is quadratic; the model is linear only when each sensor axis is
# orthogonal to its radius, condition (ii): $\theta_i - \phi_i = (2k+1)\pi/2$.
# The state-space model (Fig. 4.9) is checked against the same plate built from
# its equations of motion (4.8) with the sensor and actuator geometry as
# output and input maps.

# %%
plate = dict(mass=2.0, inertia=0.05, stiffness=(40.0, 55.0, 1.2), damping=(0.02, 0.03, 0.001))
sensors = [(0.15, 0.0, np.pi / 2), (0.15, 2 * np.pi / 3, 2 * np.pi / 3 + np.pi / 2),
           (0.15, 4 * np.pi / 3, 4 * np.pi / 3 - np.pi / 2)]      # (r_i, phi_i, theta_i)
actuators = [(0.2, np.pi / 6, np.pi / 6 + np.pi / 2), (0.2, np.pi, np.pi / 4)]
G_plate = asm.plate_on_beam(**plate, sensors=sensors, actuators=actuators, cg_channels=True)
ns, na = len(sensors), len(actuators)
H_plate = frd(G_plate, w)
H_eq410 = asm.plate_frf_eq_4_10(w, **plate, sensors=sensors, actuators=actuators)
e_plate = max_rel_diff(H_plate[:, :ns, :na], H_eq410)
res.claim("fig_4_9.plate.frf_max_rel_err", e_plate, tol=machine_tol,
          note="Fig. 4.9 state space vs eq. 4.10 evaluated in the frequency domain, all sensor/actuator pairs")
print(f"plate model vs eq. 4.10: {e_plate:.2e}")

# %% [markdown]
# A sensor that violates condition (ii) is refused, with the reason:

# %%
try:
    asm.plate_on_beam(**plate, sensors=[(0.15, 0.0, 0.3)], actuators=actuators)
except ValueError as err:
    print("ValueError:", err)
    refused = True
else:
    refused = False
res.claim("sec_4_4.condition_ii.violation_refused", refused,
          note="a sensor not orthogonal to its radius senses the quadratic radial term of eq. 4.9")

# %% [markdown]
# ### Mass added off the centre of gravity (eq. 4.11, Fig. 4.10)
#
# A mass $m_2$ at distance $\bar r$ from the c.g. enters through the lower
# block $-m_2 I_3$ acting on the c.g. accelerations $(\ddot x, \ddot y,
# \bar r\ddot\phi)$: it adds $m_2$ to both translations and $m_2\bar r^2$ to
# the inertia.  Compared with the plate built directly with those properties:

# %%
m2, r_bar = 0.4, 0.1
G_mod = asm.add_mass_off_cg(G_plate, m2, r_bar, asm.plate_cg_port(ns, na))
heavier = dict(plate, mass=plate["mass"] + m2, inertia=plate["inertia"] + m2 * r_bar**2)
H_mod = frd(G_mod, w)[:, :ns, :na]
H_heavier = asm.plate_frf_eq_4_10(w, **heavier, sensors=sensors, actuators=actuators)
e_off = max_rel_diff(H_mod, H_heavier)
res.claim("fig_4_10.mass_off_cg.frf_max_rel_err", e_off, tol=machine_tol,
          note="eq. 4.11 LFT vs eq. 4.10 with M+m2 and I_r+m2 r^2 (no translation/rotation coupling, as in the thesis)")

fig, ax = plt.subplots(figsize=(7, 3.5))
plot_frf_magnitude(ax, w, {"plate": H_plate[:, 0, 0], f"{m2} kg at r={r_bar} m (LFT, eq. 4.11)": H_mod[:, 0, 0],
                           "eq. 4.10 with M+m2, I+m2 r^2": H_heavier[:, 0, 0]},
                   styles={"eq. 4.10 with M+m2, I+m2 r^2": {"ls": ":", "lw": 2}},
                   title="Fig. 4.10 analogue: actuator 1 to accelerometer 1")
plt.show()
res.figure_caption("plate_mass_off_cg")

# %% [markdown]
# ## 4.4.3 Connection of systems with dynamics (Figs. 4.11–4.13, eq. 4.12)
#
# Two structures are connected at attachment points where each has a force
# input and a colocated acceleration output.  Constraint forces $R\lambda$
# enforce $z_2 = z_3$ (Figs. 4.11–4.12); in state space (Fig. 4.13) the only
# inversion is of the static term $Q = (D_{22} + H_{11})^{-1}$.  The same
# response follows from $\mathcal{F}_l(P, -K^{-1}) = P_{11} - P_{12}[K +
# P_{22}]^{-1}P_{21}$ (eq. 4.12), computed without inverting $K$.  Here
# Structures I and II of Table 5.1 are joined at their mass 2, and both forms
# are compared with the joined structure assembled from its equations of
# motion.

# %%
mII, dII, kII = (5.0, 7.0), (0.002, 0.003), (4.0, 8.0)
P_acc = asm.sdm_chain(mI, dI, kI, outputs=("acceleration",))
K_acc = asm.sdm_chain(mII, dII, kII, outputs=("acceleration",))
portP = asm.Port(inputs=(1,), outputs=(1,))
portK = asm.Port(inputs=(1,), outputs=(1,))
joined = asm.connect(P_acc, K_acc, portP, portK)
joined_min = asm.remove_dropped_modes(joined, n_dof=1)

M1, D1, K1 = asm.chain_mdk(mI, dI, kI)
M2, D2, K2 = asm.chain_mdk(mII, dII, kII)
Mj, Dj, Kj, L2 = asm.join_mdk(M1, D1, K1, M2, D2, K2, dofs1=[1], dofs2=[1])
exact = asm.mdk_statespace(Mj, Dj, Kj, outputs=("acceleration",))

# %% [markdown]
# The eq. (4.12) form needs Structure II only through its attachment channel
# (force and acceleration at its mass 2):

# %%
# f1 -> z1 (mass 1 of Structure I): joined-model channel 0 / exact DOF 0
H_con = frd(joined, w)[:, 0, 0]
H_exact = frd(exact, w)[:, 0, 0]
P_att = asm.sdm_chain(mI, dI, kI, outputs=("acceleration",))
K_att = subsystem(K_acc, outputs=[1], inputs=[1])
via_lft = asm.connect_lft(P_att, K_att, portP)
H_lft12 = frd(via_lft, w)[:, 0, 0]

# %% [markdown]
# Both forms against the direct assembly, and the mode that the constraint
# removes:

# %%
e_con = max_rel_diff(H_con, H_exact)
e_lft = max_rel_diff(H_lft12, H_exact)
p_exact = control.poles(exact)
e_modes = pole_distance(control.poles(joined_min), p_exact)
res.claim("fig_4_13.connect.frf_max_rel_err", e_con, tol=machine_tol,
          note="Fig. 4.13 state-space connection vs direct assembly, f1 to mass-1 acceleration")
res.claim("eq_4_12.connect_lft.frf_max_rel_err", e_lft, tol=machine_tol,
          note="F_l(P, -K^-1) computed as P11 - P12 (K + P22)^-1 P21 vs direct assembly")
res.claim("fig_4_13.connect.dropped_modes_removed", joined.nstates - joined_min.nstates == 2,
          note="one mode (two states) drops out per connected degree of freedom")
res.claim("fig_4_13.connect.pole_max_rel_err", e_modes, tol=1e-7,
          note="poles of the connected model after removing the dropped mode vs the joined structure")
print(f"states: {joined.nstates} -> {joined_min.nstates} after removing the dropped mode")

# %%
fig, ax = plt.subplots(figsize=(7, 3.5))
plot_frf_magnitude(ax, w, {"Structure I alone": frd(P_acc, w)[:, 0, 0],
                           "connected (Fig. 4.13)": H_con,
                           "F_l(P, -K^-1) (eq. 4.12)": H_lft12,
                           "direct assembly": H_exact},
                   styles={"F_l(P, -K^-1) (eq. 4.12)": {"ls": "--"}, "direct assembly": {"ls": ":", "lw": 2}},
                   title="Structures I and II of Table 5.1 joined at $m_2$: $f_1 \\to \\ddot x_1$")
plt.show()
res.figure_caption("connected_chains")

# %% [markdown]
# The thesis's printed Figs. 4.11–4.13 contain sign and index typos (the
# docstring of `cfs_support.assembly.connect` lists them); the formulas used
# here are derived from the constraint equations, and the agreement above is
# the check.
#
# ### When $Q$ does not exist
#
# With displacement (or velocity) outputs the static terms $D_{22}$ and $H_{11}$
# are zero, $Q$ does not exist, and the connection is refused with the reason
# (the thesis's restriction to acceleration-output models):

# %%
try:
    asm.connect(asm.sdm_chain(mI, dI, kI, outputs=("displacement",)),
                asm.sdm_chain(mII, dII, kII, outputs=("displacement",)), portP, portK)
except ValueError as err:
    print("ValueError:", err)
    refused = True
else:
    refused = False
res.claim("sec_4_4_3.singular_Q.refused", refused,
          note="displacement outputs: D22 + H11 = 0, so Q does not exist")

# %% [markdown]
# ## Claims of this chapter

# %%
show_table([[c.id, c.value, c.tol, c.passed] for c in res.claims], ["claim", "computed", "tol", "pass"])
res.write(results_dir);
