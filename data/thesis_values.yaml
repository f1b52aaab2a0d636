# Values PRINTED IN THE 1992 THESIS, quoted as targets to compare against.
# They are never outputs: every notebook computes its own value and the
# scorecard shows both.  Keys follow the claim ids (table -> row -> quantity).
table_5_1:            # Basic properties of the two SDM structures (p. Table 5.1)
  I:  {m: [1.0, 2.0], d: [0.001, 0.002], k: [1.0, 3.0],
       omega: [0.5365, 2.2830], zeta: [2.553e-4, 8.160e-4]}
  II: {m: [5.0, 7.0], d: [0.002, 0.003], k: [4.0, 8.0],
       omega: [0.5294, 1.8063], zeta: [1.266e-4, 3.584e-4]}
table_5_2:            # Mass 0.3 added at m2 of each structure: theoretical and LFT
  added_mass: 0.3
  I:  {theory: {omega: [0.5084, 2.2436], zeta: [2.411e-4, 8.068e-4]},
       lft:    {omega: [0.5084, 2.2436], zeta: [2.411e-4, 8.068e-4]}}
  II: {theory: {omega: [0.5215, 1.7995], zeta: [1.245e-4, 3.567e-4]},
       lft:    {omega: [0.5215, 1.7995], zeta: [1.245e-4, 3.567e-4]}}
table_5_3:            # Identified modal weights (attachment mass #1 and #2)
  I:  {alpha_1: {mass1: 4.054, mass2: 4.056}, alpha_2: {mass1: 1.325, mass2: 1.325}}
  II: {alpha_1: {mass1: 17.330, mass2: 17.308}, alpha_2: {mass1: 6.891, mass2: 6.887}}
table_5_4:            # Structures I and II joined at their m2
  exact:     {omega: [0.5309, 1.7135, 2.0987], zeta: [1.541e-4, 3.797e-4, 7.363e-4]}
  predicted: {omega: [0.5309, 1.7120, 2.0994], zeta: [1.543e-4, 3.750e-4, 7.204e-4]}
table_3_1:            # SISO benchmark (3.3.1): exact, initial, final estimates
  # exact system as the 3.3.1 text defines it: "a mode at 3.0 hz (18.8496 rad/sec) with per unit critical
  # damping of 1.66667%", gain 1.0; the table prints the same values rounded (18.850, 1.6667 %)
  exact:   {freq: 18.8496, damping: 0.0166667, gain: 1.000}
  initial: {freq: 18.00, damping: 0.14, gain: 0.30}
  uncorrupted: {freq: 18.850, damping: 0.01714, gain: 1.028, initial_error: 916.4,
                final_error: 0.367, minimum_error: 0.0, time_s: 60, iterations: 150}
  corrupted:   {freq: 18.868, damping: 0.01810, gain: 1.166, initial_error: 1231.1,
                final_error: 237.69, minimum_error: 228.7, time_s: 60, iterations: 150}
table_3_2:            # MIMO 2x2, 2 modes (3.3.2); damping as printed in percent
  exact:   {sensor1: [0.80, 0.10], sensor2: [-0.20, -1.00], actuator1: [1.00, 1.00],
            actuator2: [0.50, -15.00], freq: [18.85, 37.70], damping_percent: [0.010, 0.010]}
  initial: {sensor1: [1.0e-4, 1.0e-4], sensor2: [1.0e-4, 1.0e-4], actuator1: [1.0, 1.0],
            actuator2: [1.0, 1.0], freq: [18.00, 37.00], damping_percent: [0.100, 0.100]}
  final:   {sensor1: [0.853, 0.099], sensor2: [-0.206, -0.998], actuator1: [1.00, 1.00],
            actuator2: [0.484, -15.02], freq: [18.85, 37.70], damping_percent: [0.011, 0.010],
            iterations: 150, time_s: 150}
table_3_3:            # CFS modes: FEM estimates (quoted) and the identified "Experimental" column
  nastran:  [4.784, 4.784, 11.563, 10.852, 10.852, 21.34, 26.02, 26.02, 51.58]
  abaqus:   [5.0301, 5.0301, 11.943, 12.239, 12.239, 22.52, 26.58, 26.58, 54.401]
  experimental:
    freq:  [5.557, 5.602, 10.2577, 14.04, 14.50, 22.81, 24.75, 24.88, 39.99]
    zeta:  [0.0118, 0.0107, 0.0111, 0.0190, 0.0190, 0.0186, 0.0132, 0.0135, 0.0151]
    shape: [bending, bending, torsion, bending, bending, torsion, bending, bending, torsion]
table_5_5:            # Original and mass-modified systems (0.953 kg on the LSS bottom-plate centre, 0.614 kg on Str2), rad/s
  lss:
    original: [5.558, 5.607, 10.267, 13.972, 14.488, 22.777, 24.766, 24.868, 39.878]
    modified: [5.203, 5.278, 10.301, 14.023, 14.478, 22.965, 24.810, 24.875, 40.133]
  case1:      # "*Not enough data at low frequencies to fully identify" on the two lowest modified values
    original: [0.113, 0.085, 8.347, 8.347, 77.78, 87.78]
    modified: [0.113, 0.085, 6.600, 6.935, 72.981, 85.791]
  case2:      # printed order: direction 1 (10.637, 105.0), then direction 2 (29.71, 110.9)
    original: [10.637, 105.0, 29.71, 110.9]
    modified: [8.969, 94.745, 22.172, 110.9]
table_5_6:            # Joined-system predicted modes, rad/s, with origin ("*" = removed by model reduction -> null)
  case1:
    original: [0.084, 0.113, 5.558, 5.607, 8.347, 8.347, 10.267, 13.972, 14.488, 22.777, 24.766, 24.868, 39.878, 77.78, 87.78]
    combined: [null, null, 0.1134, 0.7913, 5.963, 6.056, 10.267, 14.008, 14.491, 22.776, 24.799, 24.878, 39.878, 65.287, 83.472]
    origin:   [Second, Second, LSS, LSS, Second, Second, LSS, LSS, LSS, LSS, LSS, LSS, LSS, Second, Second]
  case2:
    original: [5.558, 5.607, 10.267, 10.637, 13.972, 14.488, 22.777, 24.766, 24.868, 29.710, 39.878, 105.0, 110.9]
    combined: [4.970, 3.211, 10.267, 10.628, 14.103, 14.446, 22.777, 24.862, 24.900, 28.081, 39.878, 95.402, 110.91]
    origin:   [LSS, LSS, LSS, Second, LSS, LSS, LSS, LSS, LSS, Second, LSS, Second, Second]
  # 5.6 text: combined experiment's first bending pair "about 4.7", Str2 flexible mode in the combined data 11.0
  experiment: {first_bending_pair: 4.7, str2_flexible_mode: 11.0, added_modes: 1}   # 5.6: one added mode ("additional dynamics ... at 11.0 rad/sec")
  improved_case2: {str2_mode1_from: 10.63, str2_mode1_to: 11.0}
