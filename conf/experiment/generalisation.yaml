# @package _global_
# Generalisation to an unseen object (EventNetGen), one fold per held-out object: the cutting
# dataset's leave-one-object-out models without its random-split ones.
defaults:
  - override /dataset: cutting
  - override /model@models.c1: null
  - override /model@models.c2: null
  - override /model@models.clstm: null
  - _self_
# The trust study of the model with zucchini held out (the paper's EventNetGen), without the
# model reduction.
trust:
  models: [gen_zucchini]
  reduction_reference: gen_zucchini
  reduced: []
