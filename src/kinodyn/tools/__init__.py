"""Developer tools, not stages: benchmark, diff, sweep (``python -m kinodyn.<tool>``)."""
