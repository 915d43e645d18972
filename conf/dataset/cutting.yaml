# @package _global_
# The authors' real cutting data (docs/pipeline.md; ../shared/data/README.md for how to get it):
# the dataset, its label rule, its models, its trust study and its report settings.
defaults:
  # the features, one image row each (conf/features/); a dataset of your own lists its own
  - /features@dataset.features: paper
  # The cutting models of Table I (conf/model/): C1, C2, CLSTM on the random split; EventNetGen
  # per held-out object. Each is a file of its own, none changed below, so that an experiment
  # can drop any of them (`override /model@models.<key>: null`, conf/experiment/): Hydra can drop
  # a defaults-list entry but not a value set in a file's body.
  - /model@models.c1: c1
  - /model@models.c2: c2
  - /model@models.clstm: clstm
  - /model@models.gen_zucchini: gen_zucchini
  - /model@models.gen_potato: gen_potato
  - /model@models.gen_carrot: gen_carrot
  - _self_
dataset:
  name: cutting
  simulated: false
  raw_dir: data/raw/cutting_datasets
  descriptions: data/raw/dataset_descriptions.csv
  objects: [zucchini, potato, carrot]
  # Trials with no description (12_05/25) sit on the training side of this object's fold.
  unknown_object_fold: zucchini
  # the split the generalisation folders make (the authors held zucchini out)
  generalization_split: zucchini_out
# C = 1 (inhibited) when |Δp_z| at the last row of block k + H is <= threshold (metres).
label:
  feature: p_z
  threshold: 5.0e-05
  # H for the random split (EventNetC1, C2, CLSTM) and for the held-out-object splits (Gen).
  horizon: 3
  heldout_horizon: 2
trust:
  models: [c1, c2]
  reduction_reference: c1
  reduced: [reduced_net1, reduced_net2, reduced_net3]
aggregate:
  compared: [c1, c2, clstm]
  heldout: [gen_zucchini, gen_potato, gen_carrot]
  transition:
    offsets: [-4, -1, 0, 1]
  # Published Table I F1 (C = 0, C = 1), shown beside ours.
  paper_f1:
    c1: {train: [0.85, 0.82], test: [0.85, 0.85]}
    c2: {train: [0.85, 0.82], test: [0.84, 0.85]}
    clstm: {train: [0.87, 0.82], test: [0.83, 0.84]}
    gen_zucchini: {train: [0.85, 0.82], test: [0.91, 0.55]}
