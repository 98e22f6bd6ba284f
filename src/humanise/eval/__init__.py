"""Evaluation: the paper's reconstruction and generation metrics as pure functions
(``humanise.eval.metrics``), defined in docs/metrics.md."""
