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
  exact:   {freq: 18.850, damping: 0.016667, gain: 1.000}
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
