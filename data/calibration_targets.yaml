# Calibration targets of the truth simulators (issue 14 groundwork).
#
# Every independent physical fact the thesis gives about the CFS and Str2 hardware, each with
# its source in the thesis (section / table / page of the printed thesis), the thesis's value
# (a TARGET, not an output), its unit and a tolerance.  cfs_support.truth.calibration evaluates
# the truth on every target and fits declared truth parameters to them.
#
# Each target:
#   id          unique name
#   quantity    what it is, in words
#   source      where the thesis gives it
#   value       the thesis's number (kind "value"); [numerator, denominator] of two thesis numbers
#               (kind "ratio"); [low, high] (kind "interval"); a label (kind "label")
#   unit        SI unit ("1" for dimensionless)
#   tolerance   {rel: r} or {abs: a}: how well the thesis states it ("about" -> 5-10 %;
#               identified frequencies -> 0.5 %, the spread between Tables 3.3 and 5.5)
#   evaluator   {name: <evaluator>, ...arguments}: how the truth's value is computed
#               (see cfs_support.truth.calibration.EVALUATORS)
#   scored_by   claim ids of the book that compare the same quantity with the thesis: once this
#               is a calibration target those claims are checks of the calibration, not predictions
#   note        optional
#
# OUTCOMES (at the end) are results of the thesis that the book must PREDICT; they are never
# targets.  cfs_support.truth.calibration.load_targets refuses a target whose source or
# scored_by claims match an outcome.
version: 1
assumptions:
  aluminium_density: {value: 2700.0, unit: kg/m^3, note: "plates of 3.4 (the thesis gives no density)"}

