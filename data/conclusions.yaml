# The thesis's conclusions (Chapter 8) checked against the scorecard (issue 17).
#
# The book's "Conclusions" page (cfs_book.pages.conclusions_markdown) is generated from this file
# and the results JSON of the build.  Each statement of 8.1.1-8.1.4 is mapped to the claims that
# check it; its verdict is computed, never typed:
#   "not reproduced"  any of its claims fails;
#   "extended"        all pass, and the statement has `extends` (the book measures something the
#                     thesis did not);
#   "confirmed"       all pass.
# A statement with no claims is listed as "not checked".  Every claim id here must exist in the
# results (the build fails otherwise; tests/test_book.py checks it on the built book).
#
# Directions for further work (8.2): each with what this edition did, and the related claims.
version: 1
sections:
  - id: "8.1.1"
    title: Identification
    statements:
      - text: >-
          Closely spaced modes can be separated without the frequency resolution previously
          required, through multiple input and output channels.
        claims: [table_3_3.identified.pair_separated, fig_3_12.right_pair.max_window_error,
                 fig_3_11.wrong_pair.some_channels_fail]
      - text: The procedure is demonstrated on numerical setups (the benchmarks of 3.3).
        claims: [table_3_1.uncorrupted.freq, table_3_1.uncorrupted.damping, table_3_1.uncorrupted.gain,
                 table_3_1.corrupted.freq, table_3_2.best.max_rel_err, table_3_2.best.sensor1_mode1]
      - text: >-
          On the experimental setup -- three pairs of very closely spaced, lightly damped bending
          modes and three torsional modes between them -- excellent results are obtained.
        claims: [table_3_3.identified.freq_1, table_3_3.identified.freq_2, table_3_3.identified.freq_3,
                 table_3_3.identified.freq_4, table_3_3.identified.freq_5, table_3_3.identified.freq_6,
                 table_3_3.identified.freq_7, table_3_3.identified.freq_8, table_3_3.identified.freq_9,
                 table_3_3.identified.zeta_1, table_3_3.identified.zeta_2, table_3_3.identified.zeta_3,
                 table_3_3.identified.zeta_4, table_3_3.identified.zeta_5, table_3_3.identified.zeta_6,
                 table_3_3.identified.zeta_7, table_3_3.identified.zeta_8, table_3_3.identified.zeta_9]
      - text: >-
          The thesis's own curve-fit algorithm, run from the printed initial estimates, reaches the
          printed final column of the two-mode benchmark.
        claims: [table_3_2.final.sensor1_mode1, table_3_2.final.actuator2_mode2, table_3_2.final.freq_1,
                 table_3_2.final.freq_2]
      - text: >-
          Identified models reduce the problems of unknown amplifier gains and reversed signal
          polarity: the fit itself corrects a wrong sign.
        claims: [table_3_2.final.sensor2_sign_corrected]
      - text: Identified models, not finite-element estimates, can be used for compensator development.
        claims: [fig_7_1.stable, sec_7_2_2.implemented_stable, sec_7_2_2.all_iterations_stable]
        extends: >-
          The book also checks the identification against its own truth: modal excitation from the
          identified weights drives a single mode (Fig. 3.12), and the nominal model of Chapter 6 is
          identified again from the written measurement files.
        extra_claims: [fig_3_12.modal_excitation.mode1_purity, fig_3_12.modal_excitation.mode2_purity,
                       table_3_3.nominal_model.freq_1, sec_6_4.nominal_model.fit_error_max]

  - id: "8.1.2"
    title: Modification modeling
    statements:
      - text: >-
          Response mode synthesis extends to experimentally derived models of structures with
          noncolocated sensors and actuators.
        claims: [table_5_3.I.alpha_1.mass2_err, table_5_3.I.alpha_2.mass2_err, table_5_3.II.alpha_1.mass2_err,
                 table_5_3.II.alpha_2.mass2_err, fig_5_3.I.frf_rel_err, fig_5_3.II.frf_rel_err,
                 fig_5_4.predicted.low_freq_rel_err]
      - text: >-
          The alphas found from a mass modification do not depend on where the mass was placed,
          so one experiment per structure serves any connection point.
        claims: [table_5_3.I.alpha_1.location_diff, table_5_3.I.alpha_2.location_diff,
                 table_5_3.II.alpha_1.location_diff, table_5_3.II.alpha_2.location_diff]
      - text: >-
          By two experiments on each structure, the combined structure is predicted in an
          input/output framework (Table 5.4: the connected numerical example).
        claims: [table_5_4.predicted.omega_1_err, table_5_4.predicted.omega_2_err, table_5_4.predicted.omega_3_err,
                 table_5_4.predicted.zeta_1_err, table_5_4.predicted.zeta_2_err, table_5_4.predicted.zeta_3_err]
        extends: >-
          The thesis's real-mode models cannot carry the structures' non-proportional damping (its joined
          dampings miss by its model-form error, measured here). The book identifies complex-mode models
          (full modal damping matrices) from the same two experiments and predicts every joined damping
          within 1 %.
        extra_claims: [table_5_4.complex_mode.zeta_1_err, table_5_4.complex_mode.zeta_2_err,
                       table_5_4.complex_mode.zeta_3_err, table_5_4.model_form.zeta_2_err,
                       table_5_4.model_form.zeta_3_err]
      - text: >-
          The method works with locally controlled actuators (the CFS's proof masses): the CFS's
          mass-modification test identifies its alphas.
        claims: [sec_5_5.cfs_fit.converged, table_5_5.lss.alpha_converged, table_5_5.lss.modified_1,
                 table_5_5.lss.modified_2, fig_5_8.lss.lft_rel_err]
      - text: >-
          Two lightly damped structures with closely spaced modes, identified independently, are
          connected experimentally (Cases 1 and 2 of Str2).
        claims: [fig_5_10.case1.log_rms_error, fig_5_11.case2.log_rms_error, table_5_6.case1.mode_1_freq_err,
                 table_5_6.case2.mode_1_freq_err, table_5_5.case1.d1.modified_main]
      - text: >-
          If the experiments are properly carried out, the results are more accurate (5.7's
          suggestions for experimental improvements; Case 1 worse than Case 2 in the thesis).
        claims: [sec_5_6.ordering.case1_worse_than_case2, sec_5_6.ordering.improved_better_than_case2]
        extends: >-
          The book carries out the improved experiment the thesis only suggests (Case 3) and the
          a-posteriori improvement of Fig. 5.14, and measures them.
        extra_claims: [sec_5_7.ordering.case3_best, sec_5_7.case3.log_rms_error, fig_5_14.improved.log_rms_error]

  - id: "8.1.3"
    title: Active control
    statements:
      - text: >-
          Modal responses of several closely spaced modes are practically removed by the
          multivariable H-infinity / mu controller (10:1 on the first five modes).
        claims: [fig_7_1.peak_reduction.mode_1, fig_7_1.peak_reduction.mode_2, fig_7_1.peak_reduction.mode_3,
                 fig_7_1.peak_reduction.mode_4, fig_7_1.peak_reduction.mode_5, fig_7_1.peak_reduction.min_first5]
      - text: >-
          Transmission zeros are bypassed: the closed loop approaches the rigid-body (double
          differentiator) response.
        claims: [sec_7_2_3.double_differentiator.rms_db_closed, sec_7_2_3.shortfall_within_rigid_body_line]
      - text: >-
          Actuators that act through load paths (voice coils) are more effective than inertial
          proof-mass actuators.
        claims: [fig_7_5.linear.stable, fig_7_5.less_than_voice_coils, fig_7_5.stiction_small_disturbance]
      - text: >-
          The excellent control results validate the curve-fit model, and the ad hoc uncertainty
          descriptions were adequate.
        claims: [fig_7_1.stable, sec_6_5_6.robust_stability_mu_peak, sec_6_3_4.dk_improves_on_iteration_1]
        extends: >-
          The book checks the mu bounds and the grid (upper/lower bound gap, coarse vs fine grid) and
          the implementation chain (reduction, discretisation, delay), which the thesis does not report.
        extra_claims: [sec_6_5.bounds_gap_max, sec_6_5_4.coarse_not_above_fine, sec_7_2_2.implemented_stable]

  - id: "8.1.4"
    title: Active control of a modified structure
    statements:
      - text: >-
          A structure with a well-modeled uncertainty -- a structure to be attached to it -- is
          unstable under control without proper modification modeling (the nominal controller
          loses the docked structure, "the tail wagging the dog").
        claims: [fig_7_11.docked.stable, fig_7_11.docked.str2_mode_unstable, sec_7_3_2.docking_sim.nominal_str2_grows,
                 sec_7_3_2.docking_map.nominal_unstable_plausible]
        extends: >-
          The book maps the nominal controller over Str2's orientation, stiffness, damping and mass and
          over the performance level, and explains each verdict by the loop's gain and phase at the
          Str2 mode (modal loop gain, root locus over the loop gain).
        extra_claims: [sec_7_3_2.docking_map.nominal_unstable_fraction,
                       sec_7_3_2.docking_map.any_nominal_level_unstable,
                       sec_7_3_2.docking_mechanism.first_order_sign]
      - text: The same structure has excellent controlled behavior when the modification is modeled correctly.
        claims: [fig_7_12.docked.stable, fig_7_12.docked.better_than_nominal, fig_7_12.mu_peak,
                 fig_7_12.nominal_level_robust, sec_7_3_2.docking_map.robust_stable_at_modelled_orientation,
                 sec_7_3_2.docking_sim.robust_calm]
        extends: >-
          Design (b) by the thesis's procedure (performance level lowered until mu <= 1), and the
          robust controller over the docking map, orientations its docking block does not contain included.
        extra_claims: [fig_7_12.level_for_mu_1, sec_7_3_2.docking_map.robust_stable_everywhere,
                       sec_7_3_2.docking_sim.agrees_with_frequency_domain]
      - text: >-
          The LFT framework gives a method for uncertainty modeling of a structural modification
          (the docking family of 7.3.1 contains the original and the docked plant).
        claims: [sec_7_3_1.delta_plus1_is_original, sec_7_3_1.delta_minus1_is_docked]
        extends: >-
          The book adds a real-parameter (mixed mu) version of the docking block and a docking map
          over Str2's parameters.
        extra_claims: [sec_7_3_2.mixed_mu_not_above_complex, sec_7_3_2.real_block_design.docked.stable,
                       fig_7_11.docked_sensitivity.covers_thesis_mode]

further_work:
  - text: >-
      How MIMO multivariable control works for tracking problems with structural systems (responses
      above the first harmonic, the accepted SISO limit).
    done: >-
      Not studied.  The closest evidence is the vibration-reduction result: the closed loop
      approaches the rigid-body response line over the controlled band.
    claims: [sec_7_2_3.double_differentiator.rms_db_closed]
  - text: >-
      The structural modeling method as a tool for H-infinity-optimal structural modification and
      combined control-structure optimization.
    done: >-
      Not done as an optimization.  The book evaluates one controller on mass-modified structures
      (Fig. 7.10), the building block such an optimization would repeat.
    claims: [fig_7_10.mass_0g.stable, fig_7_10.mass_953g.stable, fig_7_10.mass_lowers_high_freq_response]
  - text: >-
      Extend the LFT framework to input-output nonlinear systems such as structures whose sensors
      sense the radial accelerations of torsion.
    done: >-
      Not extended.  The restriction is enforced: the assembly code refuses a sensor that violates
      condition (ii) of 4.4.1, and the truth's sensors honour it (see the errata on the sensor
      angles).
    claims: [sec_4_4.condition_ii.violation_refused]
