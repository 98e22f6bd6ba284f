"""Fronts that face into the room (``humanise.scene.fronts``): furniture whose front meets
the wall it stands against turns round; one facing the room, or hemmed in on both sides,
stays as it is."""

from __future__ import annotations

import dataclasses

import numpy as np

from humanise.scene.boxes import front_from_yaw
from humanise.scene.fronts import face_into_room
from humanise.scene.rooms import furniture as kit
from tests.synth.scenes import room

# a wall 5 cm thick whose inner face is at y = -2.4
WALL = ((0.0, -2.45, 1.2), (2.5, 0.05, 1.2))


def against_the_wall(walls=(WALL,)):
    """A room with a sofa whose back would touch the wall at y = -2.4."""
    scene = room([(kit.sofa(np.random.default_rng(0)), (0.0, 0.0), 0.0)], list(walls))
    sofa = next(o for o in scene.objects if o.label == "sofa")
    depth = float(sofa.size[1])
    centre = np.array([0.0, -2.4 + depth / 2 + 0.02, sofa.center[2]])
    return scene, sofa, centre


def facing(sofa, centre, yaw: float):
    return dataclasses.replace(sofa, center=centre, yaw=yaw, front=front_from_yaw(yaw))


def turned(scene, obj):
    others = [o for o in scene.objects if o.id != obj.id]
    out = face_into_room([*others, obj], scene.points, scene.semantic_ids, scene.instance_ids)
    return out[-1]


def test_a_front_into_the_wall_turns_round():
    scene, sofa, centre = against_the_wall()
    yaw = next(y for y in (0.0, np.pi) if front_from_yaw(y)[1] < -0.99)  # faces -y: the wall
    fixed = turned(scene, facing(sofa, centre, yaw))
    np.testing.assert_allclose(fixed.front, [0.0, 1.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(front_from_yaw(fixed.yaw), fixed.front, atol=1e-9)
    np.testing.assert_allclose(fixed.size, sofa.size)  # a half turn keeps the box


def test_a_front_into_the_room_stays():
    scene, sofa, centre = against_the_wall()
    yaw = next(y for y in (0.0, np.pi) if front_from_yaw(y)[1] > 0.99)
    kept = facing(sofa, centre, yaw)
    assert turned(scene, kept) is kept


def test_hemmed_in_on_both_sides_it_stays():
    _, sofa, _ = against_the_wall()
    depth = float(sofa.size[1])
    across = ((0.0, -2.4 + depth + 0.1, 1.2), (2.5, 0.05, 1.2))  # a wall in front too
    scene, sofa, centre = against_the_wall((WALL, across))
    yaw = next(y for y in (0.0, np.pi) if front_from_yaw(y)[1] < -0.99)
    hemmed = facing(sofa, centre, yaw)
    assert turned(scene, hemmed) is hemmed
