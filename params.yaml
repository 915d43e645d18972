dataset:
  name: cutting
  simulated: false
  raw_dir: data/raw/cutting_datasets
  descriptions: data/raw/dataset_descriptions.csv
  objects:
  - zucchini
  - potato
  - carrot
  unknown_object_fold: zucchini
  generalization_split: zucchini_out
encode:
  colormap: seismic
  block_size: 10
label:
  axis: z
  threshold: 5.0e-05
  horizon: 3
  heldout_horizon: 2
train:
  seeds:
  - 0
  - 1
  - 2
  batch_size: 32
  selection: validation
  validation_fraction: 0.2
  workers: 2
models:
  c1:
    architecture: eventnet_c
    split: random
    learning_rate: 0.001
    epochs: 25
  c2:
    architecture: eventnet_c
    split: random
    learning_rate: 0.0005
    epochs: 25
  clstm:
    architecture: eventnet_clstm
    split: random
    learning_rate: 0.001
    epochs: 25
  gen_zucchini:
    architecture: eventnet_c
    split: loo_zucchini
    learning_rate: 0.001
    epochs: 25
  gen_potato:
    architecture: eventnet_c
    split: loo_potato
    learning_rate: 0.001
    epochs: 25
  gen_carrot:
    architecture: eventnet_c
    split: loo_carrot
    learning_rate: 0.001
    epochs: 25
gradcam:
  variant: paper
  batch_size: 2048
aggregate:
  threshold: 0.7
  compared:
  - c1
  - c2
  - clstm
  heldout:
  - gen_zucchini
  - gen_potato
  - gen_carrot
  transition:
    trial: auto
    block: auto
    offsets:
    - -4
    - -1
    - 0
    - 1
  paper_f1:
    c1:
      train:
      - 0.85
      - 0.82
      test:
      - 0.85
      - 0.85
    c2:
      train:
      - 0.85
      - 0.82
      test:
      - 0.84
      - 0.85
    clstm:
      train:
      - 0.87
      - 0.82
      test:
      - 0.83
      - 0.84
    gen_zucchini:
      train:
      - 0.85
      - 0.82
      test:
      - 0.91
      - 0.55
simulation:
  seed: 0
  n_trials: 48
  held_out: felt
diff:
  tolerance: 0.0
