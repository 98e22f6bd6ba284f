"""Refinement after decoding: small corrections that make each sample touch its target and
keep out of everything else.

A decoded motion is nearly right; what is left is centimetres to decimetres: a pelvis in
the air above the seat, a forearm through the coffee table, a body behind the wall. The
refinement optimises, for all k samples in one batch, residuals of the root translation,
the global orientation and the body pose, each a linear spline over ``knots`` knots (so a
correction at the anchor frame spreads smoothly over its neighbours), against:

- penetration: the body's capsules (``humanise.synth.body_volume``, the synthesis' own
  collision volume) against the scene's points other than the floor, as signed distances
  along the nearest point's normal, so walls push a body back into the room
  (``Obstacles``: one k-d tree per scene; both faces of a wall point towards the middle of
  the floor). The target's group (the target and what rests on it) counts only for the
  actions done beside it, and there not for the parts the action touches it with (open,
  place: the forearms and hands);
- contact at the anchor frame, by the success test's own rules (``eval/success.py``): sit,
  stand up and lie down put the pelvis inside the target's footprint and within a band
  above its surface; walk, turn to and jump up end within reach of the footprint, facing
  it; open and place bring the palm that comes nearest its goal in the decoded motion
  into it (``HandAction.palm_goals``: where the success test wants a palm), at the frame
  it comes nearest; every action done beside the target keeps its pelvis out of the
  footprint and ends standing (its lowest foot joint at its rest height over the soles);
- the feet: a foot that is down in the decoded motion (ankle within 5 cm of its lowest
  height in the clip) does not slide between judged frames (nor lift, beside the
  target), and no ankle goes below the floor;
- staying close: the residuals' size and their knot-to-knot change.

A sample of an action done beside its target that was decoded inside the target's
footprint is first moved out of it (``humanise.model.standoff``), and the contact term
keeps its pelvis ``clearance`` of the way out. Adam on the knots for ``steps`` steps;
nearest points are looked up again every ``requery_every`` steps. The result is the
decoded motion plus the residuals.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from jaxtyping import Float, Int
from torch import Tensor

from humanise.body.skeleton import hand_points, joint_index
from humanise.geometry.rotations import axis_angle_to_matrix
from humanise.model.standoff import step_out
from humanise.scene.labels import NYU40_IDS
from humanise.scene.normalise import FLOOR
from humanise.scene.surfaces import resting_on, support_height
from humanise.scene.types import Scene, SceneObject
from humanise.synth.actions import spec
from humanise.synth.actions.base import HandAction, PalmGoal

VOXEL = 0.03  # metres: obstacle points are thinned to one per cell and object
SEARCH_RADIUS = 0.35  # metres: farther obstacle points cannot touch a capsule (radii < 0.2)
NEIGHBOURS = 4  # nearest points looked at per capsule sample


@dataclass(frozen=True)
class RefineConfig:
    steps: int = 30
    """Adam steps."""
    lr: float = 0.02
    knots: int = 6
    """Knots of each residual's linear spline over the clip."""
    frame_step: int = 2
    """The body is posed and judged on every this-many-th frame (and the anchor frame)."""
    requery_every: int = 15
    """Steps between nearest-point lookups."""
    penetration: float = 20.0
    contact: float = 10.0
    feet: float = 2.0
    prior: float = 1.0
    smooth: float = 1.0
    toe_height: float = 0.07
    """Foot joints lower than this over the floor in the decoded motion are held in place
    too (the skating metric counts a foot below 5 cm moving faster than 0.5 m/s)."""
    pelvis_band: tuple[float, float] = (0.08, 0.30)
    """Where the pelvis joint should end above the surface (success allows -0.05 to
    0.40 m)."""
    footprint_inside: float = 0.05
    """How far inside the target's footprint the seated pelvis should be (metres)."""
    reach: float = 0.7
    """Walk, turn to, jump up: the pelvis within this share of the action's reach of the
    target's footprint (``ActionSpec.reach``: walk's success allows 0.5 m, so 0.35 m)."""
    palm_gap: float = 0.02
    """Open, place of a target without palm goals (``HandAction.palm_goals``): the palm
    within this distance of the target's box."""
    clearance: float = 0.8
    """Actions done beside the target: the anchor pelvis at least this share of the
    action's ``standoff`` outside its footprint (``humanise.model.standoff`` moves a sample
    decoded inside it out first)."""