targets:
  # --- CFS hardware, 3.4 (p. 52-56) ---------------------------------------------------------
  - id: cfs.height
    quantity: total height of the truss
    source: {section: "3.4", page: 52}
    value: 2.32
    unit: m
    tolerance: {abs: 0.005}
    evaluator: {name: cfs.height}
  - id: cfs.side
    quantity: side of the equilateral triangular cross-section
    source: {section: "3.4", page: 52}
    value: 0.4064
    unit: m
    tolerance: {abs: 0.001}
    evaluator: {name: cfs.side}
  - id: cfs.n_bays
    quantity: number of bays
    source: {section: "3.4", page: 52}
    value: 3
    unit: "1"
    tolerance: {abs: 0}
    evaluator: {name: cfs.n_bays}
  - id: cfs.plate1_thickness
    quantity: thickness of platform 1 (solid aluminium plate, 3/8 in)
    source: {section: "3.4", page: 52}
    value: 0.00953
    unit: m
    tolerance: {rel: 0.02}
    evaluator: {name: cfs.plate_thickness, plate: 1}
  - id: cfs.plate2_thickness
    quantity: thickness of platform 2 (1/4 in, triangle cut out)
    source: {section: "3.4", page: 52}
    value: 0.0064
    unit: m
    tolerance: {rel: 0.02}
    evaluator: {name: cfs.plate_thickness, plate: 2}
  - id: cfs.plate3_thickness
    quantity: thickness of platform 3 (1/4 in, triangle cut out)
    source: {section: "3.4", page: 52}
    value: 0.0064
    unit: m
    tolerance: {rel: 0.02}
    evaluator: {name: cfs.plate_thickness, plate: 3}
  - id: cfs.plate2_cutout
    quantity: side of the triangle cut out of platforms 2 and 3 (14 in)
    source: {section: "3.4", page: 52}
    value: 0.3556
    unit: m
    tolerance: {rel: 0.01}
    evaluator: {name: cfs.plate_cutout, plate: 2}
  - id: cfs.total_mass
    quantity: mass of the primary structure ("approximately 7.78 kg")
    source: {section: "5.5.1", page: 93}
    value: 7.78
    unit: kg
    tolerance: {rel: 0.02}
    evaluator: {name: cfs.total_mass}
  - id: cfs.gravity
    quantity: the truss hangs from the ceiling plate (3.4), so gravity loads every bay in tension
    source: {section: "3.4", page: 52}
    value: 9.81
    unit: m/s^2
    tolerance: {abs: 0.01}
    evaluator: {name: cfs.gravity}
    note: "the hanging suspension: bay k carries the weight below it; the truth's K includes T_k/L"
  - id: cfs.sensor_axes
    quantity: accelerometer axes "along one structure axis and at +-45 deg to this axis"
    source: {section: "3.4.3", page: 56}
    value: 45.0
    unit: deg
    tolerance: {abs: 1.0}
    evaluator: {name: cfs.sensor_axis_angle}
    note: "known deviation: the truth puts the axes at 0/+-60 deg to honour condition (ii) of 4.4.1 at a mid-side"
  - id: cfs.sensor_platforms
    quantity: accelerometers 1-3 on platform 2, 4-6 on platform 3, half way between the longerons
    source: {section: "3.4.3", page: 56}
    value: "2,2,2,3,3,3"
    unit: "1"
    kind: label
    tolerance: {abs: 0}
    evaluator: {name: cfs.sensor_platforms}
  - id: cfs.pm_bandwidth
    quantity: proof-mass actuators' effective bandwidth ("approximately 5 Hz")
    source: {section: "3.4.2", page: 55}
    value: 5.0
    unit: Hz
    tolerance: {rel: 0.2}
    evaluator: {name: cfs.pm_pole_hz}
  - id: cfs.pm_pole_between_modes_8_9
    quantity: a proof-mass loop pole lies between modes 8 and 9 (the 90 deg phase shift)
    source: {section: "3.5.2", page: 58}
    value: [24.88, 39.99]
    unit: rad/s
    kind: interval
    tolerance: {abs: 0}
    evaluator: {name: cfs.pm_pole_rad}

  # --- Table 3.3 (p. 61): identified "Experimental" frequencies, dampings, shapes -------------
  - {id: cfs.table_3_3.freq_1, quantity: mode 1 frequency, source: {table: "3.3", page: 61}, value: 5.557, unit: rad/s, tolerance: {rel: 0.005}, evaluator: {name: cfs.omega, mode: 1}, scored_by: [table_3_3.identified.freq_1]}
  - {id: cfs.table_3_3.freq_2, quantity: mode 2 frequency, source: {table: "3.3", page: 61}, value: 5.602, unit: rad/s, tolerance: {rel: 0.005}, evaluator: {name: cfs.omega, mode: 2}, scored_by: [table_3_3.identified.freq_2]}
  - {id: cfs.table_3_3.freq_3, quantity: mode 3 frequency, source: {table: "3.3", page: 61}, value: 10.2577, unit: rad/s, tolerance: {rel: 0.005}, evaluator: {name: cfs.omega, mode: 3}, scored_by: [table_3_3.identified.freq_3]}
  - {id: cfs.table_3_3.freq_4, quantity: mode 4 frequency, source: {table: "3.3", page: 61}, value: 14.04, unit: rad/s, tolerance: {rel: 0.005}, evaluator: {name: cfs.omega, mode: 4}, scored_by: [table_3_3.identified.freq_4]}
  - {id: cfs.table_3_3.freq_5, quantity: mode 5 frequency, source: {table: "3.3", page: 61}, value: 14.50, unit: rad/s, tolerance: {rel: 0.005}, evaluator: {name: cfs.omega, mode: 5}, scored_by: [table_3_3.identified.freq_5]}
  - {id: cfs.table_3_3.freq_6, quantity: mode 6 frequency, source: {table: "3.3", page: 61}, value: 22.81, unit: rad/s, tolerance: {rel: 0.005}, evaluator: {name: cfs.omega, mode: 6}, scored_by: [table_3_3.identified.freq_6]}
  - {id: cfs.table_3_3.freq_7, quantity: mode 7 frequency, source: {table: "3.3", page: 61}, value: 24.75, unit: rad/s, tolerance: {rel: 0.005}, evaluator: {name: cfs.omega, mode: 7}, scored_by: [table_3_3.identified.freq_7]}
  - {id: cfs.table_3_3.freq_8, quantity: mode 8 frequency, source: {table: "3.3", page: 61}, value: 24.88, unit: rad/s, tolerance: {rel: 0.005}, evaluator: {name: cfs.omega, mode: 8}, scored_by: [table_3_3.identified.freq_8]}
  - {id: cfs.table_3_3.freq_9, quantity: mode 9 frequency, source: {table: "3.3", page: 61}, value: 39.99, unit: rad/s, tolerance: {rel: 0.005}, evaluator: {name: cfs.omega, mode: 9}, scored_by: [table_3_3.identified.freq_9]}
  - {id: cfs.table_3_3.zeta_1, quantity: mode 1 damping, source: {table: "3.3", page: 61}, value: 0.0118, unit: "1", tolerance: {rel: 0.1}, evaluator: {name: cfs.zeta, mode: 1}, scored_by: [table_3_3.identified.zeta_1]}
  - {id: cfs.table_3_3.zeta_2, quantity: mode 2 damping, source: {table: "3.3", page: 61}, value: 0.0107, unit: "1", tolerance: {rel: 0.1}, evaluator: {name: cfs.zeta, mode: 2}, scored_by: [table_3_3.identified.zeta_2]}
  - {id: cfs.table_3_3.zeta_3, quantity: mode 3 damping, source: {table: "3.3", page: 61}, value: 0.0111, unit: "1", tolerance: {rel: 0.1}, evaluator: {name: cfs.zeta, mode: 3}, scored_by: [table_3_3.identified.zeta_3]}
  - {id: cfs.table_3_3.zeta_4, quantity: mode 4 damping, source: {table: "3.3", page: 61}, value: 0.0190, unit: "1", tolerance: {rel: 0.1}, evaluator: {name: cfs.zeta, mode: 4}, scored_by: [table_3_3.identified.zeta_4]}
  - {id: cfs.table_3_3.zeta_5, quantity: mode 5 damping, source: {table: "3.3", page: 61}, value: 0.0190, unit: "1", tolerance: {rel: 0.1}, evaluator: {name: cfs.zeta, mode: 5}, scored_by: [table_3_3.identified.zeta_5]}
  - {id: cfs.table_3_3.zeta_6, quantity: mode 6 damping, source: {table: "3.3", page: 61}, value: 0.0186, unit: "1", tolerance: {rel: 0.1}, evaluator: {name: cfs.zeta, mode: 6}, scored_by: [table_3_3.identified.zeta_6]}
  - {id: cfs.table_3_3.zeta_7, quantity: mode 7 damping, source: {table: "3.3", page: 61}, value: 0.0132, unit: "1", tolerance: {rel: 0.1}, evaluator: {name: cfs.zeta, mode: 7}, scored_by: [table_3_3.identified.zeta_7]}
  - {id: cfs.table_3_3.zeta_8, quantity: mode 8 damping, source: {table: "3.3", page: 61}, value: 0.0135, unit: "1", tolerance: {rel: 0.1}, evaluator: {name: cfs.zeta, mode: 8}, scored_by: [table_3_3.identified.zeta_8]}
  - {id: cfs.table_3_3.zeta_9, quantity: mode 9 damping, source: {table: "3.3", page: 61}, value: 0.0151, unit: "1", tolerance: {rel: 0.1}, evaluator: {name: cfs.zeta, mode: 9}, scored_by: [table_3_3.identified.zeta_9]}
  - {id: cfs.table_3_3.shape_1, quantity: mode 1 shape, source: {table: "3.3", page: 61}, value: bending, unit: "1", kind: label, tolerance: {abs: 0}, evaluator: {name: cfs.shape, mode: 1}}
  - {id: cfs.table_3_3.shape_2, quantity: mode 2 shape, source: {table: "3.3", page: 61}, value: bending, unit: "1", kind: label, tolerance: {abs: 0}, evaluator: {name: cfs.shape, mode: 2}}
  - {id: cfs.table_3_3.shape_3, quantity: mode 3 shape, source: {table: "3.3", page: 61}, value: torsion, unit: "1", kind: label, tolerance: {abs: 0}, evaluator: {name: cfs.shape, mode: 3}}
  - {id: cfs.table_3_3.shape_4, quantity: mode 4 shape, source: {table: "3.3", page: 61}, value: bending, unit: "1", kind: label, tolerance: {abs: 0}, evaluator: {name: cfs.shape, mode: 4}}
  - {id: cfs.table_3_3.shape_5, quantity: mode 5 shape, source: {table: "3.3", page: 61}, value: bending, unit: "1", kind: label, tolerance: {abs: 0}, evaluator: {name: cfs.shape, mode: 5}}
  - {id: cfs.table_3_3.shape_6, quantity: mode 6 shape, source: {table: "3.3", page: 61}, value: torsion, unit: "1", kind: label, tolerance: {abs: 0}, evaluator: {name: cfs.shape, mode: 6}}
  - {id: cfs.table_3_3.shape_7, quantity: mode 7 shape, source: {table: "3.3", page: 61}, value: bending, unit: "1", kind: label, tolerance: {abs: 0}, evaluator: {name: cfs.shape, mode: 7}}
  - {id: cfs.table_3_3.shape_8, quantity: mode 8 shape, source: {table: "3.3", page: 61}, value: bending, unit: "1", kind: label, tolerance: {abs: 0}, evaluator: {name: cfs.shape, mode: 8}}
  - {id: cfs.table_3_3.shape_9, quantity: mode 9 shape, source: {table: "3.3", page: 61}, value: torsion, unit: "1", kind: label, tolerance: {abs: 0}, evaluator: {name: cfs.shape, mode: 9}}

  # --- Table 5.5 (p. 100): 0.953 kg at the bottom-plate centre (5.5.3), modified / original --
  # Ratios of the two columns of one identification, so the truth's own Table 3.3 error does
  # not enter; the tolerance (0.3 %) is the thesis's 4-digit precision plus the partial
  # identification's scatter.  Six of nine ratios exceed 1: a pure mass addition cannot do that.
  # The truth evaluates them on the hanging truss (the mass's weight in the bay tensions,
  # cfs.build_mdk(gravity_stiffening=True), the default).  They are missed for a reason computed by
  # calibration.mass_modification_bound: Table 5.5's change of sum 1/omega^2 is below the least
  # change any pure mass can make to a structure of the CFS's moving mass (a trace sum rule).
  - {id: cfs.table_5_5.ratio_1, quantity: mode 1 modified/original, source: {table: "5.5", section: "5.5.3", page: 100}, value: [5.203, 5.558], kind: ratio, unit: "1", tolerance: {abs: 0.003}, evaluator: {name: cfs.massmod_ratio, mode: 1, mass: 0.953}, scored_by: [table_5_5.lss.modified_1]}
  - {id: cfs.table_5_5.ratio_2, quantity: mode 2 modified/original, source: {table: "5.5", section: "5.5.3", page: 100}, value: [5.278, 5.607], kind: ratio, unit: "1", tolerance: {abs: 0.003}, evaluator: {name: cfs.massmod_ratio, mode: 2, mass: 0.953}, scored_by: [table_5_5.lss.modified_2]}
  - {id: cfs.table_5_5.ratio_3, quantity: mode 3 modified/original, source: {table: "5.5", section: "5.5.3", page: 100}, value: [10.301, 10.267], kind: ratio, unit: "1", tolerance: {abs: 0.003}, evaluator: {name: cfs.massmod_ratio, mode: 3, mass: 0.953}, scored_by: [table_5_5.lss.modified_3]}
  - {id: cfs.table_5_5.ratio_4, quantity: mode 4 modified/original, source: {table: "5.5", section: "5.5.3", page: 100}, value: [14.023, 13.972], kind: ratio, unit: "1", tolerance: {abs: 0.003}, evaluator: {name: cfs.massmod_ratio, mode: 4, mass: 0.953}, scored_by: [table_5_5.lss.modified_4]}
  - {id: cfs.table_5_5.ratio_5, quantity: mode 5 modified/original, source: {table: "5.5", section: "5.5.3", page: 100}, value: [14.478, 14.488], kind: ratio, unit: "1", tolerance: {abs: 0.003}, evaluator: {name: cfs.massmod_ratio, mode: 5, mass: 0.953}, scored_by: [table_5_5.lss.modified_5]}
  - {id: cfs.table_5_5.ratio_6, quantity: mode 6 modified/original, source: {table: "5.5", section: "5.5.3", page: 100}, value: [22.965, 22.777], kind: ratio, unit: "1", tolerance: {abs: 0.003}, evaluator: {name: cfs.massmod_ratio, mode: 6, mass: 0.953}, scored_by: [table_5_5.lss.modified_6]}
  - {id: cfs.table_5_5.ratio_7, quantity: mode 7 modified/original, source: {table: "5.5", section: "5.5.3", page: 100}, value: [24.810, 24.766], kind: ratio, unit: "1", tolerance: {abs: 0.003}, evaluator: {name: cfs.massmod_ratio, mode: 7, mass: 0.953}, scored_by: [table_5_5.lss.modified_7]}
  - {id: cfs.table_5_5.ratio_8, quantity: mode 8 modified/original, source: {table: "5.5", section: "5.5.3", page: 100}, value: [24.875, 24.868], kind: ratio, unit: "1", tolerance: {abs: 0.003}, evaluator: {name: cfs.massmod_ratio, mode: 8, mass: 0.953}, scored_by: [table_5_5.lss.modified_8]}
  - {id: cfs.table_5_5.ratio_9, quantity: mode 9 modified/original, source: {table: "5.5", section: "5.5.3", page: 100}, value: [40.133, 39.878], kind: ratio, unit: "1", tolerance: {abs: 0.003}, evaluator: {name: cfs.massmod_ratio, mode: 9, mass: 0.953}, scored_by: [table_5_5.lss.modified_9]}

  # --- Str2, 5.5.1-5.5.3 (p. 93-100) ----------------------------------------------------------
  - id: str2.total_mass
    quantity: total mass of Str2
    source: {section: "5.5.1", page: 93}
    value: 1.48
    unit: kg
    tolerance: {rel: 0.02}
    evaluator: {name: str2.total_mass}
  - id: str2.length
    quantity: overall length of Str2 ("about 0.38 m")
    source: {section: "5.5.1", page: 93}
    value: 0.38
    unit: m
    tolerance: {rel: 0.05}
    evaluator: {name: str2.length}
  - id: str2.mass_ratio
    quantity: Str2's mass relative to the primary structure's ("about 19 %")
    source: {section: "5.5.1", page: 93}
    value: 0.19
    unit: "1"
    tolerance: {abs: 0.01}
    evaluator: {name: str2.mass_ratio}
  - id: str2.accelerometer_mass
    quantity: mass of each Str2 accelerometer
    source: {section: "5.5.2", page: 94}
    value: 0.010
    unit: kg
    tolerance: {rel: 0.1}
    evaluator: {name: str2.accelerometer_mass}
  - id: str2.clamped_flexible_mode
    quantity: x-direction flexible mode, hanging with the upper mass clamped ("about 12 rad/sec")
    source: {section: "5.5.1", page: 93}
    value: 12.0
    unit: rad/s
    tolerance: {rel: 0.1}
    evaluator: {name: str2.clamped_mode, direction: 1}
  - id: str2.dir2_rigid_in_band
    quantity: number of direction-2 flexible modes in 5-40 rad/s, upper mass clamped ("only rigid body motions")
    source: {section: "5.5.1", page: 93}
    value: 0
    unit: "1"
    tolerance: {abs: 0}
    evaluator: {name: str2.clamped_modes_in_band, direction: 2, band: [5.0, 40.0]}
  # Table 5.5 (p. 100): Str2 in its fixtures (identified; fixture-dependent, rough: 10 %)
  # Case 1's two very low modes (Table 5.5; Table 5.6's "original" 0.084 / 0.113): below the 0.1 Hz
  # (0.63 rad/s) start of the chirp ("*Not enough data at low frequencies to fully identify"), hence the
  # wide tolerance.  Assigned 0.113 to direction 1 and 0.085 to direction 2 (the thesis does not say).
  - {id: str2.table_5_5.case1.low_d1, quantity: "Case 1 very low (suspension) mode, direction 1", source: {table: "5.5", section: "5.5.2", page: 100}, value: 0.113, unit: rad/s, tolerance: {rel: 0.25}, evaluator: {name: str2.case_mode, case: 1, direction: 1, modification_mass: 0.0, fixture: thesis, band: [0.02, 0.6]}}
  - {id: str2.table_5_5.case1.low_d2, quantity: "Case 1 very low (suspension) mode, direction 2", source: {table: "5.5", section: "5.5.2", page: 100}, value: 0.085, unit: rad/s, tolerance: {rel: 0.25}, evaluator: {name: str2.case_mode, case: 1, direction: 2, modification_mass: 0.0, fixture: thesis, band: [0.02, 0.6]}}
  - {id: str2.table_5_5.case1.pendulum, quantity: "Case 1 pendulum mode (both directions)", source: {table: "5.5", page: 100}, value: 8.347, unit: rad/s, tolerance: {rel: 0.1}, evaluator: {name: str2.case_mode, case: 1, direction: 1, modification_mass: 0.0, fixture: thesis, band: [5.0, 12.0]}, scored_by: [table_5_5.case1.d1.original_main]}
  - {id: str2.table_5_5.case1.pendulum_modified, quantity: "Case 1 pendulum mode with 0.614 kg at mass #1", source: {table: "5.5", page: 100}, value: 6.600, unit: rad/s, tolerance: {rel: 0.1}, evaluator: {name: str2.case_mode, case: 1, direction: 1, modification_mass: 0.614, fixture: thesis, band: [5.0, 12.0]}, scored_by: [table_5_5.case1.d1.modified_main]}
  - {id: str2.table_5_5.case2.d1.flexible, quantity: "Case 2 direction-1 flexible mode", source: {table: "5.5", page: 100}, value: 10.637, unit: rad/s, tolerance: {rel: 0.1}, evaluator: {name: str2.case_mode, case: 2, direction: 1, modification_mass: 0.0, fixture: thesis, band: [8.0, 14.0]}, scored_by: [table_5_5.case2.d1.original_main]}
  - {id: str2.table_5_5.case2.d1.flexible_modified, quantity: "Case 2 direction-1 flexible mode with 0.614 kg at mass #2", source: {table: "5.5", page: 100}, value: 8.969, unit: rad/s, tolerance: {rel: 0.1}, evaluator: {name: str2.case_mode, case: 2, direction: 1, modification_mass: 0.614, fixture: thesis, band: [6.0, 12.0]}, scored_by: [table_5_5.case2.d1.modified_main]}
  - {id: str2.table_5_5.case2.d1.clamps, quantity: "Case 2 exciter-clamp mode, direction 1", source: {table: "5.5", page: 100}, value: 105.0, unit: rad/s, tolerance: {rel: 0.1}, evaluator: {name: str2.case_mode, case: 2, direction: 1, modification_mass: 0.0, fixture: thesis, band: [60.0, 150.0]}}
  - {id: str2.table_5_5.case2.d2.assembly, quantity: "Case 2 direction-2 exciter/structure assembly mode (5.6.2: 28 rad/s)", source: {table: "5.5", section: "5.6.2", page: 100}, value: 29.71, unit: rad/s, tolerance: {rel: 0.1}, evaluator: {name: str2.case_mode, case: 2, direction: 2, modification_mass: 0.0, fixture: thesis, band: [20.0, 40.0]}, scored_by: [table_5_5.case2.d2.original_main]}
  - {id: str2.table_5_5.case2.d2.assembly_modified, quantity: "Case 2 direction-2 assembly mode with 0.614 kg at mass #2", source: {table: "5.5", page: 100}, value: 22.172, unit: rad/s, tolerance: {rel: 0.1}, evaluator: {name: str2.case_mode, case: 2, direction: 2, modification_mass: 0.614, fixture: thesis, band: [15.0, 35.0]}, scored_by: [table_5_5.case2.d2.modified_main]}

  - {id: str2.table_5_5.case2.d2.rocking, quantity: "Case 2 direction-2 high mode (Str2 rocking on the rod)", source: {table: "5.5", page: 100}, value: 110.9, unit: rad/s, tolerance: {rel: 0.1}, evaluator: {name: str2.case_mode, case: 2, direction: 2, modification_mass: 0.0, fixture: thesis, band: [60.0, 150.0]}}

  # --- the combined (bolted) experiment, 5.5.3-5.6 (p. 97-100) --------------------------------
  # Measurements of the joined hardware (not predictions): the thesis's *predictions* of it are
  # Table 5.6, which is an outcome.
  - id: str2.attachment_at_plate_centre
    quantity: Str2 attached at its mass #1 to the centre of the CFS bottom plate (distance from the centre)
    source: {section: "5.5.3", page: 97, figure: "5.5"}
    value: 0.0
    unit: m
    tolerance: {abs: 0.005}
    evaluator: {name: cfs.attachment_offset}
  - id: str2.bolted.first_bending_pair
    quantity: CFS first bending pair with Str2 bolted on ("moved to about 4.7 rad/sec")
    source: {section: "5.6", page: 99}
    value: 4.7
    unit: rad/s
    tolerance: {rel: 0.05}
    evaluator: {name: str2.bolted_first_pair}
    scored_by: [sec_5_6.experiment.first_bending_pair]
  - id: str2.bolted.flexible_mode
    quantity: Str2 flexible mode in the combined data ("at 11.0 rad/sec"; 7.3.2 "at 11 rad/sec")
    source: {section: "5.6", page: 99}
    value: 11.0
    unit: rad/s
    tolerance: {rel: 0.03}
    evaluator: {name: str2.bolted_flexible_mode}
    scored_by: [sec_5_6.experiment.str2_flexible_mode]

