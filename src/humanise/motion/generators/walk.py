"""Walking: start from standing, walk a curved path with heel-to-toe foot plants, stop
with the feet together.

Footsteps are planned along the path (alternating sides, one step length apart, a short
first step and a closing step); each foot follows ``feet.foot_track``; the pelvis passes
over the stance foot at mid-swing and between the feet at double support, sways towards
the stance leg, rotates with the swinging leg, drops on the swing side (list) and dips
where the legs' reach demands it; the trunk counter-rotates, the head stays level and the
arms swing opposite to the legs. Values from ``MOTION_FACTS``: speed 0.6-1.6 m/s, cadence
95-120 steps/min, stride 1.1-1.6 m, swing 40% of the gait cycle.
"""

from __future__ import annotations

import numpy as np

from humanise.motion.generators.curves import (
    bump,
    heading_rotation,
    keyframes,
    rot_x,
    rot_y,
    rot_z,
)
from humanise.motion.generators.feet import Placement, Step, foot_track
from humanise.motion.generators.rig import LegPlan, PosePlan
from humanise.motion.generators.style import StyleSampler
from humanise.motion.generators.upper_body import arm_directions, neck_head, spine_locals
from humanise.motion.ik import Rig

MAX_SECONDS = 4.0
MIN_DISTANCE = 1.2


class Path:
    """A planar path of constant curvature starting at the origin."""

    def __init__(self, heading0: float, curvature: float):
        self.heading0 = heading0
        self.curvature = curvature

    def heading(self, s: np.ndarray) -> np.ndarray:
        return self.heading0 + self.curvature * np.asarray(s, dtype=np.float64)

    def point(self, s: np.ndarray) -> np.ndarray:
        s = np.asarray(s, dtype=np.float64)
        h0, k = self.heading0, self.curvature
        if abs(k) < 1e-6:
            return np.stack([s * np.cos(h0), s * np.sin(h0)], axis=-1)
        h = h0 + k * s
        return np.stack([(np.sin(h) - np.sin(h0)) / k, (np.cos(h0) - np.cos(h)) / k], axis=-1)

    def offset(self, s: np.ndarray, lateral: np.ndarray | float) -> np.ndarray:
        """The point ``lateral`` metres to the left of the path at ``s``."""
        h = self.heading(s)
        left = np.stack([-np.sin(h), np.cos(h)], axis=-1)
        return self.point(s) + left * np.asarray(lateral)[..., None]


