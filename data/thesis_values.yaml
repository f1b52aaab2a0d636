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
