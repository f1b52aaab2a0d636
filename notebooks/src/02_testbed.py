# %% [markdown]
# # The testbed: the CFS and Str2 as the simulators build them
#
# The thesis's experiments ran on real hardware: the **Caltech Flexible
# Structure (CFS)** of section 3.4 -- "a 3 bay triangular cross-section hanging
# truss" bolted to the ceiling, 2.32 m tall, each side 0.4064 m -- and the
# secondary structure **Str2** of 5.5.1, "two steel masses connected to each
# other through thin aluminum strips", about 0.38 m long and 1.48 kg, that is
# bolted to the centre of the CFS's bottom plate in Chapters 5 and 7.  This book
# has no recorded data from them.  It has **truth simulators**
# (`cfs_support.truth`) built from the thesis's physical description, and every
# chapter measures them as an experimenter would.
#
# **Everything on this page is drawn from the truth side** -- the simulators'
# parameter files and matrices (`cfs_support.truth.drawing`), not an
# identified model -- and every drawing says so.  The estimation, modification
# and control code of the other chapters never sees any of it.
#
# A platform of the truss is a rigid body moving in its own plane, so its
# $(x, y, \theta)$ moves a point $p$ of it by
#
# $$
# \delta(p) = \begin{bmatrix} x - \theta\, p_y \\ y + \theta\, p_x \end{bmatrix},
# $$
#
# which is how the mode shapes below are drawn from the simulator's nine
# degrees of freedom.

# %% parameters
profile = "full"
results_dir = "../results"

# %%
import math

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import HTML, Markdown, display

from cfs_support.mode_animation import mode_animation_html
from cfs_support.plotting import show_table
from cfs_support.results import Results, thesis_values
from cfs_support.truth import calibration
from cfs_support.truth import drawing as dr

res = Results("02_testbed", profile)
targets = calibration.load_targets()
geo = dr.cfs_geometry()          # the CFS with Str2 hanging from the bottom-plate centre
print(dr.TRUTH_LABEL)

# %% [markdown]
# ## The structure (Figs. 3.7 and 5.5, as simulated)
#
# The thesis's Fig. 3.7 is a photograph and its Fig. 5.5 a schematic "not to
# scale".  The drawing below is to scale: the truss as the simulator's
# geometry puts it, with the voice-coil struts of bay 1 (3.4.1: "they support
# or induce all forces passing through the diagonals of the first bay"), the
# proof-mass actuators under the bottom platform "along the directions of the
# sides" (3.4.2), the six accelerometers "on the second and third platforms
# half way between the longerons" (3.4.3), the force/acceleration ports at the
# bottom-plate centre (5.5.3) and Str2 bolted there.

# %%
KIND = {"ceiling": ("#555555", 2.4), "plate": ("#1f4e79", 1.8), "longeron": ("#2b2b2b", 1.2),
        "diagonal": ("#9a9a9a", 0.8), "voice_coil": ("#D55E00", 2.6), "str2_block": ("#7a4f9a", 1.1),
        "str2_strip": ("#CC79A7", 1.6)}
AZ, EL = 22.0, 24.0


def draw_members(ax, nodes2d, members):
    for m in members:
        c, lw = KIND.get(m["kind"], ("#999999", 1.0))
        xy = nodes2d[m["nodes"]]
        ax.plot(xy[:, 0], xy[:, 1], color=c, lw=lw, solid_capstyle="round")


def arrows(ax, items, colour, marker, project, scale=0.09, label_offset=(0.02, 0.0), fontsize=7, labels=True):
    for it in items:
        p = project(it["point"])
        d = project(it["direction"]) * scale
        ax.plot(*p, marker=marker, color=colour, ms=6, zorder=5)
        ax.annotate("", xy=p + d, xytext=p, arrowprops=dict(arrowstyle="-|>", color=colour, lw=1.2), zorder=6)
        if labels:
            ax.text(*(p + np.asarray(label_offset)), it["name"], color=colour, fontsize=fontsize, zorder=7)


