"""The procedural clips of paper App. C's actions against their kinematic ranges
(MOTION_FACTS, docs/motions.md): jump up, turn to, open, place something."""

from __future__ import annotations

import numpy as np
import pytest

from humanise.body.regions import regions
from humanise.body.skeleton import HANDS, hand_points, joint_index
from humanise.motion.generators.jump import GRAVITY
from humanise.motion.generators.turn import turn_duration, turn_steps
from humanise.motion.measures import measure, pose
from humanise.synth.actions import procedural
from humanise.synth.actions.footprint import angle_diff, heading

SEEDS = range(6)
ACTIONS = ("jump_up", "turn_to", "open", "place")


@pytest.fixture(scope="module")
def clips(anny_model):
    return {(a, s): procedural(a, s, model=anny_model) for a in ACTIONS for s in SEEDS}


@pytest.fixture(scope="module")
def posed(clips, anny_model):
    return {key: pose(motion, anny_model, "proxy") for key, motion in clips.items()}


@pytest.mark.parametrize("action", ACTIONS)
def test_physical_plausibility(clips, anny_model, action):
    for seed in SEEDS:
        s = measure(clips[(action, seed)], anny_model)
        assert s["fps"] == 30.0 and 30 <= s["frames"] <= 120, (action, seed)
        assert s["foot_skating_m"] < 0.02, (action, seed)
        assert s["min_foot_height_m"] > -0.01, (action, seed)
        # a jump's pelvis leaves at sqrt(2 g h) (h <= 0.4 m: 2.8 m/s): up to 0.1 m a frame
        fastest = np.sqrt(2 * GRAVITY * 0.4) / 30.0 + 0.01 if action == "jump_up" else 0.05
        assert s["max_pelvis_step_m"] < fastest, (action, seed)


def test_jump_up_leaves_the_floor_and_lands_in_place(clips, posed, anny_model):
    feet = regions(anny_model, "proxy").feet
    for seed in SEEDS:
        motion, body = clips[("jump_up", seed)], posed[("jump_up", seed)]
        style = motion.source["style"]
        lowest = body.vertices[:, feet, 2].min(axis=1)
        assert lowest.max() >= 0.15  # both feet at least 15 cm off the floor
        assert abs(lowest[0]) < 0.005 and abs(lowest[-1]) < 0.005  # on the floor
        # the flight lasts 2 sqrt(2 h / g) for the drawn jump height (to a frame or two)
        airborne = np.flatnonzero(lowest > 0.01)
        flight = (airborne[-1] - airborne[0] + 1) / motion.fps
        assert flight == pytest.approx(2 * np.sqrt(2 * style["jump_height_m"] / GRAVITY),
                                       abs=2.5 / motion.fps)
        assert 0.2 <= style["jump_height_m"] <= 0.4
        # the countermovement: the pelvis drops 0.15-0.35 m before take-off
        pelvis = body.joints[:, 0]
        take_off = airborne[0]
        drop = pelvis[0, 2] - pelvis[:take_off, 2].min()
        assert 0.14 <= drop <= 0.36
        # the arms swing up for the push: the wrists above the shoulders at take-off
        wrists = body.joints[take_off, [joint_index("left_wrist"), joint_index("right_wrist")]]
        assert wrists[:, 2].min() > body.joints[take_off, joint_index("neck"), 2]
        assert np.linalg.norm(pelvis[-1, :2] - pelvis[0, :2]) < 0.05  # lands in place
        assert 1.8 <= motion.duration <= 3.1


def test_turn_to_turns_in_place_with_steps_head_first(clips, posed):
    for seed in SEEDS:
        motion, body = clips[("turn_to", seed)], posed[("turn_to", seed)]
        style = motion.source["style"]
        size, side = np.radians(style["turn_size_deg"]), style["turn_side"]
        assert 45.0 <= style["turn_size_deg"] <= 180.0
        assert angle_diff(heading(motion.global_orient[-1]), -np.pi / 2) < np.radians(2.0)
        turn = size if side == "left" else -size
        assert angle_diff(heading(motion.global_orient[0]), -np.pi / 2 - turn) < np.radians(2.0)
        low, high = turn_steps(turn)
        assert low <= motion.source["steps"] <= high  # 2-3 for 90 deg, 3-5 for 180
        short, long = turn_duration(turn)
        assert short <= style["turn_duration_s"] <= long
        pelvis = body.joints[:, 0]
        assert np.linalg.norm(pelvis - pelvis[0], axis=-1).max() < 0.06  # in place
        # the upper body leads: the shoulders are halfway round before the pelvis is
        assert _halfway(motion, "shoulders", body) < _halfway(motion, "pelvis", body)


