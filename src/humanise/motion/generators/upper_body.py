"""Upper-body parts shared by the generators: trunk bending spread over the spine, a head
that stays level, and arm directions in the chest frame."""

from __future__ import annotations

import numpy as np

from humanise.motion.generators.curves import rot_x, rot_y, rot_z


def spine_locals(flexion: np.ndarray, lateral: np.ndarray | float = 0.0,
                 twist: np.ndarray | float = 0.0) -> np.ndarray:
    """Local rotations ``[T, 3, 3, 3]`` of spine1..3 that together flex the trunk forward by
    ``flexion``, bend it towards the left by ``lateral`` and twist it (about z, to the
    left > 0) by ``twist`` radians, spread as 40 / 35 / 25 percent over the three joints."""
    flexion = np.asarray(flexion, dtype=np.float64)
    shape = flexion.shape
    lateral = np.broadcast_to(lateral, shape)
    twist = np.broadcast_to(twist, shape)
    parts = []
    for share in (0.4, 0.35, 0.25):
        parts.append(rot_z(share * twist) @ rot_x(share * flexion) @ rot_y(-share * lateral))
    return np.stack(parts, axis=-3)


def neck_head(pitch: np.ndarray, yaw: np.ndarray | float = 0.0,
              roll: np.ndarray | float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Neck and head local rotations sharing a head pitch (forward > 0), yaw and roll."""
    pitch = np.asarray(pitch, dtype=np.float64)
    yaw = np.broadcast_to(yaw, pitch.shape)
    roll = np.broadcast_to(roll, pitch.shape)
    neck = rot_z(0.5 * yaw) @ rot_x(0.5 * pitch) @ rot_y(0.5 * roll)
    head = rot_z(0.5 * yaw) @ rot_x(0.5 * pitch) @ rot_y(0.5 * roll)
    return neck, head


def arm_directions(side: str, swing: np.ndarray, abduction: np.ndarray | float,
                   elbow: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """Upper-arm and forearm unit directions in the chest frame.

    ``swing`` raises the arm forward (radians from hanging), ``abduction`` away from the
    body sideways, ``elbow`` bends the forearm forward from the upper arm's line.
    """
    swing = np.asarray(swing, dtype=np.float64)
    abduction = np.broadcast_to(abduction, swing.shape)
    elbow = np.broadcast_to(elbow, swing.shape)
    out = 1.0 if side == "left" else -1.0
    down = np.array([0.0, 0.0, -1.0])
    upper = (rot_x(-swing) @ rot_y(-out * abduction) @ down)
    fore = (rot_x(-(swing + elbow)) @ rot_y(-out * abduction * 0.6) @ down)
    return upper, fore
