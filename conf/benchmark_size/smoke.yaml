# The smoke dataset's sizes of the ground-truth benchmark (stage explain_benchmark), merged over
# conf/explain_benchmark/default.yaml: one epoch, 32 explained samples, 4 Integrated Gradients
# steps. 2.7 s instead of 24 s, for the many throwaway smoke pipelines of the slow tests (#16);
# its scores test the plumbing, not the methods. A dataset of your own needs no file here.
epochs: 1
max_samples: 32
ig_steps: 4
