models: [p]
reduction_reference: p
reduced: [reduced_net3]
max_samples: 64
max_rank_correlation: 0.5
label_randomisation_epochs: 1
label_randomisation_samples: 256
