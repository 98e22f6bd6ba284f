"""Stepping out of the target: a sample decoded inside the object it should stand beside.

The decoder places the body relative to the object's centre. For the actions done beside
an object (walk to, turn to, jump up in front of, open, place) a sample can end with its
pelvis inside the object's footprint: in a room unlike the training rooms the prior's
sample of "where to stand around it" tends to the middle of the places around it (22-58 %
of those actions' samples in unseen procedural rooms, nearly every walk in the real
living room). The refinement's gradients cannot mend that: from inside, the nearest way
out is as likely the back against the wall as the open front.

So before the optimisation a sample whose anchor pelvis is closer than half the action's
``ActionSpec.standoff`` to the footprint is moved to a free standing place: a point
``standoff`` metres outside the footprint, over the floor, on the room's side of the
walls, with no scene point within ``BODY_RADIUS`` of a column from the ankles to the head,
the one nearest where the pelvis path entered that margin (a walk ends where it came
from; a body inside at every frame moves to the free place nearest its anchor pelvis).
A clip that travels is bent by a shift that grows with the distance it has walked
(nothing at its start, all of it from the anchor on), so planted feet slide little, and
turns over its last second to face the target's nearest point; a clip done on the spot
moves rigidly and turns, whole, about its anchor pelvis to face it. With no free place a
sample stays as decoded.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np
import torch
from jaxtyping import Float
from torch import Tensor

from humanise.scene.types import SceneObject
from humanise.synth.actions.footprint import footprint_distance, footprint_sdf


class Beside(Protocol):
    """What stepping out reads of a sample's target (``refine.RefineTarget`` has it)."""

    target: SceneObject
    floor_z: float
    obstacles: Any  # ``refine.Obstacles``

BODY_RADIUS = 0.2  # metres from the pelvis column to the nearest scene point
COLUMN = (0.15, 0.45, 0.75, 1.05, 1.35, 1.65)  # heights over the floor the column is tested at
FLOOR_GAP = 0.1  # metres: a place farther than this from every floor point is off the floor
RING_SPACING = 0.05  # metres between candidate places along the ring
TRAVELLING = 0.5  # metres of pelvis path before the anchor: more is a clip that travels
TURN_FRAMES = 30  # frames over which a bent walk turns to face the target at its end


def ring(target: SceneObject, distance: float, spacing: float = RING_SPACING) -> np.ndarray:
    """Points ``[N, 2]`` every ``spacing`` metres on the curve ``distance`` metres outside
    the footprint (its sides pushed out, its corners rounded), scene frame."""
    hx, hy = target.size[:2] / 2
    pieces = []
    for corner, (sx, sy) in enumerate(((1, 1), (-1, 1), (-1, -1), (1, -1))):
        # the side leaving this corner anticlockwise, then the next corner's arc
        start = math.pi / 2 * corner
        n_arc = max(2, math.ceil(math.pi / 2 * distance / spacing))
        angles = start + np.linspace(0, math.pi / 2, n_arc, endpoint=False)
        pieces.append(np.stack([sx * hx + distance * np.cos(angles),
                                sy * hy + distance * np.sin(angles)], -1))
        side = 2 * (hx if corner % 2 == 0 else hy)
        a = np.array([sx * hx, sy * hy]) + distance * np.array([math.cos(start + math.pi / 2),
                                                                math.sin(start + math.pi / 2)])
        step = np.array([-sx, 0.0]) if corner % 2 == 0 else np.array([0.0, -sy])
        n_side = max(1, math.ceil(side / spacing))
        pieces.append(a + np.linspace(0, side, n_side, endpoint=False)[:, None] * step)
    local = np.concatenate(pieces)
    c, s = math.cos(target.yaw), math.sin(target.yaw)
    return local @ np.array([[c, s], [-s, c]]) + target.center[:2]


def free_places(xy: np.ndarray, floor_z: float, obstacles) -> np.ndarray:
    """Which places ``[N, 2]`` a body can stand at (``obstacles``: the refinement's
    ``Obstacles``): over the floor, on the room's side of its nearest wall (the walls'
    normals point into the room) and no scene point within ``BODY_RADIUS`` of the column
    over it."""
    if obstacles.floor_tree is None:
        return np.zeros(len(xy), dtype=bool)
    ok = obstacles.floor_tree.query(xy, k=1, distance_upper_bound=FLOOR_GAP)[0] < np.inf
    if obstacles.wall_tree is not None:
        waist = np.column_stack([xy, np.full(len(xy), floor_z + COLUMN[2])])
        nearest = obstacles.walls[obstacles.wall_tree.query(waist, k=1)[1]]
        inward = obstacles.normals[nearest, :2]
        ok &= ((xy - obstacles.points[nearest, :2]) * inward).sum(-1) >= 0
    if obstacles.tree is not None:
        column = np.concatenate([np.column_stack([xy, np.full(len(xy), floor_z + h)])
                                 for h in COLUMN])
        gap = obstacles.tree.query(column, k=1, distance_upper_bound=BODY_RADIUS)[0]
        ok &= np.isinf(gap).reshape(len(COLUMN), len(xy)).all(axis=0)
    return ok


