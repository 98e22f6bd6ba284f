"""Placing something on a table, shelf or counter (MOTION_FACTS): the hand that holds it in
a carry posture (elbow flexed 60-90 degrees, the hand near the waist), a reach of 0.5-1 s
that puts it down 0.3-0.6 m out from the pelvis on a top surface 0.4-1.1 m high (the
trunk bends as far as the surface needs, the knees for surfaces below 0.6 m), a hold of
0.2-0.5 s, the release, and the hand back beside the body.

The clip's frame: the person stands over the origin facing -y; the surface's near edge is
``edge_distance_m`` in front of them. The anchor frame (``source["anchor_frame"]``) is the
release: the palm 3 cm above the top surface (what it put down lies under it).
"""

from __future__ import annotations

import numpy as np

from humanise.motion.generators.curves import keyframes, ramp
from humanise.motion.generators.open import standing_feet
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
from humanise.motion.generators.rig import PosePlan
from humanise.motion.generators.sit import _stand_z
from humanise.motion.generators.style import StyleSampler
from humanise.motion.generators.upper_body import arm_directions, neck_head
from humanise.motion.ik import Rig

PALM_ABOVE = 0.03  # metres between the palm and the surface as the hand lets go
MAX_REACH = 0.6  # metres out from the pelvis (MOTION_FACTS: 0.3-0.6)


def plan_place(rig: Rig, style: StyleSampler, fps: float) -> tuple[PosePlan, dict]:
    surface = style.uniform("surface_height_m", 0.4, 1.1)
    edge = style.uniform("edge_distance_m", 0.2, 0.35)
    inset = style.uniform("place_inset_m", 0.1, 0.3)
    hand_side = style.choice("hand", ("right", "left"))
    lateral = style.uniform("place_offset_m", 0.05, 0.25)
    carry_swing = np.radians(style.uniform("carry_arm_deg", 15.0, 35.0))
    carry_elbow = np.radians(style.uniform("carry_elbow_deg", 60.0, 90.0))
    pause = style.uniform("start_pause_s", 0.1, 0.3)
    peak_speed = style.uniform("hand_speed_mps", 0.8, 1.2)
    hold = style.uniform("hold_s", 0.2, 0.5)
    back_time = style.uniform("withdraw_s", 0.4, 0.7)
    settle = style.uniform("settle_s", 0.2, 0.4)
    half_width = style.uniform("stance_half_width_m", 0.09, 0.13)
    toe_out = np.radians(style.uniform("toe_out_deg", 3.0, 9.0))

    out = -1.0 if hand_side == "right" else 1.0  # the hand's side (+x is the left)
    forward = min(edge + inset, MAX_REACH)
    spot = np.array([out * lateral, -forward, surface + PALM_ABOVE])
    stand = _stand_z(rig)
    squat = float(np.clip((0.6 - surface) / 0.2, 0.0, 1.0)) * 0.3
    start_hand = hand_at(rig, hand_side, stand, 0.05,
                         arm_directions(hand_side, np.full(1, carry_swing), np.radians(10.0),
                                        carry_elbow))
    reach_time = reach_seconds(float(np.linalg.norm(spot - start_hand)), peak_speed)

    t_down = pause + reach_time
    t_release = t_down + hold  # the anchor: the hand lets go
    t_back = t_release + back_time
    frames = int(round((t_back + settle) * fps)) + 1
    times = np.arange(frames) / fps
    anchor = int(round(t_release * fps))

    bend = lean_to_reach(rig, hand_side, spot, stand, squat, np.radians(70.0))
    key_t = [0.0, pause, t_down, t_release, t_back, times[-1]]
    trunk = keyframes(times, key_t, [0.05, 0.05, bend, bend, 0.03, 0.03])
    drop = keyframes(times, key_t, [0.0, 0.0, squat, squat, 0.0, 0.0])
    pelvis, pelvis_rot, spine = bent_over(stand, trunk, drop)
    neck, head = neck_head(pitch=-0.3 * trunk + 0.15)  # looking down at the spot
    chest_rot, chest_pos = chest(rig, pelvis, pelvis_rot, spine)

    carry = hand_from_directions(rig, hand_side, chest_rot, chest_pos,
                                 *arm_directions(hand_side, np.full(frames, carry_swing),
                                                 np.radians(10.0), carry_elbow))
    rest = hand_from_directions(rig, hand_side, chest_rot, chest_pos,
                                *hanging_arm(hand_side, frames))
    down = ramp(times, pause, t_down)[:, None]
    back = ramp(times, t_release, t_back)[:, None]
    target = (carry + down * (spot - carry)) * (1.0 - back) + rest * back
    pole = np.broadcast_to([out * 0.6, 0.2, -1.0], (frames, 3))
    arms = one_hand_reaching(rig, hand_side, chest_rot, chest_pos, target, pole)
    plan = PosePlan(pelvis=pelvis, pelvis_rot=pelvis_rot, spine=spine, neck=neck, head=head,
                    arms=arms, legs=standing_feet(rig, frames, times, half_width, toe_out))
    info = {"anchor_frame": anchor, "hand": hand_side, "reach_s": round(reach_time, 4),
            "spot": [round(float(v), 4) for v in spot]}
    return plan, info
