# @package _global_
# Table I's random-split models (EventNetC1, C2, CLSTM) on the real cutting data: the cutting
# dataset without its held-out-object models.
defaults:
  - override /dataset: cutting
  - override /model@models.gen_zucchini: null
  - override /model@models.gen_potato: null
  - override /model@models.gen_carrot: null
