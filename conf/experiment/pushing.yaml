# @package _global_
# The pushing experiment on simulated data (the default).
defaults:
  - override /dataset: pushing
