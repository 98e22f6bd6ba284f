"""The procedural library: plausibility measured through the body model, many seeds."""

from __future__ import annotations

import numpy as np
import pytest

from humanise.body.skeleton import joint_index
from humanise.errors import UserError
from humanise.motion.generators.contact import region_vertices
from humanise.motion.measures import measure, pose
from humanise.synth.actions import REGISTRY, procedural

SEEDS = range(8)
ACTIONS = ("walk", "sit", "stand_up", "lie_down")


@pytest.fixture(scope="module")
def clips(anny_model):
    return {(a, s): procedural(a, s, model=anny_model) for a in ACTIONS for s in SEEDS}


@pytest.fixture(scope="module")
def stats(clips, anny_model):
    return {key: measure(motion, anny_model) for key, motion in clips.items()}


def leg_length(motion, model) -> float:
    import torch

    rest = model.rest_joints(torch.as_tensor(motion.betas)[None])[0].numpy()
    hip, knee, ankle = (rest[joint_index(f"left_{j}")] for j in ("hip", "knee", "ankle"))
    return float(np.linalg.norm(knee - hip) + np.linalg.norm(ankle - knee))


def trunk_angle_from_vertical(joints: np.ndarray) -> np.ndarray:
    trunk = joints[..., joint_index("neck"), :] - joints[..., 0, :]
    return np.degrees(np.arccos(trunk[..., 2] / np.linalg.norm(trunk, axis=-1)))


def test_every_action_is_registered_with_a_generator():
    assert all(REGISTRY[a].planner() is not None for a in ACTIONS)
    with pytest.raises(UserError, match="unknown action 'jump'"):
        procedural("jump", 0)


@pytest.mark.parametrize("action", ACTIONS)
def test_physical_plausibility(stats, action):
    for seed in SEEDS:
        s = stats[(action, seed)]
        assert s["fps"] == 30.0 and 30 <= s["frames"] <= 120, (action, seed)
        assert s["foot_skating_m"] < 0.02, (action, seed)  # per stance
        assert s["min_foot_height_m"] > -0.01, (action, seed)
        assert s["max_pelvis_step_m"] < 0.05, (action, seed)


def test_walks_cover_a_metre_with_a_believable_gait(clips, stats, anny_model):
    for seed in SEEDS:
        assert stats[("walk", seed)]["displacement_m"] >= 1.0
        motion = clips[("walk", seed)]
        joints = pose(motion, anny_model, "markers").joints
        style = motion.source["style"]
        assert 0.6 <= style["speed_mps"] <= 1.3 and 85 <= style["cadence_spm"] <= 120
        assert 1.05 <= motion.source["stride_m"] / leg_length(motion, anny_model) <= 1.7
        # between the second landing and the last lift the pelvis bobs a few centimetres
        steps = motion.source["footsteps"]
        middle = joints[steps[1]["land_frame"]:steps[-1]["lift_frame"], 0, 2]
        assert 0.005 <= middle.max() - middle.min() <= 0.06
        # arms swing opposite to the legs: the left hand leads when the right foot does
        forward = joints[-1, 0, :2] - joints[0, 0, :2]
        forward /= np.linalg.norm(forward)
        lead_hand = (joints[:, joint_index("left_wrist"), :2]
                     - joints[:, joint_index("right_wrist"), :2]) @ forward
        lead_foot = (joints[:, joint_index("right_ankle"), :2]
                     - joints[:, joint_index("left_ankle"), :2]) @ forward
        assert np.corrcoef(lead_hand, lead_foot)[0, 1] > 0.5


