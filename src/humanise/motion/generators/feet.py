"""Foot trajectories with real foot plants: a planted foot does not move, it rolls over
its heel after landing (heel rocker) and over the ball of the foot before lifting (heel
off, toes staying flat), then swings to the next placement.

A foot placement is its *origin* on the floor (the point under the ankle at sole level)
and a heading; ``humanise.motion.ik.FootGeometry`` holds the pivots relative to it.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from humanise.motion.generators.curves import heading_rotation, rot_x, smoothstep
from humanise.motion.ik import FootGeometry


@dataclasses.dataclass(frozen=True)
class Placement:
    xy: np.ndarray  # [2] origin on the floor
    heading: float  # direction the foot points (radians from +x)


@dataclasses.dataclass(frozen=True)
class Step:
    t_lift: float
    t_land: float
    target: Placement
    heel_toe: bool = True  # roll heel-to-toe (walking) or lift flat (shuffling)
    lift_height: float = 0.08  # extra ankle height at mid-swing, metres
    toe_off_pitch: float = np.radians(35.0)  # heel-up foot pitch at lift
    heel_strike_pitch: float = np.radians(15.0)  # toes-up foot pitch at landing
    heel_off_time: float = 0.25  # seconds the heel rises before the lift
    heel_rocker_time: float = 0.12  # seconds the foot rolls onto its sole after landing


@dataclasses.dataclass
class FootTrack:
    ankle: np.ndarray  # [T, 3] ankle joint targets
    rotation: np.ndarray  # [T, 3, 3] world rotation of the foot (ankle joint)
    toe_bend: np.ndarray  # [T] toe joint rotation about x relative to the foot
    planted: np.ndarray  # [T] bool: some part of the foot is on the floor and fixed


def _pose_about(pivot_rel: np.ndarray, geom: FootGeometry, place_xy: np.ndarray,
                heading: np.ndarray, pitch: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ankle position and foot rotation for a foot pitched by ``pitch`` (toes up > 0)
    about a pivot fixed at its flat-foot position."""
    yaw = heading_rotation(heading)
    origin = np.concatenate([place_xy, np.zeros(place_xy.shape[:-1] + (1,))], axis=-1)
    pivot = origin + (yaw @ pivot_rel[:, None])[..., 0]
    rot = yaw @ rot_x(-pitch)
    ankle = pivot + (rot @ (geom.ankle - pivot_rel)[:, None])[..., 0]
    return ankle, rot


def foot_track(geom: FootGeometry, times: np.ndarray, start: Placement,
               steps: list[Step]) -> FootTrack:
    """The foot over ``times`` starting flat at ``start`` and taking ``steps`` in order."""
    count = len(times)
    place_xy = np.broadcast_to(start.xy, (count, 2)).copy()
    heading = np.full(count, start.heading)
    pitch = np.zeros(count)
    pivot = np.zeros(count, dtype=np.int8)  # 0 heel, 1 toe
    toe_bend = np.zeros(count)
    planted = np.ones(count, dtype=bool)
    swing = np.zeros(count, dtype=bool)
    current = start
    previous_step: Step | None = None
    swing_data = []
    for step in steps:
        # heel off before the lift: roll about the toe joint
        if step.heel_toe:
            t0 = max(step.t_lift - step.heel_off_time,
                     previous_step.t_land + previous_step.heel_rocker_time
                     if previous_step else -np.inf)
            sel = (times >= t0) & (times < step.t_lift)
            w = smoothstep((times[sel] - t0) / max(step.t_lift - t0, 1e-6))
            pitch[sel] = -step.toe_off_pitch * w
            pivot[sel] = 1
            toe_bend[sel] = pitch[sel]
        sel = (times >= step.t_lift) & (times < step.t_land)
        swing[sel] = True
        planted[sel] = False
        swing_data.append((sel, current, step))
        after = times >= step.t_land
        place_xy[after] = step.target.xy
        heading[after] = step.target.heading
        pitch[after] = 0.0
        toe_bend[after] = 0.0
        pivot[after] = 0
        if step.heel_toe:
            sel = (times >= step.t_land) & (times < step.t_land + step.heel_rocker_time)
            w = smoothstep((times[sel] - step.t_land) / step.heel_rocker_time)
            pitch[sel] = step.heel_strike_pitch * (1.0 - w)
        current = step.target
        previous_step = step

    ankle = np.zeros((count, 3))
    rotation = np.zeros((count, 3, 3))
    for which, rel in ((0, geom.heel), (1, geom.toe)):
        sel = (~swing) & (pivot == which)
        if sel.any():
            ankle[sel], rotation[sel] = _pose_about(rel, geom, place_xy[sel], heading[sel],
                                                    pitch[sel])

    for sel, origin, step in swing_data:
        if not sel.any():
            continue
        u = (times[sel] - step.t_lift) / (step.t_land - step.t_lift)
        p_lift = -step.toe_off_pitch if step.heel_toe else 0.0
        p_land = step.heel_strike_pitch if step.heel_toe else 0.0
        a0, _ = _pose_about(geom.toe, geom, origin.xy[None], np.array([origin.heading]),
                            np.array([p_lift]))
        a1, _ = _pose_about(geom.heel, geom, step.target.xy[None],
                            np.array([step.target.heading]), np.array([p_land]))
        # the foot first rises, then travels; horizontal travel ends a little before
        # landing, so the toes clear the floor at once and the heel comes straight down
        h = smoothstep((u - 0.12) / 0.78)[:, None]
        ankle_sel = a0 + (a1 - a0) * h
        ankle_sel[:, 2] = (a0[0, 2] + (a1[0, 2] - a0[0, 2]) * smoothstep((u - 0.3) / 0.7)
                           + step.lift_height * np.sin(np.pi * u) ** 0.8)
        turn = np.angle(np.exp(1j * (step.target.heading - origin.heading)))
        hd = origin.heading + turn * smoothstep(u)
        # the ankle returns to neutral by mid-swing, then prepares the heel strike
        p = p_lift * (1.0 - smoothstep(u / 0.55)) + p_land * smoothstep((u - 0.45) / 0.55)
        ankle[sel] = ankle_sel
        rotation[sel] = heading_rotation(hd) @ rot_x(-p)
        toe_bend[sel] = p_lift * (1.0 - smoothstep((u - 0.1) / 0.6))
    return FootTrack(ankle=ankle, rotation=rotation, toe_bend=toe_bend, planted=planted)
