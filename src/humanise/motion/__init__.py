"""Motion clips on the canonical skeleton: the Motion type, its file format, importers
(BVH, AMASS, BABEL), resampling, retargeting, measures and the procedural library."""

from humanise.motion.io import load_motion, save_motion
from humanise.motion.resample import resample
from humanise.motion.types import ACTIONS, ANCHOR_FRAME, DEFAULT_FPS, Motion

__all__ = ["ACTIONS", "ANCHOR_FRAME", "DEFAULT_FPS", "Motion", "load_motion", "resample",
           "save_motion"]