@dataclass
class Obstacles:
    """A scene's points that a body may collide with (everything but the floor), with
    their normals, instances and a k-d tree: built once per scene."""

    points: Float[np.ndarray, "N 3"]
    normals: Float[np.ndarray, "N 3"]
    instance: Int[np.ndarray, " N"]
    tree: Any  # a scipy cKDTree, None without points
    floor_tree: Any = None  # a 2-D cKDTree of the floor's points, None without a floor
    wall_tree: Any = None  # a cKDTree of the walls' points (``walls`` indexes them), or None
    walls: Int[np.ndarray, " W"] | None = None

    @classmethod
    def of(cls, scene: Scene) -> Obstacles:
        from scipy.spatial import cKDTree

        keep = np.flatnonzero(scene.semantic_ids != FLOOR)
        # one point per VOXEL cell and object: the lookups are most of the refinement's
        # time, and a cell is far smaller than a capsule
        cells = np.floor(scene.points[keep] / VOXEL).astype(np.int64)
        _, first = np.unique(np.column_stack([cells, scene.instance_ids[keep]]), axis=0,
                             return_index=True)
        keep = keep[np.sort(first)]
        points = scene.points[keep].astype(np.float64)
        if scene.normals is not None:
            normals = scene.normals[keep].astype(np.float64)
        else:  # without normals the sign is a guess: up
            normals = np.zeros_like(points)
            normals[:, 2] = 1.0
        # a wall's both faces point into the room: a body that passed its inner face is
        # pulled back, not pushed on through its outer one
        wall = scene.semantic_ids[keep] == NYU40_IDS["wall"]
        floor = scene.points[scene.semantic_ids == FLOOR]
        middle = (floor if len(floor) else scene.points)[:, :2].mean(0)
        inward = np.zeros_like(points)
        inward[:, :2] = middle - points[:, :2]
        flip = wall & ((normals * inward).sum(1) < 0)
        normals[flip] *= -1
        walls = np.flatnonzero(wall)
        return cls(points, normals, scene.instance_ids[keep].astype(np.int64),
                   cKDTree(points) if len(points) else None,
                   cKDTree(floor[:, :2]) if len(floor) else None,
                   cKDTree(points[walls]) if len(walls) else None, walls)


@dataclass
class RefineTarget:
    """What one sample's refinement needs: its action, target (whose group it may touch:
    the target and what rests on it), surface height and floor, and the scene's
    obstacles."""

    action: str
    target: SceneObject
    group: tuple[int, ...]
    surface: float | None
    floor_z: float
    obstacles: Obstacles

    @classmethod
    def prepare(cls, scene: Scene, target: SceneObject, action: str, obstacles: Obstacles,
                floor_z: float = 0.0) -> RefineTarget:
        return cls(action, target, (target.id, *resting_on(scene, target)),
                   support_height(scene, target), floor_z, obstacles)


def _apply(spline: Tensor, trans: Tensor, rotations: Tensor, d_trans: Tensor,
           d_orient: Tensor, d_pose: Tensor) -> tuple[Tensor, Tensor]:
    """The motion with the residual splines added: translation plus, the global rotation
    turned (on the left), each joint's local rotation turned (on the right)."""
    t_new = trans + torch.einsum("tk,bkc->btc", spline, d_trans)
    orient = axis_angle_to_matrix(torch.einsum("tk,bkc->btc", spline, d_orient))
    pose = axis_angle_to_matrix(torch.einsum("tk,bkjc->btjc", spline, d_pose))
    return t_new, torch.cat([orient[:, :, None] @ rotations[:, :, :1],
                             rotations[:, :, 1:] @ pose], dim=2)


