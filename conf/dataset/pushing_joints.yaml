# @package _global_
# "Your own data", shown on the simulated pushing trials: the same trials read with L = 11
# features, the paper's nine and the two joint velocities of the arm that carries the pusher
# (README, "Your own data"). SIMULATED data: every report from it says so.
defaults:
  - /features@dataset.features: paper_joint_velocities
  # EventNetP on the random split and one model with felt held out, now on 11-row images
  - /model@models.p: p
  - /model@models.gen_felt: p
  - _self_
dataset:
  name: pushing_joints
  simulated: true
  raw_dir: data/raw/pushing_datasets
  descriptions: data/raw/pushing_descriptions.csv
  objects: [cork, sandpaper, felt, gouache_paper, crafting_paper]
  unknown_object_fold: felt
  generalization_split: felt_out
# the pushing task's label rule (dataset/pushing.yaml), on the same trials
label:
  feature: p_y
  threshold: 8.0e-05
  horizon: 5
  heldout_horizon: 5
models:
  gen_felt: {split: loo_felt}
# the trust study of EventNetP without the model reduction
trust:
  models: [p]
  reduction_reference: p
  reduced: []
aggregate:
  compared: [p]
  heldout: [gen_felt]
  transition:
    offsets: [-1, 0, 4]
  paper_f1:
    p: {train: [0.99, 0.95], test: [0.97, 0.95]}
