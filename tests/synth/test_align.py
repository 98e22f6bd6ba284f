"""Placement search: known answers on hand-built rooms, pruning equal to exhaustive."""

from __future__ import annotations

import numpy as np
import pytest

from humanise.body.skeleton import joint_index
from humanise.motion.measures import pose
from humanise.scene import procedural as procedural_scene
from humanise.scene.rooms import furniture as kit
from humanise.synth.actions import procedural
from humanise.synth.align import AlignConfig, evaluate, prepare_scene
from humanise.synth.prepared import prepare_motion
from humanise.synth.targets import usable
from tests.synth.scenes import room

CONFIG = AlignConfig()


def chair_room():
    chair = kit.chair(np.random.default_rng(3))
    return room([(chair, (0.0, 0.0), 0.0)]), chair


def placed(pm, result):
    transforms = result.candidates.subset(result.accepted).transforms(pm)
    return [pm.motion.transformed(t, pm.rest_pelvis) for t in transforms]


@pytest.fixture(scope="module")
def chair_case(anny_model):
    scene, chair = chair_room()
    motion = procedural("sit", 2, model=anny_model, seat_height_m=chair.seat_height,
                        approach_m=0.0)
    pm = prepare_motion(motion, anny_model)
    ps = prepare_scene(scene)
    return scene, pm, ps, evaluate(pm, ps, scene.objects[1], CONFIG)


def test_sit_on_a_lone_chair_ends_on_the_seat_facing_away_from_the_back(chair_case,
                                                                         anny_model):
    scene, pm, ps, result = chair_case
    chair = scene.objects[1]
    assert result.accepted.sum() >= 3
    lo, hi = chair.center[:2] - chair.size[:2] / 2, chair.center[:2] + chair.size[:2] / 2
    for motion in placed(pm, result):
        joints = pose(motion, anny_model, "markers").joints
        pelvis = joints[-1, 0]
        assert np.all(pelvis[:2] > lo) and np.all(pelvis[:2] < hi)  # over the seat
        assert 0.05 < pelvis[2] - kit.chair(np.random.default_rng(3)).seat_height < 0.2
        forward = joints[-1, joint_index("left_hip")] - joints[-1, joint_index("right_hip")]
        facing = np.array([forward[1], -forward[0]])  # left hip rotated a quarter turn
        facing /= np.linalg.norm(facing)
        assert facing @ chair.front[:2] > np.cos(np.radians(31))  # away from the back


def test_a_seat_of_the_wrong_height_gives_no_contact(anny_model):
    scene, chair = chair_room()
    motion = procedural("sit", 2, model=anny_model, seat_height_m=chair.seat_height + 0.15,
                        approach_m=0.0)
    result = evaluate(prepare_motion(motion, anny_model), prepare_scene(scene),
                      scene.objects[1], CONFIG)
    assert not result.accepted.any() and result.reasons["no contact"] == len(result.candidates)


def test_stand_up_places_its_first_frame_on_the_seat(anny_model):
    scene, chair = chair_room()
    motion = procedural("stand_up", 1, model=anny_model, seat_height_m=chair.seat_height)
    pm = prepare_motion(motion, anny_model)
    assert pm.anchor == 0
    result = evaluate(pm, prepare_scene(scene), scene.objects[1], CONFIG)
    assert result.accepted.any()
    first = pose(placed(pm, result)[0], anny_model, "markers").joints[0, 0]
    assert np.linalg.norm(first[:2] - scene.objects[1].center[:2]) < 0.3


def test_no_accepted_walk_crosses_a_wall(anny_model):
    table = kit.table(np.random.default_rng(1))
    wall = ((0.0, 0.9, 1.2), (2.5, 0.05, 1.2))  # across the room, 0.9 m behind the table
    scene = room([(table, (0.0, 0.0), 0.0)], walls=[wall], size=6.0)
    target = scene.objects[-1]
    motion = procedural("walk", 5, model=anny_model)
    pm = prepare_motion(motion, anny_model)
    result = evaluate(pm, prepare_scene(scene), target, CONFIG)
    assert result.accepted.any() and result.reasons["collision"] > 0
    for moved in placed(pm, result):
        y = pose(moved, anny_model, "proxy").vertices[..., 1]
        # the whole clip stays on one side of the wall (which spans y 0.85-0.95)
        assert (y.max() < 0.85) or (y.min() > 0.95)


def test_lie_down_on_a_bed_rests_on_it(anny_model):
    bed = kit.bed(np.random.default_rng(2))
    scene = room([(bed, (0.0, 0.0), 0.3)], size=6.0)
    motion = procedural("lie_down", 4, model=anny_model, surface_height_m=bed.seat_height)
    pm = prepare_motion(motion, anny_model)
    result = evaluate(pm, prepare_scene(scene), scene.objects[1], CONFIG)
    assert result.accepted.any()
    target = scene.objects[1]
    for moved in placed(pm, result)[:3]:
        final = pose(moved, anny_model, "proxy").vertices[-1]
        c, s = np.cos(target.yaw), np.sin(target.yaw)
        local = (final[:, :2] - target.center[:2]) @ np.array([[c, -s], [s, c]])
        inside = np.all(np.abs(local) <= target.size[:2] / 2 + 0.05, axis=1).mean()
        assert inside >= 0.9


@pytest.mark.parametrize("scene_seed, room_type, action, motion_seed", [
    (7, "office", "sit", 1), (3, "living room", "walk", 2), (5, "bedroom", "lie_down", 3)])
def test_pruned_search_equals_the_exhaustive_check(anny_model, scene_seed, room_type, action,
                                                   motion_seed):
    scene = procedural_scene(scene_seed, room_type=room_type, points_per_m2=500.0)
    ps = prepare_scene(scene)
    pm = prepare_motion(procedural(action, motion_seed, model=anny_model), anny_model)
    targets = [o for o in scene.objects if usable(o, action)][:1]
    assert targets
    for target in targets:
        fast = evaluate(pm, ps, target, CONFIG)
        full = evaluate(pm, ps, target, CONFIG, exhaustive=True)
        np.testing.assert_array_equal(fast.accepted, full.accepted)
        assert fast.timing.evaluated == full.timing.evaluated == len(fast.candidates)
