# The papermill parameter sets of every chapter notebook.
# `profile` and `results_dir` are injected by cfs_book.pipeline as well.
04_lft_modification:
  quick: {n_freq: 300}
  full: {n_freq: 2000}
05a_sdm_coupling:
  quick: {n_freq: 600, n_survey: 400, points_per_bandwidth: 8}
  full: {n_freq: 4000, n_survey: 800, points_per_bandwidth: 12}
03_identification:
  quick: {freq_stride: 2, thesis_iter_staged: [5, 3, 5], thesis_iter_pair: 10, thesis_iter_long: 0,
          compare_no_hold: false, wrong_max_nfev: 40, excitation_inputs: [vc1]}
  full: {freq_stride: 1, thesis_iter_staged: [100, 50, 100], thesis_iter_pair: 60, thesis_iter_long: 600,
         compare_no_hold: true, wrong_max_nfev: 200, excitation_inputs: [vc1, pm1]}
A_full_information:
  quick: {n_gamma: 60, n_gamma_cl: 20}
  full: {n_gamma: 300, n_gamma_cl: 80}
06_synthesis_setup:
  quick: {id_w_max: 45.0, id_step: 1, id_max_nfev: 30, n_freq_mu: 150, n_iter: 2, dscale_order: 1,
          n_coarse: 30, n_fine: 400, n_eval: 1500}
  full: {id_w_max: 60.0, id_step: 1, id_max_nfev: 200, n_freq_mu: 1000, n_iter: 4, dscale_order: 1,
         n_coarse: 40, n_fine: 2000, n_eval: 4000}
07_docked_control:
  quick: {id_step: 1, id_max_nfev: 30, n_freq_mu: 30, n_iter: 2, dscale_order: 0, n_eval: 1000, alpha_stride: 4,
          pm_id_max_nfev: 6, pm_duration: 10.24, pm_n_avg: 1, sim_duration: 20.48,
          level_steps: 3, level_n_iter: 1, map_orientations_deg: [0.0, 45.0, 90.0, 135.0],
          map_thickness: [0.9, 1.0, 1.06], map_damping: [0.25, 1.0], map_mass: [1.0], map_levels: [2.0]}
  full: {id_step: 1, id_max_nfev: 60, n_freq_mu: 200, n_iter: 2, dscale_order: 0, n_eval: 3000, alpha_stride: 2,
         pm_id_max_nfev: 20, pm_duration: 40.96, pm_n_avg: 3, sim_duration: 40.96,
         level_steps: 5, level_n_iter: 2, map_orientations_deg: [0.0, 30.0, 60.0, 90.0, 120.0, 150.0],
         map_thickness: [0.88, 0.94, 1.0, 1.06], map_damping: [0.25, 1.0, 4.0], map_mass: [0.9, 1.0, 1.1],
         map_levels: [0.5, 2.0, 4.0]}
05b_connection_cases:
  quick: {cfs_max_nfev: 60, hold_iterations: 3, str2_n_avg: 1, combined_n_avg: 1, combined_record: 40.96,
          improve_max_nfev: 8, case3_n_freq: 250}
  full: {cfs_max_nfev: 200, hold_iterations: 3, str2_n_avg: 3, combined_n_avg: 3, combined_record: 163.84,
         improve_max_nfev: 60, case3_n_freq: 250}
02_testbed:
  quick: {}
  full: {}
