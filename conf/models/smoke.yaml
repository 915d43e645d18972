# Two quick models for smoke tests: EventNetP and one held-out surface, two epochs each.
p:
  architecture: eventnet_c
  split: random
  learning_rate: 3.0e-04
  epochs: 2
  precision: float32
gen_felt:
  architecture: eventnet_c
  split: loo_felt
  learning_rate: 3.0e-04
  epochs: 2
  precision: float32