def _halfway(motion, part: str, body) -> int:
    """The first frame at which ``part`` (the shoulders or the pelvis) has turned half
    way."""
    if part == "pelvis":
        yaw = np.array([heading(g) for g in motion.global_orient])
    else:  # the shoulders' facing: a quarter turn clockwise from right-to-left
        left = body.joints[:, joint_index("left_shoulder")] - body.joints[
            :, joint_index("right_shoulder")]
        yaw = np.arctan2(-left[:, 0], left[:, 1])
    start, end = yaw[0], yaw[-1]
    total = np.angle(np.exp(1j * (end - start)))
    turned = np.angle(np.exp(1j * (yaw - start)))
    return int(np.argmax(np.abs(turned) >= 0.5 * abs(total)))


def working_palm(motion, body) -> np.ndarray:
    """``[T, 3]``: the palm of the hand the clip opens or places with."""
    return hand_points(body.joints)[:, HANDS.index(motion.source["hand"])]


def test_open_reaches_the_handle_and_pulls_it_along_its_path(clips, posed):
    for seed in SEEDS:
        motion, body = clips[("open", seed)], posed[("open", seed)]
        style, anchor = motion.source["style"], motion.source["anchor_frame"]
        palm = working_palm(motion, body)
        handle = np.array(motion.source["handle"])
        assert np.linalg.norm(palm[anchor] - handle) < 0.015  # the palm on the handle
        low = 0.2 if style["opening"] == "drawer" else 0.6
        assert low <= style["handle_height_m"] <= 1.1
        # the reach takes 0.5-1.3 s with a bell-shaped speed peaking in its middle near
        # the drawn hand speed (MOTION_FACTS: about 1 m/s)
        assert 0.5 <= motion.source["reach_s"] <= 1.2
        start = int(round(style["start_pause_s"] * motion.fps))
        speed = np.linalg.norm(np.diff(palm[start:anchor + 1], axis=0), axis=-1) * motion.fps
        peak = int(np.argmax(speed))
        assert 0.2 * len(speed) <= peak <= 0.8 * len(speed)
        assert speed.max() <= 1.3 * style["hand_speed_mps"] + 0.1
        # the pull: an arc about the hinge (radius the door's width) or straight back
        pull_start = anchor + int(np.ceil(style["grasp_s"] * motion.fps))
        pull_end = anchor + int(np.floor((style["grasp_s"] + style["pull_s"]) * motion.fps))
        path = palm[pull_start:pull_end + 1]
        if style["opening"] == "hinged":
            out = -1.0 if motion.source["hand"] == "right" else 1.0
            hinge = handle[:2] + [out * style["door_width_m"], 0.0]
            radius = np.linalg.norm(path[:, :2] - hinge, axis=-1)
            assert np.abs(radius - style["door_width_m"]).max() < 0.02
        else:
            assert np.abs(path[:, 0] - handle[0]).max() < 0.02
            assert path[-1, 1] - handle[1] == pytest.approx(style["drawer_travel_m"], abs=0.02)
        # and the hand comes back beside the body, below the hips
        assert palm[-1, 2] < body.joints[-1, 0, 2]
        assert np.linalg.norm(palm[-1, :2] - body.joints[-1, 0, :2]) < 0.3


def test_place_carries_reaches_out_and_lets_go_above_the_top(clips, posed):
    for seed in SEEDS:
        motion, body = clips[("place", seed)], posed[("place", seed)]
        style, anchor = motion.source["style"], motion.source["anchor_frame"]
        palm = working_palm(motion, body)
        assert 0.4 <= style["surface_height_m"] <= 1.1
        above = palm[anchor, 2] - style["surface_height_m"]
        assert 0.0 <= above <= 0.05  # the palm just above the top as it lets go
        out = np.linalg.norm(palm[anchor, :2] - body.joints[anchor, 0, :2])
        assert 0.3 <= out <= 0.65  # MOTION_FACTS: reach out 0.3-0.6 m
        # the carry: the elbow of the placing arm flexed 60-90 degrees before the reach
        s = motion.source["hand"]
        shoulder, elbow, wrist = (body.joints[1, joint_index(f"{s}_{j}")]
                                  for j in ("shoulder", "elbow", "wrist"))
        upper, fore = elbow - shoulder, wrist - elbow
        flexion = np.degrees(np.arccos(upper @ fore / np.linalg.norm(upper)
                                       / np.linalg.norm(fore)))
        assert 55.0 <= flexion <= 95.0
        # withdrawn: hanging beside the hips
        assert palm[-1, 2] < body.joints[-1, 0, 2]
        assert np.linalg.norm(palm[-1, :2] - body.joints[-1, 0, :2]) < 0.3
