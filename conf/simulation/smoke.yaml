# A few short simulated trials for smoke tests (seconds, not minutes).
seed: 0
n_trials: 6
held_out: felt
