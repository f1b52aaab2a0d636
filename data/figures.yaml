# The book's figures, numbered like the thesis's (issue 17).
#
# One entry per figure a chapter notebook draws (each plt.show() and each mode-shape animation), in book
# order.  The notebook displays the caption right after the figure with ``res.figure_caption("<id>")``
# (cfs_support.figures; tests/test_figures.py checks every figure cell has one).
#
#   id        stable id (used by the notebooks and as the HTML anchor "figure-<id>")
#   notebook  the chapter notebook stem that draws it
#   number    the book's figure number: the thesis's number where the book redraws a thesis figure
#             ("3.9"; "3.3–3.6" for one book figure redrawing several), else "<chapter>.B<k>" (beyond the thesis)
#   thesis    the thesis figures it corresponds to ([] beyond the thesis)
#   quote     the thesis's statement it checks, VERBATIM from the thesis text (the figure's caption and/or
#             the sentence of the text that makes the claim); a list of passages, each verbatim
#   section   where the quoted statement is in the thesis
#   page      thesis page: the figure's page (List of Figures) for a caption, the section's first page
#             (Table of Contents) for text
#   shows     one line: what this figure shows here
#   claims    ids of claims of the same notebook that check the statement (linked from the caption)
figures:
  # ------------------------------------------------------------------ 02 the testbed
  - id: testbed_geometry
    notebook: 02_testbed
    number: "3.7/5.5"
    thesis: ["3.7", "5.5"]
    quote:
      - "They are placed so that when activated, they support or induce all forces passing through the diagonals of the first bay."
      - "Structural behavior is sensed through 6 uniaxial Sunstrand QA700 accelerometers placed on the second and third platforms half way between the longerons."
    section: "3.4.1, 3.4.3"
    page: 54
    shows: "the CFS and Str2 as the truth simulator builds them, to scale: voice coils, proof masses, accelerometers, the port and Str2"
    claims: [sec_3_4.truth.height, sec_3_4.truth.side, sec_3_4_3.truth.sensor_axis_angle, sec_3_4_3.truth.condition_ii_residual]
  - id: testbed_cfs_modes
    notebook: 02_testbed
    number: "3.B1"
    thesis: []
    quote:
      - "In particular, the experimental setup has three pairs of very closely spaced, lightly damped bending modes and three torsional ones spaced between the pairs."
    section: "8.1.1"
    page: 160
    shows: "the truth CFS's nine modes, animated, the close bending pairs boxed side by side"
    claims: [table_3_3.truth.freq_1, table_3_3.truth.shape_1, table_3_3.truth.freq_2, table_3_3.truth.shape_2]
  - id: testbed_bolted_modes
    notebook: 02_testbed
    number: "5.B1"
    thesis: []
    quote:
      - "Therefore, its mass is about 19% the size of the primary structure's mass of approximately 7.78kg (16lb)."
      - "The two closely spaced, first bending modes (5.5 and 5.6 rad/sec) were moved to about 4.7 rad/sec by the second structure."
    section: "5.5.1, 5.6"
    page: 93
    shows: "the modes below 45 rad/s of the truth CFS with Str2 bolted on, animated (what Chapters 5 and 7 predict)"
    claims: [sec_5_5_1.truth.cfs_mass, sec_5_5_1.truth.str2_mass, sec_5_5_1.truth.str2_length]
  # ------------------------------------------------------------------ 03 identification
  - id: benchmark_sdof_fits
    notebook: 03_identification
    number: "3.1–3.2"
    thesis: ["3.1", "3.2"]
    quote:
      - "The algorithm converged in both cases even though the initial estimates were not very good."
      - "The final fit still manages to capture the modal peak quite nicely."
    section: "3.3.1"
    page: 50
    shows: "the single-mode benchmark, exact and noise-corrupted: data, initial estimate, the thesis's algorithm and the best method"
    claims: [table_3_1.uncorrupted.freq, table_3_1.uncorrupted.damping, table_3_1.corrupted.freq, table_3_1.corrupted.final_over_minimum_error]
  - id: benchmark_mimo_fits
    notebook: 03_identification
    number: "3.3–3.6"
    thesis: ["3.3", "3.4", "3.5", "3.6"]
    quote:
      - "Initial estimates in all these cases have amplitudes which are too small and dampings which are too large."
      - "Note that for this channel the phase of the initial estimates is off by π radians."
    section: "3.3.2"
    page: 52
    shows: "the four channels of the two-input, two-output, two-mode benchmark: data, initial estimate and the two fits"
    claims: [table_3_2.final.freq_1, table_3_2.final.freq_2, table_3_2.final.sensor2_sign_corrected, table_3_2.best.max_rel_err]
  - id: chirp_spectrum
    notebook: 03_identification
    number: "3.8"
    thesis: ["3.8"]
    quote:
      - "This signal is chosen because it is quite smooth in the time domain and in the frequency domain (both amplitude and phase)."
    section: "3.5.1"
    page: 57
    shows: "the eq. 3.13 chirp in time, the magnitude of its Fourier transform and its smooth unwrapped phase"
    claims: [fig_3_8.excitation.chirp_phase_smoother]
  - id: cfs_rms_fit
    notebook: 03_identification
    number: "3.9"
    thesis: ["3.9"]
    quote:
      - "The increase in magnitude with frequency is due to dynamics in the proof mass actuators which are tracking commanded displacements."
      - "It can be seen that the model catches all the modes."
    section: "3.5.2"
    page: 59
    shows: "RMS sums over the 36 simulated CFS channels of the data, the identified model and the error"
    claims: [table_3_3.identified.freq_1, table_3_3.identified.freq_9, table_3_3.identified.pair_separated]
  - id: cfs_channel_fit
    notebook: 03_identification
    number: "3.10"
    thesis: ["3.10"]
    quote:
      - "Both the peaks and the valleys of the amplitude are fit well."
    section: "3.5.2"
    page: 60
    shows: "voice coil 1 to accelerometer 1, data and identified model, magnitude and phase"
    claims: [table_3_3.identified.freq_1, table_3_3.identified.zeta_1]
  - id: close_pair_fits
    notebook: 03_identification
    number: "3.11–3.12"
    thesis: ["3.11", "3.12"]
    quote:
      - "When the peak is modeled with a single mode, some input/output channels may have good peaks, but others will not."
      - "Here, the phase values are good for both transfer functions (#2 on the left, and #3 on the right)."
    section: "3.5.4, 3.6"
    page: 63
    shows: "the channels that fit worst and best with the pair held at 5.6/6.1 rad/s (left) and with the identified close pair (right)"
    claims: [fig_3_11.wrong_pair.some_channels_fail, fig_3_12.right_pair.max_window_error]
  # ------------------------------------------------------------------ 04 LFT modification
  - id: series_chain_lft
    notebook: 04_lft_modification
    number: "4.5"
    thesis: ["4.5"]
    quote:
      - "These can be cascaded with any number of SDM systems."
      - "For one-dimensional or chain-type structures, this application of LFTs is straightforward and exact."
    section: "4.3, 4.1"
    page: 72
    shows: "a three-mass chain assembled by LFTs against the same chain from its equations of motion"
    claims: [fig_4_5.series_lft.frf_max_rel_err, fig_4_5.series_lft.pole_max_rel_err]
  - id: plate_mass_off_cg
    notebook: 04_lft_modification
    number: "4.10"
    thesis: ["4.10"]
    quote:
      - "It may be noted that $-m_2[I_n]$ is placed in the lower block of the LFT."
    section: "4.4.2"
    page: 77
    shows: "a mass added off the plate's centre of gravity by the eq. 4.11 LFT against the plate rebuilt with the added mass and inertia"
    claims: [fig_4_10.mass_off_cg.frf_max_rel_err]
  - id: connected_chains
    notebook: 04_lft_modification
    number: "4.13"
    thesis: ["4.13"]
    quote:
      - "It is easy to check that the transfer functions from f_2 to z_2 are equal to those from f_3 to z_3 ."
    section: "4.4.3"
    page: 81
    shows: "Structures I and II joined at m_2 by the Fig. 4.13 state space and by eq. 4.12, against the direct assembly"
    claims: [fig_4_13.connect.frf_max_rel_err, eq_4_12.connect_lft.frf_max_rel_err, fig_4_13.connect.pole_max_rel_err]
  # ------------------------------------------------------------------ 05a SDM coupling
  - id: sdm_exact_coupling
    notebook: 05a_sdm_coupling
    number: "5.B2"
    thesis: []
    quote:
      - "These plots demonstrate that the dynamics of both original systems appear clearly where they did not previously appear. That is, modes due to Structure II appear in responses of Structure I's masses and vice-versa."
    section: "5.4"
    page: 89
    shows: "each structure alone and the two joined, by the LFT of the exact models and by direct assembly"
    claims: [fig_5_4.exact.frf_max_rel_err]
  - id: sdm_identified_fits
    notebook: 05a_sdm_coupling
    number: "5.2"
    thesis: ["5.2"]
    quote:
      - "The only error visible is in structure II at the zero between modes."
    section: "5.4"
    page: 91
    shows: "the full identification of Structures I and II against the data, with a zoom on mode 1"
    claims: [fig_5_2.I.omega_1_err, fig_5_2.I.zeta_1_err, fig_5_2.II.omega_1_err, fig_5_2.II.zeta_1_err]
  - id: sdm_mass_modified
    notebook: 05a_sdm_coupling
    number: "5.3"
    thesis: ["5.3"]
    quote:
      - "From these small differences in responses, it is still possible to identify the necessary values for the connection procedure."
    section: "5.4"
    page: 92
    shows: "each structure with 0.3 at m_2: the modified data against the LFT modification of the identified model"
    claims: [fig_5_3.I.frf_rel_err, fig_5_3.II.frf_rel_err]
  - id: sdm_predicted_coupling
    notebook: 05a_sdm_coupling
    number: "5.4"
    thesis: ["5.4"]
    quote:
      - "The only visible error between the LFT connection procedure and the exact theoretical response is at very small amplitudes. This is caused by the error in the base system identification."
    section: "5.4"
    page: 93
    shows: "the joined structures predicted from the identified models against the exact joined system"
    claims: [fig_5_4.predicted.low_freq_rel_err]
  # ------------------------------------------------------------------ 05b connection cases
  - id: str2_fixture_fits
    notebook: 05b_connection_cases
    number: "5.6–5.7"
    thesis: ["5.6", "5.7"]
    quote:
      - "There is a very low frequency mode in these models due to the first pendulum mode."
      - "In this case, it was very important to fit the quasi-static/residual terms of the model accurately."
    section: "5.5.2"
    page: 97
    shows: "Str2 in its Case 1 and Case 2 fixtures, accelerometer 2, directions 1 and 2: data and identified model"
    claims: [fig_5_6.case1.d1.rel_error, fig_5_6.case1.d2.rel_error, fig_5_7.case2.d1.rel_error, fig_5_7.case2.d2.rel_error]
  - id: modified_rms
    notebook: 05b_connection_cases
    number: "5.8–5.9"
    thesis: ["5.8", "5.9"]
    quote:
      - "Using the differences between the original model and modified responses, the modal weights are found."
      - "The solid lines show the modified fit which comes from performing an LFT mass modification on the original systems' models (dotted lines)."
    section: "5.5.3"
    page: 99
    shows: "RMS sums of the original and mass-modified CFS and Str2 (Cases 1, 2) with the LFT modification of the identified models"
    claims: [fig_5_8.lss.lft_rel_err, table_5_5.lss.alpha_converged]
  - id: combined_rms
    notebook: 05b_connection_cases
    number: "5.10–5.11"
    thesis: ["5.10", "5.11"]
    quote:
      - "While the first modes are shifted to lower frequencies in the experimental response, the prediction appears to move them to higher frequencies."
      - "The lowest modes are predicted at lower frequencies, although one of them is shifted down too far."
    section: "5.6.1, 5.6.2"
    page: 102
    shows: "RMS sums over the 36 CFS channels of the CFS alone, the combined experiment and the Case 1 / Case 2 predictions"
    claims: [fig_5_10.case1.log_rms_error, fig_5_11.case2.log_rms_error, sec_5_6.ordering.case1_worse_than_case2]
  - id: thesis_vs_today_fixtures
    notebook: 05b_connection_cases
    number: "5.B3"
    thesis: []
    quote:
      - "While the first modes are shifted to lower frequencies in the experimental response, the prediction appears to move them to higher frequencies."
      - "The lowest modes are predicted at lower frequencies, although one of them is shifted down too far."
    section: "5.6.1, 5.6.2"
    page: 102
    shows: "RMS sums over the 36 CFS channels: the combined experiment against the Case 1 / Case 2 predictions from the thesis's fixtures and from today's"
    claims: [sec_5_6.ordering.thesis_experiment.case1_worse_than_case2, fig_5_10.thesis_experiment.case1.log_rms_error, fig_5_11.thesis_experiment.case2.log_rms_error]
  - id: str2_channel_predictions
    notebook: 05b_connection_cases
    number: "5.12–5.13"
    thesis: ["5.12", "5.13"]
    quote:
      - "it can be seen that modes from the LSS appear in the response of Str2's sensors."
      - "These results are significantly better than Case 1."
    section: "5.6.1, 5.6.2"
    page: 104
    shows: "voice coil 1 to Str2 accelerometer 2, both directions: the combined experiment against the Case 1 and Case 2 predictions"
    claims: [fig_5_10.case1.log_rms_error, fig_5_11.case2.log_rms_error, sec_5_6.experiment.str2_flexible_mode]
  - id: improved_case2
    notebook: 05b_connection_cases
    number: "5.14–5.15"
    thesis: ["5.14", "5.15"]
    quote:
      - "Here, the LSS modes appear correctly in the individual transfer functions to Str2. The mode due to bending of Str2 also appears nicely in direction 1, as visual observations indicated."
    section: "5.6.3"
    page: 107
    shows: "the a-posteriori improved Case 2 against the combined experiment: RMS sums and voice coil 1 to Str2 accelerometer 2"
    claims: [fig_5_14.improved.log_rms_error, fig_5_14.improved.str2_mode1, sec_5_6.ordering.improved_better_than_case2]
  - id: case3_fit
    notebook: 05b_connection_cases
    number: "5.B4"
    thesis: []
    quote:
      - "Other suggestions for improvement of the test procedure include testing the secondary system in a gravity-free environment and testing the system with fixtures that do not allow for pendulum modes."
    section: "5.7"
    page: 107
    shows: "Case 3, Str2 on the soft suspension of 5.7: the stepped-sine data against the identified model"
    claims: [sec_5_7.case3.fit_rel_error]
  - id: case3_prediction
    notebook: 05b_connection_cases
    number: "5.B5"
    thesis: []
    quote:
      - "To avoid the problems with fixturing, the best approach is to fully sense all directions of motion at the attachment locations. By properly accounting for these motions in the connection procedure, the physical joints are modeled correctly."
    section: "5.7"
    page: 107
    shows: "the joined structure predicted from Case 3 against the experiment and the Case 2 prediction"
    claims: [sec_5_7.case3.log_rms_error, sec_5_7.case3.max_mode_freq_err, sec_5_7.ordering.case3_best]
  # ------------------------------------------------------------------ 06 synthesis set-up
  - id: sensing_rolloff
    notebook: 06_synthesis_setup
    number: "6.2"
    thesis: ["6.2"]
    quote:
      - "The displacement sensed signal's magnitude rolls off with frequency, while the acceleration sensed signal remains generally flat."
    section: "6.4.2"
    page: 120
    shows: "a two-mode structure sensed by acceleration and by (scaled) displacement"
    claims: [fig_6_2.acc_is_s2_disp_error]
  - id: performance_spec
    notebook: 06_synthesis_setup
    number: "6.4"
    thesis: ["6.4"]
    quote:
      - "The unscaled transfer function (dashed) results in controllers which nicely control the higher frequency modes, but do not affect the lowest modes. When the scaled objective (dotted) is used, effort is placed to control all the modes."
    section: "6.4.2"
    page: 123
    shows: "proof mass 1 to accelerometer 4: measured, the identified model unscaled and the scaled performance objective"
    claims: [sec_6_4.nominal_model.fit_error_max]
  - id: additive_uncertainty
    notebook: 06_synthesis_setup
    number: "6.6"
    thesis: ["6.6"]
    quote:
      - "Uncertainty here has the most effect on the system where the system has low amplitudes. The magnitude increase at high frequencies is used to force the controller to roll off, thereby avoiding unmodeled modes."
    section: "6.4.4"
    page: 128
    shows: "voice coil 1 to accelerometer 4, measured and modelled, with the additive uncertainty weight"
    claims: [fig_6_6.weight_dc_error]
  - id: dk_mu_bounds
    notebook: 06_synthesis_setup
    number: "6.B1"
    thesis: []
    quote:
      - "It is possible that the μ will decrease the first few steps, and then it will increase. Since the goal is to reduce μ , the K from the iteration with the smallest value of μ should be used."
    section: "6.3.4"
    page: 117
    shows: "upper and lower μ bounds of the closed loop at each D-K iteration"
    claims: [sec_6_3_4.iter_1.mu_peak, sec_6_3_4.best_mu_not_increasing, sec_6_3_4.dk_improves_on_iteration_1, sec_6_5.bounds_gap_max]
  - id: dk_dscales
    notebook: 06_synthesis_setup
    number: "6.B2"
    thesis: []
    quote:
      - "Another reason to split up the uncertainty weights is that generally the D-scales will not need as many states for the polynomial that fits them."
    section: "6.4.4"
    page: 125
    shows: "the optimal D-scale magnitudes of the two uncertainty blocks per iteration and their rational fits"
    claims: [sec_6_5_5.dscale_states_added]
  - id: mu_grid_resolution
    notebook: 06_synthesis_setup
    number: "6.B3"
    thesis: []
    quote:
      - "This creates a tradeoff between the resolution of the bounds and the computational time necessary to find the maximum value of μ over all frequencies."
    section: "6.5.4"
    page: 133
    shows: "robust-performance and robust-stability μ on fine and coarse frequency grids"
    claims: [sec_6_5_4.coarse_grid_peak_rel_change, sec_6_5_4.rs_coarse_grid_peak_rel_change, sec_6_5_4.coarse_not_above_fine]
  - id: controller_hankel
    notebook: 06_synthesis_setup
    number: "7.B1"
    thesis: []
    quote:
      - "These are then model-reduced down to around 30 states using Hankel singular value methods. Only those states with Hankel singular values greater than 1×10^{-4} are kept."
    section: "7.2.2"
    page: 143
    shows: "the Hankel singular values of the kept controller and the 1e-4 threshold of the reduction"
    claims: [sec_7_2_2.states_before, sec_7_2_2.states_after, sec_7_2_2.implemented_stable]
  - id: synthesis_closed_loop
    notebook: 06_synthesis_setup
    number: "7.B2"
    thesis: ["7.1"]
    quote:
      - "The modal peak reduction is of at least 10:1 (open loop:closed loop) for the first few modes."
    section: "7.2.3"
    page: 143
    shows: "the implemented voice-coil controller of this chapter on the truth: RMS sum at accelerometers 4-6 to proof mass 1, open and closed loop"
    claims: [sec_7_2_3.first_peak_reduced, sec_7_2_2.spectral_radius]
  # ------------------------------------------------------------------ 07 docked control
  - id: voice_coil_rms
    notebook: 07_docked_control
    number: "7.1"
    thesis: ["7.1"]
    quote:
      - "Figure 7.1 has the RMS sums of the transfer functions from proof mass 1 to accelerometers 4, 5, and 6. The modal peak reduction is of at least 10:1 (open loop:closed loop) for the first few modes."
    section: "7.2.3"
    page: 145
    shows: "the best voice-coil controller on the truth CFS: RMS sum at accelerometers 4-6 to proof mass 1, open and closed loop"
    claims: [fig_7_1.peak_reduction.min_first5, fig_7_1.stable]
  - id: voice_coil_pm1_acc6
    notebook: 07_docked_control
    number: "7.2"
    thesis: ["7.2"]
    quote:
      - "The closed loop (solid) amplitude approaches the response of a rigid member: Peaks are reduced and valleys are filled in."
    section: "7.2.3"
    page: 146
    shows: "proof mass 1 to accelerometer 6, magnitude and phase, open and closed loop"
    claims: [sec_7_2_3.double_differentiator.rms_db_closed, sec_7_2_3.shortfall_within_rigid_body_line]
  - id: voice_coil_all_sensors
    notebook: 07_docked_control
    number: "7.3"
    thesis: ["7.3"]
    quote:
      - "Redistribution of energy to sensors not used for control is quite evident here."
    section: "7.2.3"
    page: 147
    shows: "RMS sum at all six accelerometers to proof mass 1, open and closed loop"
    claims: [fig_7_3.energy_shifted_to_unsensed]
  - id: voice_coil_less_performance
    notebook: 07_docked_control
    number: "7.4"
    thesis: ["7.4"]
    quote:
      - "Figure 7.4 presents behavior of the CFS with a controller where performance has been reduced and uncertainty has been increased. Performance at the lowest frequency modes is not as good as with the controller in Figure 7.3"
    section: "7.2.3"
    page: 148
    shows: "the controller with less performance and more uncertainty: RMS sum at all six accelerometers, open and closed loop"
    claims: [fig_7_4.stable, fig_7_4.lower_low_mode_performance, fig_7_4.smaller_mid_bay_increase]
  - id: docking_controllers
    notebook: 07_docked_control
    number: "7.11–7.13"
    thesis: ["7.11", "7.12", "7.13"]
    quote:
      - "On the left, the controller is applied to the original system: good performance is obtained at the bottom bay sensors. On the right, the closed loop performance is unstable."
      - "Only slight modal responses can be seen in (b)."
      - "By just increasing the amount of additive and multiplicative uncertainties, controllers are developed which are stable for both configurations."
    section: "7.3.2"
    page: 156
    shows: "controllers (a) nominal, (b) docking block and (c) larger uncertainty on the original CFS (left) and with Str2 docked (right)"
    claims: [fig_7_11.original.stable, fig_7_11.docked.stable, fig_7_12.original.stable, fig_7_12.docked.stable, fig_7_13.original.stable, fig_7_13.docked.stable]
  - id: docking_map_orientation
    notebook: 07_docked_control
    number: "7.B5"
    thesis: []
    quote:
      - "When the second structure is attached, the additional mode due to bending of Str2 in direction 1 at 11 rad/sec is excited by the compensator, so the performance and overall stability of the closed loop system is destroyed."
    section: "7.3.2"
    page: 156
    shows: "the map: damping of the Str2 mode in closed loop over Str2's orientation, stiffness, damping and mass, for controllers (a), (b) and (c)"
    claims: [sec_7_3_2.docking_map.nominal_unstable_fraction, sec_7_3_2.docking_map.nominal_unstable_plausible, sec_7_3_2.docking_map.any_nominal_level_unstable, sec_7_3_2.docking_map.robust_stable_at_modelled_orientation, sec_7_3_2.docking_map.robust_stable_everywhere]
  - id: docking_root_locus
    notebook: 07_docked_control
    number: "7.B6"
    thesis: []
    quote:
      - "That is, it seems that although the controller destabilizes the Str2 mode, it still effectively controls the modes it was designed to attenuate."
      - "A descriptive analogy is motions of the tail wagging the dog."
    section: "7.3.2"
    page: 156
    shows: "why: the Str2 pole's locus as the loop gain goes from 0 to 2, for a stable and an unstable point of the map"
    claims: [sec_7_3_2.docking_mechanism.first_order_sign]
  - id: docking_modal_gain
    notebook: 07_docked_control
    number: "7.B7"
    thesis: []
    quote:
      - "Motions of the bottom bay of the CFS are kept very small until Str2's vibrations become large. Then, the forces due to these motions start exciting the CFS."
    section: "7.3.2"
    page: 156
    shows: "the loop's gain and phase at the Str2 mode (the pole's first-order departure ds/dk) over Str2's orientation, against the mode's own decay rate"
    claims: [sec_7_3_2.docking_mechanism.first_order_sign]
  - id: mass_modified_cfs
    notebook: 07_docked_control
    number: "7.10"
    thesis: ["7.10"]
    quote:
      - "As can be seen, addition of these masses slightly reduces the higher frequency responses of the controlled system, thereby improving the controller performance."
    section: "7.3.2"
    page: 154
    shows: "the controller designed with 953 g on the truth CFS with 0, 430 and 953 g at the bottom bay"
    claims: [fig_7_10.mass_0g.stable, fig_7_10.mass_430g.stable, fig_7_10.mass_953g.stable, fig_7_10.mass_lowers_high_freq_response]
  - id: proof_mass_controller
    notebook: 07_docked_control
    number: "7.5"
    thesis: ["7.5"]
    quote:
      - "Performance here is much less than that obtained by the voice coil controller for several reasons."
      - "Second, these actuators have significant stiction which is a nonlinear effect."
    section: "7.2.4"
    page: 149
    shows: "the proof-mass controller: RMS sum at all six accelerometers to voice coil 1, on the linear truth and through the nonlinear proof masses"
    claims: [fig_7_5.linear.stable, fig_7_5.less_than_voice_coils, fig_7_5.stiction_small_disturbance]
  - id: colocated_pm_acc
    notebook: 07_docked_control
    number: "7.6"
    thesis: ["7.6"]
    quote:
      - "It can be seen that structure dynamics are obscured by noise"
    section: "7.2.4"
    page: 150
    shows: "colocated proof mass 1 / accelerometer 4: the nonlinear experiment with bearing noise against the model"
    claims: [fig_7_6.colocated_noise_deviation]
  - id: docking_block_structures
    notebook: 07_docked_control
    number: "7.B3"
    thesis: []
    quote:
      - "The precise Δ -block structure for mass modification is a scalar times identity block."
      - "Instead, a full complex Δ -block is used here $(\\overline{\\sigma}(\\Delta) \\leq 1)$, with a slight loss of performance and with an increase in robustness."
    section: "7.3.2"
    page: 153
    shows: "μ of controller (b) with the docking block as a full complex block, a complex repeated scalar and a real repeated scalar"
    claims: [sec_7_3_2.mixed_mu_not_above_complex, sec_7_3_2.full_block_conservatism, sec_7_3_2.mixed_mu_gap]
  - id: docking_time_domain
    notebook: 07_docked_control
    number: "7.B4"
    thesis: []
    quote:
      - "This is shown by the large peak at 11 rad/sec, which resulted from increasing motions of the flexible mode of Str2. The bottom bay was quite still, but Str2 started moving quite significantly."
    section: "7.3.2"
    page: 156
    shows: "Str2 docks during a run: Str2 and bottom-bay accelerations in open loop and under controllers (a) and (b)"
    claims: [sec_7_3_2.docking_sim.free_loop_marginal, sec_7_3_2.docking_sim.nominal_str2_grows, sec_7_3_2.docking_sim.robust_calm]
  # ------------------------------------------------------------------ Appendix i
  - id: fi_gamma_scans
    notebook: A_full_information
    number: "i.1"
    thesis: ["i.1"]
    quote:
      - "The solution X_{∞} for this may be computed if the bracketed (Hamiltonian) matrix in Figure i.1 does not have any eigenvalues on the imaginary axis."
      - "For stability, the positive definite solution is used."
    section: "i.2"
    page: 167
    shows: "the Fig. i.1 Hamiltonian's distance from the imaginary axis, and the norm and smallest eigenvalue of X_∞, against γ"
    claims: [fig_i_1.free.x_inf_blows_up, fig_i_1.free.axis_condition_not_sufficient, fig_i_1.grounded.eigenvalues_reach_axis, fig_i_1.X_inf.positive_definite]
  - id: compensator_sweep
    notebook: A_full_information
    number: "i.B1"
    thesis: []
    quote:
      - "The full compensator is assembled from the FI and the OE parts."
      - "In the correct solution, however, the relation for H is different from the one generated here algebraically."
    section: "i.4"
    page: 170
    shows: "closed-loop norms of the central, the separated and the eq. (i.21) compensators against γ, and ρ(X_∞Y_∞)/γ²"
    claims: [sec_i_4.coupling_condition_matters, sec_i_4.central_achieves_gamma_above_opt, sec_i_4.variational_never_achieves_gamma]
