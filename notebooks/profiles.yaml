# The papermill parameter sets of every chapter notebook.
# `profile` and `results_dir` are injected by cfs_support.pipeline as well.
04_lft_modification:
  quick: {n_freq: 300}
  full: {n_freq: 2000}
05a_sdm_coupling:
  quick: {n_freq: 600}
  full: {n_freq: 4000}
