"""What every stage shares: params and their checks, errors, artifacts, provenance, the stage
runner and process parallelism."""
