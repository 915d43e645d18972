# Root of the Hydra composition. params.yaml is this composition, written out (DVC composes it
# on `dvc exp run`; tests/test_params.py checks that the committed params.yaml equals it).
defaults:
  - dataset: cutting
  - encode: seismic
  - label: cutting
  - _self_
