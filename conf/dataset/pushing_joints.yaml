# "Your own data", shown on the simulated pushing trials: the same trials read with L = 11
# features, the paper's nine and the two joint velocities of the arm that carries the pusher
# (README, "Your own data"). SIMULATED data: every report from it says so.
defaults:
  - /features@features: paper_joint_velocities
  - _self_
name: pushing_joints
simulated: true
raw_dir: data/raw/pushing_datasets
descriptions: data/raw/pushing_descriptions.csv
objects: [cork, sandpaper, felt, gouache_paper, crafting_paper]
unknown_object_fold: felt
generalization_split: felt_out
