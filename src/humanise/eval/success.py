"""Success rates a user understands: did the body do what the sentence asked, with that
object, without walking through another one? Each action's spec says what that means
(``ActionSpec.succeeds``, made of the tests in ``humanise.synth.actions.success``: sit and
lie down rest on the target at the last frame, stand up at the first, walk ends beside it,
facing it, standing); this is the per-case wrapper the evaluation calls."""

from __future__ import annotations

from typing import Any

import numpy as np

from humanise.synth.actions import spec
from humanise.synth.actions.success import Judged, SuccessScene


class SuccessTest:
    """The test of one case, prepared once for its samples."""

    def __init__(self, case, feet: np.ndarray, tree: Any = None) -> None:
        """``feet``: the mask of the foot vertices of the meshes it will judge; ``tree``:
        a ``cKDTree`` over the scene's non-floor points when the caller has one."""
        self.case = case
        self.rules = spec(case.action)
        self.scene = SuccessScene(case.scene, case.target, case.target_group, case.floor_z,
                                  feet, tree)

    def judged_frame(self, joints: np.ndarray) -> int:
        """The frame of a sample (its joints ``[T, 22, 3]``) the test judges."""
        return self.rules.judged_frame(self.scene, joints)

    def __call__(self, joints: np.ndarray, global_orient: np.ndarray, frame: int,
                 vertices: np.ndarray, faces: np.ndarray, around: np.ndarray) -> bool:
        """Whether a sample succeeds, from its joints ``[T, 22, 3]``, global orientation
        ``[T, 3]`` and its body mesh ``[V, 3]`` at the judged ``frame`` (the anchor)."""
        return self.rules.succeeds(self.scene, Judged(joints, global_orient, frame, vertices,
                                                      faces, around))
