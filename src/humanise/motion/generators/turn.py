"""Turning in place to face something (MOTION_FACTS): a step turn of ``turn_size_deg``
(45-180 degrees) to the ``turn_side`` with 2-3 steps for 90 degrees and 3-5 for 180,
taking 1-1.5 s for 90 degrees and 1.5-2.5 s for 180; the head leads, then the trunk, then
the pelvis and feet. Smaller turns take one or two steps.

The clip's frame: the person stands over the origin and ends facing -y (the anchor is the
last frame), so a turn of 90 degrees to the left starts facing +x.
"""

from __future__ import annotations

import numpy as np

from humanise.motion.generators.curves import heading_rotation, ramp, rot_x, smoothstep
from humanise.motion.generators.feet import Placement, Step, foot_track
from humanise.motion.generators.rig import LegPlan, PosePlan
from humanise.motion.generators.sit import FACING, _stand_z
from humanise.motion.generators.style import StyleSampler
from humanise.motion.generators.upper_body import arm_directions, neck_head, spine_locals
from humanise.motion.ik import Rig


def turn_steps(turn: float) -> tuple[int, int]:
    """The range of steps a turn of ``turn`` radians takes (MOTION_FACTS)."""
    size = abs(turn)
    if size < np.radians(50.0):
        return 1, 2
    if size <= np.radians(110.0):
        return 2, 3
    return 3, 5


def turn_duration(turn: float) -> tuple[float, float]:
    """Seconds a step turn of ``turn`` radians takes: 1-1.5 s for 90 degrees, 1.5-2.5 s
    for 180, in proportion between."""
    share = float(np.clip((abs(turn) - np.pi / 2) / (np.pi / 2), -1.0, 1.0))
    if share < 0:
        return 1.0 + 0.3 * share, 1.5 + 0.3 * share  # smaller turns: a little quicker
    return 1.0 + 0.5 * share, 1.5 + 1.0 * share


def plan_turn_to(rig: Rig, style: StyleSampler, fps: float) -> tuple[PosePlan, dict]:
    size = np.radians(style.uniform("turn_size_deg", 45.0, 180.0))
    turn = size if style.choice("turn_side", ("left", "right")) == "left" else -size
    steps = style.integer("turn_steps", *turn_steps(turn))
    duration = style.uniform("turn_duration_s", *turn_duration(turn))
    pause = style.uniform("start_pause_s", 0.1, 0.3)
    settle = style.uniform("settle_s", 0.3, 0.5)
    half_width = style.uniform("stance_half_width_m", 0.09, 0.13)
    lift = style.uniform("foot_lift_m", 0.03, 0.06)
    toe_out = np.radians(style.uniform("toe_out_deg", 3.0, 9.0))
    lead = style.uniform("head_lead_s", 0.1, 0.25)
    arm = np.radians(style.uniform("arm_hang_deg", 3.0, 10.0))
    start = FACING - turn
    t0, t1 = pause, pause + duration
    frames = int(round((t1 + settle) * fps)) + 1
    times = np.arange(frames) / fps

    # steps: the foot on the turn's side first, alternating; step k turns the stepping
    # foot to the heading the body has reached by then, the last of each foot to the end
    sign = {"left": 1.0, "right": -1.0}
    first = "left" if turn > 0 else "right"
    sides = [first if k % 2 == 0 else ("right" if first == "left" else "left")
             for k in range(steps)]
    spacing = duration / (steps + 0.5)
    plans: dict[str, list[Step]] = {"left": [], "right": []}
    last = {side: max((k for k in range(steps) if sides[k] == side), default=-1)
            for side in plans}
    for k, side in enumerate(sides):
        heading = FACING if k == last[side] else start + turn * (k + 1) / steps
        left = np.array([-np.sin(heading), np.cos(heading)])
        place = Placement(sign[side] * half_width * left, heading + sign[side] * toe_out)
        t_lift = t0 + 0.25 * spacing + k * spacing
        plans[side].append(Step(t_lift=t_lift, t_land=t_lift + 0.75 * spacing, target=place,
                                heel_toe=False, lift_height=lift))
    tracks = {}
    for side in plans:
        left = np.array([-np.sin(start), np.cos(start)])
        begin = Placement(sign[side] * half_width * left, start + sign[side] * toe_out)
        steps_of_side = plans[side]
        if not steps_of_side:  # one step turns pivot the other foot at the end
            steps_of_side = [Step(t_lift=t1 - 0.3 * spacing, t_land=t1,
                                  target=Placement(sign[side] * half_width * np.array(
                                      [-np.sin(FACING), np.cos(FACING)]),
                                      FACING + sign[side] * toe_out),
                                  heel_toe=False, lift_height=0.5 * lift)]
        tracks[side] = foot_track(rig.feet[side], times, begin, steps_of_side)

    # head first, then trunk, then pelvis (their headings reach the end in that order)
    pelvis_share = smoothstep((times - t0 - lead) / max(duration - lead, 1e-3))
    trunk_share = smoothstep((times - t0 - 0.5 * lead) / max(duration - lead, 1e-3))
    head_share = smoothstep((times - t0) / max(duration - lead, 1e-3))
    pelvis_heading = start + turn * pelvis_share
    pelvis = np.stack([np.zeros(frames), np.zeros(frames),
                       np.full(frames, _stand_z(rig) - 0.005)], axis=-1)
    moving = ramp(times, t0, t0 + 0.2) * (1.0 - ramp(times, t1 - 0.1, t1 + 0.2))
    tilt = np.radians(3.0) * moving
    pelvis_rot = heading_rotation(pelvis_heading) @ rot_x(tilt)
    spine = spine_locals(flexion=0.5 * tilt, twist=turn * (trunk_share - pelvis_share))
    neck, head = neck_head(pitch=-0.5 * tilt, yaw=turn * (head_share - trunk_share))
    arms = {side: arm_directions(side, arm * (1.0 + moving), np.radians(8.0),
                                 np.radians(15.0) + 0.3 * moving)
            for side in ("left", "right")}
    plan = PosePlan(pelvis=pelvis, pelvis_rot=pelvis_rot, spine=spine, neck=neck, head=head,
                    arms=arms, legs={side: LegPlan(track=tracks[side]) for side in tracks})
    return plan, {"turn_deg": round(float(np.degrees(turn)), 3), "steps": steps}
