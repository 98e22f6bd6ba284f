"""Motion clips on the canonical skeleton: the Motion type, its file format, importers
(BVH, AMASS, BABEL), resampling, retargeting, measures and the procedural library."""

from humanise.motion.io import load_motion, load_motions, save_motion, save_motions
from humanise.motion.resample import resample
from humanise.motion.types import ACTIONS, ANCHOR_FRAME, DEFAULT_FPS, Motion

__all__ = ["ACTIONS", "ANCHOR_FRAME", "DEFAULT_FPS", "Motion", "load_motion", "load_motions",
           "resample", "save_motion", "save_motions"]
