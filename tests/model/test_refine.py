"""Refinement after decoding, on hand-built rooms with a real body: it pushes a body out of
a box it stands in, leaves a clean motion where it is, puts a seated pelvis on the seat,
keeps a body inside the room's walls, and holds feet that glide over the floor (by the
evaluation's skating measure)."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy.spatial import cKDTree

from humanise.body.regions import regions
from humanise.body.skeleton import joint_index
from humanise.geometry.rotations import axis_angle_to_matrix
from humanise.model.refine import Obstacles, RefineConfig, Refiner, RefineTarget
from humanise.scene.rooms import furniture as kit
from humanise.synth.body_volume import CollisionRule
from tests.synth.scenes import room

FRAMES = 20


def standing(model, x: float, y: float, facing: float, k: int = 2
             ) -> tuple[torch.Tensor, torch.Tensor]:
    """k still, upright bodies standing on the floor (their soles at z = 0), facing
    ``facing`` (radians from +x)."""
    rest = model.forward(torch.zeros(1, 3), torch.zeros(1, 3), torch.zeros(1, 21, 3),
                         lod="proxy")
    sole = rest.vertices[0, regions(model, "proxy").feet, 2].min()
    trans = torch.tensor([float(x), float(y), -float(sole)]).expand(k, FRAMES, 3).clone()
    yaw = facing + np.pi / 2  # the rest body faces -y
    rotvec = torch.zeros(k, FRAMES, 22, 3)
    rotvec[..., 0, 2] = yaw
    return trans, axis_angle_to_matrix(rotvec)


def collisions(refiner: Refiner, obstacles: Obstacles, group, joints: torch.Tensor) -> int:
    """Obstacle points (outside the target's group) closer to a capsule's axis than its core
    radius: the synthesis' own collision test."""
    samples = refiner.capsule_samples(joints).reshape(-1, 3).numpy()
    core = np.tile(CollisionRule().core(refiner.radius.numpy()), len(samples) // len(
        refiner.radius))
    keep = ~np.isin(obstacles.instance, group)
    tree = cKDTree(obstacles.points[keep])
    hits = tree.query_ball_point(samples, core)
    return int(sum(len(h) for h in hits))


@pytest.fixture(scope="module")
def refiner(anny_model):
    return Refiner(anny_model, RefineConfig(steps=40))


def setting(pieces, walls=()):
    scene = room(pieces, walls=walls, density=2500.0)
    return scene, Obstacles.of(scene)


def test_a_body_standing_in_a_box_is_pushed_out(refiner, anny_model):
    rng = np.random.default_rng(0)
    scene, obstacles = setting([(kit.table(rng), (0.0, 1.2), 0.0), (kit.box(rng), (0.0, 0.0),
                                                                       0.0)])
    table = next(o for o in scene.objects if o.label == "table")
    box = next(o for o in scene.objects if o.label == "box")
    target = RefineTarget.prepare(scene, table, "walk", obstacles)
    # the body stands with its shins in the box, facing the table behind it
    trans, rotations = standing(anny_model, 0.0, 0.1, np.pi / 2)
    rig = refiner.rig.prepare(anny_model.default_betas(1))
    before = collisions(refiner, obstacles, target.group, refiner.rig(rig, trans, rotations)[1])
    new_trans, new_rot, terms = refiner.refine([target] * 2, trans, rotations,
                                               anny_model.default_betas(1))
    after = collisions(refiner, obstacles, target.group, refiner.rig(rig, new_trans,
                                                                     new_rot)[1])
    assert box.top_z < 0.6 and before > 50
    assert after <= 0.2 * before, (before, after)
    assert terms["penetration_after"] < 0.2 * terms["penetration_before"]


def test_a_clean_motion_moves_by_millimetres_at_most(refiner, anny_model):
    rng = np.random.default_rng(1)
    scene, obstacles = setting([(kit.table(rng), (0.0, 1.0), 0.0)])
    table = scene.objects[-1]
    near_edge = table.center[1] - table.size[1] / 2 - 0.3  # 30 cm from the table, facing it
    trans, rotations = standing(anny_model, 0.0, float(near_edge), np.pi / 2)
    target = RefineTarget.prepare(scene, table, "walk", obstacles)
    rig = refiner.rig.prepare(anny_model.default_betas(1))
    joints = refiner.rig(rig, trans, rotations)[1]
    assert collisions(refiner, obstacles, target.group, joints) == 0
    new_trans, new_rot, _ = refiner.refine([target] * 2, trans, rotations,
                                           anny_model.default_betas(1))
    moved = (refiner.rig(rig, new_trans, new_rot)[1] - joints).norm(dim=-1)
    assert float(moved.max()) <= 0.005


