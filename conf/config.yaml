# Root of the Hydra composition. params.yaml is this composition, written out (DVC composes it
# on `dvc exp run`; tests/test_params.py checks that the committed params.yaml equals it, and
# `python -m kinodyn.config [OVERRIDE ...]` rewrites it after an edit of conf/).
# The dataset choice selects its label rule, its models and its report settings.
defaults:
  - dataset: pushing
  - encode: seismic
  - label: ${dataset}
  - train: default
  - models: ${dataset}
  - gradcam: paper
  - trust: ${dataset}
  - aggregate: ${dataset}
  - simulation: ${dataset}
  - _self_

# `python -m kinodyn.diff` (and CI) fail when a metric moves by more than this.
diff:
  tolerance: 0.0