def entry_point(pelvis: np.ndarray, target: SceneObject, margin: float, anchor: int
                ) -> np.ndarray:
    """Where a pelvis path ``[T, 2]`` last came within ``margin`` of the footprint before
    its ``anchor`` frame: the last frame outside it; the anchor's own place when none is."""
    outside = footprint_sdf(target, pelvis[:anchor + 1]) >= margin
    frames = np.flatnonzero(outside)
    return pelvis[frames[-1] if len(frames) else anchor]


def step_out(trans: Float[Tensor, "K T 3"], rotations: Float[Tensor, "K T 22 3 3"],
             pelvis_offset: Float[Tensor, " 3"], targets: Sequence[Beside], standoff: float,
             anchor: int) -> tuple[Tensor, Tensor, np.ndarray]:
    """Each sample whose anchor pelvis is closer than half ``standoff`` to its target's
    footprint moved to a free place ``standoff`` outside it (see the module doc), and
    which samples moved (``[K]``); ``targets``: each sample's, ``pelvis_offset``: the
    pelvis joint less ``trans`` (the rest pose's pelvis)."""
    k, frames = trans.shape[:2]
    trans, rotations = trans.clone(), rotations.clone()
    pelvis = (trans + pelvis_offset).detach().numpy().astype(np.float64)
    moved = np.zeros(k, dtype=bool)
    free: dict[int, np.ndarray] = {}  # each target's free places, found once
    for i, target in enumerate(targets):
        obj = target.target
        if footprint_sdf(obj, pelvis[i, anchor, :2]) >= 0.5 * standoff:
            continue
        if obj.id not in free:
            places = ring(obj, standoff)
            free[obj.id] = places[free_places(places, target.floor_z, target.obstacles)]
        if not len(free[obj.id]):
            continue
        came_from = entry_point(pelvis[i, :, :2], obj, standoff, anchor)
        best = free[obj.id][np.argmin(np.linalg.norm(free[obj.id] - came_from, axis=1))]
        shift = best - pelvis[i, anchor, :2]
        path = np.linalg.norm(np.diff(pelvis[i, :anchor + 1, :2], axis=0), axis=1)
        if path.sum() > TRAVELLING:  # bend the walk: the shift grows with the path walked
            share = np.concatenate([[0.0], np.cumsum(path) / path.sum(),
                                    np.ones(frames - anchor - 1)])
            trans[i, :, :2] += torch.as_tensor(share[:, None] * shift, dtype=trans.dtype)
            _face_at_the_end(trans[i], rotations[i], pelvis_offset, obj, anchor)
        else:  # on the spot: move it whole and turn it to face the target
            trans[i, :, :2] += torch.as_tensor(shift, dtype=trans.dtype)
            _face(trans[i], rotations[i], pelvis_offset, obj, anchor)
        moved[i] = True
    return trans, rotations, moved


def _turn_needed(trans: Tensor, rotations: Tensor, pelvis_offset: Tensor,
                 target: SceneObject, anchor: int) -> tuple[float, Tensor]:
    """The turn (radians, in (-pi, pi]) that makes one clip face the target's nearest
    footprint point at its anchor frame (anny's front is its -y axis), and the anchor
    pelvis."""
    centre = (trans[anchor] + pelvis_offset).detach()
    forward = -rotations[anchor, 0, :2, 1]
    _, nearest = footprint_distance(target, centre[:2].numpy()[None].astype(np.float64))
    towards = torch.as_tensor(nearest[0], dtype=trans.dtype) - centre[:2]
    turn = float(torch.atan2(towards[1], towards[0]) - torch.atan2(forward[1], forward[0]))
    return math.remainder(turn, 2 * math.pi), centre


def _yaw(angle: Float[Tensor, " T"]) -> Float[Tensor, "T 3 3"]:
    c, s = torch.cos(angle), torch.sin(angle)
    zero, one = torch.zeros_like(angle), torch.ones_like(angle)
    return torch.stack([torch.stack([c, -s, zero], -1), torch.stack([s, c, zero], -1),
                        torch.stack([zero, zero, one], -1)], -2)


def _face(trans: Tensor, rotations: Tensor, pelvis_offset: Tensor, target: SceneObject,
          anchor: int) -> None:
    """Turn one clip done on the spot, whole, about the vertical through its anchor pelvis
    so that it faces the target there."""
    turn, centre = _turn_needed(trans, rotations, pelvis_offset, target, anchor)
    yaw = _yaw(torch.full((len(trans),), turn, dtype=trans.dtype))
    pelvis = trans + pelvis_offset
    trans[:] = centre + torch.einsum("tij,tj->ti", yaw, pelvis - centre) - pelvis_offset
    rotations[:, 0] = yaw @ rotations[:, 0]


def _face_at_the_end(trans: Tensor, rotations: Tensor, pelvis_offset: Tensor,
                     target: SceneObject, anchor: int) -> None:
    """Turn a walk towards the target over its last ``TURN_FRAMES`` before the anchor
    (each frame about its own pelvis, a smooth step from none to the whole turn)."""
    turn, _ = _turn_needed(trans, rotations, pelvis_offset, target, anchor)
    t = torch.arange(len(trans), dtype=trans.dtype)
    x = ((t - (anchor - TURN_FRAMES)) / TURN_FRAMES).clamp(0, 1)
    rotations[:, 0] = _yaw(turn * x * x * (3 - 2 * x)) @ rotations[:, 0]
