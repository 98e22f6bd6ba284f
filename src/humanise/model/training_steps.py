"""The parts every optimisation loop here shares: the learning-rate schedule, the step
itself, the progress bar and the metrics log. ``humanise train``, ``humanise
pretrain-scene`` and the action recogniser's training each run their own data through a
``TrainingSteps``:

    steps = TrainingSteps(optimizer, total=1000, desc="train", progress=True)
    while not steps.finished:
        loss = ...
        steps.take(loss, postfix={"loss": f"{loss.item():.3f}"})
    steps.close()

The learning rate of step ``s`` (counted from 0) is each parameter group's base rate times
``SCHEDULES[schedule](s, total)``; the factor depends on the step alone, so a run resumed
at step ``s`` (``done=s``) follows the same curve as an uninterrupted one.
"""

from __future__ import annotations

import json
import logging
import math
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import torch
from torch import Tensor, nn


def cosine(step: int, total: int) -> float:
    """Half a cosine from 1 at step 0 to 0 at ``total`` (and after)."""
    return 0.5 * (1.0 + math.cos(math.pi * min(step, total) / max(total, 1)))


def constant(step: int, total: int) -> float:
    return 1.0


log = logging.getLogger(__name__)

SCHEDULES: dict[str, Callable[[int, int], float]] = {"cosine": cosine, "constant": constant}


class MetricsLog:
    """Metrics rows: one JSON object per line appended to ``path`` (and, with
    ``tensorboard``, every number but ``step`` and ``epoch`` as a TensorBoard scalar at
    its row's ``step``). ``fresh`` starts the file empty."""

    def __init__(self, path: Path, tensorboard: Path | None = None, fresh: bool = False):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if fresh:
            self.path.write_text("")
        self._writer = None
        if tensorboard is not None:
            from humanise.extras import available

            if available("train"):
                from torch.utils.tensorboard import SummaryWriter

                self._writer = SummaryWriter(str(tensorboard))
            else:
                log.warning("tensorboard is not installed: no TensorBoard logs (metrics.jsonl "
                            "has every row; pip install 'humanise[train]' for them)")

    def write(self, row: dict[str, Any]) -> None:
        from humanise.errors import WriteError

        try:
            with open(self.path, "a") as f:
                f.write(json.dumps(row) + "\n")
        except OSError as error:
            raise WriteError.of(error, self.path) from None
        if self._writer is not None:
            for key, value in row.items():
                if key not in ("step", "epoch") and isinstance(value, (int, float)):
                    self._writer.add_scalar(key, value, row["step"])

    def forget_after(self, step: int) -> None:
        """Drop the rows of steps after ``step`` (a killed run wrote them after its last
        checkpoint; the resumed run writes them again)."""
        from humanise.io_utils import write_text_atomic

        if self.path.is_file():
            rows = [line for line in self.path.read_text().splitlines()
                    if line.strip() and json.loads(line)["step"] <= step]
            write_text_atomic(self.path, "".join(r + "\n" for r in rows))

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()


class TrainingSteps:
    """Optimiser steps ``done`` .. ``total`` of one run, each setting the scheduled
    learning rates, back-propagating, clipping the gradient norm of ``clip_params`` (all
    the optimiser's parameters by default) to ``grad_clip`` when positive, stepping, and
    advancing the progress bar."""

    def __init__(self, optimizer: torch.optim.Optimizer, total: int, *,
                 schedule: str = "cosine", done: int = 0, grad_clip: float = 0.0,
                 clip_params: Iterable[nn.Parameter] | None = None, desc: str = "train",
                 progress: bool = False) -> None:
        from tqdm import tqdm

        if schedule not in SCHEDULES:
            raise ValueError(f"schedule {schedule!r}: expected one of {', '.join(SCHEDULES)}")
        self.optimizer, self.total, self.done = optimizer, total, done
        self.factor = SCHEDULES[schedule]
        self.base_lrs = [group["lr"] for group in optimizer.param_groups]
        self.grad_clip = grad_clip
        self.clip_params = (list(clip_params) if clip_params is not None else
                            [p for group in optimizer.param_groups for p in group["params"]])
        self.bar = tqdm(total=total, initial=done, desc=desc, unit="step",
                        disable=not progress, dynamic_ncols=True)

    @property
    def finished(self) -> bool:
        return self.done >= self.total

    @property
    def lr(self) -> float:
        """The first group's learning rate of the latest step."""
        return float(self.optimizer.param_groups[0]["lr"])

    def take(self, loss: Tensor, postfix: dict[str, Any] | None = None) -> float:
        """One optimiser step on ``loss``; returns its value."""
        factor = self.factor(self.done, self.total)
        for group, base in zip(self.optimizer.param_groups, self.base_lrs, strict=True):
            group["lr"] = base * factor
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if self.grad_clip > 0:
            nn.utils.clip_grad_norm_(self.clip_params, self.grad_clip)
        self.optimizer.step()
        self.done += 1
        self.bar.update(1)
        if postfix:
            self.bar.set_postfix(postfix)
        return float(loss.detach())

    def close(self) -> None:
        self.bar.close()