def _spline(frames: int, knots: int) -> Tensor:
    """``[T, K]`` linear-interpolation weights of K knots spread over T frames."""
    at = torch.linspace(0, knots - 1, frames)
    weights = (1 - (at[:, None] - torch.arange(knots)[None]).abs()).clamp(min=0)
    return weights / weights.sum(1, keepdim=True)


class Refiner:
    """Refines batches of decoded motions for one body model (see the module doc)."""

    def __init__(self, model, config: RefineConfig | None = None) -> None:
        from humanise.body.markers import SequenceMarkers
        from humanise.synth.body_volume import build_capsules

        self.config = config or RefineConfig()
        self.model = model
        self.rig = SequenceMarkers(model)
        caps = build_capsules(model)
        self._parent = torch.as_tensor(caps.parent)
        self._child = torch.as_tensor(np.maximum(caps.child, 0))
        self._is_bone = torch.as_tensor(caps.child >= 0)
        self._before = torch.as_tensor(np.maximum(caps.before, 0))
        self._extend = torch.as_tensor(caps.extend, dtype=torch.float32)
        self._fraction = torch.as_tensor(caps.fraction, dtype=torch.float32)
        self.radius = torch.as_tensor(caps.radius, dtype=torch.float32)
        self._capsules = caps
        self._ankles = [joint_index("left_ankle"), joint_index("right_ankle")]
        self._toes = [joint_index("left_foot"), joint_index("right_foot")]
        self._soles: dict[bytes, float] = {}

    def sole_height(self, betas: Tensor) -> float:
        """How high the lowest ankle or foot joint stands over the soles (the feet's lowest
        vertex) in the rest pose: where it is when a foot is flat on the floor."""
        key = betas.detach().cpu().numpy().tobytes()
        if key not in self._soles:
            from humanise.body.regions import regions

            with torch.no_grad():
                rest = self.model.forward(torch.zeros(1, 3), torch.zeros(1, 3),
                                          torch.zeros(1, 21, 3), betas, lod="proxy")
            feet = torch.as_tensor(regions(self.model, "proxy").feet)
            low = rest.joints[0, self._ankles + self._toes, 2].min()
            self._soles[key] = float(low - rest.vertices[0, feet, 2].min())
        return self._soles[key]

    def capsule_samples(self, joints: Float[Tensor, "... 22 3"]) -> Float[Tensor, "... S 3"]:
        """The capsules' axis samples (``Capsules.samples``, differentiable)."""
        start = joints[..., self._parent, :]
        beyond = start + self._extend[:, None] * (start - joints[..., self._before, :])
        end = torch.where(self._is_bone[:, None], joints[..., self._child, :], beyond)
        return start + self._fraction[:, None] * (end - start)

    def refine(self, targets: list[RefineTarget], trans: Float[Tensor, "K T 3"],
               rotations: Float[Tensor, "K T 22 3 3"], betas: Float[Tensor, "1 S"]
               ) -> tuple[Tensor, Tensor, dict[str, float]]:
        """Refined ``trans`` (the body model's translation, scene frame) and rotations
        (local, the root's global) of k samples, each against its own target
        (``targets[i]``; one action for all), and the mean loss terms before and after."""
        cfg = self.config
        k, frames = trans.shape[:2]
        if len(targets) != k or len({t.action for t in targets}) != 1:
            raise ValueError("refine: one target per sample, all of one action")
        action = targets[0].action
        rules = spec(action)
        rig = self.rig.prepare(betas)
        anchor = rules.anchor_frame(frames)
        stepped = 0
        if rules.standoff > 0:  # out of the target first, if decoded inside it
            offset = self.model.rest_joints(betas)[0, 0].detach()  # pelvis = trans + offset
            trans, rotations, moved = step_out(trans, rotations, offset, targets,
                                               rules.standoff, anchor)
            stepped = int(moved.sum())
        # beside the target, it is an obstacle too, but for the parts the action touches it
        # with; what rests on it (sit, lie down) leaves it to the contact term
        exempt = self._capsules.exempt(rules.touching if rules.standoff > 0 else None)
        judged = sorted({*range(0, frames, cfg.frame_step), anchor})
        full_spline = _spline(frames, min(cfg.knots, frames))
        knots = full_spline.shape[1]
        # the body is posed on the judged frames only: the residuals are splines, so
        # what holds there holds between
        spline = full_spline[judged]
        trans_j, rotations_j = trans[:, judged], rotations[:, judged]
        anchor_j = judged.index(anchor)
        d_trans = torch.zeros(k, knots, 3, requires_grad=True)
        d_orient = torch.zeros(k, knots, 3, requires_grad=True)
        d_pose = torch.zeros(k, knots, 21, 3, requires_grad=True)
        optimiser = torch.optim.Adam([d_trans, d_orient, d_pose], lr=cfg.lr)
        with torch.no_grad():
            _, joints0 = self.rig(rig, trans_j, rotations_j)
            ankle_z = joints0[..., self._ankles, 2]
            planted = ankle_z <= ankle_z.min(dim=1, keepdim=True).values + 0.05  # [K, T, 2]
            # the skating metric's feet: foot joints low over the floor (eval.runner)
            floor = torch.as_tensor([t.floor_z for t in targets], dtype=joints0.dtype)
            low_toes = joints0[..., self._toes, 2] - floor[:, None, None] < cfg.toe_height
        boxes = _Boxes(targets, cfg.palm_gap)
        sole = self.sole_height(betas)
        reach_at = None
        if rules.contact_kind == "hand":  # the frame and palm nearest its goal
            with torch.no_grad():
                gap = boxes.palm_gap(hand_points(joints0))  # [K, T, 2]
                nearest_at = gap.reshape(k, -1).argmin(dim=1)
            reach_at = (nearest_at // 2, nearest_at % 2)
        nearest = None
        first: dict[str, float] = {}
        terms: dict[str, Tensor] = {}
        for step in range(cfg.steps + 1):
            t_new, r_new = _apply(spline, trans_j, rotations_j, d_trans, d_orient, d_pose)
            _, joints = self.rig(rig, t_new, r_new)
            samples = self.capsule_samples(joints)  # [K, J, S, 3]
            # (the last step only reports the terms: the last lookup's points serve it)
            if nearest is None or (step % cfg.requery_every == 0 and step < cfg.steps):
                nearest = _nearest_points(targets, samples.detach(), exempt)
            terms = self._terms(boxes, action, joints, r_new, samples, nearest,
                                (planted, ankle_z), sole,
                                anchor_j, d_trans, d_orient, d_pose, low_toes, reach_at)
            total = sum(getattr(cfg, name) * value for name, value in terms.items())
            if step == 0:
                first = {name: float(v.detach()) for name, v in terms.items()}
            if step == cfg.steps:
                break
            optimiser.zero_grad()
            total.backward()  # type: ignore[union-attr]
            optimiser.step()
        report = {f"{name}_before": v for name, v in first.items()}
        report["stepped_out"] = float(stepped)
        report.update({f"{name}_after": float(v.detach()) for name, v in terms.items()})
        with torch.no_grad():
            t_all, r_all = _apply(full_spline, trans, rotations, d_trans, d_orient, d_pose)
        return t_all, r_all, report

    def _terms(self, boxes: _Boxes, action: str, joints: Tensor, rotations: Tensor,
               samples: Tensor, nearest: tuple[Tensor, Tensor, Tensor],
               planted_at: tuple[Tensor, Tensor], sole: float,
               anchor: int, d_trans: Tensor, d_orient: Tensor, d_pose: Tensor,
               low_toes: Tensor, reach_at: tuple[Tensor, Tensor] | None = None
               ) -> dict[str, Tensor]:
        k = len(joints)
        points, normals, valid = nearest
        radius = self.radius.expand(samples.shape[:-1])
        signed = ((samples - points) * normals).sum(-1)
        close = valid & ((samples - points).norm(dim=-1) < radius + 0.05)
        penetration = ((radius - signed).clamp(min=0) * close).square().sum() / k
        if reach_at is None:
            contact = self._contact(boxes, action, joints[:, anchor], rotations[:, anchor],
                                    sole) / k
        else:  # a palm onto the target's surface, where it came nearest
            frame, hand = reach_at
            palms = hand_points(joints)[torch.arange(k), frame, hand]  # [K, 3]
            gap = boxes.palm_gap(palms[:, None, None])[:, 0, 0]
            at_reach = joints[torch.arange(k), frame]  # judged where the hand does it
            contact = (gap.square().sum() + self._clear(boxes, action, at_reach, sole)) / k
        ankles = joints[..., self._ankles, :]
        slide = (ankles[:, 1:, :, :2] - ankles[:, :-1, :, :2]).norm(dim=-1)
        planted, planted_z = planted_at  # a planted ankle does not slide
        held = planted[:, 1:] & planted[:, :-1]
        # beside its target, whose points then push the body, nor lift (resting on it,
        # holding the ankles' heights makes the feet slide as the pelvis settles)
        lifted = (ankles[..., 2] - planted_z) * planted * (spec(action).standoff > 0)
        under = (boxes.floor_z[:, None, None] + 0.04 - ankles[..., 2]).clamp(min=0)
        toes = joints[..., self._toes, :2]
        toe_slide = (toes[:, 1:] - toes[:, :-1]).norm(dim=-1)
        toe_held = low_toes[:, 1:] & low_toes[:, :-1]
        feet = ((slide * held).square().sum() + under.square().sum() + lifted.square().sum()
                + (toe_slide * toe_held).square().sum()) / k
        prior = (d_trans.square().sum() + 0.5 * d_orient.square().sum()
                 + 0.1 * d_pose.square().sum()) / k
        smooth = sum((d[:, 1:] - d[:, :-1]).square().sum()
                     for d in (d_trans, d_orient, d_pose)) / k
        return {"penetration": penetration, "contact": contact, "feet": feet, "prior": prior,
                "smooth": smooth}  # type: ignore[dict-item]

    def _contact(self, boxes: _Boxes, action: str, joints: Tensor, rotations: Tensor,
                 sole: float) -> Tensor:
        """The anchor frame's distance from the success test's conditions, per action."""
        cfg = self.config
        pelvis = joints[:, 0]
        outside = boxes.footprint_sdf(pelvis[:, :2])
        if spec(action).contact_kind in ("seat", "surface"):  # resting on it
            height = pelvis[:, 2] - boxes.surface
            low, high = cfg.pelvis_band
            per_sample = ((outside + cfg.footprint_inside).clamp(min=0).square()
                          + (low - height).clamp(min=0).square()
                          + (height - high).clamp(min=0).square())
            return (per_sample * boxes.has_surface).sum()
        # beside it (walk): within reach, facing the footprint's nearest point (anny's
        # front is -y)
        far = (outside - cfg.reach * spec(action).reach).clamp(min=0).square()
        forward = -rotations[:, 0, :2, 1]
        towards = boxes.nearest_on_footprint(pelvis[:, :2]) - pelvis[:, :2]
        cos = (forward * towards).sum(-1) / (forward.norm(dim=-1) * towards.norm(dim=-1)
                                             ).clamp(min=1e-6)
        facing = (0.95 - cos).clamp(min=0) * (outside > 0.02)
        return (far + 0.1 * facing).sum() + self._clear(boxes, action, joints, sole)

    def _clear(self, boxes: _Boxes, action: str, joints: Tensor, sole: float) -> Tensor:
        """Beside the target at the anchor frame (``joints``: ``[K, 22, 3]``): how far the
        pelvis is inside the margin it keeps from the target's footprint, and how far the
        lowest foot joint is from standing on the floor (``sole``: its height over the
        soles)."""
        margin = self.config.clearance * spec(action).standoff
        near = (margin - boxes.footprint_sdf(joints[:, 0, :2])).clamp(min=0).square()
        low = joints[:, self._ankles + self._toes, 2].min(dim=1).values
        standing = (low - boxes.floor_z - sole).square()
        return (near + standing).sum()


def _nearest_points(targets: list[RefineTarget], samples: Tensor, exempt: np.ndarray
                    ) -> tuple[Tensor, Tensor, Tensor]:
    """Each sample point's nearest obstacle point, and that point's normal: the target's
    group counts only for the capsules not ``exempt`` (``[S]``: the parts the action
    touches it with, as in synthesis); ``valid`` is False where none is within
    ``SEARCH_RADIUS`` among the ``NEIGHBOURS`` nearest (near the target its own points come
    first: what hides behind them cannot be reached without touching the target)."""
    obstacles = targets[0].obstacles
    points = torch.zeros_like(samples)
    normals = torch.zeros_like(samples)
    valid = torch.zeros(samples.shape[:-1], dtype=torch.bool)
    if obstacles.tree is None:
        return points, normals, valid
    flat = samples.reshape(len(samples), -1, 3)
    _, index = obstacles.tree.query(flat.reshape(-1, 3).numpy(), k=NEIGHBOURS,
                                    distance_upper_bound=SEARCH_RADIUS)
    index = index.reshape(len(samples), -1, NEIGHBOURS)
    found = index < len(obstacles.points)
    safe = np.where(found, index, 0)
    exempt_rows = np.tile(exempt, flat.shape[1] // len(exempt))[:, None]
    for row, target in enumerate(targets):
        usable = found[row] & ~(np.isin(obstacles.instance[safe[row]], target.group)
                                & exempt_rows)
        first = usable.argmax(axis=1)
        pick = safe[row][np.arange(len(first)), first]
        shape = samples[row].shape
        points[row] = torch.as_tensor(obstacles.points[pick], dtype=samples.dtype).view(shape)
        normals[row] = torch.as_tensor(obstacles.normals[pick], dtype=samples.dtype).view(shape)
        valid[row] = torch.as_tensor(usable.any(axis=1)).view(shape[:-1])
    return points, normals, valid


class _Boxes:
    """The samples' targets as tensors: footprint rectangles, surfaces, floors."""

    def __init__(self, targets: list[RefineTarget], palm_gap: float = 0.02) -> None:
        objs = [t.target for t in targets]
        self.centre = torch.as_tensor(np.array([o.center[:2] for o in objs]), dtype=torch.float32)
        self.half = torch.as_tensor(np.array([o.size[:2] / 2 for o in objs]), dtype=torch.float32)
        yaw = np.array([o.yaw for o in objs])
        self.cos = torch.as_tensor(np.cos(yaw), dtype=torch.float32)
        self.sin = torch.as_tensor(np.sin(yaw), dtype=torch.float32)
        self.surface = torch.as_tensor([t.surface if t.surface is not None else 0.0
                                        for t in targets], dtype=torch.float32)
        self.has_surface = torch.as_tensor([t.surface is not None for t in targets],
                                           dtype=torch.float32)
        self.floor_z = torch.as_tensor([t.floor_z for t in targets], dtype=torch.float32)
        # the box's height span; its top is the surface where it has one (a table top)
        self.bottom = torch.as_tensor([o.center[2] - o.size[2] / 2 for o in objs],
                                      dtype=torch.float32)
        self.top = torch.as_tensor([t.surface if t.surface is not None
                                    else t.target.center[2] + t.target.size[2] / 2
                                    for t in targets], dtype=torch.float32)
        self.palm_gap_m = palm_gap
        self.goals, self.has_goals = _palm_goals(targets)

    def local(self, xy: Float[Tensor, "K ... 2"]) -> Float[Tensor, "K ... 2"]:
        """Points of sample ``K`` in its target's box frame."""
        extra = [1] * (xy.dim() - 2)
        d = xy - self.centre.view(-1, *extra, 2)
        cos, sin = self.cos.view(-1, *extra), self.sin.view(-1, *extra)
        return torch.stack([cos * d[..., 0] + sin * d[..., 1],
                            -sin * d[..., 0] + cos * d[..., 1]], -1)

    def footprint_sdf(self, xy: Float[Tensor, "K 2"]) -> Float[Tensor, " K"]:
        """Signed distance to each footprint rectangle (negative inside)."""
        q = self.local(xy).abs() - self.half
        return q.clamp(min=0).norm(dim=-1) + q.max(dim=-1).values.clamp(max=0)

    def box_distance(self, points: Float[Tensor, "K T H 3"]) -> Float[Tensor, "K T H"]:
        """Signed distance of points (``[K, T, H, 3]``, sample ``K``'s) to each sample's
        target box: its footprint between its bottom and its top (negative inside)."""
        local = self.local(points[..., :2])
        mid = (self.bottom + self.top)[:, None, None] / 2
        half_z = ((self.top - self.bottom)[:, None, None] / 2)
        q = torch.cat([local.abs() - self.half[:, None, None],
                       ((points[..., 2] - mid).abs() - half_z)[..., None]], dim=-1)
        return q.clamp(min=0).norm(dim=-1) + q.max(dim=-1).values.clamp(max=0)

    def palm_gap(self, palms: Float[Tensor, "K T H 3"]) -> Float[Tensor, "K T H"]:
        """How far palms (sample ``K``'s) are from where the action wants a palm
        (``HandAction.palm_goals``: the nearest of its boxes), or, for a target without
        goals, from within ``palm_gap`` of its box."""
        fallback = (self.box_distance(palms).abs() - self.palm_gap_m).clamp(min=0)
        if self.goals is None:
            return fallback
        centre, ax, ay, lo, hi = (g[:, None, None] for g in self.goals)  # [K, 1, 1, G, .]
        rel = palms[..., None, :2] - centre
        local = torch.stack([(rel * ax).sum(-1), (rel * ay).sum(-1),
                             palms[..., None, 2].expand(rel.shape[:-1])], -1)
        excess = (lo - local).clamp(min=0) + (local - hi).clamp(min=0)
        gap = excess.norm(dim=-1).min(dim=-1).values
        return torch.where(self.has_goals[:, None, None], gap, fallback)

    def nearest_on_footprint(self, xy: Float[Tensor, "K 2"]) -> Float[Tensor, "K 2"]:
        local = torch.maximum(torch.minimum(self.local(xy), self.half), -self.half)
        back = torch.stack([self.cos * local[:, 0] - self.sin * local[:, 1],
                            self.sin * local[:, 0] + self.cos * local[:, 1]], -1)
        return back + self.centre


def _palm_goals(targets: list[RefineTarget]) -> tuple[tuple[Tensor, ...] | None, Tensor]:
    """The samples' ``PalmGoal`` boxes as tensors ``[K, G, ...]`` (a sample with fewer
    goals repeats its first), and which samples have any; None for actions without."""
    rules = spec(targets[0].action)
    if not isinstance(rules, HandAction):
        return None, torch.zeros(len(targets), dtype=torch.bool)
    goals = [rules.palm_goals(t.target, t.surface) for t in targets]
    width = max((len(g) for g in goals), default=0)
    if width == 0:
        return None, torch.zeros(len(targets), dtype=torch.bool)
    rows = []
    for g in goals:
        g = g or [PalmGoal(np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, 1.0]),
                           np.zeros(3), np.zeros(3))]  # a stand-in: its sample falls back
        rows.append(g + [g[0]] * (width - len(g)))
    fields = ("centre", "axis_x", "axis_y", "lo", "hi")
    tensors = tuple(torch.as_tensor(np.array([[getattr(goal, f) for goal in row]
                                              for row in rows]), dtype=torch.float32)
                    for f in fields)
    return tensors, torch.as_tensor([bool(g) for g in goals])
