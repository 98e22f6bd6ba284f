"""BVH import: parsing any channel order, both naming families, errors, real CMU data."""

from __future__ import annotations

import numpy as np
import pytest

from humanise.errors import UserError
from humanise.motion import bvh
from humanise.motion.measures import measure, pose
from tests.motion.bvh_fixture import LEG_LENGTH_CM, SKELETON, standing_frames, write_bvh


def test_parse_reads_hierarchy_and_channel_orders(tmp_path):
    frames = standing_frames(3)
    path = write_bvh(tmp_path / "a.bvh", frames, orders={0: "ZXY", 3: "XYZ"})
    clip = bvh.read_bvh(path)
    assert clip.names[:3] == ["Hips", "LHipJoint", "LeftUpLeg"]
    assert clip.parents[2] == 1 and clip.parents[17] == 13
    assert clip.channels[0][3:] == ["zrotation", "xrotation", "yrotation"]
    assert clip.channels[3] == ["xrotation", "yrotation", "zrotation"]
    assert clip.values.shape == (3, 3 + 3 * len(SKELETON))
    assert clip.fps == pytest.approx(60.0, rel=1e-5)


def test_forward_kinematics_in_closed_form(tmp_path):
    frames = standing_frames(1)
    frames[0, 3] = 90.0  # the root's first channel: a quarter turn about z
    frames[0, 3 + 3 * 3 + 1] = 90.0  # left knee, channel order XYZ: 90 deg about y
    clip = bvh.read_bvh(write_bvh(tmp_path / "a.bvh", frames, orders={0: "ZXY", 3: "XYZ"}))
    _, pos = bvh.forward(clip)
    hip = pos[0, 2]
    # Rz(90) maps x -> y, y -> -x: the hip offset (9, -8, 0) becomes (8, 9, 0)
    np.testing.assert_allclose(hip, [8.0, 9.0 + 88.0, 0.0], atol=1e-9)
    # the knee's own rotation does not move the knee, only the ankle: the shin (0, -40, 0)
    # stays along -y under a rotation about y, then the root turn maps it to (40, 0, 0)
    np.testing.assert_allclose(pos[0, 4] - pos[0, 3], [40.0, 0.0, 0.0], atol=1e-9)


@pytest.mark.parametrize("style", ["mb", "max"])
def test_both_naming_families_map_onto_the_canonical_skeleton(tmp_path, style):
    clip = bvh.read_bvh(write_bvh(tmp_path / "a.bvh", standing_frames(2), style=style))
    mapped = [clip.names[k] for k in bvh.map_joints(clip)]
    expected_spine = (["LowerBack", "Spine", "Spine1"] if style == "mb"
                      else ["lowerback", "Chest", "Chest2"])
    assert mapped[3] == expected_spine[0] and mapped[6] == expected_spine[1]
    assert mapped[9] == expected_spine[2]
    assert mapped[12] == ("Neck" if style == "mb" else "lowerneck")
    assert mapped[16] == ("LeftArm" if style == "mb" else "LeftShoulder")
    assert mapped[13] == ("LeftShoulder" if style == "mb" else "LeftCollar")


def test_missing_joints_are_named(tmp_path):
    path = write_bvh(tmp_path / "a.bvh", standing_frames(2), drop_joint="LeftLeg")
    with pytest.raises(UserError, match=r"a.bvh: .*missing left_knee \(leftleg"):
        bvh.map_joints(bvh.read_bvh(path), path)


@pytest.mark.parametrize("damage, message", [
    (lambda t: t.replace("MOTION", "MOTON"), "no MOTION section"),
    (lambda t: t.rsplit("\n", 3)[0] + "\n", "truncated: the header says 4 frames"),
    (lambda t: t.replace("CHANNELS 3 Zrotation Yrotation Xrotation",
                         "CHANNELS 3 Zrotation Yrotation", 1), "bad CHANNELS"),
    (lambda t: t.replace("0.00000", "abc", 1), "non-numeric"),
])
def test_malformed_files_give_one_clear_line(tmp_path, damage, message):
    path = write_bvh(tmp_path / "a.bvh", standing_frames(4))
    path.write_text(damage(path.read_text()))
    with pytest.raises(UserError, match=message):
        bvh.read_bvh(path)


def test_mismatched_value_count(tmp_path):
    frames = standing_frames(3)
    path = write_bvh(tmp_path / "a.bvh", frames)
    lines = path.read_text().splitlines()
    lines[-1] = lines[-1] + " 1.0"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(UserError, match="frame 2 has 79 values, the hierarchy declares 78"):
        bvh.read_bvh(path)


def test_import_converts_axes_units_and_drops_a_tpose(tmp_path, anny_model):
    frames = standing_frames(121, walk_cm=100.0)
    frames[1:, 3 + 3 * 18] = 70.0  # arms down from the T-pose (LeftArm about z)
    frames[1:, 3 + 3 * 22] = -70.0
    path = write_bvh(tmp_path / "walk.bvh", frames)  # frame 0 is a T-pose
    motion = bvh.import_bvh(path, anny_model, action="walk")
    assert motion.source["dropped_tpose_frame"] and motion.fps == 30.0
    assert motion.num_frames == 60  # 119 / 60 s at 30 fps
    model_leg = float(np.linalg.norm(np.diff(
        anny_model.rest_joints()[0, [1, 4, 7]].numpy(), axis=0), axis=-1).sum())
    scale = model_leg / LEG_LENGTH_CM
    assert motion.source["scale"] == pytest.approx(scale, rel=1e-6)
    joints = pose(motion, anny_model, "markers").joints
    travel = joints[-1, 0] - joints[0, 0]
    # BVH forward (+z) becomes the canonical forward (-y), in metres
    # frames 1..119 of 0..120 are kept: the root covers 118 / 120 of the metre
    np.testing.assert_allclose(travel, [0.0, -100.0 * 118 / 120 * scale, 0.0], atol=2e-3)
    stats = measure(motion, anny_model)
    assert abs(stats["min_foot_height_m"]) < 0.01  # grounded


def test_real_cmu_walk(realdata, anny_model):
    motion = bvh.import_bvh(realdata / "cmu" / "131_02.bvh", anny_model, action="walk")
    stats = measure(motion, anny_model)
    assert 0.8 <= stats["pelvis_height_m"] <= 1.1
    assert abs(stats["min_foot_height_m"]) < 0.05
    # the root travels about 30 CMU units of about 0.0564 m
    assert 1.4 <= stats["displacement_m"] <= 2.0
    assert stats["max_pelvis_step_m"] < 0.05
    # mostly planted feet; the clip's own stylised toe slides remain
    assert stats["foot_skating_mean_m"] < 0.03
    assert motion.source["foot_plants"]["left"] > 5 and motion.source["foot_plants"]["right"] > 5
