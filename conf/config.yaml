# Root of the Hydra composition. params.yaml is this composition, written out by
# `python -m kinodyn.config [OVERRIDE ...]` (which records its overrides below) or by DVC on
# `dvc exp run -S ...`; tests/test_params.py checks that the committed params.yaml equals the
# composition of its recorded overrides. The dataset choice selects its label rule, its models,
# its report settings and (simulated data only) its simulation settings.
defaults:
  - _self_
  - dataset: pushing
  - encode: seismic
  - label: ${dataset}
  - train: default
  - models: ${dataset}
  - gradcam: paper
  - explain_benchmark: default
  # a dataset's own sizes of that benchmark, where it has any (conf/benchmark_size/smoke.yaml)
  - optional benchmark_size@explain_benchmark: ${dataset}
  - trust: ${dataset}
  - aggregate: ${dataset}
  - optional simulation: ${dataset}

# The Hydra overrides this composition was made with: written by `python -m kinodyn.config`
# (a list, [] for the defaults); null when something else composed it (`dvc exp run -S`, whose
# overrides DVC keeps in the experiment). No stage computes with it; reports record it.
overrides: null
# The simulate stage's settings (the pushing simulator, kinodyn.simulator): 48 trials (4 added
# masses x 5 surfaces, repeated), the generalisation folders holding out one surface. A dataset
# of simulated trials may change them in conf/simulation/<dataset>.yaml; real data needs none.
simulation:
  seed: 0
  n_trials: 48
  held_out: felt
  # The robot, fitted on the authors' real cutting trials (../shared/data, 43 described trials)
  # by `python -m kinodyn.tools.calibrate` (kinodyn.data.calibration; docs/pipeline.md item 22).
  # Kp (1/s): Ka f_ref = Kp (p - p_d) - dp_d/dt on y, median of the 42 trials fitting with
  # R² >= 0.99 (median R² 0.99996).
  kp: 1.0
  # Pure delay of the command (s, whole 5 ms ticks); with the pusher's 20 ms lag the simulated
  # command-to-velocity delay is 62 ms, the real one 62 ms (median of the 6 trials where the
  # delay model fits with R² >= 0.99 and unit gain; median R² 0.99936).
  command_delay_s: 0.04
  # Force sensor: residual noise sigma (N) and its lag-1 autocorrelation (medians over the
  # trials), per-trial bias sigma (N, spread of the first 20 rows' mean across trials).
  force_noise_n: 0.038
  force_noise_rho: 0.36
  force_bias_n: 0.45
# `python -m kinodyn.diff` (and CI) fail when a metric moves by more than `tolerance`; when
# the two runs' numerics differ (kinodyn.numerics.record: another CPU kind, torch or NumPy),
# by more than `numerics_tolerance`, and reports are then not compared byte for byte.
diff:
  tolerance: 0.0
  numerics_tolerance: 0.1