fig = plt.figure(figsize=(10.5, 7.0))
gs = fig.add_gridspec(2, 2, width_ratios=[1.25, 1.0])
ax = fig.add_subplot(gs[:, 0])
proj = lambda v: dr.project(v, AZ, EL)  # noqa: E731
sc = dr.scene(geo, AZ, EL)
draw_members(ax, sc["nodes"], sc["members"])
arrows(ax, geo["sensors"], "#009E73", "^", proj, labels=False)     # labelled in the plan views
arrows(ax, geo["proof_masses"], "#0072B2", "s", proj, labels=False)
for vc in geo["voice_coils"]:
    a, b = sc["nodes"][vc["strut"]]
    ax.text(*(0.5 * (a + b) + [0.015, 0.0]), vc["name"], color="#D55E00", fontsize=8)
port = proj(geo["port"]["point"])
ax.plot(*port, marker="*", color="k", ms=11, zorder=8)
ax.text(port[0] + 0.3, port[1] - 0.12, "port: " + ", ".join(geo["port"]["inputs"]), fontsize=7)
ax.plot([port[0], port[0] + 0.29], [port[1], port[1] - 0.1], color="k", lw=0.5)
for lev, z in enumerate(geo["platform_z"]):
    p = proj(np.array([0.3, 0.0, z]))
    ax.text(*p, "ceiling" if lev == 0 else f"platform {lev}", fontsize=8, color="#1f4e79")
s2 = geo["str2"]
p = proj(s2["mass2_cg"])
ax.text(p[0] + 0.05, p[1], "Str2\n(mass #1 bolted,\nmass #2 below)", fontsize=8, color="#7a4f9a")
ax.set_aspect("equal")
ax.set_axis_off()
ax.set_title("(a) CFS with Str2 bolted to the bottom-plate centre")

for k, platform in enumerate((2, 3)):
    axp = fig.add_subplot(gs[k, 1])
    top = lambda v: np.asarray(v)[:2]  # noqa: E731  plan view: x right, y up
    lev_nodes = geo["nodes"][3 * platform: 3 * platform + 3]
    tri = np.vstack([lev_nodes, lev_nodes[:1]])
    axp.plot(tri[:, 0], tri[:, 1], color="#1f4e79", lw=1.8)
    arrows(axp, [s for s in geo["sensors"] if s["platform"] == platform], "#009E73", "^", top, scale=0.07,
           label_offset=(0.012, 0.012), fontsize=8)
    if platform == 3:
        arrows(axp, geo["proof_masses"], "#0072B2", "s", top, scale=0.05, label_offset=(-0.05, -0.035), fontsize=8)
        axp.plot(0, 0, marker="*", color="k", ms=11)
        half = s2["y_offset"] * 1.6
        axp.add_patch(plt.Rectangle((-half, -half), 2 * half, 2 * half, fill=False, ec="#7a4f9a", lw=1.2))
    o = np.array([-0.26, -0.16])
    axp.annotate("", xy=o + [0.08, 0], xytext=o, arrowprops=dict(arrowstyle="-|>", color="0.3"))
    axp.text(*(o + [0.085, -0.005]), "x", fontsize=8)
    axp.annotate("", xy=o + [0, 0.08], xytext=o, arrowprops=dict(arrowstyle="-|>", color="0.3"))
    axp.text(*(o + [0.005, 0.085]), "y", fontsize=8)
    axp.set_aspect("equal")
    axp.set_axis_off()
    axp.set_title(f"({'bc'[k]}) platform {platform}, seen from above")
fig.suptitle("Figs. 3.7 / 5.5 as simulated -- " + dr.TRUTH_LABEL, fontsize=9, y=0.995)
fig.tight_layout()
plt.show()
res.figure_caption("testbed_geometry")

# %% [markdown]
# The accelerometer axes lie along the platform sides, at 0 and $\pm 60°$ to
# the structure's x-axis, where 3.4.3 prints "$\pm 45°$"; the
# [errata](../errata) explain why (condition (ii) of 4.4.1: an axis not
# perpendicular to its radius senses the radial acceleration of torsion).
# The two claims below compute both facts from the simulator's geometry.

# %%
sens = geo["sensors"]


def fold(deg):
    a = abs(deg) % 180.0
    return min(a, 180.0 - a)


