# Root of the Hydra composition. params.yaml is this composition, written out (DVC composes it
# on `dvc exp run`; tests/test_params.py checks that the committed params.yaml equals it).
defaults:
  - dataset: cutting
  - encode: seismic
  - label: cutting
  - train: default
  - gradcam: paper
  - aggregate: paper
  - model@models.c1: c1
  - model@models.c2: c2
  - model@models.clstm: clstm
  - model@models.gen_zucchini: gen_zucchini
  - model@models.gen_potato: gen_potato
  - model@models.gen_carrot: gen_carrot
  - _self_
