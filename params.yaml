overrides: []
simulation:
  seed: 0
  n_trials: 48
  held_out: felt
  kp: 1.0
  command_delay_s: 0.05
  velocity_lag_s: 0.06
  tracking_damping: 400.0
  viscous_friction: 60.0
  force_noise_n:
  - 0.0119
  - 0.0578
  - 0.0119
  force_noise_slope:
  - -1.7
  - -1.75
  - -2.35
  position_noise_m:
  - 2.5e-07
  - 3.0e-07
  - 4.5e-07
  force_bias_n: 0.45
  row_period_s:
  - 0.0044
  - 0.005
  row_period_spread: 0.2
  row_period_time_s: 1.0
  tick_clock_s: 0.003
  missed_tick: 0.045
diff:
  tolerance: 0.0
  numerics_tolerance: 0.1
dataset:
  features:
  - name: p_x
    file: positions.txt
    column: field.vector.x
    group: displacement
    relative: true
    symbol: "\u0394p_x"
  - name: p_y
    file: positions.txt
    column: field.vector.y
    group: displacement
    relative: true
    symbol: "\u0394p_y"
  - name: p_z
    file: positions.txt
    column: field.vector.z
    group: displacement
    relative: true
    symbol: "\u0394p_z"
  - name: F_x
    file: forces.txt
    column: field.wrench.force.x
    group: force
    relative: false
    symbol: F_x
  - name: F_y
    file: forces.txt
    column: field.wrench.force.y
    group: force
    relative: false
    symbol: F_y
  - name: F_z
    file: forces.txt
    column: field.wrench.force.z
    group: force
    relative: false
    symbol: F_z
  - name: u_x
    file: f_ref.txt
    column: field.vector.x
    group: input
    relative: false
    symbol: u_x
  - name: u_y
    file: f_ref.txt
    column: field.vector.y
    group: input
    relative: false
    symbol: u_y
  - name: u_z
    file: f_ref.txt
    column: field.vector.z
    group: input
    relative: false
    symbol: u_z
  name: pushing
  simulated: true
  raw_dir: data/raw/pushing_datasets
  descriptions: data/raw/pushing_descriptions.csv
  objects:
  - cork
  - sandpaper
  - felt
  - gouache_paper
  - crafting_paper
  unknown_object_fold: felt
  generalization_split: felt_out
encode:
  colormap: seismic
  block_size: 10
label:
  feature: p_y
  threshold: 8.0e-05
  horizon: 5
  heldout_horizon: 5
train:
  seeds:
  - 0
  - 1
  - 2
  batch_size: 32
  selection: refit
  validation_fraction: 0.2
  workers: 2
models:
  p:
    architecture: eventnet_c
    split: random
    learning_rate: 0.0003
    epochs: 30
    precision: float32
  gen_cork:
    architecture: eventnet_c
    split: loo_cork
    learning_rate: 0.0003
    epochs: 30
    precision: float32
  gen_sandpaper:
    architecture: eventnet_c
    split: loo_sandpaper
    learning_rate: 0.0003
    epochs: 30
    precision: float32
  gen_felt:
    architecture: eventnet_c
    split: loo_felt
    learning_rate: 0.0003
    epochs: 30
    precision: float32
  gen_gouache_paper:
    architecture: eventnet_c
    split: loo_gouache_paper
    learning_rate: 0.0003
    epochs: 30
    precision: float32
  gen_crafting_paper:
    architecture: eventnet_c
    split: loo_crafting_paper
    learning_rate: 0.0003
    epochs: 30
    precision: float32
gradcam:
  methods:
  - paper
  - hirescam
  batch_size: 256
explain_benchmark:
  seeds:
  - 0
  - 1
  - 2
  - 3
  - 4
  n_trials: 6
  test_trials: 2
  epochs: 4
  learning_rate: 0.001
  label:
    feature: p_y
    threshold: 8.0e-05
    horizon: 5
  planted:
    row: F_y
    start: 3
    width: 4
    edge_start: 8
    edge_width: 2
    amplitude: 1.0
  shortcut:
    agreement: 0.95
    contrast: 0.5
    min_accuracy_drop: 0.1
  max_samples: 64
  standard_samples: 32
  ig_steps: 16
  methods:
  - paper
  - hirescam
  - released
  - integrated_gradients
  - occlusion
  - random
trust:
  models:
  - p
  reduction_reference: p
  reduced:
  - reduced_net1
  - reduced_net2
  - reduced_net3
  max_samples: 512
  max_rank_correlation: 0.5
  label_randomisation_epochs: 5
  label_randomisation_samples: 4000
aggregate:
  threshold: 0.7
  compared:
  - p
  heldout:
  - gen_cork
  - gen_sandpaper
  - gen_felt
  - gen_gouache_paper
  - gen_crafting_paper
  transition:
    trial: auto
    block: auto
    offsets:
    - -1
    - 0
    - 4
  paper_f1:
    p:
      train:
      - 0.99
      - 0.95
      test:
      - 0.97
      - 0.95
  bootstrap:
    resamples: 2000
    seed: 0
