"""BVH import: parse any channel order, map joint names onto the canonical skeleton,
convert y-up to z-up, scale to metres and retarget onto the body model.

Two naming families are recognised (case-insensitive, namespace prefixes such as
``mixamorig:`` dropped): MotionBuilder (Hips, LeftUpLeg, LeftLeg, LeftFoot, LeftToeBase,
Spine, Spine1, LeftShoulder = collar, LeftArm, LeftForeArm, LeftHand, Neck, Head) and the
3dsMax-friendly one of the CMU conversions (Hips, LeftHip, LeftKnee, LeftAnkle, LeftToe,
lowerback, Chest, Chest2, LeftCollar, LeftShoulder, LeftElbow, LeftWrist, lowerneck, Head).
The spine joints are taken structurally: spine3 is the joint the collars hang from, spine1
and spine2 the first and middle joints between it and the hips; the neck is spine3's child
towards the head. Joints in between (LHipJoint, Neck1, ...) still count: their rotations
are part of the world rotations that are transferred.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import torch
from scipy.spatial.transform import Rotation

from humanise.body import skeleton
from humanise.body.skeleton import JOINT_NAMES, joint_index
from humanise.body.types import BodyModel
from humanise.errors import UserError
from humanise.io_utils import check_finite
from humanise.motion.footlock import lock_feet
from humanise.motion.grounding import ground_on_floor
from humanise.motion.resample import resample
from humanise.motion.retarget import retarget
from humanise.motion.types import DEFAULT_FPS, Motion, check_fps

Y_UP_TO_Z_UP = np.array(skeleton.Y_UP_TO_Z_UP)  # BVH files are y-up

_AXES = {"xrotation": "X", "yrotation": "Y", "zrotation": "Z"}
_POSITIONS = {"xposition": 0, "yposition": 1, "zposition": 2}

# canonical joint -> accepted names, per naming family (left side; right mirrors it)
_MOTIONBUILDER = {
    "pelvis": ("hips",), "left_hip": ("leftupleg",), "left_knee": ("leftleg",),
    "left_ankle": ("leftfoot",), "left_foot": ("lefttoebase", "lefttoe"),
    "left_collar": ("leftshoulder",), "left_shoulder": ("leftarm",),
    "left_elbow": ("leftforearm",), "left_wrist": ("lefthand",), "head": ("head",),
}
_3DSMAX = {
    "pelvis": ("hips",), "left_hip": ("lefthip", "leftupleg"), "left_knee": ("leftknee",),
    "left_ankle": ("leftankle",), "left_foot": ("lefttoe", "lefttoebase"),
    "left_collar": ("leftcollar",), "left_shoulder": ("leftshoulder",),
    "left_elbow": ("leftelbow",), "left_wrist": ("leftwrist",), "head": ("head",),
}
_OPTIONAL = ("left_foot", "right_foot")
MAX_ABS_VALUE = 1e6  # offsets (file units) and angles (degrees); beyond is damage
MAX_VALUES = 20_000_000  # frames x channels (an hour at 120 fps is about 30 million)


@dataclasses.dataclass
class BvhClip:
    names: list[str]
    parents: list[int]
    offsets: np.ndarray  # [J, 3] in file units
    channels: list[list[str]]  # per joint, lower-case channel names in file order
    frame_time: float
    values: np.ndarray  # [F, total channels]

    @property
    def fps(self) -> float:
        """Frames per second; a whole number when the frame time is one written to a few
        decimals (0.0333333 s is 30 fps, 0.008333 s is 120 fps)."""
        fps = 1.0 / self.frame_time
        whole = round(fps)
        return float(whole) if whole > 0 and abs(fps - whole) < 1e-4 * fps else fps


def read_bvh(path: str | Path) -> BvhClip:
    """Parse a BVH file; malformed files raise ``UserError`` naming the problem."""
    path = Path(path)
    if not path.is_file():
        raise UserError("no such file", path)
    try:
        text = path.read_text(errors="replace")
    except OSError as err:
        raise UserError(f"cannot read ({err.strerror})", path) from None
    match = re.search(r"^\s*MOTION\s*$", text, flags=re.M)
    if match is None:
        raise UserError("not a BVH file: no MOTION section", path)
    head, motion = text[:match.start()], text[match.end():]
    tokens = head.split()
    if not tokens or tokens[0] != "HIERARCHY":
        raise UserError("not a BVH file: it does not start with HIERARCHY", path)
    names: list[str] = []
    parents: list[int] = []
    offsets: list[list[float]] = []
    channels: list[list[str]] = []
    stack: list[int] = []
    i = 1
    try:
        while i < len(tokens):
            tok = tokens[i]
            if tok in ("ROOT", "JOINT"):
                names.append(tokens[i + 1])
                parents.append(stack[-1] if stack else -1)
                offsets.append([0.0, 0.0, 0.0])
                channels.append([])
                i += 2
            elif tok == "End":
                names.append("")  # end sites have no channels; dropped below
                parents.append(stack[-1])
                offsets.append([0.0, 0.0, 0.0])
                channels.append([])
                i += 2
            elif tok == "{":
                stack.append(len(names) - 1)
                i += 1
            elif tok == "}":
                stack.pop()
                i += 1
            elif tok == "OFFSET":
                offsets[-1] = [float(t) for t in tokens[i + 1:i + 4]]
                if len(offsets[-1]) != 3:
                    raise UserError("truncated OFFSET line", path)
                i += 4
            elif tok == "CHANNELS":
                count = int(tokens[i + 1])
                channels[-1] = [t.lower() for t in tokens[i + 2:i + 2 + count]]
                unknown = [c for c in channels[-1] if c not in _AXES and c not in _POSITIONS]
                if len(channels[-1]) != count or unknown:
                    raise UserError(f"bad CHANNELS line for joint {names[-1]!r}", path)
                i += 2 + count
            else:
                raise UserError(f"unexpected token {tok!r} in the HIERARCHY section", path)
    except (IndexError, ValueError):
        raise UserError("truncated or malformed HIERARCHY section", path) from None

    if stack or not names:
        raise UserError("unbalanced braces in the HIERARCHY section", path)
    check_finite(np.array(offsets), "OFFSET values", path, MAX_ABS_VALUE)

    lines = motion.strip().splitlines()
    frames, frame_time = _frame_header(lines, path)
    total = sum(len(c) for c in channels)
    if frames * total > MAX_VALUES:
        raise UserError(f"{frames} frames of {total} channels is over the {MAX_VALUES:g} "
                        "values this reader takes", path)
    rows = [line.split() for line in lines[2:] if line.strip()]
    if len(rows) < frames:
        raise UserError(f"truncated: the header says {frames} frames, the file has "
                        f"{len(rows)}", path)
    bad = next((k for k, r in enumerate(rows[:frames]) if len(r) != total), None)
    if bad is not None:
        raise UserError(f"frame {bad} has {len(rows[bad])} values, the hierarchy declares "
                        f"{total} channels", path)
    try:
        values = np.array(rows[:frames], dtype=np.float64).reshape(frames, total)
    except ValueError:
        raise UserError("non-numeric values in the MOTION section", path) from None
    check_finite(values, "values in the MOTION section", path, MAX_ABS_VALUE)
    keep = [k for k, n in enumerate(names) if n]
    # end sites carry no channels and no children: dropping them leaves indices valid
    remap = {old: new for new, old in enumerate(keep)}
    return BvhClip(
        names=[names[k] for k in keep],
        parents=[remap.get(parents[k], -1) for k in keep],
        offsets=np.array([offsets[k] for k in keep]),
        channels=[channels[k] for k in keep],
        frame_time=frame_time,
        values=values,
    )


def _frame_header(lines: list[str], path: Path) -> tuple[int, float]:
    """The ``Frames:`` count and ``Frame Time:`` (seconds) of the MOTION section, checked."""
    try:
        frames = int(lines[0].split(":")[1])
        frame_time = float(lines[1].split(":")[1])
    except (IndexError, ValueError):
        raise UserError("missing 'Frames:' or 'Frame Time:' line", path) from None
    if frames < 0:
        raise UserError(f"'Frames: {frames}' is negative", path)
    if not frame_time > 0:  # NaN too
        raise UserError(f"'Frame Time: {frame_time:g}' is not a positive number of seconds",
                        path)
    check_fps(1.0 / frame_time, f"'Frame Time: {frame_time:g}' gives", path)
    return frames, frame_time


def forward(clip: BvhClip, frames: slice | None = None) -> tuple[np.ndarray, np.ndarray]:
    """World rotations ``[F, J, 3, 3]`` and positions ``[F, J, 3]`` in the file's frame
    and units. Rotation channels compose in the order listed (intrinsic)."""
    values = clip.values if frames is None else clip.values[frames]
    count = values.shape[0]
    num = len(clip.names)
    world_rot = np.zeros((count, num, 3, 3))
    world_pos = np.zeros((count, num, 3))
    column = 0
    for j in range(num):
        chans = clip.channels[j]
        block = values[:, column:column + len(chans)]
        column += len(chans)
        local_pos = np.broadcast_to(clip.offsets[j], (count, 3)).copy()
        order = "".join(_AXES[c] for c in chans if c in _AXES)
        if any(c in _POSITIONS for c in chans):
            for k, c in enumerate(chans):
                if c in _POSITIONS:
                    local_pos[:, _POSITIONS[c]] = block[:, k]
        if order:
            angles = block[:, [k for k, c in enumerate(chans) if c in _AXES]]
            local_rot = Rotation.from_euler(order, angles, degrees=True).as_matrix()
        else:
            local_rot = np.broadcast_to(np.eye(3), (count, 3, 3))
        p = clip.parents[j]
        if p < 0:
            world_rot[:, j] = local_rot
            world_pos[:, j] = local_pos
        else:
            world_rot[:, j] = world_rot[:, p] @ local_rot
            world_pos[:, j] = world_pos[:, p] + (world_rot[:, p] @ local_pos[..., None])[..., 0]
    return world_rot, world_pos


def rest_positions(clip: BvhClip) -> np.ndarray:
    """Joint positions ``[J, 3]`` of the rest pose (all rotations zero)."""
    pos = np.zeros((len(clip.names), 3))
    for j, p in enumerate(clip.parents):
        pos[j] = clip.offsets[j] if p < 0 else pos[p] + clip.offsets[j]
    return pos


def _normalise_name(name: str) -> str:
    name = name.split(":")[-1].lower()
    return re.sub(r"[\s_.\-]", "", name)


def map_joints(clip: BvhClip, path: str | Path = "") -> list[int]:
    """For each canonical joint, the index of the BVH joint that plays its part (-1 for a
    missing optional toe). Raises ``UserError`` listing the joints it cannot find."""
    norm = [_normalise_name(n) for n in clip.names]
    index = {n: k for k, n in enumerate(norm)}
    table = _MOTIONBUILDER if "leftarm" in index else _3DSMAX
    found: dict[str, int] = {}
    missing: list[str] = []
    for side, other in (("left", "left"), ("right", "right")):
        for joint, aliases in table.items():
            name = joint.replace("left", side) if joint.startswith("left") else joint
            if name in found:
                continue
            candidates = [a.replace("left", other) for a in aliases]
            hit = next((index[c] for c in candidates if c in index), None)
            if hit is None:
                if name not in _OPTIONAL:
                    missing.append(f"{name} ({' or '.join(candidates)})")
                continue
            found[name] = hit
    if "left_collar" in found and "right_collar" in found:
        spine3 = clip.parents[found["left_collar"]]
        chain = []
        k = spine3
        while k >= 0 and k != found.get("pelvis"):
            chain.append(k)
            k = clip.parents[k]
        chain.reverse()  # from just above the hips up to spine3
        if not chain or k < 0:
            missing.append("spine (no joints between the hips and the collars)")
        else:
            found["spine1"], found["spine2"], found["spine3"] = (
                chain[0], chain[len(chain) // 2] if len(chain) > 2 else chain[0], chain[-1])
            neck = found.get("head", -1)
            while neck >= 0 and clip.parents[neck] != spine3:
                neck = clip.parents[neck]
            if neck < 0:
                missing.append("neck (the head does not hang from the collars' parent)")
            else:
                found["neck"] = neck
    if missing:
        raise UserError("cannot map the BVH joints onto the canonical skeleton; missing "
                        + ", ".join(missing), path)
    return [found.get(name, -1) for name in JOINT_NAMES]


def leading_tpose(clip: BvhClip, world_rot: np.ndarray) -> bool:
    """Whether frame 0 is a T-pose added by a converter: all joint rotations zero, or a
    jump to frame 1 far larger than any later frame-to-frame change."""
    if clip.values.shape[0] < 3:
        return False
    rot_cols = [k for k, c in enumerate(c for ch in clip.channels for c in ch) if c in _AXES]
    root_rot = len([c for c in clip.channels[0] if c in _AXES])
    if np.abs(clip.values[0, rot_cols[root_rot:]]).max(initial=0.0) < 1e-3:
        return True

    def change(a: np.ndarray, b: np.ndarray) -> float:
        rel = np.swapaxes(a, -1, -2) @ b
        cos = (np.trace(rel, axis1=-2, axis2=-1) - 1.0) / 2.0
        return float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))).max())

    first = change(world_rot[0], world_rot[1])
    later = max(change(world_rot[t], world_rot[t + 1])
                for t in range(1, min(world_rot.shape[0] - 1, 60)))
    return first > 20.0 and first > 5.0 * later


def canonical_source(clip: BvhClip, joint_map: list[int]) -> tuple[np.ndarray, np.ndarray,
                                                                    np.ndarray]:
    """The clip as the retargeter wants it, in z-up file units: world rotations
    ``[F, 22, 3, 3]``, pelvis positions ``[F, 3]`` and rest joints ``[22, 3]``."""
    world_rot, world_pos = forward(clip)
    rest = rest_positions(clip)
    conv = Y_UP_TO_Z_UP
    idx = [k if k >= 0 else joint_map[joint_index("left_ankle") + (1 if "right" in n else 0)]
           for k, n in zip(joint_map, JOINT_NAMES, strict=True)]
    rot = conv @ world_rot[:, idx] @ conv.T
    rest22 = rest[idx] @ conv.T
    for j, k in enumerate(joint_map):  # a missing toe: a point ahead of the ankle
        if k < 0:
            rest22[j] = rest22[j - 3] + np.array([0.0, -0.1, -0.05]) * _leg_length(rest22)
    pelvis = world_pos[:, joint_map[0]] @ conv.T
    return rot, pelvis, rest22


def _leg_length(rest22: np.ndarray) -> float:
    hip, knee, ankle = (rest22[joint_index(n)] for n in ("left_hip", "left_knee",
                                                          "left_ankle"))
    return float(np.linalg.norm(knee - hip) + np.linalg.norm(ankle - knee))


def import_bvh(path: str | Path, model: BodyModel, *, betas: np.ndarray | None = None,
               scale: float | None = None, action: str | None = None,
               fps: float = DEFAULT_FPS, clean: bool = True) -> Motion:
    """A BVH clip retargeted onto ``model``, at ``fps``, its floor at z = 0.

    ``scale`` converts file units to metres; by default it makes the subject's leg (hip to
    ankle, rest pose) as long as the body model's, which also fits CMU's units (about
    0.056 m). A leading converter T-pose frame is dropped. ``clean`` (default) grounds the
    feet on the floor and locks planted feet; ``clean=False`` keeps the file's motion as
    it is (a clip ``humanise export`` wrote comes back joint for joint).
    """
    clip = read_bvh(path)
    joint_map = map_joints(clip, path)
    if betas is None:
        betas = model.default_betas(1)[0].detach().cpu().numpy()
    target_rest = model.rest_joints(
        torch.as_tensor(betas, dtype=model.dtype, device=model.device)[None]
    )[0].detach().cpu().double().numpy()
    rot, pelvis, rest = canonical_source(clip, joint_map)
    if not _leg_length(rest) > 1e-9:
        raise UserError("the legs have no length in the rest pose (are the OFFSETs zero?)",
                        path)
    if scale is None:
        scale = _leg_length(target_rest) / _leg_length(rest)
    elif not 0 < scale < math.inf:
        raise UserError(f"scale must be a positive number, got {scale:g}", path)
    world_rot, _ = forward(clip, slice(0, 3))
    start = 1 if leading_tpose(clip, world_rot) else 0
    if (clip.values.shape[0] - start - 1) * clip.frame_time < 1.0 - 1e-6:
        raise UserError(f"clip too short: {clip.values.shape[0] - start} frames at "
                        f"{clip.fps:g} fps is under 1 s", path)
    motion = retarget(rot[start:], pelvis[start:] * scale, rest * scale, target_rest,
                      fps=clip.fps, betas=np.asarray(betas), body_backend=model.backend,
                      action=action,
                      source={"format": "bvh", "file": Path(path).name, "scale": scale,
                              "source_fps": clip.fps, "dropped_tpose_frame": bool(start),
                              "source_frames": int(clip.values.shape[0])})
    motion = resample(motion, fps)
    if clean:
        motion = lock_feet(ground_on_floor(motion, model), model)
    if not motion.is_finite():  # a backstop: the checks above should make this unreachable
        raise UserError("the clip does not survive retargeting (non-finite result)", path)
    return motion
