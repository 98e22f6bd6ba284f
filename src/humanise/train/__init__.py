"""Training: the loop, distributed data parallel, checkpoints, scene pre-training."""
