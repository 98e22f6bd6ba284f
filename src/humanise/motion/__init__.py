"""Motion clips on the canonical skeleton: the Motion type, its file format, importers
(BVH, AMASS, BABEL), resampling, retargeting, measures and the procedural library (its
clips by action name: ``humanise.synth.actions.procedural``)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from humanise.motion.io import (
    is_humanise_motion,
    load_motion,
    load_motions,
    save_motion,
    save_motions,
)
from humanise.motion.resample import resample
from humanise.motion.types import DEFAULT_FPS, Motion

if TYPE_CHECKING:
    from humanise.body.types import BodyModel

__all__ = ["DEFAULT_FPS", "Motion", "load", "load_motion", "load_motions", "resample",
           "save_motion", "save_motions"]


def load(path: str | Path, model: BodyModel | None = None, *, action: str | None = None,
         scale: float | None = None, clean: bool = True) -> Motion:
    """Any supported motion file as a Motion at 30 fps on ``model`` (default: anny).

    ``.bvh``: BVH import; ``.npz`` in the project's format: read as is; other ``.npz``:
    AMASS import. ``action`` labels imported clips; ``scale`` converts BVH units to metres;
    ``clean=False`` keeps a BVH clip as it is (no floor grounding, no foot locking).
    """
    from humanise.errors import UserError

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".npz" and is_humanise_motion(path):
        motion = load_motion(path)
        if action is not None:
            motion.action = action
        return motion
    if suffix not in (".bvh", ".npz"):
        raise UserError("unknown motion format: expected .bvh or .npz (humanise or AMASS)",
                        path)
    if model is None:
        from humanise import body

        model = body.load("anny")
    if suffix == ".bvh":
        from humanise.motion.bvh import import_bvh

        return import_bvh(path, model, scale=scale, action=action, clean=clean)
    from humanise.motion.amass import import_amass

    return import_amass(path, model, action=action)
