"""Training: config, checkpoints, trainer (PyTorch)."""