axis_angle = max(fold(math.degrees(math.atan2(s["direction"][1], s["direction"][0]))) for s in sens)
V = geo["nodes"][3:6, :2]   # platform 1 vertices: the sides' own directions, independent of the sensor data
side_angle = max(fold(math.degrees(math.atan2(*(V[(k + 1) % 3] - V[k])[::-1]))) for k in range(3))
radial = max(abs(np.dot(s["direction"][:2], s["point"][:2]) / np.linalg.norm(s["point"][:2])) for s in sens)
t_axes = targets["cfs.sensor_axes"]
res.claim("sec_3_4_3.truth.sensor_axis_angle", axis_angle, thesis=t_axes.target, tol=1e-9,
          reference=side_angle, thesis_typo=True,
          note="largest angle (deg) of an accelerometer axis to the structure x-axis in the truth, against the "
               "printed '+-45 deg'; the reference is the angle of the triangle's sides, computed from the vertex "
               "coordinates: an axis along a side at a mid-side point is perpendicular to its radius "
               "(condition (ii) of 4.4.1), which +-45 deg is not (see the errata)")
res.claim("sec_3_4_3.truth.condition_ii_residual", radial, tol=1e-12,
          note="largest |cos| of the angle between an accelerometer axis and its radius from the platform centre "
               "(0: condition (ii) of 4.4.1 holds, no radial acceleration is sensed)")
print(f"largest axis angle to x: {axis_angle:.3f} deg (sides: {side_angle:.3f} deg); "
      f"largest radial component {radial:.1e}")

# %% [markdown]
# ## The parts list
#
# The simulator lumps every part at the platform it is bolted to ("modeled as
# lumped masses and lumped rotational inertias", 3.5.3); half of each member
# goes to each end, so the top half of bay 1 sits on the fixed ceiling.  The
# budget closes at the mass quoted in 5.5.1.

# %%
parts = dr.parts_list()
show_table([[r["part"], r["count"], r["mass"], r["moving"], r["note"]] for r in parts],
           ["part", "items", "mass (kg)", "moving (kg)", "note (from the simulator's parameter file)"], digits=4,
           caption="CFS parts (truth simulator, data/cfs_truth.json)")
s2parts = dr.str2_parts_list()
show_table([[r["part"], r["mass"], r["note"]] for r in s2parts], ["part", "mass (kg)", "note"], digits=4,
           caption="Str2 parts (truth simulator, data/str2_truth.json)")

for claim_id, target_id, value in (
        ("sec_3_4.truth.height", "cfs.height", float(geo["platform_z"][0] - geo["platform_z"][-1])),
        ("sec_3_4.truth.side", "cfs.side", float(np.linalg.norm(geo["nodes"][1] - geo["nodes"][0]))),
        ("sec_5_5_1.truth.cfs_mass", "cfs.total_mass", parts[-1]["mass"]),
        ("sec_5_5_1.truth.str2_mass", "str2.total_mass", s2parts[-1]["mass"]),
        ("sec_5_5_1.truth.str2_length", "str2.length", float(geo["str2"]["total_length"]))):
    t = targets[target_id]
    tol = t.scale / abs(t.target)
    res.claim(claim_id, value, thesis=t.target, tol=tol,
              note=f"{t.quantity} ({t.source_text()}); a calibration target of the simulator, so this checks its "
                   "construction, not a prediction")

# %% [markdown]
# ## The modes
#
# The simulator's nine modes against Table 3.3's "Experimental" column (the
# targets it is calibrated to; the FEM estimates the thesis quotes are shown
# for comparison).  The close pairs -- modes 1-2, 4-5 and 7-8, "three pairs of
# very closely spaced, lightly damped bending modes and three torsional ones
# spaced between the pairs" (8.1.1) -- are the two bending directions of each
# bending mode; the simulator splits them by a small asymmetry of the bays.

# %%
t33 = thesis_values("table_3_3")
modes = dr.mode_table()
rows = []
for r in modes:
    k = r["mode"]
    rows.append([k, r["omega"], t33["experimental"]["freq"][k - 1], t33["nastran"][k - 1], t33["abaqus"][k - 1],
                 r["zeta"], r["shape"], t33["experimental"]["shape"][k - 1], r["torsion_fraction"],
                 "--" if r["pair"] is None else f"{r['pair']} ({100 * r['split']:.2f} %)"])
    res.claim(f"table_3_3.truth.freq_{k}", r["omega"], thesis=t33["experimental"]["freq"][k - 1], tol=0.005,
              note="truth simulator's undamped frequency; Table 3.3 is its calibration target (0.5 %, the spread "
                   "between Tables 3.3 and 5.5), so this checks the calibration")
    res.claim(f"table_3_3.truth.shape_{k}", r["shape"] == t33["experimental"]["shape"][k - 1],
              note="bending/torsion label of the truth's mode by kinetic-energy share vs Table 3.3")
