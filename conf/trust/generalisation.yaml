# The trust study of the generalisation preset (experiment/generalisation.yaml): the model
# with zucchini held out (the paper's EventNetGen), without the model reduction.
defaults:
  - cutting
  - _self_
models: [gen_zucchini]
reduction_reference: gen_zucchini
reduced: []
