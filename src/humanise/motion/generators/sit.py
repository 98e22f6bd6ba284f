"""Sitting down and standing up (facts from MOTION_FACTS: 1.5-3 s, feet planted about
shoulder-width apart and slightly behind the knees, seated hips and knees near 90 deg, the
pelvis joint 0.08-0.15 m above the seat, stand-up in four phases).

The clip's frame: seated, the pelvis is above the origin facing -y, the seat behind it;
the feet are in front at ``y = -reach``. Sitting may start with short backward shuffle
steps towards the seat (the approach). Seat contact is made exact after assembly (see
``procedural.ContactTarget``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from humanise.motion.generators.contact import ContactTarget
from humanise.motion.generators.curves import bump, heading_rotation, keyframes, ramp, rot_x
from humanise.motion.generators.feet import Placement, Step, foot_track
from humanise.motion.generators.rig import LegPlan, PosePlan
from humanise.motion.generators.style import StyleSampler
from humanise.motion.generators.upper_body import arm_directions, neck_head, spine_locals
from humanise.motion.ik import Rig

SEAT_OFFSET_GUESS = 0.1  # pelvis joint above the seat surface before contact correction
FACING = -np.pi / 2  # the clip faces -y
# standing pelvis below full leg reach: near full extension 3 mm already bends the knees
# about 8 degrees (the hip-ankle distance changes with the cosine of the knee angle)
STANDING_DROP = 0.003


@dataclasses.dataclass
class SeatedGeometry:
    seat_height: float
    pelvis_height: float
    feet_y: float  # foot origins' y (in front of the pelvis at y = 0)
    half_width: float  # foot origins at x = +-half_width


def seated_geometry(rig: Rig, seat_height: float, shin_tilt: float,
                    half_width: float) -> SeatedGeometry:
    """Where the feet go for a seated pose on a seat of ``seat_height``: the shin tilted by
    ``shin_tilt`` (ankle behind the knee > 0), the thigh from hip to knee."""
    pelvis_z = seat_height + SEAT_OFFSET_GUESS
    thigh = float(np.linalg.norm(rig.offset("left_knee", "left_hip")))
    shin = float(np.linalg.norm(rig.offset("left_ankle", "left_knee")))
    ankle_h = float(rig.feet["left"].ankle[2])
    hip_z = pelvis_z + rig.offset("left_hip", "pelvis")[2]
    knee_z = ankle_h + shin * np.cos(shin_tilt)
    drop = np.clip(hip_z - knee_z, -0.6 * thigh, 0.9 * thigh)
    thigh_run = np.sqrt(thigh**2 - drop**2)
    hip_y = rig.offset("left_hip", "pelvis")[1]
    feet_y = hip_y - thigh_run + shin * np.sin(shin_tilt)
    return SeatedGeometry(seat_height=seat_height, pelvis_height=pelvis_z,
                          feet_y=float(feet_y), half_width=half_width)


def _feet(rig: Rig, times: np.ndarray, geo: SeatedGeometry, approach: float,
          step_times: list[tuple[float, float]], first: str, lift: float,
          toe_out: float) -> dict:
    """Foot tracks: start ``approach`` metres further forward, shuffle back to the seat."""
    sign = {"left": 1.0, "right": -1.0}
    tracks = {}
    order = [first, "right" if first == "left" else "left"]
    for side in ("left", "right"):
        x = sign[side] * geo.half_width
        heading = FACING + sign[side] * toe_out
        start = Placement(np.array([x, geo.feet_y - approach]), heading)
        steps = []
        if approach > 0:
            t_lift, t_land = step_times[order.index(side)]
            steps.append(Step(t_lift=t_lift, t_land=t_land,
                              target=Placement(np.array([x, geo.feet_y]), heading),
                              heel_toe=False, lift_height=lift))
        tracks[side] = foot_track(rig.feet[side], times, start, steps)
    return tracks


def _sit_common(style: StyleSampler, rig: Rig) -> tuple[SeatedGeometry, dict]:
    seat = style.uniform("seat_height_m", 0.35, 0.65)
    shin_tilt = np.radians(style.uniform("shin_tilt_deg", -5.0, 15.0))
    half = style.uniform("feet_half_width_m", 0.1, 0.16)
    geo = seated_geometry(rig, seat, shin_tilt, half)
    params = {
        "lean": np.radians(style.uniform("trunk_lean_deg", 30.0, 45.0)),
        "seated_trunk": np.radians(style.uniform("seated_trunk_deg", -4.0, 8.0)),
        "seated_tilt": np.radians(style.uniform("seated_pelvis_tilt_deg", -12.0, -4.0)),
        "toe_out": np.radians(style.uniform("toe_out_deg", 3.0, 10.0)),
        "hand_swing": np.radians(style.uniform("seated_arm_deg", 15.0, 30.0)),
        "hand_elbow": np.radians(style.uniform("seated_elbow_deg", 45.0, 70.0)),
        "reach_forward": np.radians(style.uniform("arm_reach_deg", 10.0, 35.0)),
    }
    return geo, params


def _upper_body(times: np.ndarray, trunk: np.ndarray, pelvis_pitch: np.ndarray,
                seatedness: np.ndarray, reach: np.ndarray, p: dict) -> tuple:
    spine = spine_locals(flexion=trunk - pelvis_pitch)
    neck, head = neck_head(pitch=-0.55 * trunk)
    arms = {}
    for side in ("left", "right"):
        swing = p["hand_swing"] * seatedness + p["reach_forward"] * reach
        elbow = np.radians(15.0) + (p["hand_elbow"] - np.radians(15.0)) * seatedness
        arms[side] = arm_directions(side, swing, np.radians(8.0), elbow)
    return spine, neck, head, arms


def _stand_z(rig: Rig) -> float:
    return rig.standing_pelvis_height - STANDING_DROP


def plan_sit(rig: Rig, style: StyleSampler, fps: float) -> tuple[PosePlan, dict]:
    geo, p = _sit_common(style, rig)
    approach = style.uniform("approach_m", 0.0, 0.3)
    approach = approach if approach > 0.05 else 0.0
    step_time = style.uniform("approach_step_s", 0.4, 0.55)
    pause = style.uniform("start_pause_s", 0.1, 0.3)
    duration = style.uniform("sit_duration_s", 1.5, 2.2)
    settle = style.uniform("settle_s", 0.15, 0.3)
    first = style.choice("first_foot", ("left", "right"))
    lift = style.uniform("foot_lift_m", 0.03, 0.05)
    step_times = [(pause, pause + 0.75 * step_time),
                  (pause + step_time, pause + 1.75 * step_time)] if approach else []
    t0 = (step_times[-1][1] + 0.1) if approach else pause
    t1 = t0 + duration
    frames = int(round((t1 + settle) * fps)) + 1
    times = np.arange(frames) / fps
    tracks = _feet(rig, times, geo, approach, step_times, first, lift, p["toe_out"])

    u = np.clip((times - t0) / duration, 0.0, 1.0)
    # pelvis: over the feet while standing, then back and down onto the seat
    stand_y = geo.feet_y - approach + 0.0
    if approach:
        y_keys_t = [0.0, step_times[0][0], step_times[0][1], step_times[1][1], t0]
        y_keys = [stand_y, stand_y, stand_y + 0.5 * approach, geo.feet_y, geo.feet_y]
        standing_y = keyframes(times, y_keys_t, y_keys)
    else:
        standing_y = np.full(frames, geo.feet_y)
    back = ramp(u, 0.02, 0.85)
    down = ramp(u, 0.08, 0.97)
    y = standing_y * (1.0 - back)
    z = _stand_z(rig) + (geo.pelvis_height - _stand_z(rig)) * down
    pelvis = np.stack([np.zeros(frames), y, z], axis=-1)
    trunk = p["lean"] * bump(u, 0.0, 0.55, 1.0) + p["seated_trunk"] * ramp(u, 0.55, 1.0)
    pelvis_pitch = 0.6 * p["lean"] * bump(u, 0.0, 0.5, 0.95) + p["seated_tilt"] * ramp(u, 0.5, 1.0)
    pelvis_rot = heading_rotation(FACING) @ rot_x(pelvis_pitch)
    spine, neck, head, arms = _upper_body(times, trunk, pelvis_pitch, ramp(u, 0.5, 1.0),
                                          bump(u, 0.05, 0.5, 0.9), p)
    plan = PosePlan(pelvis=pelvis, pelvis_rot=pelvis_rot, spine=spine, neck=neck, head=head,
                    arms=arms, legs={s: LegPlan(track=tracks[s]) for s in tracks})
    return plan, {"contacts": [ContactTarget("seat", frames - 1, geo.seat_height, down)]}


def plan_stand_up(rig: Rig, style: StyleSampler, fps: float) -> tuple[PosePlan, dict]:
    geo, p = _sit_common(style, rig)
    pause = style.uniform("start_pause_s", 0.1, 0.4)
    duration = style.uniform("stand_duration_s", 1.4, 2.4)
    settle = style.uniform("settle_s", 0.3, 0.6)
    sway = style.uniform("stabilise_sway_m", 0.005, 0.015)
    t0, t1 = pause, pause + duration
    frames = int(round((t1 + settle) * fps)) + 1
    times = np.arange(frames) / fps
    tracks = _feet(rig, times, geo, 0.0, [], "left", 0.0, p["toe_out"])
    u = np.clip((times - t0) / duration, 0.0, 1.0)
    # flexion momentum (trunk forward while seated), seat off, extension, stabilisation
    forward = ramp(u, 0.22, 0.75)
    up = ramp(u, 0.3, 0.92)
    y = geo.feet_y * forward
    z = geo.pelvis_height + (_stand_z(rig) - geo.pelvis_height) * up
    settle_t = np.clip(times - t1, 0.0, None)
    y = y + sway * np.sin(2 * np.pi * settle_t / 1.2) * np.exp(-settle_t / 0.5) * (times > t1)
    pelvis = np.stack([np.zeros(frames), y, z], axis=-1)
    seated = 1.0 - ramp(u, 0.25, 0.6)
    trunk = (p["seated_trunk"] * (1.0 - ramp(u, 0.0, 0.3))
             + p["lean"] * bump(u, 0.0, 0.33, 0.9))
    pelvis_pitch = (p["seated_tilt"] * (1.0 - ramp(u, 0.0, 0.3))
                    + 0.6 * p["lean"] * bump(u, 0.05, 0.38, 0.9))
    pelvis_rot = heading_rotation(FACING) @ rot_x(pelvis_pitch)
    spine, neck, head, arms = _upper_body(times, trunk, pelvis_pitch, seated,
                                          bump(u, 0.1, 0.35, 0.75), p)
    plan = PosePlan(pelvis=pelvis, pelvis_rot=pelvis_rot, spine=spine, neck=neck, head=head,
                    arms=arms, legs={s: LegPlan(track=tracks[s]) for s in tracks})
    return plan, {"contacts": [ContactTarget("seat", 0, geo.seat_height, 1.0 - up)]}
