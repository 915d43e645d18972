# @package _global_
# The authors' released protocol, to match the paper's Table I number for number: the Table I
# models (EventNetC1, C2, CLSTM) on the real cutting data, each trained on every training trial
# and kept at the epoch of best macro-F1 on the TEST trials (train.selection: test). The test
# set chooses the model, so everything it produces is marked OPTIMISTIC (report and metrics);
# its report goes to reports/cutting_authors_protocol/, never over the honest one.
defaults:
  - override /dataset: cutting
  # Table I's models (experiment/table1.yaml): the cutting dataset's without the held-out ones
  - override /model@models.gen_zucchini: null
  - override /model@models.gen_potato: null
  - override /model@models.gen_carrot: null
  - _self_
dataset:
  name: cutting_authors_protocol
train:
  selection: test
trust:
  models: [c1]
  reduced: []
