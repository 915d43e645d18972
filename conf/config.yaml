# Root of the Hydra composition. params.yaml is this composition, written out by
# `python -m kinodyn.config [OVERRIDE ...]` (which records its overrides below) or by DVC on
# `dvc exp run -S ...`; tests/test_params.py checks that the committed params.yaml equals the
# composition of its recorded overrides. The dataset choice selects its label rule, its models,
# its report settings and (simulated data only) its simulation settings.
defaults:
  - _self_
  - dataset: pushing
  - encode: seismic
  - label: ${dataset}
  - train: default
  - models: ${dataset}
  - gradcam: paper
  - explain_benchmark: default
  - trust: ${dataset}
  - aggregate: ${dataset}
  - optional simulation: ${dataset}

# The Hydra overrides this composition was made with: written by `python -m kinodyn.config`
# (a list, [] for the defaults); null when something else composed it (`dvc exp run -S`, whose
# overrides DVC keeps in the experiment). No stage computes with it; reports record it.
overrides: null
# The simulate stage's settings (the pushing simulator, kinodyn.simulator): 48 trials (4 added
# masses x 5 surfaces, repeated), the generalisation folders holding out one surface. A dataset
# of simulated trials may change them in conf/simulation/<dataset>.yaml; real data needs none.
simulation:
  seed: 0
  n_trials: 48
  held_out: felt
# `python -m kinodyn.diff` (and CI) fail when a metric moves by more than this.
diff:
  tolerance: 0.0