show_table(rows, ["mode", "ω truth (rad/s)", "ω Table 3.3 (target)", "NASTRAN (thesis)", "ABAQUS (thesis)", "ζ truth",
                  "shape", "Table 3.3 shape", "torsion share", "pair partner (split)"], digits=5,
           caption="Table 3.3 -- the truth simulator's modes (thesis values are targets)")

# %% [markdown]
# ### Mode shapes, animated
#
# Each close pair side by side (the animation is drawn from the simulator's
# mass-normalised shapes, every mode at the same display rate and amplitude;
# it plays offline, in plain JavaScript).  In each pair the two modes bend the
# truss in two nearly perpendicular directions; the torsion modes twist the
# platforms against each other.

# %%
cfs_modes = dr.cfs_mode_shapes()
sc0 = dr.scene(cfs_modes["geometry"], AZ, EL)
panels = [{"title": f"mode {k + 1}", "subtitle": f"{w:.3f} rad/s, {s}", "displacement": dr.project(d, AZ, EL)}
          for k, (w, s, d) in enumerate(zip(cfs_modes["omega"], cfs_modes["shape"], cfs_modes["displacements"]))]
pairs = [[a - 1, b - 1] for a, b in dr.PAIRS]
singles = [[k] for k in range(len(panels)) if not any(k in p for p in pairs)]
groups = sorted(pairs + singles, key=lambda g: g[0])
display(HTML(mode_animation_html(sc0["nodes"], sc0["members"], panels, groups=groups, amplitude=0.14,
                                 panel_width=125, title="The CFS's nine modes (close pairs boxed together)",
                                 label=dr.TRUTH_LABEL)))
res.figure_caption("testbed_cfs_modes")

# %% [markdown]
# ## Str2 bolted to the CFS
#
# Bolted at the bottom-plate centre, Str2 adds 19 % to the mass (5.5.1) and a
# flexible mode of its own; the joined structure's modes below 45 rad/s are
# drawn the same way (the strips bend with the beam shape of the simulator's
# elements).  These are the modes Chapters 5 and 7 predict from identified
# models -- the predictions never see this page.

# %%
bolted = dr.bolted_mode_shapes()
keep = [k for k, w in enumerate(bolted["omega"]) if w < 45.0]
show_table([[k + 1, bolted["omega"][k], bolted["str2_fraction"][k]] for k in keep],
           ["mode", "ω truth (rad/s, undamped)", "kinetic energy in Str2"], digits=4,
           caption="Modes of the CFS with Str2 bolted on (truth simulator)")
scb = dr.scene(bolted["geometry"], AZ, EL)
bpanels = [{"title": f"mode {k + 1}", "subtitle": f"{bolted['omega'][k]:.3f} rad/s, Str2 {100 * bolted['str2_fraction'][k]:.0f} %",
            "displacement": dr.project(bolted["displacements"][k], AZ, EL)} for k in keep]
bgroups, k = [], 0
while k < len(keep):   # boxes: neighbours within 5 % of each other are shown together
    g = [k]
    while k + 1 < len(keep) and bolted["omega"][keep[k + 1]] < 1.05 * bolted["omega"][keep[k]]:
        k += 1
        g.append(k)
    bgroups.append(g)
    k += 1
display(HTML(mode_animation_html(scb["nodes"], scb["members"], bpanels, groups=bgroups, amplitude=0.14,
                                 panel_width=125, title="CFS + Str2 (bolted): modes below 45 rad/s",
                                 label=dr.TRUTH_LABEL)))
res.figure_caption("testbed_bolted_modes")

# %% [markdown]
# ## The hardware facts the simulators are calibrated to
#
# Every independent physical fact the thesis gives about the hardware is a
# declared calibration target (`data/calibration_targets.yaml`, with its
# source in the thesis and a tolerance); the table is the simulators' residual
# on each, in tolerances, computed now by `cfs_support.truth.calibration`.
# Targets are never outcomes: the results of 5.6 and 7.3 are predictions.

# %%
display(Markdown(calibration.report_markdown(calibration.evaluate(targets))))