# Facts of the thesis the twin needs but the text does not give: free parameters of the twin
# (issue 14's map runs over them), never fitted to an outcome.
free_parameters:
  - {name: str2_orientation, note: "angle of Str2's direction 1 to the CFS x axis (Fig. 5.5 is not reproduced in the text)"}
  - {name: str2_damping, note: "the thesis gives no Str2 damping"}
  - {name: attachment_compliance, note: "the bolt's stiffness; 5.6.1 discusses bolt vs hinge"}
  - {name: str2_strip_thickness, note: "sets the flexible mode; the 12 (clamped) and 11.0 (bolted) rad/s facts constrain it"}

# OUTCOMES: what the book must predict.  Never calibration targets: no target may be scored by a
# claim matching an outcome's `claims` patterns (regular expressions on claim ids), nor cite one
# of its `tables` / `figures` as its source.  (Sections are not used for the check: 5.6 holds
# both the combined experiment's measurements, which are facts, and the predictions.)
outcomes:
  - id: sec_5_6.case_ordering
    what: "Case 2 predicts the combined structure better than Case 1 (5.6, Figs. 5.10-5.11, 5.14)"
    claims: ['^sec_5_6\.ordering', '^sec_5_7\.ordering']
    figures: ["5.10", "5.11", "5.12", "5.13", "5.14", "5.15"]
  - id: table_5_6.errors
    what: "Table 5.6: the joined-system predicted modes and their errors"
    claims: ['^table_5_6\.']
    tables: ["5.6"]
  - id: sec_5_7.fixture_findings
    what: "5.7: consequences of the fixtures (negative alpha_res, unstable predictions, ideal fixture)"
    claims: ['^sec_5_7\.']
  - id: sec_7_3.docked_stability
    what: "7.3.2, Figs. 7.10-7.13: the nominal controller destabilises the docked structure, the robust one does not"
    claims: ['^fig_7_1[0-3]\.', '^sec_7_3']
    figures: ["7.10", "7.11", "7.12", "7.13"]
  - id: fig_7_1.reductions
    what: "Figs. 7.1-7.4: the 10:1 reductions of the first five modes"
    claims: ['^fig_7_[1-4]\.', 'peak_reduction']
    figures: ["7.1", "7.2", "7.3", "7.4"]
  - id: mu_levels
    what: "mu levels of the designs (6.3-6.5, 7.3)"
    claims: ['mu_peak', '_mu_', '^sec_6_']