def plan_walk(rig: Rig, style: StyleSampler, fps: float) -> tuple[PosePlan, dict]:
    leg = float(np.linalg.norm(rig.offset("left_knee", "left_hip"))
                + np.linalg.norm(rig.offset("left_ankle", "left_knee")))
    slow = style.choice("pace", ("normal", "normal", "normal", "slow")) == "slow"
    if slow:
        cadence = style.uniform("cadence_spm", 85.0, 100.0)
        speed = style.uniform("speed_mps", 0.6, 0.9)
    else:
        cadence = style.uniform("cadence_spm", 95.0, 120.0)
        speed = style.uniform("speed_mps", 0.9, 1.3)
    # stride follows speed and cadence, within 1.1-1.65 leg lengths (about 1.1-1.6 m for
    # an average adult); the speed then follows the stride
    stride = float(np.clip(speed * 120.0 / cadence, 1.1 * leg, 1.65 * leg))
    speed = stride * cadence / 120.0
    step_time = 60.0 / cadence
    step_len = stride / 2.0
    curvature = style.uniform("curvature_per_m", -0.5, 0.5)
    turn = style.uniform("start_turn_rad", -0.6, 0.6)
    width = style.uniform("step_width_m", 0.1, 0.18)
    stand_width = style.uniform("stance_width_m", 0.18, 0.26)
    lift = style.uniform("foot_lift_m", 0.05, 0.09)
    toe_off = np.radians(style.uniform("toe_off_deg", 30.0, 45.0))
    heel_strike = np.radians(style.uniform("heel_strike_deg", 10.0, 20.0))
    toe_out = np.radians(style.uniform("toe_out_deg", 2.0, 9.0))
    pause = style.uniform("start_pause_s", 0.1, 0.25)
    settle = style.uniform("settle_s", 0.2, 0.4)
    first = style.choice("first_foot", ("left", "right"))
    arm_amp = np.radians(style.uniform("arm_swing_deg", 15.0, 25.0))
    elbow0 = np.radians(style.uniform("elbow_deg", 20.0, 35.0))
    pelvis_yaw_amp = np.radians(style.uniform("pelvis_rotation_deg", 3.0, 6.0))
    list_amp = np.radians(style.uniform("pelvis_list_deg", 3.0, 5.0))
    sway = style.uniform("pelvis_sway_m", 0.015, 0.025)
    lean = np.radians(style.uniform("trunk_lean_deg", 2.0, 6.0))
    counter = style.uniform("trunk_counter_rotation", 0.3, 0.6)

    swing_time = 0.8 * step_time
    max_steps = int((MAX_SECONDS - pause - settle - swing_time) / step_time) + 1
    # at least 1.2 m: 0.6 + (steps - 2) step lengths
    min_steps = min(max(4, int(np.ceil(2.0 + MIN_DISTANCE / step_len - 0.6))), max_steps)
    steps = style.integer("steps", min_steps, max_steps)

    path = Path(-np.pi / 2 + turn, curvature)
    sides = [first if k % 2 == 0 else ("right" if first == "left" else "left")
             for k in range(steps)]
    arc = [0.6 * step_len]
    for _ in range(steps - 2):
        arc.append(arc[-1] + step_len)
    arc.append(arc[-1])  # the closing step brings the feet together
    sign = {"left": 1.0, "right": -1.0}
    t_lift = [pause + k * step_time for k in range(steps)]
    t_land = [t + swing_time for t in t_lift]
    t_end = t_land[-1] + settle
    frames = int(round(t_end * fps)) + 1
    times = np.arange(frames) / fps

    start_heading = -np.pi / 2
    plans: dict[str, list[Step]] = {"left": [], "right": []}
    for k in range(steps):
        side = sides[k]
        half = (stand_width if k == steps - 1 else width) / 2.0
        target = path.offset(np.array(arc[k]), sign[side] * half)
        heading = float(path.heading(np.array(arc[k]))) + sign[side] * toe_out
        closing = k == steps - 1
        plans[side].append(Step(
            t_lift=t_lift[k], t_land=t_land[k], target=Placement(target, heading),
            lift_height=lift * (0.6 if closing or k == 0 else 1.0),
            toe_off_pitch=toe_off * (0.5 if k == 0 else 1.0),
            heel_strike_pitch=heel_strike * (0.5 if closing else 1.0),
            heel_off_time=0.45 * step_time if k else 0.3 * step_time,
            heel_rocker_time=0.2 * step_time))
    tracks = {}
    for side in ("left", "right"):
        start = Placement(np.array([sign[side] * stand_width / 2.0, 0.0]),
                          start_heading + sign[side] * toe_out)
        tracks[side] = foot_track(rig.feet[side], times, start, plans[side])

    # pelvis progress: between the feet at each double support (even spacing in time and
    # space gives a steady speed); lateral sway towards the stance foot at mid-swing
    key_t, key_s = [0.0, pause], [0.0, 0.0]
    lat_t, lat_v = [0.0, pause], [0.0, 0.0]
    previous = 0.0
    for k in range(steps):
        stance_side = "right" if sides[k] == "left" else "left"
        last = k == steps - 1
        lat_t += [0.5 * (t_lift[k] + t_land[k]), t_land[k] + (0.5 * settle if last
                                                            else 0.1 * step_time)]
        lat_v += [(0.4 if last else 1.0) * sign[stance_side] * sway, 0.0]
        if not last:
            key_t.append(t_land[k] + 0.1 * step_time)
            key_s.append(0.5 * (previous + arc[k]))
        previous = arc[k]
    key_t += [t_land[-1] + 0.5 * settle, t_end]
    key_s += [arc[-1], arc[-1]]
    lat_t.append(t_end)
    lat_v.append(0.0)
    s = keyframes(times, key_t, key_s)
    lateral = keyframes(times, lat_t, lat_v)
    ground = path.offset(s, lateral)

    # heading: the start turn is taken during the first step
    heading = path.heading(s)
    turn_in = np.clip((times - pause) / (t_land[1] - pause), 0.0, 1.0)
    heading = heading - turn * (1.0 - (turn_in * turn_in * (3 - 2 * turn_in)))
    forward = np.stack([np.cos(heading), np.sin(heading)], axis=-1)

    def ahead(side: str) -> np.ndarray:  # how far a foot is ahead of the pelvis
        return np.sum((tracks[side].ankle[:, :2] - ground) * forward, axis=-1)

    lead_left = np.clip((ahead("left") - ahead("right")) / step_len, -1.0, 1.0)
    swing_bump = {side: sum((bump(times, st.t_lift, 0.5 * (st.t_lift + st.t_land), st.t_land)
                             for st in plans[side]), np.zeros(frames)) for side in plans}
    pelvis_yaw = -pelvis_yaw_amp * lead_left
    pelvis_list = list_amp * (swing_bump["left"] - swing_bump["right"])
    moving = np.clip(np.gradient(s, times) / max(step_len / step_time, 1e-6), 0.0, 1.0)
    tilt = 0.5 * lean * moving
    pelvis_rot = heading_rotation(heading) @ rot_z(pelvis_yaw) @ rot_y(pelvis_list) @ rot_x(tilt)

    z = np.full(frames, rig.standing_pelvis_height - 0.005)
    pelvis = np.concatenate([ground, z[:, None]], axis=-1)
    twist = -(1.0 + counter) * pelvis_yaw
    spine = spine_locals(flexion=0.5 * lean * moving, lateral=-0.8 * pelvis_list, twist=twist)
    neck, head = neck_head(pitch=-0.5 * lean * moving, yaw=counter * pelvis_yaw,
                           roll=0.0 * pelvis_list)
    arms = {}
    for side in ("left", "right"):
        opposite = -lead_left if side == "left" else lead_left
        swing = arm_amp * opposite
        elbow = elbow0 + 0.5 * elbow0 * np.clip(opposite, 0.0, 1.0)
        arms[side] = arm_directions(side, swing, np.radians(8.0), elbow)
    plan = PosePlan(pelvis=pelvis, pelvis_rot=pelvis_rot, spine=spine, neck=neck, head=head,
                    arms=arms, legs={side: LegPlan(track=tracks[side]) for side in tracks})
    info = {"path_length_m": round(float(arc[-1]), 4), "speed_mps": round(speed, 4),
            "stride_m": round(stride, 4),
            "footsteps": [{"side": sides[k], "lift_frame": int(np.ceil(t_lift[k] * fps)),
                           "land_frame": int(np.ceil(t_land[k] * fps))} for k in range(steps)]}
    return plan, info
