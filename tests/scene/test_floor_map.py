"""The floor map (``humanise.scene.floor_map``): inside the room where the floor is, outside
past its edge and through its walls, sparse sampling closed without growing the room; and
the evaluation's ``outside_room_rate`` of a body that walks out through a wall."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from humanise.data.report import sample_quality
from humanise.motion.measures import pose
from humanise.scene import procedural
from humanise.scene.floor_map import FloorMap
from tests.synth.scenes import room
from tests.viz.conftest import walking_motion


def test_a_square_floor_is_inside_and_its_surroundings_are_not():
    scene = room([], size=4.0, density=60.0)  # about 1 point per 0.13 m: gaps to close
    floor = FloorMap.from_scene(scene)
    assert floor is not None
    inside = floor.inside(np.array([[0.0, 0.0], [1.8, 1.8], [-1.9, 0.3], [1.0, -1.5]]))
    assert inside.all()
    beyond = floor.inside(np.array([[2.3, 0.0], [0.0, -2.3], [9.0, 9.0], [-3.0, 0.0]]))
    assert not beyond.any()  # the closing fills holes, not the outside


def test_a_scene_without_floor_points_has_no_map():
    scene = room([], size=4.0)
    no_floor = dataclasses.replace(scene, semantic_ids=np.zeros_like(scene.semantic_ids))
    assert FloorMap.from_scene(no_floor) is None


def test_a_procedural_room_ends_at_its_walls():
    scene = procedural(3)
    floor = FloorMap.from_scene(scene)
    walls = [o for o in scene.objects if o.label == "wall"]
    assert floor is not None and walls
    lo = scene.points[:, :2].min(0)
    hi = scene.points[:, :2].max(0)
    centre = (lo + hi) / 2
    assert floor.inside(centre[None])[0]
    assert not floor.inside(np.array([[hi[0] + 0.5, centre[1]], [centre[0], lo[1] - 0.5]])).any()


def test_a_body_walking_out_through_a_wall_is_outside_for_those_frames(anny_model):
    scene = room([], size=4.0)  # the floor ends at x = 2 m
    target = scene.objects[0].id
    across = walking_motion(anny_model, 60, offset=(2.0, 0.0))  # x from 1.5 to 2.5 m
    centres = pose(across, anny_model, "proxy").vertices.mean(1)
    beyond = float((centres[:, 0] > 2.0).mean())
    q = sample_quality(across, target, 0, 0.0, scene, anny_model, frame_step=1)
    assert 0.3 < beyond < 0.7
    assert q["outside_room_rate"] == pytest.approx(beyond, abs=0.1)  # the edge: one cell
    inside = sample_quality(walking_motion(anny_model, 60), target, 0, 0.0, scene,
                            anny_model, frame_step=1)
    assert inside["outside_room_rate"] == 0.0
