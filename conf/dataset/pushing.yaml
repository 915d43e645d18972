# @package _global_
# Simulated pushing (kinodyn.simulator): a box pushed along y on five surfaces, written in the
# authors' file format by the simulate stage. Objects are the surfaces, so leave-one-object-out
# is leave-one-surface-out. SIMULATED data: every report from it says so.
defaults:
  # the features, one image row each (conf/features/); a dataset of your own lists its own
  - /features@dataset.features: paper
  # EventNetP (conf/model/p.yaml) on the random split, and one model with EventNetP's settings
  # per held-out surface (leave-one-surface-out), its split set below.
  - /model@models.p: p
  - /model@models.gen_cork: p
  - /model@models.gen_sandpaper: p
  - /model@models.gen_felt: p
  - /model@models.gen_gouache_paper: p
  - /model@models.gen_crafting_paper: p
  - _self_
dataset:
  name: pushing
  simulated: true
  raw_dir: data/raw/pushing_datasets
  descriptions: data/raw/pushing_descriptions.csv
  objects: [cork, sandpaper, felt, gouache_paper, crafting_paper]
  unknown_object_fold: felt
  # the split the generalisation folders make (the simulator holds felt out there)
  generalization_split: felt_out
# The paper's pushing task: C = 1 when |Δp_y| at the last row of block k + H is <= 0.08 mm.
label:
  feature: p_y
  threshold: 8.0e-05
  horizon: 5
  heldout_horizon: 5
models:
  gen_cork: {split: loo_cork}
  gen_sandpaper: {split: loo_sandpaper}
  gen_felt: {split: loo_felt}
  gen_gouache_paper: {split: loo_gouache_paper}
  gen_crafting_paper: {split: loo_crafting_paper}
trust:
  models: [p]
  reduction_reference: p
  reduced: [reduced_net1, reduced_net2, reduced_net3]
aggregate:
  compared: [p]
  heldout: [gen_cork, gen_sandpaper, gen_felt, gen_gouache_paper, gen_crafting_paper]
  transition:
    offsets: [-1, 0, 4]
  paper_f1:
    p: {train: [0.99, 0.95], test: [0.97, 0.95]}
