# Errata of the thesis: the misprints and contradictions this edition found (issue 17).
#
# The book's errata page (cfs_book.pages.errata_markdown) is generated from this file and the
# results JSON of the build: for each entry it shows the claims named under `claims` with their
# computed value, the thesis's printed value (from the claim record, never typed here) and
# pass/fail, each linked to the notebook cell that computed it.  A claim id named here that no
# notebook records fails the book build (and tests/test_book.py).
#
# Each entry:
#   id          unique slug (letters, digits, '-'), the entry's anchor on the page
#   title       one line
#   where       where in the thesis: {section, items: [tables, figures, equations]}
#   printed     what the thesis prints or says (in words; printed numbers are shown from the claims)
#   finding     why it is taken to be wrong (or which reading is taken, for a contradiction)
#   book_uses   what this edition uses instead
#   discussed   where the code discusses it (module, function or notebook)
#   claims      the computed evidence: claim ids
#   calibration_targets  optional: ids in data/calibration_targets.yaml that record the same fact
version: 1
errata:
  - id: table-5-2-omega-2
    title: "Table 5.2: the second frequency of each modified structure"
    where: {section: "5.4", items: ["Table 5.2"]}
    printed: >-
      The second natural frequency of Structure I and of Structure II after the mass addition, in
      both the "theory" and the "LFT" columns.
    finding: >-
      Both printed values disagree with the theory they are said to equal, while every damping
      ratio of the same table agrees to all printed digits.  Rebuilding each structure with the added
      mass and solving the undamped eigenproblem K v = omega^2 M v gives the values computed here;
      for Structure I the printed number has two digits transposed.
    book_uses: >-
      The computed frequencies; each claim is marked "thesis typo" and passes against the
      independent eigenvalue reference, while its rel. diff still shows the distance from the print.
    discussed: ["notebooks/src/05a_sdm_coupling.py (Table 5.2 section, TYPO_NOTE)"]
    claims: [table_5_2.I.theory.omega_2, table_5_2.I.lft.omega_2, table_5_2.II.theory.omega_2,
             table_5_2.II.lft.omega_2, table_5_2.I.theory.zeta_2, table_5_2.II.theory.zeta_2]

  - id: eq-4-3-sign
    title: "Eq. (4.3): the sign of the coupling terms of the series SDM chain"
    where: {section: "4.3", items: ["eq. (4.3)", "Figs. 4.4-4.5"]}
    printed: >-
      The right-hand side of the second equation of motion carries -k_2 x_1 - d_2 x_1'.
    finding: >-
      The spring and damper between masses 1 and 2 pull mass 2 towards mass 1: eq. (4.2) gives
      +k_2 x_1 + d_2 x_1'.  With the printed sign the chain is not the structure of Fig. 4.4.
    book_uses: >-
      The sign that follows from eq. (4.2); the series LFT of Fig. 4.5 then equals the equations of
      motion to machine precision.
    discussed: ["cfs_support.assembly.series_sdm_lft (docstring)"]
    claims: [fig_4_5.series_lft.frf_max_rel_err, fig_4_5.series_lft.pole_max_rel_err]

  - id: figs-4-11-4-13-signs
    title: "Figs. 4.11-4.13: signs and indices of the connection formulas"
    where: {section: "4.4.3", items: ["Fig. 4.11", "Fig. 4.12", "Fig. 4.13"]}
    printed: >-
      Fig. 4.13 (state-space connection) prints a minus sign on every entry that couples the two
      structures or carries f2/f3; Fig. 4.12's z3 row starts with K21 where K11 belongs, and carries
      a stray '*'; Fig. 4.11's (z2, f3) and (z2, f4) entries print P12.
    finding: >-
      Derived from the constraint equations with Q = (D22 + H11)^-1, the coupling entries are '+'
      (e.g. z2/f3 = D22 Q H11 > 0 at high frequency for two masses), z3 = z2 requires K11, and the
      Fig. 4.11 entries are -P22 R1 B^-1 R2* K11 and -P22 R1 B^-1 R2* K12.
    book_uses: >-
      The derived formulas; the connected model equals a direct M, D, K assembly to machine
      precision, and so does the LFT form of eq. (4.12).
    discussed: ["cfs_support.assembly.connect (docstring, 'Differences from the printed figures')",
                "notebooks/src/04_lft_modification.py"]
    claims: [fig_4_13.connect.frf_max_rel_err, fig_4_13.connect.pole_max_rel_err,
             eq_4_12.connect_lft.frf_max_rel_err]

  - id: fig-5-1-index
    title: "Fig. 5.1: a repeated index in the mass-modification LFT"
    where: {section: "5.2", items: ["Fig. 5.1"]}
    printed: >-
      T_mod = T_ij + [T_ix T_iy] (-m I) (I - T_xx (-m I))^-1 [T_yj; T_yj].
    finding: >-
      The last factor must be [T_xj; T_yj]: the rows of the modification's input are the
      transfer functions from input j to both modified coordinates.
    book_uses: >-
      [T_xj; T_yj]; the mass addition then equals the rebuilt chain on every realisation.
    discussed: ["cfs_support.assembly.add_mass (Notes)"]
    claims: [table_5_2.I.lft.frf_max_rel_err, table_5_2.II.lft.frf_max_rel_err]

  - id: docking-delta-sign
    title: "7.3.1: which delta is the original plant, and the signs of Figs. 7.8-7.9"
    where: {section: "7.3.1", items: ["Fig. 7.7", "Fig. 7.8", "Fig. 7.9"]}
    printed: >-
      The text says both "When delta = -1, the resulting transfer function gives the original
      plant P" and "delta = -1 generates the attached system F_l(P, -K^-1)".  Fig. 7.8 prints
      -P12 S^-1 in its (1,2) block; Fig. 7.9 prints its whole Delta-input column with a minus sign
      and D12 in the (z, xk) entry.
    finding: >-
      With the map of Fig. 7.7, delta_hat = (1 - delta)/2, delta = +1 gives the original plant P11
      and delta = -1 the docked structure.  The (1,2) block of Fig. 7.8 is +P12 S^-1 (with the
      printed sign the family is not the docking family); Fig. 7.9's printed column is the
      delta -> -delta variant, and the (z, xk) entry is -1/2 D22 Q G (D12 has the wrong dimensions).
    book_uses: >-
      delta = +1 original, delta = -1 docked (cfs_support.docking's default convention, "fig7.7");
      convention="fig7.9" builds the printed variant.  Both ends are checked on the identified CFS and
      Str2 models.
    discussed: ["cfs_support.docking (module docstring, 'Which delta is which')"]
    claims: [sec_7_3_1.delta_plus1_is_original, sec_7_3_1.delta_minus1_is_docked]

  - id: case-1-excitation
    title: "5.5-5.6: where Case 1 was excited"
    where: {section: "5.5.2, 5.5.3, 5.6.1", items: ["Case 1 of Str2"]}
    printed: >-
      5.5.2: Case 1 "used a flexure with o-ring stock and excitations at mass #2"; 5.6.1: "Case 1,
      which used the soft flexure and excitation at mass #1".
    finding: >-
      5.5.3 puts Case 1's 0.614 kg modification mass at mass #1 and says that in both Str2 cases the
      actuator and the attachment locations were different (a colocated mass is cancelled by the
      displacement-tracking loop).  So two statements and the procedure say mass #2; 5.6.1's
      "mass #1" contradicts them.
    book_uses: >-
      Excitation at mass #2 and the modification mass at mass #1 (the Str2 truth's case parameters).
      Chapter 5b runs both readings on the thesis's Case-1 fixture (str2 `exciter_at`, 1 or 2) and
      computes the consequence of each: the prediction error of the joined system and the share of
      Table 5.6's Case-1 modes reproduced.
    discussed: ["cfs_support.truth.str2 (case parameters, note of case 1; case_spec exciter_at)", "data/str2_truth.json",
                "notebooks 05b_connection_cases: 'Where was Case 1 excited? Both readings of the thesis'"]
    claims: [fig_5_6.case1.d1.rel_error, table_5_5.case1.d1.original_main, table_5_5.case1.d1.modified_main,
             fig_5_10.case1.log_rms_error, sec_5_6_1.excitation_mass2.log_rms_error,
             sec_5_6_1.excitation_mass1.log_rms_error, sec_5_6_1.excitation_mass2.table_5_6_within_10pct,
             sec_5_6_1.excitation_mass1.table_5_6_within_10pct]

  - id: table-3-2-damping
    title: "Table 3.2: percent or fraction of critical damping"
    where: {section: "3.3.2", items: ["Table 3.2"]}
    printed: >-
      The damping row is headed "Damping (%)" and reads 0.010 (exact), 0.100 (initial) and
      0.011 / 0.010 (final).
    finding: >-
      Read literally these are percent (zeta = 1e-4), and the thesis's own algorithm run from the
      printed initial estimates then stalls at once; read as fractions of critical (zeta = 1 %) it
      ends near the thesis's final column.  The header's "(%)" is taken to be the misprint.
    book_uses: >-
      The fraction reading by default (cfs_support.benchmark_problems.benchmark_problem; both
      readings are available); the printed numbers are kept as damping_printed.
    discussed: ["cfs_support.benchmark_problems.thesis_benchmarks (Notes)", "notebooks/src/03_identification.py"]
    claims: [table_3_2.best.sensor1_mode1, table_3_2.final.freq_1, table_3_2.final.freq_2,
             table_3_2.final.actuator2_mode2, table_3_2.final.sensor2_sign_corrected]

  - id: sensor-angles
    title: "3.4.3: the accelerometer angles"
    where: {section: "3.4.3", items: ["accelerometers 1-6"]}
    printed: >-
      The accelerometers sit on platforms 2 and 3 "half way between the longerons" and "are oriented
      to be along one structure axis and at +-45 degrees to this axis".
    finding: >-
      At the mid-point of a side of an equilateral triangle an axis at +-45 degrees is not
      perpendicular to the sensor's radius, so it would sense the radial (centripetal) acceleration
      of torsion (eq. 4.9) -- the nonlinearity that condition (ii) of 4.4.1 excludes and that 8.2
      names as the assembly method's main restriction.  Along the sides the axes are at 0 and
      +-60 degrees to the structure axis.
    book_uses: >-
      Axes along the sides (0 and +-60 degrees), honouring condition (ii); the calibration target
      records this as a known deviation.  The assembly code refuses a sensor that violates (ii).
    discussed: ["cfs_support.truth.cfs (module docstring, Sensors)", "data/calibration_targets.yaml (cfs.sensor_axes)"]
    claims: [sec_3_4_3.truth.sensor_axis_angle, sec_3_4_3.truth.condition_ii_residual,
             sec_4_4.condition_ii.violation_refused]
    calibration_targets: [cfs.sensor_axes]

  - id: fig-i-3-sign
    title: "Appendix i: the sign of Fig. i.3 and the missing term of (i.21)"
    where: {section: "Appendix i.3", items: ["Fig. i.3", "eq. (i.21)"]}
    printed: >-
      Fig. i.3's lower-left block is +(C1^T C1 - C2^T C2); eq. (i.21) lacks a term.
    finding: >-
      With the convention of Fig. i.1 the block must be -(C1^T C1 - C2^T C2); the printed
      Hamiltonian does not give Y_inf, and (i.21) as derived equals minus the missing term at
      Y = inv(Y_inf).  The compensator built from the printed equations never achieves gamma.
    book_uses: >-
      The sign that follows from (i.21) and the complete equation; the result matches [DGK] and
      SLICOT.
    discussed: ["notebooks/src/A_full_information.py (Fig. i.3 section)", "cfs_support.fullinfo"]
    claims: [fig_i_3.as_printed.fails, sec_i_3.missing_term.identity_rel_err,
             sec_i_3.variational_compensator.fails, fig_i_3.Y_inf.rel_err]
