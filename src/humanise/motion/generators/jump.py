"""Jumping up in place (MOTION_FACTS): a countermovement (the pelvis drops 0.15-0.35 m, the
knees flex, the arms swing back, the trunk leans forward), a push of 0.2-0.3 s that ends on
the toes with the arms swinging up, a ballistic flight of ``2 sqrt(2 h / g)`` for a jump
height ``h`` of 0.2-0.4 m (so both feet leave the floor by well over 15 cm), a landing on
the balls of the feet that the knees absorb (the pelvis 0.08-0.18 m below standing), and
back to standing in 0.3-0.6 s. The whole jump, pause and settling included, lasts 1.8-3 s.

The clip's frame: the person stands over the origin facing -y and lands where they took
off; the anchor is the last frame (standing, facing the way they jumped).
"""

from __future__ import annotations

import numpy as np

from humanise.motion.generators.curves import heading_rotation, keyframes, rot_x
from humanise.motion.generators.feet import FootTrack, _pose_about
from humanise.motion.generators.rig import LegPlan, PosePlan
from humanise.motion.generators.sit import FACING, _stand_z
from humanise.motion.generators.style import StyleSampler
from humanise.motion.generators.upper_body import arm_directions, neck_head, spine_locals
from humanise.motion.ik import Rig

GRAVITY = 9.81


def _hermite(t: np.ndarray, t0: float, t1: float, z0: float, z1: float, v0: float,
             v1: float) -> np.ndarray:
    """The cubic from ``(t0, z0)`` with velocity ``v0`` to ``(t1, z1)`` with ``v1``."""
    d = t1 - t0
    u = np.clip((t - t0) / d, 0.0, 1.0)
    h00, h10 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u
    h01, h11 = -2 * u**3 + 3 * u**2, u**3 - u**2
    return h00 * z0 + h10 * d * v0 + h01 * z1 + h11 * d * v1


def plan_jump_up(rig: Rig, style: StyleSampler, fps: float) -> tuple[PosePlan, dict]:
    height = style.uniform("jump_height_m", 0.2, 0.4)
    depth = style.uniform("countermovement_m", 0.15, 0.35)
    absorb = style.uniform("landing_drop_m", 0.08, 0.18)
    pause = style.uniform("start_pause_s", 0.1, 0.3)
    down_time = style.uniform("countermovement_s", 0.35, 0.5)
    push_time = style.uniform("push_s", 0.2, 0.3)
    absorb_time = style.uniform("absorb_s", 0.12, 0.2)
    recover_time = style.uniform("recover_s", 0.3, 0.6)
    settle = style.uniform("settle_s", 0.2, 0.4)
    half_width = style.uniform("feet_half_width_m", 0.09, 0.14)
    toe_out = np.radians(style.uniform("toe_out_deg", 3.0, 10.0))
    toe_off = np.radians(style.uniform("toe_off_deg", 30.0, 40.0))
    lean = np.radians(style.uniform("trunk_lean_deg", 25.0, 40.0))
    arm_back = np.radians(style.uniform("arm_back_deg", 35.0, 60.0))
    arm_up = np.radians(style.uniform("arm_up_deg", 110.0, 160.0))

    speed = float(np.sqrt(2 * GRAVITY * height))  # take-off speed for the jump height
    flight = 2 * speed / GRAVITY
    t_low = pause + down_time  # the bottom of the countermovement
    t_off = t_low + push_time
    t_land = t_off + flight
    t_absorbed = t_land + absorb_time
    t_stand = t_absorbed + recover_time
    frames = int(round((t_stand + settle) * fps)) + 1
    times = np.arange(frames) / fps

    # feet: flat, then up on the toes for the push, toes first at landing, heels down
    pitch = keyframes(times, [0.0, t_low - 0.05, t_off, t_land, t_land + 0.08, times[-1]],
                      [0.0, 0.0, -toe_off, -0.8 * toe_off, 0.0, 0.0])
    flying = (times > t_off) & (times < t_land)
    tau = np.clip(times - t_off, 0.0, flight)
    lift = np.where(flying, speed * tau - 0.5 * GRAVITY * tau**2, 0.0)
    legs, sign = {}, {"left": 1.0, "right": -1.0}
    on_toes = 0.0
    for side in ("left", "right"):
        geom = rig.feet[side]
        heading = FACING + sign[side] * toe_out
        xy = np.broadcast_to([sign[side] * half_width, 0.0], (frames, 2))
        ankle, rotation = _pose_about(geom.toe, geom, xy, np.full(frames, heading), pitch)
        on_toes = max(on_toes, float(_pose_about(geom.toe, geom, xy[:1], np.array([heading]),
                                                 np.array([-toe_off]))[0][0, 2]
                                     - geom.ankle[2]))
        ankle = ankle + lift[:, None] * np.array([0.0, 0.0, 1.0])
        toe_bend = np.where(flying, 0.3 * pitch, pitch)  # toes flat on the floor, else pointed
        track = FootTrack(ankle=ankle, rotation=rotation, toe_bend=toe_bend, planted=~flying)
        legs[side] = LegPlan(track=track)

    # pelvis: down, pushed up onto the toes at take-off speed, ballistic, absorbed, standing
    stand = _stand_z(rig)
    z_off = stand + on_toes
    z = np.full(frames, stand)
    down = (times >= pause) & (times < t_low)
    z[down] = _hermite(times[down], pause, t_low, stand, stand - depth, 0.0, 0.0)
    push = (times >= t_low) & (times <= t_off)
    z[push] = _hermite(times[push], t_low, t_off, stand - depth, z_off, 0.0, speed)
    z[flying] = z_off + lift[flying]
    land = (times >= t_land) & (times < t_absorbed)
    z[land] = _hermite(times[land], t_land, t_absorbed, z_off, stand - absorb, -speed, 0.0)
    rise = (times >= t_absorbed) & (times < t_stand)
    z[rise] = _hermite(times[rise], t_absorbed, t_stand, stand - absorb, stand, 0.0, 0.0)
    pelvis = np.stack([np.zeros(frames), np.zeros(frames), z], axis=-1)

    key_t = [0.0, pause, t_low, t_off, t_land, t_absorbed, t_stand, times[-1]]
    trunk = keyframes(times, key_t, [0.05, 0.05, lean, -0.05, 0.08, 0.5 * lean, 0.05, 0.05])
    pelvis_pitch = 0.5 * trunk
    swing = keyframes(times, key_t, [0.05, 0.05, -arm_back, arm_up, 0.4 * arm_up, 0.3, 0.05,
                                     0.05])
    elbow = keyframes(times, key_t, [0.3, 0.3, 0.2, 0.15, 0.4, 0.6, 0.3, 0.3])
    pelvis_rot = heading_rotation(FACING) @ rot_x(pelvis_pitch)
    spine = spine_locals(flexion=trunk - pelvis_pitch)
    neck, head = neck_head(pitch=-0.6 * trunk)
    arms = {side: arm_directions(side, swing, np.radians(10.0), elbow)
            for side in ("left", "right")}
    plan = PosePlan(pelvis=pelvis, pelvis_rot=pelvis_rot, spine=spine, neck=neck, head=head,
                    arms=arms, legs=legs)
    info = {"take_off_frame": int(np.ceil(t_off * fps)), "land_frame": int(np.ceil(t_land * fps)),
            "flight_s": round(flight, 4)}
    return plan, info
