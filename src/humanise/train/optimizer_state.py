"""Adam's state as named tensors, so a resumable checkpoint stores it as safetensors
(``humanise.data.checkpoint``) instead of pickling ``optimizer.state_dict()``."""

from __future__ import annotations

import torch
from torch import Tensor


def optimizer_tensors(optimizer: torch.optim.Optimizer) -> tuple[dict[str, Tensor], list]:
    """Adam's per-parameter state as named tensors, and its param groups as JSON."""
    state = optimizer.state_dict()
    tensors = {f"optim.{index}.{name}": (value if isinstance(value, Tensor)
                                         else torch.tensor(value))
               for index, entries in state["state"].items() for name, value in entries.items()}
    return tensors, state["param_groups"]


def restore_optimizer(optimizer: torch.optim.Optimizer, tensors: dict[str, Tensor],
                      groups: list) -> None:
    state: dict[int, dict[str, Tensor]] = {}
    for key, value in tensors.items():
        if key.startswith("optim."):
            _, index, name = key.split(".", 2)
            state.setdefault(int(index), {})[name] = value
    optimizer.load_state_dict({"state": state, "param_groups": groups})
