# @package _global_
# Generalisation to an unseen object (EventNetGen), one fold per held-out object.
defaults:
  - override /dataset: cutting
  - override /label: cutting
  - override /models: generalisation
  - override /aggregate: cutting
  - override /trust: generalisation