def test_a_seated_pelvis_ends_on_the_seat(refiner, anny_model):
    rng = np.random.default_rng(2)
    scene, obstacles = setting([(kit.stool(rng), (0.0, 0.0), 0.0)])
    stool = scene.objects[-1]
    target = RefineTarget.prepare(scene, stool, "sit", obstacles)
    assert target.surface is not None
    # a body 25 cm beside the stool, its pelvis 5 cm below the seat height
    trans, rotations = standing(anny_model, 0.0, -0.25 - stool.size[1] / 2, np.pi / 2)
    rig = refiner.rig.prepare(anny_model.default_betas(1))
    pelvis = refiner.rig(rig, trans, rotations)[1][:, -1, 0]
    trans = trans + torch.tensor([0.0, 0.0, float(target.surface - 0.05 - pelvis[0, 2])])
    new_trans, new_rot, terms = refiner.refine([target] * 2, trans, rotations,
                                               anny_model.default_betas(1))
    pelvis = refiner.rig(rig, new_trans, new_rot)[1][:, -1, 0]
    inside = (pelvis[:, :2] - torch.as_tensor(stool.center[:2], dtype=torch.float32)).abs()
    assert (inside <= torch.as_tensor(stool.size[:2] / 2 + 0.05, dtype=torch.float32)).all()
    height = pelvis[:, 2] - target.surface
    assert ((height >= -0.05) & (height <= 0.40)).all()  # the success test's band
    assert terms["contact_after"] < 0.1 * terms["contact_before"]


def test_a_body_behind_a_wall_comes_back_into_the_room(refiner, anny_model):
    rng = np.random.default_rng(3)
    wall = ((0.0, 2.0, 1.2), (2.5, 0.05, 1.2))  # a wall along y = 2, the room below it
    scene, obstacles = setting([(kit.cabinet(rng), (1.5, 1.6), np.pi)], walls=[wall])
    cabinet = next(o for o in scene.objects if o.label == "cabinet")
    target = RefineTarget.prepare(scene, cabinet, "walk", obstacles)
    # the body straddles the wall's inner face, 10 cm into it
    trans, rotations = standing(anny_model, -1.0, 1.92, np.pi / 2)
    rig = refiner.rig.prepare(anny_model.default_betas(1))
    before = refiner.rig(rig, trans, rotations)[1]
    new_trans, new_rot, _ = refiner.refine([target] * 2, trans, rotations,
                                           anny_model.default_betas(1))
    after = refiner.rig(rig, new_trans, new_rot)[1]
    assert collisions(refiner, obstacles, target.group, after) < collisions(
        refiner, obstacles, target.group, before)
    assert float(after[..., 1].max()) < float(before[..., 1].max())  # moved away, into -y


def test_feet_gliding_over_the_floor_are_held(refiner, anny_model):
    from humanise.eval.runner import foot_skating_ratio

    rng = np.random.default_rng(3)
    scene, obstacles = setting([(kit.table(rng), (0.0, 1.0), 0.0)])
    table = scene.objects[-1]
    target = RefineTarget.prepare(scene, table, "walk", obstacles)
    # a still pose that glides 3 cm a frame (0.9 m/s) towards the table, feet down
    near_edge = table.center[1] - table.size[1] / 2 - 0.3
    trans, rotations = standing(anny_model, 0.0, float(near_edge), np.pi / 2)
    trans[..., 1] += torch.linspace(-0.03 * (FRAMES - 1), 0.0, FRAMES)
    rig = refiner.rig.prepare(anny_model.default_betas(1))
    before = refiner.rig(rig, trans, rotations)[1].numpy()
    new_trans, new_rot, terms = refiner.refine([target] * 2, trans, rotations,
                                               anny_model.default_betas(1))
    after = refiner.rig(rig, new_trans, new_rot)[1].numpy()
    assert foot_skating_ratio(before, 0.0) > 0.9  # every frame step skates
    assert foot_skating_ratio(after, 0.0) < 0.5 * foot_skating_ratio(before, 0.0)
    assert terms["feet_after"] < 0.5 * terms["feet_before"]


def test_a_body_beside_its_target_ends_with_a_foot_on_the_floor(refiner, anny_model):
    rng = np.random.default_rng(5)
    scene, obstacles = setting([(kit.table(rng), (0.0, 1.0), 0.0)])
    table = scene.objects[-1]
    target = RefineTarget.prepare(scene, table, "walk", obstacles)
    near_edge = table.center[1] - table.size[1] / 2 - 0.3
    trans, rotations = standing(anny_model, 0.0, float(near_edge), np.pi / 2)
    trans[..., 2] += 0.06  # both feet 6 cm over the floor: not standing
    betas = anny_model.default_betas(1)
    new_trans, new_rot, _ = refiner.refine([target] * 2, trans, rotations, betas)
    rig = refiner.rig.prepare(betas)
    feet = [joint_index(n) for n in ("left_ankle", "right_ankle", "left_foot", "right_foot")]
    low = refiner.rig(rig, new_trans, new_rot)[1][:, -1, feet, 2].min(dim=1).values
    assert (low - refiner.sole_height(betas)).abs().max() < 0.02  # from 6 cm (success: 5)
