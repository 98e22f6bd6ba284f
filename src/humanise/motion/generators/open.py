"""Opening a door, cabinet, wardrobe, fridge or drawer (MOTION_FACTS): standing in front of
it, a reach with a bell-shaped hand speed peaking at ``hand_speed_mps`` (about 1 m/s: 0.5-1.2
s) brings the palm to the handle (0.6-1.1 m high on doors, 0.2-1.1 m on drawers), then the
pull of 0.5-1.2 s moves it along an arc about the hinge (radius the door's width, 0.4-0.9 m,
opening 25-45 degrees) or, for a drawer, straight back 0.3-0.45 m, while the trunk leans
back a little; then the hand lets go and comes back. The trunk bends forward as far as the
handle needs and the knees bend for handles below 0.6 m. What is pulled stops 20 cm in
front of the pelvis: a drawer is opened from further back, a door's arc is cut short
(``source["opened_deg"]``). The furniture itself does not move: the clip is the body's part.

The clip's frame: the person stands over the origin facing -y, the front face is the plane
``y = -front_distance`` in front of them. The anchor frame (``source["anchor_frame"]``) is
the grasp: the palm on the handle, on the front face.
"""

from __future__ import annotations

import numpy as np

from humanise.motion.generators.curves import keyframes, ramp
from humanise.motion.generators.feet import Placement, foot_track
from humanise.motion.generators.reach import (
    bent_over,
    chest,
    hand_at,
    hand_from_directions,
    hanging_arm,
    lean_to_reach,
    one_hand_reaching,
    reach_seconds,
)
from humanise.motion.generators.rig import LegPlan, PosePlan
from humanise.motion.generators.sit import FACING, _stand_z
from humanise.motion.generators.style import StyleSampler
from humanise.motion.generators.upper_body import neck_head
from humanise.motion.ik import Rig

OPENINGS = ("hinged", "drawer")


def standing_feet(rig: Rig, frames: int, times: np.ndarray, half_width: float,
                  toe_out: float) -> dict[str, LegPlan]:
    """Both feet planted side by side under the origin, facing -y."""
    sign = {"left": 1.0, "right": -1.0}
    return {side: LegPlan(track=foot_track(
        rig.feet[side], times, Placement(np.array([sign[side] * half_width, 0.0]),
                                         FACING + sign[side] * toe_out), []))
        for side in sign}


def plan_open(rig: Rig, style: StyleSampler, fps: float) -> tuple[PosePlan, dict]:
    opening = style.choice("opening", OPENINGS)
    handle_height = style.uniform("handle_height_m", 0.2 if opening == "drawer" else 0.6, 1.1)
    distance = style.uniform("front_distance_m", 0.4, 0.55)  # pelvis to the front face
    hand_side = style.choice("hand", ("right", "left"))
    lateral = style.uniform("handle_offset_m", 0.1, 0.25)
    width = style.uniform("door_width_m", 0.4, 0.9)
    angle = np.radians(style.uniform("opening_deg", 25.0, 45.0))
    travel = style.uniform("drawer_travel_m", 0.3, 0.45)
    pause = style.uniform("start_pause_s", 0.1, 0.3)
    peak_speed = style.uniform("hand_speed_mps", 0.8, 1.2)
    hold = style.uniform("grasp_s", 0.1, 0.25)
    pull_time = style.uniform("pull_s", 0.5, 1.2)
    back_time = style.uniform("withdraw_s", 0.4, 0.7)
    settle = style.uniform("settle_s", 0.2, 0.3)
    # what is pulled stops 20 cm in front of the pelvis: a drawer is opened from further
    # back, a door's arc is cut short
    if opening == "drawer":
        distance = max(distance, travel + 0.2)
    angle = min(angle, float(np.arcsin(np.clip((distance - 0.2) / width, 0.0, 1.0))))
    half_width = style.uniform("stance_half_width_m", 0.09, 0.13)
    toe_out = np.radians(style.uniform("toe_out_deg", 3.0, 9.0))
    lean_back = np.radians(style.uniform("pull_lean_deg", 3.0, 8.0))

    out = -1.0 if hand_side == "right" else 1.0  # the hand's side (+x is the left)
    handle = np.array([out * lateral, -distance, handle_height])
    stand = _stand_z(rig)
    squat = float(np.clip((0.6 - handle_height) / 0.4, 0.0, 1.0)) * 0.4

    # the reach lasts as long as its path needs for the hand's speed to peak at
    # ``hand_speed_mps``: from the hanging hand to the handle
    start_hand = hand_at(rig, hand_side, stand, 0.03, hanging_arm(hand_side, 1))
    reach_time = reach_seconds(float(np.linalg.norm(handle - start_hand)), peak_speed)
    t_reach = pause + reach_time  # the palm is on the handle: the anchor
    t_pull = t_reach + hold
    t_open = t_pull + pull_time
    t_back = t_open + back_time
    frames = int(round((t_back + settle) * fps)) + 1
    times = np.arange(frames) / fps
    anchor = int(round(t_reach * fps))

    # the trunk bends forward as far as the handle needs (squatting for low ones) and
    # leans back a little as it pulls
    bend = lean_to_reach(rig, hand_side, handle, stand, squat, np.radians(70.0))
    key_t = [0.0, pause, t_reach, t_pull, t_open, t_back, times[-1]]
    trunk = keyframes(times, key_t, [0.03, 0.03, bend, bend, bend - lean_back, 0.03, 0.03])
    drop = keyframes(times, key_t, [0.0, 0.0, squat, squat, squat, 0.0, 0.0])
    pelvis, pelvis_rot, spine = bent_over(stand, trunk, drop)
    neck, head = neck_head(pitch=-0.4 * trunk)
    chest_rot, chest_pos = chest(rig, pelvis, pelvis_rot, spine)

    # the handle's path: on the front face at the grasp, then along the opening
    pull = ramp(times, t_pull, t_open)
    if opening == "hinged":  # the hinge beyond the handle on the hand's side
        hinge = handle + np.array([out * width, 0.0, 0.0])
        phi = angle * pull
        path = hinge + width * np.stack([-out * np.cos(phi), np.sin(phi),
                                         np.zeros(frames)], axis=-1)
    else:
        path = handle + np.outer(travel * pull, [0.0, 1.0, 0.0])
    rest_upper, rest_fore = hanging_arm(hand_side, frames)
    rest_hand = hand_from_directions(rig, hand_side, chest_rot, chest_pos, rest_upper,
                                     rest_fore)
    on = ramp(times, pause, t_reach) * (1.0 - ramp(times, t_open, t_back))
    target = rest_hand + on[:, None] * (path - rest_hand)
    pole = np.broadcast_to([out * 0.5, 0.3, -1.0], (frames, 3))
    arms = one_hand_reaching(rig, hand_side, chest_rot, chest_pos, target, pole)
    plan = PosePlan(pelvis=pelvis, pelvis_rot=pelvis_rot, spine=spine, neck=neck, head=head,
                    arms=arms, legs=standing_feet(rig, frames, times, half_width, toe_out))
    info = {"anchor_frame": anchor, "hand": hand_side, "reach_s": round(reach_time, 4),
            "opened_deg": round(float(np.degrees(angle)), 3),
            "front_distance_m": round(float(distance), 4),
            "handle": [round(float(v), 4) for v in handle]}
    return plan, info
