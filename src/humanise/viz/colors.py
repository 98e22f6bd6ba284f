"""Colours for the viewer and the renders: a colour map for per-point weights, a palette for
NYU40 classes, and the colours of bodies.

All colours are uint8 RGB unless a name says otherwise.
"""

from __future__ import annotations

import numpy as np
from jaxtyping import Float, Int

# matplotlib's viridis at 0.0, 0.1, ..., 1.0 (interpolated linearly in between).
_VIRIDIS = np.array([
    [68, 1, 84], [72, 36, 117], [65, 68, 135], [53, 95, 141], [42, 120, 142], [33, 145, 140],
    [34, 168, 132], [68, 191, 112], [122, 209, 81], [189, 223, 38], [253, 231, 37],
], dtype=np.float64)

# ScanNet's colour for each NYU40 class id (index 0: unlabelled).
NYU40_PALETTE = np.array([
    (0, 0, 0), (174, 199, 232), (152, 223, 138), (31, 119, 180), (255, 187, 120),
    (188, 189, 34), (140, 86, 75), (255, 152, 150), (214, 39, 40), (197, 176, 213),
    (148, 103, 189), (196, 156, 148), (23, 190, 207), (178, 76, 76), (247, 182, 210),
    (66, 188, 102), (219, 219, 141), (140, 57, 197), (202, 185, 52), (51, 176, 203),
    (200, 54, 131), (92, 193, 61), (78, 71, 183), (172, 114, 82), (255, 127, 14),
    (91, 163, 138), (153, 98, 156), (140, 153, 101), (158, 218, 229), (100, 125, 154),
    (178, 127, 135), (120, 185, 128), (146, 111, 194), (44, 160, 44), (112, 128, 144),
    (96, 207, 209), (227, 119, 194), (213, 92, 176), (94, 106, 211), (82, 84, 163),
    (100, 85, 144),
], dtype=np.uint8)
UNLABELLED_COLOR = (128, 128, 128)

# Bodies: one colour per motion shown together (cycled), the target and anchor highlights.
BODY_COLORS: tuple[tuple[int, int, int], ...] = (
    (86, 136, 222), (235, 126, 58), (80, 176, 104), (200, 82, 160), (150, 120, 220),
    (60, 180, 190), (220, 190, 60), (160, 100, 70),
)
TARGET_COLOR = (230, 40, 40)
ANCHOR_COLOR = (255, 170, 0)


def viridis(values: Float[np.ndarray, " N"]) -> Int[np.ndarray, "N 3"]:
    """Colours for values in [0, 1] (clipped)."""
    x = np.clip(np.asarray(values, dtype=np.float64), 0.0, 1.0) * (len(_VIRIDIS) - 1)
    lo = np.minimum(np.floor(x).astype(np.int64), len(_VIRIDIS) - 2)
    w = (x - lo)[..., None]
    return np.rint((1 - w) * _VIRIDIS[lo] + w * _VIRIDIS[lo + 1]).astype(np.uint8)


def normalise_weights(weights: Float[np.ndarray, " N"]) -> Float[np.ndarray, " N"]:
    """Weights rescaled to [0, 1] (min to 0, max to 1; constant weights map to 0.5)."""
    w = np.asarray(weights, dtype=np.float64)
    low, high = float(w.min()), float(w.max())
    if high - low < 1e-12:
        return np.full_like(w, 0.5)
    return (w - low) / (high - low)


def class_colors(semantic_ids: Int[np.ndarray, " N"]) -> Int[np.ndarray, "N 3"]:
    """ScanNet's NYU40 colours for per-point class ids (grey for ids outside 1..40)."""
    ids = np.asarray(semantic_ids, dtype=np.int64)
    known = (ids >= 1) & (ids < len(NYU40_PALETTE))
    out = np.empty((len(ids), 3), dtype=np.uint8)
    out[:] = UNLABELLED_COLOR
    out[known] = NYU40_PALETTE[ids[known]]
    return out


def body_color(index: int) -> tuple[int, int, int]:
    return BODY_COLORS[index % len(BODY_COLORS)]


def gradient(start: tuple[int, int, int], stop: tuple[int, int, int],
             count: int) -> Int[np.ndarray, "K 3"]:
    """``count`` colours from ``start`` to ``stop`` (both included)."""
    w = np.linspace(0.0, 1.0, count)[:, None] if count > 1 else np.ones((1, 1))
    return np.rint((1 - w) * np.asarray(start) + w * np.asarray(stop)).astype(np.uint8)
