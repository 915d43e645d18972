# Simulated pushing (kinodyn.simulator): a box pushed along y on five surfaces, written in the
# authors' file format by the simulate stage. Objects are the surfaces, so leave-one-object-out
# is leave-one-surface-out. SIMULATED data: every report from it says so.
# the features, one image row each (conf/features/); a dataset of your own lists its own
defaults:
  - /features@features: paper
  - _self_
name: pushing
simulated: true
raw_dir: data/raw/pushing_datasets
descriptions: data/raw/pushing_descriptions.csv
objects: [cork, sandpaper, felt, gouache_paper, crafting_paper]
unknown_object_fold: felt
# the split the generalisation folders make (the simulator holds felt out there)
generalization_split: felt_out
