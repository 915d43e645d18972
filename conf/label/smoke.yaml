# The paper's pushing task: C = 1 when |Δp_y| at the last row of block k + H is <= 0.08 mm.
feature: p_y
threshold: 8.0e-05
horizon: 5
heldout_horizon: 5
