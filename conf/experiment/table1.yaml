# @package _global_
# Table I's random-split models (EventNetC1, C2, CLSTM) on the real cutting data.
defaults:
  - override /dataset: cutting
  - override /label: cutting
  - override /models: table1
  - override /aggregate: cutting
