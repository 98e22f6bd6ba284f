"""Inputs of the viewer and the renders: motion files and per-point weights (scene specs:
``humanise.scene.specs``).

Each reader raises ``UserError`` (one line naming the file and the problem) for bad input.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np
from jaxtyping import Float

from humanise.errors import UserError
from humanise.io_utils import read_npy, read_npz
from humanise.motion.types import Motion


def load_motion_files(paths: list[Path]) -> list[tuple[str, Motion]]:
    """Every sample of every motion file, named ``file`` (one sample) or ``file[k]``."""
    from humanise.motion import load_motions

    named = []
    for path in paths:
        motions = load_motions(path)
        for k, motion in enumerate(motions):
            named.append((path.stem if len(motions) == 1 else f"{path.stem}[{k}]", motion))
    return named


class TimelineStep(NamedTuple):
    """One step of a multi-step motion (``humanise.model.steps``): frames
    ``first_frame`` to ``last_frame`` (inclusive) do ``text``."""

    first_frame: int
    last_frame: int
    text: str


def step_at(steps: Sequence[TimelineStep], frame: int) -> tuple[int, TimelineStep] | None:
    """The (index, step) a frame belongs to (a shared first frame: the later step's)."""
    found = None
    for number, step in enumerate(steps):
        if step.first_frame <= frame <= step.last_frame:
            found = (number, step)
    return found


def load_steps(path: str | Path) -> tuple[TimelineStep, ...]:
    """The steps of a multi-step generation file (``steps_json``), or none for any other
    motion file."""
    import json

    path = Path(path)
    if path.suffix.lower() != ".npz":
        return ()
    arrays = read_npz(path, "motion file", keys=("steps_json",))
    if "steps_json" not in arrays:
        return ()
    try:
        steps = json.loads(str(arrays["steps_json"]))
        return tuple(TimelineStep(int(s["first_frame"]), int(s["last_frame"]), str(s["text"]))
                     for s in steps)
    except (ValueError, TypeError, KeyError) as err:
        raise UserError(f"field 'steps_json' is not a list of steps ({err})", path) from None


def load_weights(path: str | Path, num_points: int) -> Float[np.ndarray, " N"]:
    """Per-point weights, one per scene point: a ``.npy`` file holding ``[N]`` (or
    ``[N, 1]``) finite floats, or the ``attention`` array of a ``humanise generate`` file."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".npz":
        arrays = read_npz(path, "generation file", keys=("attention",))
        if "attention" not in arrays:
            raise UserError("no attention in this file (humanise generate writes one, "
                            "except for the concatenation ablation)", path)
        weights = arrays["attention"]
    elif suffix == ".npy":
        weights = read_npy(path, "attention weights file")  # sizes checked before loading
    else:
        raise UserError("attention weights must be a .npy file or a generation .npz", path)
    if weights.ndim == 2 and weights.shape[1] == 1:
        weights = weights[:, 0]
    if weights.ndim != 1 or not np.issubdtype(weights.dtype, np.number):
        raise UserError(f"expected an [N] array of numbers, got shape {weights.shape} "
                        f"of {weights.dtype}", path)
    if len(weights) != num_points:
        raise UserError(f"{len(weights)} weights for a scene of {num_points} points", path)
    weights = weights.astype(np.float64)
    if not np.isfinite(weights).all():
        raise UserError("weights contain non-finite values", path)
    return weights
