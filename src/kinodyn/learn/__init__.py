"""Stage train: the model registry, the networks, the training loop and the runs."""
