"""The training loop and what a run directory holds: checkpoints, the run state, its lock, its logs."""
