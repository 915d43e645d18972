# A tiny SIMULATED pushing dataset for smoke tests and first runs: six trials of the pushing
# simulator, two quick models. Reports go to reports/smoke/.
# the features, one image row each (conf/features/); a dataset of your own lists its own
defaults:
  - /features@features: paper
  - _self_
name: smoke
simulated: true
raw_dir: data/raw/pushing_datasets
descriptions: data/raw/pushing_descriptions.csv
objects: [cork, sandpaper, felt, gouache_paper, crafting_paper]
unknown_object_fold: felt
generalization_split: felt_out
