"""The training runtime: interaction loops, checkpoints, logging."""
