# The papermill parameter sets of every chapter notebook.
# `profile` and `results_dir` are injected by cfs_support.pipeline as well.
04_lft_modification:
  quick: {n_freq: 300}
  full: {n_freq: 2000}
05a_sdm_coupling:
  quick: {n_freq: 600, n_survey: 400, points_per_bandwidth: 8}
  full: {n_freq: 4000, n_survey: 800, points_per_bandwidth: 12}
A_full_information:
  quick: {n_gamma: 60, n_gamma_cl: 20}
  full: {n_gamma: 300, n_gamma_cl: 80}
