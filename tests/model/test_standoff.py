"""Stepping out of the target (``humanise.model.standoff``) on hand-built rooms with a real
body: the ring of places is where it says; a walk decoded into a table ends beside it on
the side it came from, facing it, its start where it was; a body standing still inside a
cabinet against a wall moves out at the front, whole, and faces it; a body already beside
its target, or one with nowhere free to go, is left alone; and the refinement keeps a
walk that ended inside its target outside it."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from humanise.geometry.rotations import matrix_to_axis_angle
from humanise.model.refine import Obstacles, RefineConfig, Refiner, RefineTarget
from humanise.model.standoff import BODY_RADIUS, RING_SPACING, free_places, ring, step_out
from humanise.scene.rooms import furniture as kit
from humanise.scene.types import SceneObject
from humanise.synth.actions import spec
from humanise.synth.actions.footprint import angle_diff, footprint_sdf, heading
from tests.model.test_refine import standing
from tests.synth.scenes import room

FRAMES = 60  # two seconds: longer than the turn at a walk's end


def _long(trans: torch.Tensor, rotations: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """``test_refine.standing``'s still bodies, ``FRAMES`` long."""
    times = FRAMES // trans.shape[1]
    return trans.repeat(1, times, 1), rotations.repeat(1, times, 1, 1, 1)


def _box(yaw: float) -> SceneObject:
    return SceneObject(1, "table", 7, np.array([0.3, -0.2, 0.4]), np.array([1.2, 0.6, 0.8]),
                       yaw, np.arange(1))


@pytest.mark.parametrize("yaw", [0.0, 0.7, -2.0])
def test_the_ring_lies_its_distance_outside_the_footprint_without_gaps(yaw):
    box = _box(yaw)
    places = ring(box, 0.3)
    assert np.allclose(footprint_sdf(box, places), 0.3, atol=1e-9)
    closed = np.vstack([places, places[:1]])
    assert np.linalg.norm(np.diff(closed, axis=0), axis=1).max() <= RING_SPACING + 1e-9
    # it goes round once: the angles about the centre cover the circle
    angles = np.sort(np.arctan2(*(places - box.center[:2]).T[::-1]))
    assert np.diff(np.r_[angles, angles[0] + 2 * math.pi]).max() < 0.3


def _offset(model) -> torch.Tensor:
    """The pelvis less ``trans``: the rest pose's pelvis."""
    return model.rest_joints()[0, 0].detach()


def _pelvis(refiner, model, trans, rotations) -> np.ndarray:
    rig = refiner.rig.prepare(model.default_betas(1))
    return refiner.rig(rig, trans, rotations)[1][..., 0, :].numpy()


def _facing_error(rotations: torch.Tensor, pelvis: np.ndarray, target: SceneObject) -> float:
    """Degrees between the body's heading at the last frame and its target's nearest point."""
    from humanise.synth.actions.footprint import footprint_distance

    _, nearest = footprint_distance(target, pelvis[None, :2].astype(np.float64))
    towards = math.atan2(*(nearest[0] - pelvis[:2])[::-1])
    orient = matrix_to_axis_angle(rotations[-1, 0]).numpy()
    return math.degrees(float(angle_diff(np.array(heading(orient)), towards)))


def _stepped_out(refiner, model, trans, rotations, target):
    """``step_out`` of one clip at its action's standoff, anchored at its last frame, and
    the moved clip's pelvis path."""
    new_trans, new_rot, moved = step_out(trans, rotations, _offset(model), [target],
                                         spec(target.action).standoff, FRAMES - 1)
    return new_trans, new_rot, moved, _pelvis(refiner, model, new_trans, new_rot)[0]


@pytest.fixture(scope="module")
def refiner(anny_model):
    return Refiner(anny_model, RefineConfig(steps=40))


def test_a_walk_decoded_into_the_table_ends_beside_it_where_it_came_from(refiner, anny_model):
    rng = np.random.default_rng(0)
    scene = room([(kit.table(rng), (0.0, 1.0), 0.0)], density=2500.0)
    table = scene.objects[-1]
    target = RefineTarget.prepare(scene, table, "walk", Obstacles.of(scene))
    # a walk from 2 m in front (-y) that ends at the table's centre, facing a bit askew
    trans, rotations = _long(*standing(anny_model, 0.0, -1.0, math.pi / 2 + 0.4, k=1))
    trans[..., 1] += torch.linspace(0.0, 2.0, FRAMES)
    new_trans, new_rot, moved, pelvis = _stepped_out(refiner, anny_model, trans, rotations,
                                                     target)
    standoff = spec("walk").standoff
    assert moved.tolist() == [True]
    assert footprint_sdf(table, pelvis[-1, :2]) == pytest.approx(standoff, abs=1e-5)
    assert pelvis[-1, 1] < table.center[1] - table.size[1] / 2  # in front, where it came from
    assert torch.equal(new_trans[0, 0], trans[0, 0])  # the walk starts where it did
    assert _facing_error(new_rot[0], pelvis[-1], table) < 1.0  # turned to face it at the end
    assert torch.equal(new_rot[0, 0], rotations[0, 0])  # not at the start


