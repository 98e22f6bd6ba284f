"""The viewer's opening view: where the browser's camera starts, which scene points it sends
first and which of them start hidden.

The camera looks down ``ELEVATION_DEG`` on the bodies from the open side of the room
(``cutaway.open_side``, preferring to look from the room's centre towards the bodies, so the
room is behind them); without motions it looks at the room's centre. Hidden at first (a GUI
toggle shows them): the ceiling (``cutaway.ceiling``) and the near side, everything above
the floor band on the camera's side of a vertical clip plane ``VIEW_MARGIN`` in front of the
bodies (``cutaway.near_side``). The browser gets a seeded random subset of at most
``VIEW_POINTS`` points first, which it receives in a moment even for a scan of half a million
points.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from jaxtyping import Float, Int

from humanise.scene.types import Scene
from humanise.viz import cutaway
from humanise.viz.camera import Camera, side_view

if TYPE_CHECKING:
    from humanise.viz.viewer import Track

VIEW_POINTS = 80_000  # points sent first: a moment's transfer, dense enough to see a room
VIEW_MARGIN = 1.5  # metres in front of the bodies: the browser's camera is high, keep more
ELEVATION_DEG = 35.0
MIN_DISTANCE = 3.5  # metres from the camera to what it looks at
FOCUS_POSES = 30  # poses of each motion that stand for it


@dataclasses.dataclass(frozen=True)
class OpeningView:
    """Attributes:
        position: ``[3]`` the camera's position.
        look_at: ``[3]`` the point it looks at.
        hidden: ``[N]`` bool, one per scene point: hidden until the user shows them.
    """

    position: Float[np.ndarray, " 3"]
    look_at: Float[np.ndarray, " 3"]
    hidden: np.ndarray


def display_subset(count: int, limit: int = VIEW_POINTS, seed: int = 0) -> Int[np.ndarray, " K"]:
    """Sorted indices of at most ``limit`` of ``count`` points, a seeded random subset."""
    if count <= limit:
        return np.arange(count)
    return np.sort(np.random.default_rng(seed).choice(count, size=limit, replace=False))


def _poses(track: Track) -> Float[np.ndarray, "T V 3"]:
    frames = np.unique(np.linspace(0, track.num_frames - 1, FOCUS_POSES).astype(int))
    return np.asarray(track.vertices[frames], dtype=np.float64)


def opening_view(scene: Scene, tracks: Sequence[Track]) -> OpeningView:
    """The opening view of ``scene`` (with at least one point) with the bodies of
    ``tracks`` (see the module docstring)."""
    points = np.asarray(scene.points, dtype=np.float64)
    low, high = points.min(0), points.max(0)
    centre = (low + high) / 2
    focus = (np.concatenate([_poses(t).reshape(-1, 3) for t in tracks]) if tracks
             else centre[None])
    hidden = cutaway.ceiling(scene, float(focus[:, 2].max()))
    f_low, f_high = focus.min(0), focus.max(0)
    target = (f_low + f_high) / 2
    towards = target[:2] - centre[:2]
    preferred = towards if np.linalg.norm(towards) > 0.3 else np.array([0.0, 1.0])
    direction = cutaway.horizontal(preferred)
    if tracks and (~hidden).any():
        def camera_for(d: np.ndarray) -> Camera:
            return side_view(f_low, f_high, d, 640, 480, elevation_deg=ELEVATION_DEG)

        direction = cutaway.open_side(points[~hidden], _poses(tracks[0]), tracks[0].faces,
                                      preferred, False, camera_for)
    hidden |= cutaway.near_side(points, direction, focus, margin=VIEW_MARGIN)
    elevation = np.radians(ELEVATION_DEG)
    forward = np.array([direction[0] * np.cos(elevation), direction[1] * np.cos(elevation),
                        -np.sin(elevation)])
    distance = max(MIN_DISTANCE, 0.6 * float(np.linalg.norm(high[:2] - low[:2])))
    return OpeningView(position=target - distance * forward, look_at=target, hidden=hidden)
