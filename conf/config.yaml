# Root of the Hydra composition. params.yaml is this composition, written out by
# `python -m kinodyn.config [OVERRIDE ...]` (which records its overrides below) or by DVC on
# `dvc exp run -S ...`; tests/test_params.py checks that the committed params.yaml equals the
# composition of its recorded overrides. The dataset choice is one file, conf/dataset/<name>.yaml
# (`# @package _global_`): its dataset section and its label rule, models, trust study, report
# settings and (simulated data only) its simulation and benchmark sizes.
defaults:
  - _self_
  - encode: seismic
  - train: default
  - gradcam: paper
  - explain_benchmark: default
  # last: what the dataset sets (its trust and report settings, the smoke dataset's benchmark
  # sizes and simulation) is merged over the shared values above and below
  - dataset: pushing

# The Hydra overrides this composition was made with: written by `python -m kinodyn.config`
# (a list, [] for the defaults); null when something else composed it (`dvc exp run -S`, whose
# overrides DVC keeps in the experiment). No stage computes with it; reports record it.
overrides: null
# The simulate stage's settings (the pushing simulator, kinodyn.simulator): 48 trials (4 added
# masses x 5 surfaces, repeated), the generalisation folders holding out one surface. A dataset
# of simulated trials may change them in its conf/dataset/<name>.yaml; real data needs none.
simulation:
  seed: 0
  n_trials: 48
  held_out: felt
  # The robot, fitted on the authors' real cutting trials (../shared/data, 43 described trials)
  # so that `kinodyn calibrate --against pushing` measures on the simulated files what it
  # measures on the real ones (kinodyn.data.robot_fit; docs/pipeline.md item 22).
  # Kp (1/s): Ka f_ref = Kp (p - p_d) - dp_d/dt on y, median of the 42 trials fitting with
  # R² >= 0.99 (median R² 0.99996).
  kp: 1.0
  # The command's pure delay (s, whole 5 ms ticks) and the end effector's velocity lag (s):
  # together the windowed command-to-motion delay of the real trials, 80 ms.
  command_delay_s: 0.05
  velocity_lag_s: 0.06
  # Under a load F the end effector settles at u - F / b (b, N s/m), and the sliding box's
  # friction grows by c_v v (c_v, N s/m): the real trials' motion / command gain under load.
  tracking_damping: 400.0
  viscous_friction: 60.0
  # Force sensor noise per axis (x, y, z): its expected std within a 10-row block about its
  # line (N; 12 % above the real medians 0.0106 / 0.0516 / 0.0106, which a block's median std
  # falls short of its expectation by), its spectrum's log-log slope above 5 Hz (set so that
  # the force in motion has the real slopes -1.90 / -1.94 / -2.55 at 5-50 Hz); the position
  # noise per axis (m); the per-trial force bias (N, spread of the first 20 rows' mean).
  force_noise_n: [0.0119, 0.0578, 0.0119]
  force_noise_slope: [-1.7, -1.75, -2.35]
  position_noise_m: [2.5e-07, 3.0e-07, 4.5e-07]
  force_bias_n: 0.45
  # When the controller ticks and writes a row (kinodyn.data.simulator.controller_ticks): the
  # real rows lie on a 3 ms clock and their rate wanders within a trial. A trial's mean period
  # (s) is drawn from this range, wanders with a log-std and a correlation time (s), each tick
  # waits for the clock's next (s), and one in 22 is missed: per trial the real mean spacing
  # (4.76 ms median), a 10-row block's spread of durations (CV 0.20), the share of one-tick
  # spacings (47.5 %) and of spacings above 7.5 ms (4.6 %).
  row_period_s: [0.0044, 0.0050]
  row_period_spread: 0.2
  row_period_time_s: 1.0
  tick_clock_s: 0.003
  missed_tick: 0.045
# `python -m kinodyn.diff` (and CI) fail when a metric moves by more than `tolerance`; when
# the two runs' numerics differ (kinodyn.numerics.record: another CPU kind, torch or NumPy),
# by more than `numerics_tolerance`, and reports are then not compared byte for byte.
diff:
  tolerance: 0.0
  numerics_tolerance: 0.1
# The sections the dataset's file (conf/dataset/<name>.yaml) and the groups above fill, named here
# so that params.yaml lists them in this order; `???` marks what every dataset must set.
dataset: {}
encode: {}
# C = 1 (inhibited) when |feature| at the last row of block k + H is <= threshold; feature names
# the row (any of dataset.features by name); horizon is H for the random split, heldout_horizon
# for the held-out-object splits.
label: {}
train: {}
# key -> a model (conf/model/: architecture, split, learning_rate, epochs, precision), each
# trained once per seed
models: {}
gradcam: {}
explain_benchmark: {}
# Can the explanations be trusted? (stage trust) Models analysed (at every seed; [] for no
# study), the model whose first seed's training the reduced networks repeat, the reduced networks
# (reduced_net1..3, the paper's; [] for none), and the study's sizes.
trust:
  models: ???
  reduction_reference: ???
  reduced: ???
  # test samples explained by every method (a seeded choice)
  max_samples: 512
  # a sanity check passes when the randomised maps' rank correlation falls below this
  max_rank_correlation: 0.5
  label_randomisation_epochs: 5
  label_randomisation_samples: 4000
# The report's settings (stage aggregate).
aggregate:
  # Feature utilisation: a feature row "is used" by a sample when its normalised map has a cell
  # above this threshold (the authors' notebook used 0.7).
  threshold: 0.7
  # Models compared in the transition figure and the comparison section (keys of `models`).
  compared: ???
  # Leave-one-object-out models (keys of `models`), one per held-out object.
  heldout: ???
  # Transition sequence (Fig. 4): a test trial of the random split and the block b where its
  # label switches; "auto" picks the first trial (in id order) with a 0 -> 1 switch that every
  # compared model has samples around. Blocks shown: b + each offset.
  transition:
    trial: auto
    block: auto
    offsets: ???
  # Published F1 (C = 0, C = 1) per model key, shown beside ours ({} for none).
  paper_f1: {}
  # trial-level 95 % intervals: a cluster bootstrap over the test trials and the seeds
  bootstrap:
    resamples: 2000
    seed: 0
