# A few short simulated trials for smoke tests (seconds, not minutes). The robot (kp,
# command_delay_s, the force sensor) is the calibrated one of conf/config.yaml's simulation.
seed: 0
n_trials: 6
held_out: felt
