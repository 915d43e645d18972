# The pushing simulator (kinodyn.simulator): SIMULATED trials in the authors' file format.
# 48 trials (4 added masses x 5 surfaces, repeated); the generalisation folders hold out one
# surface.
seed: 0
n_trials: 48
held_out: felt
