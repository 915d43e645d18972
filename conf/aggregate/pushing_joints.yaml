# Report settings (aggregate/pushing.yaml) for the two models of models/pushing_joints.yaml.
defaults:
  - pushing
  - _self_
heldout: [gen_felt]
