# @package _global_
# Every cutting experiment of the paper (Table I, Fig. 4-7) on the real data.
defaults:
  - override /dataset: cutting
