"""Lying down on a surface (bed, sofa, table top; top 0.3-0.8 m high): sit on its edge,
then lower the trunk towards the head side while the legs swing up onto the surface, and
end supine (MOTION_FACTS: 2.5-5 s; here at most 4 s to fit a 120-frame clip).

The clip's frame: the surface lies behind the start position, beyond its edge at y = 0
(the surface covers y > 0); the person stands facing -y, sits with the pelvis just inside
the edge and ends lying along x with the head towards +x (``head_side="left"``, the
person's left as they stand) or -x. Surfaces too high to sit on with the feet on the
floor lift the feet (the legs' IK lets them rise).
"""

from __future__ import annotations

import numpy as np

from humanise.motion.generators.contact import ContactTarget
from humanise.motion.generators.curves import (
    bump,
    heading_rotation,
    keyframes,
    ramp,
    rot_x,
    slerp_matrices,
)
from humanise.motion.generators.rig import LegPlan, PosePlan
from humanise.motion.generators.sit import FACING, _feet, _stand_z, seated_geometry
from humanise.motion.generators.style import StyleSampler
from humanise.motion.generators.upper_body import arm_directions, neck_head, spine_locals
from humanise.motion.ik import Rig

# supine, head towards +x or -x: columns are the body's left, back and up axes in the world
_SUPINE = {
    "left": np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]),
    "right": np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]),
}


def plan_lie_down(rig: Rig, style: StyleSampler, fps: float) -> tuple[PosePlan, dict]:
    surface = style.uniform("surface_height_m", 0.3, 0.8)
    head_side = style.choice("head_side", ("left", "right"))
    edge_in = style.uniform("edge_sit_depth_m", 0.08, 0.14)
    lie_in = style.uniform("lie_depth_m", 0.3, 0.45)
    half = style.uniform("feet_half_width_m", 0.1, 0.15)
    shin_tilt = np.radians(style.uniform("shin_tilt_deg", 0.0, 12.0))
    toe_out = np.radians(style.uniform("toe_out_deg", 3.0, 10.0))
    lean = np.radians(style.uniform("trunk_lean_deg", 20.0, 35.0))
    tilt = np.radians(style.uniform("seated_pelvis_tilt_deg", -12.0, -4.0))
    pause = style.uniform("start_pause_s", 0.1, 0.2)
    sit_time = style.uniform("sit_duration_s", 1.25, 1.6)
    lie_time = style.uniform("lie_duration_s", 1.4, 1.8)
    settle = style.uniform("settle_s", 0.15, 0.25)
    knee_lift = np.radians(style.uniform("knee_lift_deg", 100.0, 120.0))
    head_pitch = np.radians(style.uniform("head_pitch_deg", 5.0, 20.0))

    geo = seated_geometry(rig, surface, shin_tilt, half)
    geo.feet_y += edge_in  # the seated pelvis sits at y = edge_in
    t1 = pause + sit_time
    t2 = t1 + lie_time
    frames = int(round((t2 + settle) * fps)) + 1
    times = np.arange(frames) / fps
    tracks = _feet(rig, times, geo, 0.0, [], "left", 0.0, toe_out)
    ua = np.clip((times - pause) / sit_time, 0.0, 1.0)
    ub = np.clip((times - t1) / lie_time, 0.0, 1.0)

    # phase A: sit on the edge
    back, down = ramp(ua, 0.02, 0.85), ramp(ua, 0.08, 0.97)
    seated = np.array([0.0, edge_in, geo.pelvis_height])
    standing = np.array([0.0, geo.feet_y, _stand_z(rig)])
    pelvis_a = np.stack([np.zeros(frames), standing[1] + (seated[1] - standing[1]) * back,
                         standing[2] + (seated[2] - standing[2]) * down], axis=-1)
    # phase B: a curve from the edge to lying, rising a little as the body turns
    side = 1.0 if head_side == "left" else -1.0
    lying = np.array([-side * 0.12, lie_in, surface + 0.12])
    control = np.array([-side * 0.04, 0.5 * (edge_in + lie_in), seated[2] + 0.05])
    w = ramp(ub, 0.0, 0.95)[:, None]
    pelvis_b = (1 - w) ** 2 * seated + 2 * (1 - w) * w * control + w**2 * lying
    pelvis = np.where((times < t1)[:, None], pelvis_a, pelvis_b)

    trunk_a = lean * bump(ua, 0.0, 0.55, 1.0)
    pitch_a = 0.6 * lean * bump(ua, 0.0, 0.5, 0.95) + tilt * ramp(ua, 0.5, 1.0)
    sitting_rot = heading_rotation(FACING) @ rot_x(pitch_a)
    turn = ramp(ub, 0.05, 0.9)
    pelvis_rot = slerp_matrices(sitting_rot, np.broadcast_to(_SUPINE[head_side],
                                                             sitting_rot.shape), turn)
    # the seated pelvis tilt fades as the body turns onto its back
    trunk = trunk_a + np.radians(15.0) * bump(ub, 0.0, 0.4, 1.0)
    spine = spine_locals(flexion=trunk - pitch_a * (1.0 - turn),
                         lateral=side * np.radians(10.0) * bump(ub, 0.0, 0.4, 1.0))
    neck, head = neck_head(pitch=-0.55 * trunk_a + head_pitch * turn)

    arms = {}
    for arm in ("left", "right"):
        leading = (arm == head_side)
        swing = np.radians(20.0) * ramp(ua, 0.5, 1.0) * (1.0 - turn)
        abduction = np.radians(8.0) + (np.radians(35.0) if leading else 0.0) * bump(
            ub, 0.0, 0.45, 1.0) + np.radians(4.0) * turn
        elbow = np.radians(15.0) + np.radians(45.0) * ramp(ua, 0.5, 1.0) * (1.0 - turn)
        arms[arm] = arm_directions(arm, swing, abduction, elbow)

    # legs: IK on the floor while sitting; the feet lift straight up, then direct rotations
    # swing the legs up and out
    for track in tracks.values():
        track.ankle[:, 2] += 0.12 * ramp(ub, 0.0, 0.2)
        track.planted &= ub <= 0.0
    ik_weight = 1.0 - ramp(ub, 0.12, 0.4)
    hip_flex = keyframes(times, [t1, t1 + 0.35 * lie_time, t2], [np.pi / 2, knee_lift,
                                                                 np.radians(6.0)])
    knee_flex = keyframes(times, [t1, t1 + 0.35 * lie_time, t2],
                          [np.pi / 2, knee_lift, np.radians(6.0)])
    ankle_flex = np.radians(20.0) * ramp(ub, 0.4, 1.0)
    direct = {"hip": rot_x(-hip_flex), "knee": rot_x(knee_flex), "ankle": rot_x(ankle_flex),
              "foot": rot_x(np.zeros(frames))}
    legs = {s: LegPlan(track=tracks[s], ik_weight=ik_weight, direct=direct, allow_lift=True)
            for s in tracks}
    plan = PosePlan(pelvis=pelvis, pelvis_rot=pelvis_rot, spine=spine, neck=neck, head=head,
                    arms=arms, legs=legs)
    sit_frame = int(round(t1 * fps))
    contacts = [
        ContactTarget("seat", sit_frame, surface, down * (1.0 - ramp(ub, 0.0, 0.4))),
        ContactTarget("seat+back", frames - 1, surface, ramp(ub, 0.2, 1.0)),
    ]
    return plan, {"contacts": contacts}