def test_a_body_inside_a_cabinet_at_a_wall_moves_out_at_the_front_whole(refiner, anny_model):
    rng = np.random.default_rng(1)
    wall = ((0.0, 1.6, 1.2), (2.5, 0.05, 1.2))  # a wall along y = 1.6, the room below it
    scene = room([(kit.cabinet(rng), (0.0, 1.3), math.pi)], walls=[wall], density=2500.0)
    cabinet = next(o for o in scene.objects if o.label == "cabinet")
    target = RefineTarget.prepare(scene, cabinet, "turn_to", Obstacles.of(scene))
    # standing still, 3 cm behind the cabinet's centre, facing away from it (+x)
    trans, rotations = _long(*standing(anny_model, 0.0, float(cabinet.center[1]) + 0.03, 0.0, k=1))
    new_trans, new_rot, moved, pelvis = _stepped_out(refiner, anny_model, trans, rotations,
                                                     target)
    standoff = spec("turn_to").standoff
    assert moved.tolist() == [True]
    assert footprint_sdf(cabinet, pelvis[:, :2]) == pytest.approx(standoff, abs=1e-5)
    assert (pelvis[:, 1] < cabinet.center[1] - cabinet.size[1] / 2).all()  # the room's side
    assert np.ptp(pelvis[:, :2] - _pelvis(refiner, anny_model, trans, rotations)[0, :, :2],
                  axis=0).max() < 1e-5  # every frame moved by the same shift: rigid
    assert _facing_error(new_rot[0], pelvis[-1], cabinet) < 1.0


def test_a_body_beside_its_target_or_with_nowhere_to_go_stays(refiner, anny_model):
    rng = np.random.default_rng(2)
    scene = room([(kit.table(rng), (0.0, 1.0), 0.0)], density=2500.0)
    table = scene.objects[-1]
    target = RefineTarget.prepare(scene, table, "walk", Obstacles.of(scene))
    beside = float(table.center[1] - table.size[1] / 2 - 0.3)
    trans, rotations = _long(*standing(anny_model, 0.0, beside, math.pi / 2, k=1))
    offset = _offset(anny_model)
    new_trans, new_rot, moved = step_out(trans, rotations, offset, [target], 0.25, FRAMES - 1)
    assert not moved.any()
    assert torch.equal(new_trans, trans) and torch.equal(new_rot, rotations)
    # asked to stand 5 m from a table in a 5 m room: no place is on the floor
    places = ring(table, 0.25)
    assert free_places(places, 0.0, target.obstacles).any()
    assert not free_places(ring(table, 5.0), 0.0, target.obstacles).any()
    inside = _long(*standing(anny_model, 0.0, float(table.center[1]), math.pi / 2, k=1))
    _, _, moved = step_out(*inside, offset, [target], 5.0, FRAMES - 1)
    assert not moved.any()
    _, _, moved = step_out(*inside, offset, [target], 0.25, FRAMES - 1)
    assert moved.all()


def test_free_places_keep_a_body_radius_from_every_point(anny_model):
    rng = np.random.default_rng(3)
    scene = room([(kit.table(rng), (0.0, 0.0), 0.0)], density=2500.0)
    obstacles = Obstacles.of(scene)
    table = scene.objects[-1]
    near = np.array([[0.0, table.size[1] / 2 + BODY_RADIUS - 0.05]])
    far = np.array([[0.0, table.size[1] / 2 + BODY_RADIUS + 0.1]])
    off_floor = np.array([[4.0, 0.0]])  # beyond the 5 m room's edge
    got = free_places(np.vstack([near, far, off_floor]), 0.0, obstacles)
    assert got.tolist() == [False, True, False]
    # behind a wall (along y = 1.6, the floor going on beyond it): not the room
    wall = ((0.0, 1.6, 1.2), (2.5, 0.05, 1.2))
    walled = room([(kit.table(rng), (0.0, 0.0), 0.0)], walls=[wall], density=2500.0)
    got = free_places(np.array([[0.0, 1.2], [0.0, 2.1]]), 0.0, Obstacles.of(walled))
    assert got.tolist() == [True, False]


def test_refinement_keeps_a_walk_that_ended_in_its_target_outside_it(refiner, anny_model):
    rng = np.random.default_rng(4)
    scene = room([(kit.table(rng), (0.0, 1.0), 0.0)], density=2500.0)
    table = scene.objects[-1]
    target = RefineTarget.prepare(scene, table, "walk", Obstacles.of(scene))
    trans, rotations = _long(*standing(anny_model, 0.0, -1.0, math.pi / 2))
    trans[..., 1] += torch.linspace(0.0, 2.0, FRAMES)
    new_trans, new_rot, terms = refiner.refine([target] * 2, trans, rotations,
                                               anny_model.default_betas(1))
    assert terms["stepped_out"] == 2
    pelvis = _pelvis(refiner, anny_model, new_trans, new_rot)
    margin = RefineConfig().clearance * spec("walk").standoff
    assert (footprint_sdf(table, pelvis[:, -1, :2]) >= margin - 0.02).all()
