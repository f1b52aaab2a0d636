# The papermill parameter sets of every chapter notebook.
# `profile` and `results_dir` are injected by cfs_support.pipeline as well.
04_lft_modification:
  quick: {}
  full: {}
