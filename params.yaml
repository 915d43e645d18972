dataset:
  name: cutting
  raw_dir: data/raw/cutting_datasets
  descriptions: data/raw/dataset_descriptions.csv
  objects:
  - zucchini
  - potato
  - carrot
  unknown_object_fold: zucchini
encode:
  colormap: seismic
  block_size: 10
label:
  axis: z
  threshold: 5.0e-05
  horizon: 3
  heldout_horizon: 2
