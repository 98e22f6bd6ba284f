"""``humanise eval``: every metric of docs/metrics.md for trained runs on a set of cases.

For each case (a test sample, or a sentence of a cases file) a model draws
``max(samples, apd_samples)`` motions of the case's length from its prior, with the case's
body shape and a seed from the case id. The first ``samples`` give the goal distance, the
success rate, the action recognition, the recogniser's features and the physical
plausibility; all ``apd_samples`` give the APD. Split cases also get the reconstruction
errors (the test clips through the posterior mean) and the same figures for their ground
truth, so each generated figure has the data's beside it.

Per action, a figure is the mean over the action's cases of the per-case mean over
samples; ``overall`` is the mean over all cases. FID and diversity are over the pooled
features.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm import tqdm

from humanise.errors import UserError
from humanise.eval import feature_stats
from humanise.eval.cases import EvalCase
from humanise.eval.metrics import (
    GoalTarget,
    average_pairwise_distance,
    l1_x100,
    mean_point_error_mm,
)
from humanise.eval.success import SuccessTest
from humanise.geometry.triangles import vertex_faces
from humanise.motion.types import Motion
from humanise.scene.floor_map import FloorMap
from humanise.synth.actions.footprint import footprint_distance

BASELINES = ("none", "gt-action", "gt-action-target")
PLAUSIBILITY = ("collision_distance_m", "nontarget_penetration_rate", "nontarget_depth_m",
                "foot_skating_m", "floor_contact", "target_contact", "outside_room_rate")
CONTACT_M = 0.02  # a body this close to its target at the anchor frame touches it
# foot skating after GMD (Karunratanakul et al. 2023), with the thresholds of our issue: a
# foot joint below SKATE_HEIGHT above the floor moving faster than SKATE_SPEED (at 30 fps:
# 1.67 cm a frame) skates in that frame
SKATE_HEIGHT = 0.05
SKATE_SPEED = 0.5
MOTION_FPS = 30.0
FRAME_STEP = 3  # the collision measures look at every FRAME_STEP-th frame (10 Hz)


@dataclass(frozen=True)
class EvalOptions:
    samples: int = 10
    apd_samples: int = 20
    plausibility_samples: int = 3
    """Of the ``samples``, how many get the physical plausibility measures: the costliest
    (about 0.1 s a motion), and a mean over samples needs fewer to settle."""
    baseline: str = "none"
    seed: int = 0
    refine: bool = True
    """Refine each sample after decoding (``humanise.model.refine``), as generation does."""
    progress: bool = True


# --------------------------------------------------------------------------- bodies
class Bodies:
    """The body model's views the metrics need: joints and markers of whole clips, and the
    proxy mesh of chosen frames."""

    def __init__(self, device: str = "cpu", backend: str = "anny") -> None:
        from humanise import body
        from humanise.body.markers import SequenceMarkers
        from humanise.body.regions import regions

        self.backend = backend
        self.model = body.load(backend, device=device)
        self.sequence = SequenceMarkers(self.model)
        self.faces = self.model.proxy_faces
        self.feet = regions(self.model, "proxy").feet
        self.around: np.ndarray | None = None

    def _t(self, x: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(np.asarray(x), dtype=self.model.dtype, device=self.model.device)

    @torch.no_grad()
    def markers_and_joints(self, motions: list[Motion]) -> tuple[np.ndarray, np.ndarray]:
        """``[K,T,M,3]`` markers and ``[K,T,22,3]`` joints of equal-length clips."""
        rig = self.sequence.prepare(self._t(np.stack([m.betas for m in motions])))
        markers, joints = self.sequence.from_axis_angle(
            rig, self._t(np.stack([m.trans for m in motions])),
            self._t(np.stack([m.global_orient for m in motions])),
            self._t(np.stack([m.body_pose for m in motions])))
        return markers.double().cpu().numpy(), joints.double().cpu().numpy()

    @torch.no_grad()
    def meshes(self, motions: list[Motion], frame: int | list[int]) -> np.ndarray:
        """``[K,V,3]`` proxy meshes of each motion at ``frame`` (one for all, or one each)."""
        frames = [frame] * len(motions) if isinstance(frame, int) else frame
        picked = list(zip(motions, frames, strict=True))
        trans, orient, pose = (self._t(np.stack([getattr(m, name)[t] for m, t in picked]))
                               for name in ("trans", "global_orient", "body_pose"))
        out = self.model.forward(trans, orient, pose,
                                 self._t(np.stack([m.betas for m in motions])), lod="proxy")
        vertices = out.vertices.double().cpu().numpy()
        if self.around is None:
            self.around = vertex_faces(self.faces, vertices.shape[1])
        return vertices

    @torch.no_grad()
    def clip_meshes(self, motions: list[Motion]) -> np.ndarray:
        """``[K,T,V,3]`` proxy meshes of every frame of equal-length clips of one body
        shape, posed in one batch (the body's rest shape is built once)."""
        if len({m.betas.tobytes() for m in motions}) > 1:
            return np.stack([self.clip_meshes([m])[0] for m in motions])
        frames = motions[0].num_frames

        def rows(name: str) -> torch.Tensor:
            stacked = np.stack([getattr(m, name) for m in motions])
            return self._t(stacked.reshape(len(motions) * frames, *stacked.shape[2:]))

        out = self.model.forward(rows("trans"), rows("global_orient"), rows("body_pose"),
                                 self._t(motions[0].betas[None]), lod="proxy")
        return out.vertices.double().cpu().numpy().reshape(len(motions), frames, -1, 3)


# --------------------------------------------------------------------------- one case
def _case_figures(case: EvalCase, motions: list[Motion], bodies: Bodies,
                  success: SuccessTest, goal: GoalTarget, options: EvalOptions,
                  recognizer: Any, tree: Any) -> tuple[dict[str, float], np.ndarray | None]:
    """The per-case figures of ``motions`` (the first ``samples`` are judged, all give the
    APD) and the recogniser's features of the judged ones."""
    from humanise.data.report import sample_quality

    judged = motions[:options.samples]
    markers, joints = bodies.markers_and_joints(motions)
    # each sample is judged at its action's anchor: the first or last frame, or (open,
    # place) the frame its palm comes nearest the target
    anchors = [success.judged_frame(joints[i]) for i in range(len(judged))]
    meshes = bodies.meshes(judged, anchors)
    assert bodies.around is not None
    goal_m = goal.distances(meshes, bodies.faces)
    figures: dict[str, float] = {
        "foot_skating_ratio": foot_skating_ratio(joints[:len(judged)], case.floor_z),
        "goal_distance_m": float(np.mean(goal_m)),
        "goal_distance_nearest_vertex_m": float(np.mean(goal.nearest_vertex_distances(meshes))),
        "success": float(np.mean([
            success(joints[i], judged[i].global_orient, anchors[i], meshes[i], bodies.faces,
                    bodies.around) for i in range(len(judged))])),
    }
    reach, _ = footprint_distance(case.target, joints[np.arange(len(judged)), anchors, 0, :2])
    figures["pelvis_to_footprint_m"] = float(reach.mean())
    figures["pelvis_within_half_metre"] = float((reach <= 0.5).mean())
    if len(motions) >= 2:
        figures["apd_m"] = average_pairwise_distance(markers[:options.apd_samples])
    quality = []
    checked = judged[:options.plausibility_samples]
    posed = list(bodies.clip_meshes(checked)) if checked else []
    floor_map = FloorMap.from_scene(case.scene) if checked else None
    for motion, vertices, anchor in zip(checked, posed, anchors, strict=False):
        q = sample_quality(motion, case.target.id, anchor, case.floor_z, case.scene,
                           bodies.model, tree, vertices, FRAME_STEP, floor_map)
        q["target_contact"] = float(q["target_distance_m"] <= CONTACT_M)
        quality.append(q)
    for key in PLAUSIBILITY:
        figures[key] = float(np.mean([q[key] for q in quality])) if quality else float("nan")
    features = None
    if recognizer is not None:
        recognised = recognizer.recognize(judged, floor_z=case.floor_z)
        figures["action_recognised"] = float(np.mean([lab == case.action
                                                      for lab in recognised.labels]))
        features = recognised.embeddings
    return figures, features


# --------------------------------------------------------------------------- a model
Figures = tuple[dict[str, dict[str, float]], dict[str, np.ndarray]]
"""Per case id: its figures, and the recogniser's features of its judged samples."""


@dataclasses.dataclass
class Results:
    """One row of the evaluation: its ``figures`` (what the report shows: the overall,
    per-action, per-relation-family and per-case figures) and each case's recogniser
    ``features`` (``[samples, F]``, kept out of the report; the FID pools them)."""

    figures: dict[str, Any]
    features: dict[str, np.ndarray]


def evaluate_model(generator: Any, cases: list[EvalCase], options: EvalOptions,
                   recognizer: Any = None, bodies: Bodies | None = None,
                   reconstruction: dict[str, dict[str, float]] | None = None,
                   name: str = "model", pool: Any = None, run_index: int = 0,
                   journal: Any = None) -> Results:
    """Every generation figure of one model (see the module doc) and, given
    ``reconstruction`` (per-case errors of ``reconstruction_errors``), those too. With a
    ``pool`` (``eval.pool.CasePool``) the cases run in its workers, whose run
    ``run_index`` is this generator; with a ``journal`` (``eval.journal.Journal``) the
    cases it holds are not computed again and each new one goes into it."""
    _check_baseline(generator, options.baseline, name)
    start = time.perf_counter()
    per_case, features = _cases(cases, f"model{run_index}", f"eval {name}", options,
                                journal, lambda todo, done: (
                                    model_figures(generator, todo, options, recognizer,
                                                  bodies or Bodies(), done)
                                    if pool is None else
                                    pool.figures(run_index, todo, options, done)))
    for case_id, figures in per_case.items():
        if reconstruction is not None and case_id in reconstruction:
            figures.update(reconstruction[case_id])
    return Results({"name": name, "baseline": options.baseline, "cases": len(cases),
                    "seconds": round(time.perf_counter() - start, 2),
                    **summarise(cases, per_case, features)}, _ordered(cases, features))


def _cases(cases: list[EvalCase], row: str, label: str, options: EvalOptions, journal: Any,
           compute: Any) -> Figures:
    """The figures of ``cases``: those in the journal read back, the others computed by
    ``compute(todo, done)`` (which calls ``done(figures, features)`` as cases finish)."""
    per_case, features = journal.load(row) if journal is not None else ({}, {})
    todo = [c for c in cases if c.case_id not in per_case]
    bar = tqdm(total=len(cases), initial=len(cases) - len(todo), desc=label, unit="case",
               disable=not options.progress)

    def done(figures: dict, feats: dict) -> None:
        if journal is not None:
            journal.add(row, figures, feats)
        bar.update(len(figures))

    new_cases, new_features = compute(todo, done) if todo else ({}, {})
    bar.close()
    per_case, features = {**per_case, **new_cases}, {**features, **new_features}
    order = [c.case_id for c in cases]  # the cases' order, whoever finished first
    return ({k: per_case[k] for k in order if k in per_case},
            {k: features[k] for k in order if k in features})


def model_figures(generator: Any, cases: list[EvalCase], options: EvalOptions,
                  recognizer: Any, bodies: Bodies, done: Any = None) -> Figures:
    """The per-case figures of the generator's samples; ``done(figures, features)`` with
    each case's after it."""
    k = max(options.samples, options.apd_samples)
    takes = tuple(getattr(generator, "takes", ()))
    per_case: dict[str, dict[str, float]] = {}
    features: dict[str, np.ndarray] = {}
    chains: dict[str, Any] = {}  # a multi-step case's generation, for its later steps
    for case, tree in _with_trees(cases):
        given: dict[str, Any] = {}
        if options.baseline != "none" and "action" in takes:
            given["action"] = case.action
        if options.baseline == "gt-action-target":
            given["target_centre"] = case.target.center  # a grounded run's region, too
        betas = case.truth.betas if case.truth is not None else None
        join: float | None = None
        if case.chain is None:
            generation = generator.generate(case.scene, case.text, k=k, frames=case.frames,
                                            seed=case.seed(options.seed), betas=betas,
                                            refine=options.refine, anyway=True, **given)
            motions, action = generation.motions, generation.action
            chosen = getattr(generation, "target_object", None)
        else:
            motions, action, chosen, join = _step_of_chain(generator, case, chains, k, betas,
                                                           options)
        figures, feats = _case_figures(case, motions, bodies,
                                       SuccessTest(case, bodies.feet, tree),
                                       GoalTarget(_target_points(case)), options, recognizer,
                                       tree)
        figures["action_head_correct"] = float(action == case.action)
        if join is not None:
            figures["join_pelvis_step_m"] = join
        if chosen is not None:
            figures["grounding_correct"] = float(chosen.id == case.target.id)
        per_case[case.case_id] = figures
        if feats is not None:
            features[case.case_id] = feats
        if done is not None:
            done({case.case_id: figures}, {} if feats is None else {case.case_id: feats})
    return per_case, features


def _step_of_chain(generator: Any, case: EvalCase, chains: dict[str, Any], k: int,
                   betas: np.ndarray | None, options: EvalOptions
                   ) -> tuple[list[Motion], str, Any, float | None]:
    """A multi-step case's step: its frames of each sample (the whole instruction is
    generated once, for its first step asked), the step's action and object, and for a
    later step the largest frame-to-frame pelvis step around its join (metres)."""
    from humanise.model.steps import generate_steps

    chain = case.chain
    assert chain is not None
    if chain.chain_id not in chains:
        chains[chain.chain_id] = generate_steps(
            generator, case.scene, chain.instruction, k=k, frames=case.frames,
            seed=case.seed(options.seed), betas=betas, refine=options.refine, anyway=True)
    whole = chains[chain.chain_id]
    step = whole.steps[chain.index]
    motions = [m.slice(step.first_frame, step.last_frame + 1) for m in whole.motions]
    join = None
    if chain.index > 0:
        around = slice(max(step.first_frame - 1, 0), step.first_frame + 2)
        join = max(float(np.linalg.norm(np.diff(m.trans[around], axis=0), axis=-1).max())
                   for m in whole.motions[:options.samples])
    return motions, step.action, step.target_object, join


def _check_baseline(generator: Any, baseline: str, name: str) -> None:
    if baseline not in BASELINES:
        raise UserError(f"unknown baseline {baseline!r} (one of {', '.join(BASELINES)})")
    takes = tuple(getattr(generator, "takes", ()))
    if baseline == "none" and "action" in takes:
        raise UserError(f"{name} takes the true action as input: evaluate it with "
                        "--baseline gt-action" + ("-target" if "target" in takes else ""))
    if baseline == "gt-action" and "target" in takes:
        raise UserError(f"{name} takes the true target as input: evaluate it with "
                        "--baseline gt-action-target")
    if baseline == "gt-action" and "action" not in takes:
        raise UserError(f"{name} does not take the true action as input: the gt-action "
                        "baseline needs a run trained with --preset cpu-gt-action")
    if baseline == "gt-action-target" and not (set(takes) >= {"action", "target"}
                                               or generator.config.model.grounded):
        raise UserError(f"{name} takes neither the true action and target nor a target "
                        "region: the gt-action-target baseline needs a run trained with "
                        "--preset cpu-gt-action-target (or a grounded run)")


def _with_trees(cases):
    """Each case with a k-d tree over its scene's non-floor points, built once per scene."""
    from scipy.spatial import cKDTree

    from humanise.scene.normalise import FLOOR

    scene, tree = None, None
    for case in cases:
        if case.scene is not scene:
            scene = case.scene
            tree = cKDTree(scene.points[scene.semantic_ids != FLOOR].astype(np.float64))
        yield case, tree


def _target_points(case: EvalCase) -> np.ndarray:
    return case.scene.points[np.isin(case.scene.instance_ids, case.target_group)]


def evaluate_data(cases: list[EvalCase], options: EvalOptions, recognizer: Any = None,
                  bodies: Bodies | None = None, pool: Any = None,
                  journal: Any = None) -> Results:
    """The same figures for the cases' ground-truth clips (one sample each; no APD)."""
    truthful = [c for c in cases if c.truth is not None]
    per_case, features = _cases(truthful, "data", "eval data", options, journal,
                                lambda todo, done: (
                                    data_figures(todo, options, recognizer,
                                                 bodies or Bodies(), done)
                                    if pool is None else pool.figures(None, todo, options,
                                                                      done)))
    return Results({"name": "test data", "cases": len(truthful),
                    **summarise(truthful, per_case, features)}, _ordered(truthful, features))


def data_figures(cases: list[EvalCase], options: EvalOptions, recognizer: Any,
                 bodies: Bodies, done: Any = None) -> Figures:
    """The per-case figures of the ground-truth clips; ``done(figures, features)`` with
    each case's after it."""
    one = dataclasses.replace(options, samples=1, apd_samples=1, plausibility_samples=1)
    per_case, features = {}, {}
    for case, tree in _with_trees(cases):
        assert case.truth is not None
        figures, feats = _case_figures(case, [case.truth], bodies,
                                       SuccessTest(case, bodies.feet, tree),
                                       GoalTarget(_target_points(case)), one, recognizer, tree)
        per_case[case.case_id] = figures
        if feats is not None:
            features[case.case_id] = feats
        if done is not None:
            done({case.case_id: figures}, {} if feats is None else {case.case_id: feats})
    return per_case, features


# --------------------------------------------------------------------------- reconstruction
@torch.no_grad()
def reconstruction_errors(generator: Any, cases: list[EvalCase], root: Path, split: str,
                          bodies: Bodies, progress: bool = True, batch_size: int = 32
                          ) -> dict[str, dict[str, float]]:
    """Per case: the test clip through the posterior mean and back (paper 5.2). L1 x 100
    of the pelvis translation (metres), the global orientation (6D) and the body pose
    (axis-angle of the 21 body joints), whatever the model's own representation; MPJPE
    over the 22 canonical joints and MPVPE over the proxy mesh's vertices, millimetres.
    Only valid (unpadded) frames count."""
    from humanise.geometry.rotations import matrix_to_rotation_6d
    from humanise.model.batches import Augment, TokenCache, TrainingData, make_batch
    from humanise.model.text_encoder import TextFeatureCache

    config = generator.config
    model = generator.model
    data = TrainingData.load(root, split, config.model, config.seed)
    wanted = {c.case_id for c in cases}
    indices = [i for i, clip in enumerate(data.clips) if clip.sample_id in wanted]
    tokens = TokenCache(model.scene_encoder, data.scenes, 1, generator.device)
    texts = TextFeatureCache(generator.text)
    rep = model.representation
    errors: dict[str, dict[str, float]] = {}
    bar = tqdm(total=len(indices), desc="reconstruction", unit="clip", disable=not progress)
    for start in range(0, len(indices), batch_size):
        chosen = indices[start:start + batch_size]
        batch = make_batch(data, chosen, [Augment()] * len(chosen), 1, rep, texts, tokens,
                           generator.device)
        out = model(batch.scene, batch.words, batch.word_mask, batch.betas,
                    batch.motion, batch.mask, batch.target_id,
                    batch.target_centre, sample_posterior=False, action=batch.action)
        pred_pelvis, pred_rot = rep.decode(out.motion)
        true_pelvis, true_rot = rep.decode(batch.motion)
        pred_aa, true_aa = rep.axis_angle(pred_rot), rep.axis_angle(true_rot)
        rest = batch.rest_pelvis[:, None]
        for row, index in enumerate(chosen):
            clip = data.clips[index]
            n = len(clip.pelvis)

            def cut(x: torch.Tensor, row: int = row, n: int = n) -> np.ndarray:
                return x[row:row + 1, :n].double().cpu().numpy()

            pred_orient = matrix_to_rotation_6d(pred_rot[row:row + 1, :n, 0])
            true_orient = matrix_to_rotation_6d(true_rot[row:row + 1, :n, 0])
            pred_motion = _motion(pred_pelvis[row, :n] - rest[row], pred_aa[row, :n],
                                  clip.betas, bodies.backend)
            true_motion = _motion(true_pelvis[row, :n] - rest[row], true_aa[row, :n],
                                  clip.betas, bodies.backend)
            _, pred_joints = bodies.markers_and_joints([pred_motion])
            _, true_joints = bodies.markers_and_joints([true_motion])
            pred_mesh = bodies.clip_meshes([pred_motion])
            true_mesh = bodies.clip_meshes([true_motion])
            errors[clip.sample_id] = {
                "translation_l1x100": float(l1_x100(cut(pred_pelvis), cut(true_pelvis))[0]),
                "orientation_l1x100": float(l1_x100(pred_orient.double().cpu().numpy(),
                                                    true_orient.double().cpu().numpy())[0]),
                "pose_l1x100": float(l1_x100(cut(pred_aa[:, :, 1:].flatten(2)),
                                             cut(true_aa[:, :, 1:].flatten(2)))[0]),
                "mpjpe_mm": float(mean_point_error_mm(pred_joints, true_joints)[0]),
                "mpvpe_mm": float(mean_point_error_mm(pred_mesh, true_mesh)[0]),
            }
        bar.update(len(chosen))
    bar.close()
    return errors


def _motion(trans: torch.Tensor, rotvec: torch.Tensor, betas: np.ndarray,
            backend: str) -> Motion:
    """A model-frame clip as a Motion (for the body model; the frame does not matter to
    errors between two clips in the same frame)."""
    r = rotvec.double().cpu().numpy()
    return Motion(fps=30.0, trans=trans.double().cpu().numpy(), global_orient=r[:, 0],
                  body_pose=r[:, 1:], betas=np.asarray(betas), body_backend=backend)


# --------------------------------------------------------------------------- summaries
def summarise(cases: list[EvalCase], per_case: dict[str, dict[str, float]],
              features: dict[str, np.ndarray]) -> dict[str, Any]:
    """Per-action and overall means of the per-case figures (NaN-free ones), the pooled
    recogniser statistics, and the per-case figures themselves."""
    by_action: dict[str, list[str]] = {}
    for case in cases:
        if case.case_id in per_case:
            by_action.setdefault(case.action, []).append(case.case_id)
    ordered = [c.case_id for c in cases if c.case_id in per_case]
    by_family: dict[str, list[str]] = {}
    for case in cases:
        if case.case_id in per_case:
            by_family.setdefault(case.relation_family, []).append(case.case_id)
    out: dict[str, Any] = {"overall": _means([per_case[i] for i in ordered]),
                           "per_action": {a: _means([per_case[i] for i in ids])
                                          for a, ids in sorted(by_action.items())},
                           "per_relation_family": {f: _means([per_case[i] for i in ids])
                                                   for f, ids in sorted(by_family.items())}}
    by_step: dict[str, list[str]] = {}  # multi-step cases: their first steps, second, ...
    for case in cases:
        if case.chain is not None and case.case_id in per_case:
            by_step.setdefault(str(case.chain.index + 1), []).append(case.case_id)
    if by_step:
        out["per_step"] = {n: _means([per_case[i] for i in ids])
                           for n, ids in sorted(by_step.items(), key=lambda kv: int(kv[0]))}
    if features:
        pooled = np.concatenate([features[i] for i in ordered if i in features])
        out["overall"]["diversity"] = feature_stats.diversity(pooled)
        groups = [features[i] for i in ordered if i in features and len(features[i]) > 1]
        if groups:
            out["overall"]["multimodality"] = feature_stats.multimodality(groups)
    out["per_case"] = {i: per_case[i] for i in ordered}
    return out


def _ordered(cases: list[EvalCase], features: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {c.case_id: features[c.case_id] for c in cases if c.case_id in features}


def foot_skating_ratio(joints: np.ndarray, floor_z: float) -> float:
    """The share of frame steps in which a foot joint (``left_foot``, ``right_foot``) is
    below ``SKATE_HEIGHT`` above the floor and moves faster than ``SKATE_SPEED``
    horizontally (``joints [K,T,22,3]`` at ``MOTION_FPS``), averaged over the K clips."""
    from humanise.body.skeleton import joint_index

    if joints.shape[1] < 2:
        return 0.0
    feet = joints[:, :, [joint_index("left_foot"), joint_index("right_foot")]]
    low = feet[:, 1:, :, 2] - floor_z < SKATE_HEIGHT
    speed = np.linalg.norm(np.diff(feet[..., :2], axis=1), axis=-1) * MOTION_FPS
    return float(((low & (speed > SKATE_SPEED)).any(-1)).mean())


def _means(rows: list[dict[str, float]]) -> dict[str, float]:
    keys = sorted({k for r in rows for k in r})
    means = {}
    for key in keys:
        values = np.array([r[key] for r in rows if key in r and np.isfinite(r[key])])
        if len(values):
            means[key] = float(values.mean())
    return means


def frechet(generated: Results, data: Results) -> float | None:
    """FID of a model's pooled recogniser features against the test data's."""
    a, b = generated.features, data.features
    if not a or not b:
        return None
    return feature_stats.frechet_distance(np.concatenate(list(a.values())),
                                          np.concatenate(list(b.values())))
