# @package _global_
# A tiny SIMULATED pushing dataset for smoke tests and first runs: six trials of the pushing
# simulator, two quick models. Reports go to reports/smoke/.
defaults:
  # the features, one image row each (conf/features/); a dataset of your own lists its own
  - /features@dataset.features: paper
  # Two quick models: EventNetP and one held-out surface, two epochs each (below).
  - /model@models.p: p
  - /model@models.gen_felt: p
  - _self_
dataset:
  name: smoke
  simulated: true
  raw_dir: data/raw/pushing_datasets
  descriptions: data/raw/pushing_descriptions.csv
  objects: [cork, sandpaper, felt, gouache_paper, crafting_paper]
  unknown_object_fold: felt
  generalization_split: felt_out
# The paper's pushing task: C = 1 when |Δp_y| at the last row of block k + H is <= 0.08 mm.
label:
  feature: p_y
  threshold: 8.0e-05
  horizon: 5
  heldout_horizon: 5
models:
  p: {epochs: 2}
  gen_felt: {split: loo_felt, epochs: 2}
trust:
  models: [p]
  reduction_reference: p
  reduced: [reduced_net3]
  max_samples: 64
  label_randomisation_epochs: 1
  label_randomisation_samples: 256
aggregate:
  compared: [p]
  heldout: [gen_felt]
  transition:
    offsets: [-1, 0, 4]
# The ground-truth benchmark (stage explain_benchmark) at smoke size, merged over
# conf/explain_benchmark/default.yaml: two seeds (the fewest with an interval, so the gate and
# the tiers still run), one epoch, 16 explained samples (8 of them for the standard metrics),
# 4 Integrated Gradients steps: a few seconds instead of a minute, for the many throwaway smoke
# pipelines of the slow tests (#16); its scores test the plumbing, not the methods. A dataset
# of your own needs none of this.
explain_benchmark:
  seeds: [0, 1]
  epochs: 1
  max_samples: 16
  standard_samples: 8
  ig_steps: 4
# A few short simulated trials for smoke tests (seconds, not minutes). The robot (kp,
# command_delay_s, the force sensor) is the calibrated one of conf/config.yaml's simulation.
simulation:
  seed: 0
  n_trials: 6
  held_out: felt
