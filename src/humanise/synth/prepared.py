"""A motion clip prepared for alignment: what the checks need, posed once in its own frame.

``prepare_motion`` poses the clip on the body model, the one step of synthesis that needs
the model (and torch). ``save_prepared`` / ``load_prepared`` keep the result next to the
dataset's motions (``DIR/prepared/<motion_id>.npz``: numpy arrays and a JSON header, no
pickle), so synthesis workers load numpy files only and start in a fraction of a second.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial.transform import Rotation

from humanise.body.skeleton import hand_points
from humanise.errors import UserError
from humanise.io_utils import atomic_path
from humanise.motion.types import Motion
from humanise.synth.actions import spec
from humanise.synth.body_volume import CollisionRule
from humanise.synth.placement import PreparedMotion
from humanise.synth.sweep import SweepTree
from humanise.versioned import check_versioned, versioned

if TYPE_CHECKING:
    from humanise.body.types import BodyModel
    from humanise.synth.body_volume import Capsules

FORMAT = "humanise.prepared_motion"
VERSION = 3
SUPPORT_PROBE = 0.02  # metres: the support check probes the floor under planted feet this often
MAX_PROBES = 4000


def _heading(motion_rotvec: np.ndarray, pelvis: np.ndarray, neck: np.ndarray) -> float:
    forward = Rotation.from_rotvec(motion_rotvec).apply([0.0, -1.0, 0.0])
    if np.hypot(forward[0], forward[1]) < 0.5:  # lying: use the head's direction
        forward = neck - pelvis
    return float(np.arctan2(forward[1], forward[0]))


def prepare_motion(motion: Motion, model: BodyModel, action: str | None = None,
                   rule: CollisionRule | None = None) -> PreparedMotion:
    """Pose ``motion`` (as ``action``, by default its own) and gather what alignment needs
    under the collision ``rule`` (the sweep's bounds depend on it)."""
    from humanise.body.regions import regions
    from humanise.motion.measures import CONTACT_HEIGHT, pose, rest_pelvis
    action = action or motion.action or "walk"
    posed = pose(motion, model, "proxy")
    vertices = posed.vertices.astype(np.float32)
    rules = spec(action)
    anchor = rules.anchor_of(motion, posed.joints)
    reg = regions(model, "proxy")
    pelvis = posed.joints[:, 0]
    heading = _heading(motion.global_orient[anchor].astype(np.float64), pelvis[anchor],
                       posed.joints[anchor, 12])
    kind = rules.contact_kind
    at_anchor = vertices[anchor]
    if kind not in ("seat", "surface"):  # a hand's contact is its palm (anchor_hands)
        patch = np.zeros(0, dtype=np.int64)
    else:  # the buttocks sit on a seat; buttocks and back lie on a surface
        resting = reg.seat if kind == "seat" else reg.seat | reg.back
        low = float(at_anchor[resting, 2].min())
        patch = np.flatnonzero(resting & (at_anchor[:, 2] < low + 0.02))
    foot = np.flatnonzero(reg.feet)
    frames, ids = np.nonzero(vertices[:, foot, 2] < CONTACT_HEIGHT)
    points = vertices[frames, foot[ids]]
    # a planted foot stays put: one probe per SUPPORT_PROBE square of ground it covers
    cells = np.floor(points[:, :2] / SUPPORT_PROBE).astype(np.int64)
    first = np.sort(np.unique(cells, axis=0, return_index=True)[1])
    if len(first) > MAX_PROBES:  # a spread subset is as good a probe of the floor
        first = first[np.linspace(0, len(first) - 1, MAX_PROBES).astype(int)]
    capsules = _capsules(model)
    exempt = capsules.exempt(rules.touching)
    axes = capsules.samples(posed.joints).astype(np.float32)
    rule = rule or CollisionRule()
    core = rule.core(capsules.radius)
    return PreparedMotion(
        motion=motion, action=action, anchor=int(anchor), ref_xy=pelvis[anchor, :2].copy(),
        ref_angle=heading, anchor_vertices=at_anchor.copy(), patch=patch,
        anchor_hands=hand_points(posed.joints[anchor]).astype(np.float64),
        planted=points[first], capsule_axes=axes, capsule_radius=capsules.radius,
        capsule_core=core, capsule_exempt=exempt,
        rest_pelvis=np.asarray(rest_pelvis(model, motion.betas)), rule=rule,
        sweeps=_sweeps(axes, core, exempt))


def _sweeps(axes: np.ndarray, core: np.ndarray, exempt: np.ndarray
            ) -> tuple[SweepTree | None, SweepTree | None]:
    """Sweep trees over the core radii (a point collides within them: depth 0)."""
    built = [SweepTree.build(axes, np.flatnonzero(mask), core) if mask.any() else None
             for mask in (~exempt, exempt)]
    return built[0], built[1]


_CAPSULES: dict[int, tuple[BodyModel, Capsules]] = {}


def _capsules(model: BodyModel) -> Capsules:
    from humanise.synth.body_volume import build_capsules

    if id(model) not in _CAPSULES or _CAPSULES[id(model)][0] is not model:
        _CAPSULES[id(model)] = (model, build_capsules(model))
    return _CAPSULES[id(model)][1]


_ARRAYS = ("ref_xy", "anchor_vertices", "anchor_hands", "patch", "planted", "capsule_axes",
           "capsule_radius", "capsule_core", "capsule_exempt", "rest_pelvis")


def save_prepared(prepared: PreparedMotion, path: str | Path) -> None:
    """Write everything but the motion itself (the dataset keeps it in ``motions/``)."""
    header = {**versioned(FORMAT, VERSION, {}), "action": prepared.action,
              "anchor": prepared.anchor, "ref_angle": prepared.ref_angle,
              "num_frames": prepared.motion.num_frames,
              "rule": dataclasses.asdict(prepared.rule),
              "sweeps": [sweep is not None for sweep in prepared.sweeps]}
    arrays = {name: np.asarray(getattr(prepared, name)) for name in _ARRAYS}
    for k, sweep in enumerate(prepared.sweeps):
        if sweep is not None:
            arrays.update({f"sweep{k}.{f.name}": getattr(sweep, f.name)
                           for f in dataclasses.fields(sweep)})
    arrays["header_json"] = np.array(json.dumps(header))
    with atomic_path(Path(path)) as tmp, open(tmp, "wb") as f:
        np.savez(f, **arrays)  # type: ignore[arg-type]


def load_prepared(path: str | Path, motion: Motion,
                  rule: CollisionRule | None = None) -> PreparedMotion:
    """Read a ``save_prepared`` file for ``motion``, prepared under ``rule`` (numpy only)."""
    rule = rule or CollisionRule()
    try:
        with np.load(path, allow_pickle=False) as data:
            header = check_versioned(json.loads(str(data["header_json"])), FORMAT, VERSION,
                                     "prepared motion", path)
            if header.get("num_frames") != motion.num_frames:
                raise UserError("not a prepared motion for this clip", path)
            if header.get("rule") != dataclasses.asdict(rule):
                raise UserError(f"prepared under another collision rule {header.get('rule')}",
                                path)
            arrays = {name: data[name] for name in _ARRAYS}
            sweeps = [SweepTree(**{f.name: data[f"sweep{k}.{f.name}"]
                                   for f in dataclasses.fields(SweepTree)}) if present else None
                      for k, present in enumerate(header["sweeps"])]
    except (OSError, KeyError, ValueError) as err:
        raise UserError(f"unreadable prepared motion: {err}", path) from None
    return PreparedMotion(motion=motion, action=header["action"], anchor=int(header["anchor"]),
                          ref_angle=float(header["ref_angle"]), sweeps=(sweeps[0], sweeps[1]),
                          rule=rule, **arrays)
