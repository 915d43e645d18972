# C = 1 (inhibited) when |Δp_z| at the last row of block k + H is <= threshold (metres);
# feature names the row (any of dataset.features by name).
feature: p_z
threshold: 5.0e-05
# H for the random split (EventNetC1, C2, CLSTM) and for the held-out-object splits (Gen).
horizon: 3
heldout_horizon: 2