def test_sit_ends_on_the_seat(clips, anny_model):
    for seed in SEEDS:
        motion = clips[("sit", seed)]
        contact = motion.source["contacts"][0]
        seat = motion.source["style"]["seat_height_m"]
        assert 0.35 <= seat <= 0.65 and contact["frame"] == motion.num_frames - 1
        buttocks = region_vertices(motion, anny_model, -1, "seat")
        assert buttocks[:, 2].min() == pytest.approx(seat, abs=0.005)
        joints = pose(motion, anny_model, "markers").joints
        pelvis = joints[-1, 0]
        assert 0.07 <= pelvis[2] - seat <= 0.16  # MOTION_FACTS: 0.08-0.15
        # over the contact patch: centred across it, at most a hand's width behind or ahead
        centre = np.array(contact["patch_center_xy"])
        assert abs(pelvis[0] - centre[0]) < 0.02 and abs(pelvis[1] - centre[1]) < 0.1
        assert trunk_angle_from_vertical(joints[-1]) < 20.0
        # feet planted in front of the seat, knees bent about a right angle (or more open
        # on high stools)
        knee = joints[-1, joint_index("left_knee")]
        hip, ankle = joints[-1, joint_index("left_hip")], joints[-1, joint_index("left_ankle")]
        cos = (hip - knee) @ (ankle - knee) / np.linalg.norm(hip - knee) / np.linalg.norm(
            ankle - knee)
        assert 60.0 <= np.degrees(np.arccos(cos)) <= 145.0


def test_stand_up_starts_seated_and_ends_upright(clips, anny_model):
    for seed in SEEDS:
        motion = clips[("stand_up", seed)]
        seat = motion.source["style"]["seat_height_m"]
        assert motion.source["contacts"][0]["frame"] == 0
        assert region_vertices(motion, anny_model, 0, "seat")[:, 2].min() == pytest.approx(
            seat, abs=0.005)
        joints = pose(motion, anny_model, "markers").joints
        assert trunk_angle_from_vertical(joints[-1]) < 10.0
        import torch

        rest = anny_model.rest_joints(torch.as_tensor(motion.betas)[None])[0].numpy()
        stand = rest[0, 2] - rest[joint_index("left_ankle"), 2]
        final = joints[-1, 0, 2] - joints[-1, joint_index("left_ankle"), 2]
        assert final > 0.97 * stand
        # flexion momentum: the trunk leans forward before the pelvis leaves the seat
        assert trunk_angle_from_vertical(joints).max() > 25.0


def test_lie_down_ends_on_the_surface(clips, anny_model):
    for seed in SEEDS:
        motion = clips[("lie_down", seed)]
        surface = motion.source["style"]["surface_height_m"]
        joints = pose(motion, anny_model, "markers").joints
        assert abs(90.0 - trunk_angle_from_vertical(joints[-1])) < 20.0  # near horizontal
        back = region_vertices(motion, anny_model, -1, "seat+back")
        assert back[:, 2].min() == pytest.approx(surface, abs=0.005)
        # the whole body is over the surface (y > 0) and above it at the end
        final = pose(motion, anny_model, "proxy").vertices[-1]
        assert final[:, 1].min() > 0.0 and final[:, 2].min() > surface - 0.01
        head_x = joints[-1, joint_index("head"), 0] - joints[-1, 0, 0]
        assert np.sign(head_x) == (1 if motion.source["style"]["head_side"] == "left" else -1)


def test_same_seed_same_clip_and_seeds_differ(anny_model, clips):
    again = procedural("walk", 3, model=anny_model)
    np.testing.assert_array_equal(again.body_pose, clips[("walk", 3)].body_pose)
    np.testing.assert_array_equal(again.trans, clips[("walk", 3)].trans)
    assert clips[("walk", 3)].num_frames != clips[("walk", 4)].num_frames or not np.allclose(
        clips[("walk", 3)].trans, clips[("walk", 4)].trans)
    assert not np.allclose(clips[("sit", 1)].betas, clips[("sit", 2)].betas)


def test_style_values_can_be_fixed_and_are_recorded(anny_model):
    motion = procedural("sit", 5, model=anny_model, seat_height_m=0.45, approach_m=0.0)
    assert motion.source["style"]["seat_height_m"] == 0.45
    assert motion.source["contacts"][0]["surface_height_m"] == pytest.approx(0.45, abs=0.005)
    lie = procedural("lie_down", 5, model=anny_model, head_side="right")
    assert lie.source["style"]["head_side"] == "right"
    with pytest.raises(ValueError, match="unknown style parameters: seat_colour"):
        procedural("sit", 5, model=anny_model, seat_colour="red")
    with pytest.raises(ValueError, match="head_side='up'"):
        procedural("lie_down", 5, model=anny_model, head_side="up")
