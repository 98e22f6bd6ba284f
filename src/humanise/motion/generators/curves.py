"""Smooth scalar profiles and small rotation helpers for the procedural motions (numpy)."""

from __future__ import annotations

import numpy as np
from scipy.interpolate import PchipInterpolator
from scipy.spatial.transform import Rotation


def smoothstep(x: np.ndarray | float) -> np.ndarray:
    """Minimum-jerk ease from 0 to 1 on [0, 1] (zero velocity and acceleration at both
    ends), clamped outside."""
    x = np.clip(np.asarray(x, dtype=np.float64), 0.0, 1.0)
    return x * x * x * (10.0 + x * (-15.0 + 6.0 * x))


def ramp(t: np.ndarray, start: float, stop: float) -> np.ndarray:
    """``smoothstep`` of ``t`` mapped from ``[start, stop]`` (a step when they coincide)."""
    if stop <= start:
        return (np.asarray(t) >= start).astype(np.float64)
    return smoothstep((np.asarray(t) - start) / (stop - start))


def bump(t: np.ndarray, start: float, peak: float, stop: float) -> np.ndarray:
    """0 outside ``[start, stop]``, 1 at ``peak``, smooth in between."""
    return ramp(t, start, peak) * (1.0 - ramp(t, peak, stop))


def keyframes(t: np.ndarray, times: list[float], values: list[float]) -> np.ndarray:
    """Monotone cubic (PCHIP) interpolation through ``(times, values)``, held at the ends;
    it never overshoots the key values."""
    t = np.clip(np.asarray(t, dtype=np.float64), times[0], times[-1])
    return PchipInterpolator(times, values)(t)


def rot_x(angle: np.ndarray | float) -> np.ndarray:
    return _axis_rotation(angle, 0)


def rot_y(angle: np.ndarray | float) -> np.ndarray:
    return _axis_rotation(angle, 1)


def rot_z(angle: np.ndarray | float) -> np.ndarray:
    return _axis_rotation(angle, 2)


def _axis_rotation(angle: np.ndarray | float, axis: int) -> np.ndarray:
    angle = np.asarray(angle, dtype=np.float64)
    rotvec = np.zeros(angle.shape + (3,))
    rotvec[..., axis] = angle
    return Rotation.from_rotvec(rotvec.reshape(-1, 3)).as_matrix().reshape(angle.shape + (3, 3))


def slerp_matrices(a: np.ndarray, b: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Per-frame spherical interpolation between rotation matrices ``a`` and ``b``."""
    w = np.asarray(w, dtype=np.float64)
    rel = Rotation.from_matrix(np.swapaxes(a, -1, -2) @ b).as_rotvec()
    return a @ Rotation.from_rotvec(rel * w[..., None]).as_matrix()


def heading_rotation(heading: np.ndarray | float) -> np.ndarray:
    """The yaw turning the canonical facing (-y) to the direction ``heading`` (radians in
    the xy-plane, measured from +x)."""
    return rot_z(np.asarray(heading) + np.pi / 2)
