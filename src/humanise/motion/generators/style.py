"""Seeded style sampling shared by the procedural generators."""

from __future__ import annotations

from typing import Any

import numpy as np

from humanise.body.types import BodyModel

# anny phenotype ranges for adults of varied build (0.5 is anny's average, 1.63 m)
_ANNY_RANGES = {"gender": (0.0, 1.0), "age": (0.45, 0.75), "muscle": (0.25, 0.75),
                "weight": (0.3, 0.7), "height": (0.35, 0.65), "proportions": (0.35, 0.65)}


class StyleSampler:
    """Draws named style values from a seeded generator and records them.

    A value given by the caller (``overrides``) wins over the draw, and is recorded too, so
    every clip's source metadata says exactly which values made it.
    """

    def __init__(self, rng: np.random.Generator, overrides: dict[str, Any]):
        self.rng = rng
        self.overrides = dict(overrides)
        self.values: dict[str, Any] = {}

    def uniform(self, name: str, low: float, high: float) -> float:
        draw = float(self.rng.uniform(low, high))  # always draw: later draws stay stable
        value = float(self.overrides.pop(name, draw))
        self.values[name] = value
        return value

    def choice(self, name: str, options: tuple[Any, ...]) -> Any:
        draw = options[int(self.rng.integers(len(options)))]
        value = self.overrides.pop(name, draw)
        if value not in options:
            raise ValueError(f"style {name}={value!r}: choose one of {options}")
        self.values[name] = value
        return value

    def integer(self, name: str, low: int, high: int) -> int:
        """An integer in ``[low, high]`` (a given value is brought into that range: the
        bounds keep the clip feasible, e.g. within its length limit)."""
        draw = int(self.rng.integers(low, high + 1))
        value = min(max(int(self.overrides.pop(name, draw)), low), high)
        self.values[name] = value
        return value

    def check_used(self) -> None:
        if self.overrides:
            raise ValueError(f"unknown style parameters: {', '.join(sorted(self.overrides))}")


def sample_betas(model: BodyModel, style: StyleSampler) -> np.ndarray:
    """A body shape: anny phenotypes drawn from adult ranges; other backends keep their
    average shape with small shape-coefficient noise."""
    default = model.default_betas(1)[0].detach().cpu().double().numpy()
    if model.backend == "anny":
        return np.array([style.uniform(f"shape_{name}", *_ANNY_RANGES[name])
                         for name in model.beta_names])
    noise = np.array([style.uniform(f"shape_{k}", -1.0, 1.0) for k in range(min(4, len(default)))])
    betas = default.copy()
    betas[: len(noise)] += noise
    return betas