# %% [markdown]
# ### Why Table 5.5's mass-modified frequencies are missed
#
# The hardware hangs (3.4), so the 0.953 kg placed on the bottom plate also
# loads every bay: the truth adds its weight to the bay tensions (gravity, or
# geometric, stiffness), which is what lets the torsion modes rise, as they
# do in Table 5.5.  The first pair still falls too far.  The reason is a sum
# rule: for any structure, the sum of ``1/omega**2`` over its modes is the
# trace of its flexibility times its mass, so a point mass ``m`` changes it
# by ``m`` times the static flexibility at its point - at least
# ``m S / M_moving`` (``S``: Table 3.3's bending part) if the bottom is the
# most flexible point.  Table 5.5's change is *below* that bound: no pure mass
# addition to a structure of the CFS's mass can produce it, and a stiffness
# increase of at least the amount below is needed.  The truth's gravity
# stiffening supplies that much, but its bottom plate is more flexible than
# the bound's minimum, and with Table 3.3's nine frequencies and the mass
# budget that flexibility is fixed.  A truss model with platform tilt and
# bending + shear bays (15 DOF) was tried and did no better with physical
# tilt inertias (see the docstring of `cfs_support.truth.cfs`), so the
# misses are reported, not forced.  Chapter 5's pure-mass LFT prediction of
# the modification therefore carries a physical model error, as the thesis's
# did.

# %%
bound = calibration.mass_modification_bound(targets)
pure55 = {r.target.id: r.truth for r in calibration.evaluate(
    targets, gravity_stiffening=False, ids=[f"cfs.table_5_5.ratio_{k}" for k in range(1, 10)])}
hang55 = {r.target.id: r.truth for r in calibration.evaluate(
    targets, ids=[f"cfs.table_5_5.ratio_{k}" for k in range(1, 10)])}
show_table([[k, f"{targets[f'cfs.table_5_5.ratio_{k}'].target:.4f} (thesis)",
             f"{pure55[f'cfs.table_5_5.ratio_{k}']:.4f}", f"{hang55[f'cfs.table_5_5.ratio_{k}']:.4f}"]
            for k in range(1, 10)],
           ["mode", "Table 5.5 modified/original", "truth, pure mass", "truth, hanging (weight in the bays)"])
show_table([["Table 5.5 (thesis)", f"{bound.thesis:.5f}"],
             ["least change any pure mass can make (m S / M_moving)", f"{bound.pure_mass_lower_bound:.5f}"],
             ["truth, pure mass", f"{bound.truth_pure_mass:.5f}"],
             ["truth, hanging (gravity stiffening)", f"{bound.truth_gravity:.5f}"],
             ["stiffening needed to reach the thesis from the bound", f"{bound.stiffening_needed:.5f}"],
             ["first-pair mean ratio allowed to a pure mass (modes 3-9 as measured)",
              f"{bound.first_pair_ratio_bound:.4f} (thesis {bound.thesis_first_pair_ratio:.4f})"]],
           ["change of sum 1/omega^2 with 0.953 kg (s^2)", "value"])

# %% [markdown]
# The 0.953 kg is a body, not a point: its own polar inertia lowers the
# torsion modes while its weight raises them.  The thesis does not describe
# its shape, so its radius of gyration is calibrated to Table 5.5's nine
# ratios (`calibration.calibrate_added_mass`; only the torsion modes respond):

# %%
rg_fit = calibration.calibrate_added_mass()
rg = rg_fit.cfs_params["added_mass"]["radius_of_gyration"]
show_table([["radius of gyration r_g (m)", f"{rg:.4f}"],
            ["polar inertia 0.953 kg x r_g^2 (kg m^2)", f"{0.953 * rg ** 2:.3g}"],
            ["radius of a 1.2 cm thick steel disc of 0.953 kg (m)", f"{math.sqrt(0.953 / (7850 * math.pi * 0.012)):.4f}"],
            ["r_g of that disc, radius / sqrt(2) (m)", f"{math.sqrt(0.953 / (7850 * math.pi * 0.012)) / math.sqrt(2):.4f}"],
            ["fit converged", rg_fit.converged]],
           ["the modification mass, calibrated", "value"])

# %% [markdown]
# ## Claims of this chapter

# %%
show_table([[c.id, c.value, c.thesis, c.passed] for c in res.claims], ["claim", "computed", "thesis", "pass"])
res.write(results_dir);
