"""Putting an imported clip's floor at z = 0."""

from __future__ import annotations

import dataclasses

import numpy as np

from humanise.body.regions import regions
from humanise.body.types import BodyModel
from humanise.motion.measures import pose
from humanise.motion.types import Motion


def ground_on_floor(motion: Motion, model: BodyModel, percentile: float = 5.0) -> Motion:
    """Shift the clip vertically so its feet rest on z = 0.

    The floor is taken as a low percentile over frames of the lowest foot vertex, so a few
    noisy frames (or a jump) do not lift the whole clip.
    """
    posed = pose(motion, model, "proxy")
    feet = regions(model, "proxy").feet
    lowest = posed.vertices[:, feet, 2].min(axis=1)
    shift = float(np.percentile(lowest, percentile))
    trans = motion.trans.astype(np.float64)
    trans[:, 2] -= shift
    return dataclasses.replace(motion, trans=trans,
                               source={**motion.source, "floor_shift_m": round(-shift, 5)})
