# Can the explanations be trusted? (stage trust) Models analysed (their first seed), the
# model whose training the reduced networks repeat, and the study's sizes.
models: [p]
reduction_reference: p
reduced: [reduced_net1, reduced_net2, reduced_net3]
# test samples explained by every method (a seeded choice)
max_samples: 512
# a sanity check passes when the randomised maps' rank correlation falls below this
max_rank_correlation: 0.5
label_randomisation_epochs: 5
label_randomisation_samples: 4000
