# The trust study of the sweeps (experiment/sweep.yaml): EventNetC1 with small samples, no
# reduced networks (as trust/smoke.yaml, sized for one sweep job on 2 cores).
models: [c1]
reduction_reference: c1
reduced: []
max_samples: 64
max_rank_correlation: 0.5
label_randomisation_epochs: 1
label_randomisation_samples: 256
