"""Generation from a trained run: ``Generator.from_checkpoint(RUN).generate(scene, text)``.

Returns k motions in the scene's frame in one batch, with the predicted target centre, the
predicted action and the [CLS]-to-scene attention per scene point (paper Fig. 4). A scene's
points and tokens are prepared once and cached, so a second sentence in the same scene costs
the fusion and the decoder only.

A model trained with ``model.given`` (paper Table A3's baselines, ``--preset cpu-gt-action``
or ``cpu-gt-action-target``) also takes the true action and/or target centre:
``generate(..., action="sit", target_centre=c)``; ``Generator.takes`` says which.
"""

from __future__ import annotations

import dataclasses
import json
import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from jaxtyping import Float

from humanise.errors import UserError
from humanise.model.continuation import StartState, blend_into_start
from humanise.model.inputs import ModelScene
from humanise.model.mentions import nothing_named
from humanise.model.network import Condition, HumaniseCVAE, SceneInput, Start
from humanise.model.objects import ObjectTable, object_batch
from humanise.model.text_encoder import TextEncoder
from humanise.motion.types import Motion
from humanise.scene.types import Scene

log = logging.getLogger(__name__)

MAX_SAMPLES = 256
MIN_FRAMES, MAX_FRAMES = 2, 600


@dataclass
class Generation:
    text: str
    motions: list[Motion]
    target_centre: Float[np.ndarray, " 3"]
    """Predicted target centre in the scene frame (the grounded variant: its region; the
    given centre when the model used one)."""
    action: str
    """The action head's prediction (the motions carry the given action when the model
    took one)."""
    action_probabilities: dict[str, float]
    attention: Float[np.ndarray, " N"] | None
    """[CLS]-to-scene attention of each scene point (of its nearest token), sums to 1 over
    tokens; None for the concatenation ablation."""
    meta: dict[str, Any] = field(default_factory=dict)
    target_object: ChosenObject | None = None
    """The object the motions were generated for (object-grounded models)."""
    object_probabilities: dict[int, float] = field(default_factory=dict)
    """Object id -> the grounder's probability that the sentence names it."""
    sample_objects: list[int] = field(default_factory=list)
    """The object each sample was decoded for (samples split between near-tied objects)."""
    steps: list[Step] = field(default_factory=list)
    """A multi-step instruction's steps (``humanise.model.steps``; the fields above are
    its last step's); empty for one step."""

    def save(self, path: str | Path) -> Path:
        from humanise.motion.io import save_motions

        grounding = {"target_object": (None if self.target_object is None
                                       else dataclasses.asdict(self.target_object)),
                     "object_probabilities": {str(k): v for k, v in
                                              self.object_probabilities.items()},
                     "sample_objects": self.sample_objects}
        extra = {"text": np.array(self.text),
                 "grounding_json": np.array(json.dumps(grounding, sort_keys=True)),
                 "target_centre": self.target_centre.astype(np.float32),
                 "predicted_action": np.array(self.action),
                 "generation_json": np.array(json.dumps(self.meta, sort_keys=True))}
        if self.attention is not None:
            extra["attention"] = self.attention.astype(np.float32)
        if self.steps:
            extra["steps_json"] = np.array(json.dumps([s.as_json() for s in self.steps]))
        return save_motions(self.motions, path, extra)


@dataclass(frozen=True)
class ChosenObject:
    id: int
    label: str
    probability: float


@dataclass(frozen=True)
class Step:
    """One step of a joined generation (``humanise.model.steps``)."""

    text: str
    first_frame: int
    """Its first frame in the joined motion (the previous step's last)."""
    last_frame: int
    """Its last frame (inclusive)."""
    action: str
    target_object: ChosenObject | None
    target_centre: list[float]
    """Scene frame, metres."""
    seed: int

    def as_json(self) -> dict[str, Any]:
        return {**dataclasses.asdict(self), "target_object": (
            None if self.target_object is None else dataclasses.asdict(self.target_object))}


TIE_RATIO = 0.5
"""Objects scored at least this share of the best one's probability split the samples."""


def split_samples(probabilities: np.ndarray, k: int) -> np.ndarray:
    """Which object row each of k samples is decoded for: the best object, and the objects
    within ``TIE_RATIO`` of it, each in proportion to its probability (largest remainders;
    the best first, so one sample always goes to it)."""
    best = float(probabilities.max())
    rows = np.flatnonzero(probabilities >= TIE_RATIO * best)
    rows = rows[np.argsort(-probabilities[rows], kind="stable")]
    share = probabilities[rows] / probabilities[rows].sum() * k
    counts = np.floor(share).astype(int)
    for r in np.argsort(-(share - counts), kind="stable")[:k - counts.sum()]:
        counts[r] += 1
    return np.repeat(rows, counts)


class Generator:
    """A trained model ready to generate: ``Generator.from_checkpoint(run=None)`` loads a
    run folder (or, without one, the shipped checkpoint); ``generate(scene, text, k=,
    frames=, seed=, refine=True)`` grounds the sentence in the scene's objects, decodes k
    motions conditioned on the chosen object and refines them against the scene, and
    returns a ``Generation`` (motions, chosen object, probabilities over objects)."""

    def __init__(self, model: HumaniseCVAE, config, text: TextEncoder, meta: dict[str, Any],
                 device: torch.device) -> None:
        self.model = model.eval()
        self.config = config
        self.text = text
        self.meta = meta
        self.device = device
        self._scenes: dict[int, tuple[Scene, ModelScene, SceneInput, ObjectTable | None]] = {}
        from humanise import body

        # the body the training data was posed on (checkpoints before this field: anny)
        self.body_backend = str(meta.get("body_backend", "anny"))
        self.body = body.load(self.body_backend, device=device)

    @classmethod
    def from_checkpoint(cls, run: str | Path | None = None, device: str = "cpu"
                        ) -> Generator:
        """The model of a run folder (or its model.json); without one, the checkpoint
        shipped with humanise."""
        from humanise.data.checkpoint import load
        from humanise.model.run_config import TrainConfig

        if run is None:
            from humanise.model import shipped

            run = shipped.path()
        run = Path(run)
        stem = run / "model" if run.is_dir() else run.with_suffix("")
        tensors, meta = load(stem, kind="model")
        try:
            config = TrainConfig.from_json(meta["config"])
        except (KeyError, ValueError) as err:
            raise UserError(f"checkpoint config: {err}", stem.with_suffix(".json")) from None
        text_meta = meta.get("text_encoder", {})
        text = TextEncoder(text_meta.get("name", config.model.text.model),
                           config.model.text.max_tokens, device)
        if text.width != text_meta.get("width", text.width):
            raise UserError(f"the run used a {text_meta['width']}-wide text encoder; "
                            f"{text.name} is {text.width} wide", stem.with_suffix(".json"))
        try:
            model = HumaniseCVAE(config.model, text.width)
        except (ValueError, AssertionError, RuntimeError) as err:
            raise UserError(f"the checkpoint's config does not make a model ({err})",
                            stem.with_suffix(".json")) from None
        state = {k[len("model."):]: v for k, v in tensors.items() if k.startswith("model.")}
        missing, unexpected = model.load_state_dict(state, strict=False)
        if missing or unexpected:
            raise UserError(f"weights do not fit the model ({len(missing)} missing, "
                            f"{len(unexpected)} unexpected tensors)",
                            stem.with_suffix(".safetensors"))
        return cls(model.to(device), config, text, meta, torch.device(device))

    @property
    def takes(self) -> tuple[str, ...]:
        """The true inputs the model takes (``model.given``: ``action``, ``target``)."""
        return tuple(self.config.model.given)

    def _given_hint(self) -> str:
        given = self.takes
        preset = {("action",): "cpu-gt-action",
                  ("action", "target"): "cpu-gt-action-target"}.get(tuple(sorted(given)))
        how = f"--preset {preset}" if preset else f"model.given={list(given)}"
        return f"trained with {how}"

    # ------------------------------------------------------------------ scenes
    def prepare(self, scene: Scene) -> tuple[ModelScene, SceneInput]:
        """The scene's points, (frozen or not, the network is fixed here) tokens and, for
        an object-grounded model, objects."""
        key = id(scene)
        if key not in self._scenes:
            from humanise.model.batches import scene_seed

            if scene.num_points == 0:
                raise UserError(f"scene {scene.scene_id!r} has no points")
            cfg = self.config.model.scene
            prepared = ModelScene.from_scene(scene, cfg.num_points,
                                             scene_seed(self.config.seed, scene.scene_id),
                                             cfg.use_color)
            xyz = torch.as_tensor(prepared.xyz, device=self.device)[None]
            feats = torch.as_tensor(prepared.features, device=self.device)[None]
            with torch.no_grad():
                tokens = self.model.scene_encoder(xyz, feats)
            inputs = SceneInput(xyz=xyz, features=feats,
                                instance=torch.as_tensor(prepared.instance,
                                                         device=self.device)[None],
                                tokens=tokens.tokens, token_xyz=tokens.xyz,
                                token_index=tokens.index)
            table = self._objects(scene, prepared)
            self._scenes = {key: (scene, prepared, inputs, table)}  # keep one: the one in use
            if table is not None:
                inputs.objects = object_batch(
                    [table], np.zeros(1), np.zeros((1, 2)),
                    self._label_features(table.labels)).to(self.device)
        _, prepared, inputs, _ = self._scenes[key]
        return prepared, inputs

    def objects(self, scene: Scene) -> ObjectTable | None:
        """The scene's groundable objects as the model sees them (None: it grounds on
        tokens, or the scene lists no instances)."""
        self.prepare(scene)
        return self._scenes[id(scene)][3]

    def _objects(self, scene: Scene, prepared: ModelScene) -> ObjectTable | None:
        from humanise.model.batches import scene_seed

        cfg = self.config.model
        if not self.model.grounds_objects:
            return None
        table = ObjectTable.from_scene(scene, prepared.T_scene_model[:3, 3], cfg.object_points,
                                       scene_seed(self.config.seed, scene.scene_id),
                                       cfg.scene.use_color)
        if len(table) == 0:
            log.warning("scene %r lists no object instances: grounding on scene tokens "
                        "instead of objects", scene.scene_id)
            return None
        return table

    def _label_features(self, labels: tuple[str, ...]) -> dict[str, torch.Tensor]:
        unique = sorted(set(labels))
        words, mask = self.text.encode(unique)
        pooled = (words * mask[..., None]).sum(1) / mask.sum(1, keepdim=True).clamp(min=1)
        return dict(zip(unique, pooled.cpu(), strict=True))

    # ------------------------------------------------------------------ sampling
    @torch.no_grad()
    def generate(self, scene: Scene, text: str, k: int = 10, frames: int = 60, seed: int = 0,
                 betas: np.ndarray | None = None,
                 target_centre: np.ndarray | None = None,
                 action: str | None = None, anyway: bool = False,
                 refine: bool = True, start: StartState | None = None) -> Generation:
        """k motions of ``frames`` frames for ``text`` in ``scene``. ``target_centre``
        (scene frame) replaces the grounded variant's predicted region (the true-target
        baseline of paper Table A3) and is the given target of a model that takes one;
        ``action`` (one of the model's actions) is the given action of a model that takes
        it (``takes``). A model that takes an input refuses to go without it. A sentence
        that names no object of the scene is refused (``UserError``, one line listing the
        scene's objects) unless ``anyway``. ``refine`` (default) corrects each sample's
        contact with its object and its penetration of everything else after decoding
        (``humanise.model.refine``); ``refine=False`` returns the decoder's motions.
        ``start`` (one body, or one per sample; a model trained with ``start_state``):
        the motions begin at it, exactly (``humanise.model.continuation``), with its body
        shape unless ``betas`` is given."""
        use_action, use_target = self._check_request(scene, text, k, frames, target_centre,
                                                     action, anyway)
        model, cfg = self.model, self.config.model
        prepared, scene_in = self.prepare(scene)
        words, word_mask = self.text.encode([text])
        if start is not None:
            start = self._check_start(start, k)
            betas = start.betas if betas is None else betas
        shape = self._betas(betas)
        start_in = None if start is None else self._start_input(start, shape, prepared)
        given_target = (torch.as_tensor(prepared.to_model(np.asarray(target_centre, float)),
                                        dtype=torch.float32, device=self.device)[None]
                        if use_target else None)
        given_action = (torch.tensor([cfg.actions.index(str(action))], device=self.device)
                        if use_action else None)
        condition = model.condition(scene_in, words, word_mask, shape,
                                    given_action=given_action, given_target=given_target)
        region, rows, grounding = None, None, {}
        if cfg.grounded and given_target is not None:  # the true-target baseline
            region = given_target.expand(k, -1)
        elif condition.object_logits is not None:
            grounding = self._grounding(scene, condition, k)
            rows = torch.as_tensor(grounding.pop("rows"), device=self.device)
        gen = torch.Generator(device=self.device).manual_seed(seed)
        sampled = model.sample_condition(condition.repeat(k), scene_in.repeat(k), frames,
                                         gen, region, rows, start_in)
        pelvis, rotations = model.representation.decode(sampled.motion)
        trans_t = (pelvis - self.body.rest_joints(shape)[0, 0]
                   + torch.as_tensor(prepared.T_scene_model[:3, 3], dtype=pelvis.dtype,
                                     device=pelvis.device))
        probs = ({a: 1.0 for a in cfg.actions} if condition.action_logits is None else
                 dict(zip(cfg.actions, condition.action_logits.softmax(-1)[0].tolist(),
                          strict=True)))
        predicted = max(probs, key=probs.__getitem__)
        acting = str(action) if use_action else predicted
        refined: dict[str, Any] = {}
        if refine:
            guess = sampled.region if sampled.region is not None else condition.target_centre
            trans_t, rotations, refined = self._refine(
                scene, acting, grounding.get("sample_objects"),
                None if guess is None else guess[0].cpu().numpy(), prepared, trans_t,
                rotations, shape)
        if start is not None:
            trans_t, rotations = self._begin_at(start, trans_t, rotations)
        rotvec = model.representation.axis_angle(rotations).cpu().numpy()
        trans = trans_t.cpu().numpy()
        centre = self._target_centre(scene, given_target, sampled.region, condition, grounding)
        meta = {"seed": seed, "k": k, "frames": frames, "checkpoint_step":
                self.meta.get("state", {}).get("best_step"), "grounded": cfg.grounded,
                "given_target": use_target, "given_action": action if use_action else None,
                "refined": refined or False, "started_from": start is not None}
        motions = [Motion(fps=30.0, trans=trans[i], global_orient=rotvec[i, :, 0],
                          body_pose=rotvec[i, :, 1:], betas=shape[0].cpu().numpy(),
                          body_backend=self.body_backend, action=acting,
                          source={"generated": text, "seed": seed, "sample": i})
                   for i in range(k)]
        return Generation(text=text, motions=motions,
                          target_centre=centre + prepared.T_scene_model[:3, 3],
                          action=predicted, action_probabilities=probs,
                          attention=self._point_attention(scene, prepared, condition),
                          meta=meta, **grounding)

    def _check_request(self, scene: Scene, text: str, k: int, frames: int,
                       target_centre: np.ndarray | None, action: str | None,
                       anyway: bool) -> tuple[bool, bool]:
        """Refuse a request ``generate`` cannot serve (``UserError``, one line); whether
        the given action and the given target centre are used."""
        if not 1 <= k <= MAX_SAMPLES:
            raise UserError(f"k = {k}: choose 1 to {MAX_SAMPLES} samples")
        if not MIN_FRAMES <= frames <= MAX_FRAMES:
            raise UserError(f"frames = {frames}: choose {MIN_FRAMES} to {MAX_FRAMES}")
        cfg, takes = self.config.model, self.takes
        if action is not None and action not in cfg.actions:
            raise UserError(f"action {action!r}: this model knows "
                            f"{', '.join(cfg.actions)}")
        if "action" in takes and action is None:
            raise UserError("this model takes the true action as input "
                            f"({self._given_hint()}): pass action=...")
        if "target" in takes and target_centre is None:
            raise UserError("this model takes the true target centre as input "
                            f"({self._given_hint()}): pass target_centre=...")
        if target_centre is not None:
            centre = np.asarray(target_centre, dtype=np.float64)
            if centre.shape != (3,) or not np.isfinite(centre).all():
                raise UserError("target_centre: expected 3 finite numbers (scene frame)")
        use_action = action is not None and "action" in takes
        use_target = target_centre is not None and ("target" in takes or cfg.grounded)
        if action is not None and not use_action:
            log.warning("action %r is ignored: this model does not take the action", action)
        if target_centre is not None and not use_target:
            log.warning("target_centre is ignored: this model neither is grounded nor "
                        "takes the target centre")
        if not isinstance(text, str) or not _is_utf8(text):
            raise UserError("the text is not valid UTF-8: write the sentence in UTF-8")
        if not text.strip():
            raise UserError("empty text: say what to do, e.g. 'sit on the sofa'")
        if scene.num_points == 0:
            raise UserError(f"scene {scene.scene_id!r} has no points")
        complaint = nothing_named(text, [o.label for o in scene.objects], scene.scene_id)
        if complaint is not None and not anyway:
            raise UserError(complaint)
        return use_action, use_target

    def _check_start(self, start: StartState, k: int) -> StartState:
        if not self.config.model.start_state:
            raise UserError("this model was not trained to continue from a pose (its "
                            "model.start_state is off): generate without a start, or use "
                            "a model trained with it (the objects preset)")
        if start.body_backend != self.body_backend:
            raise UserError(f"the start is a {start.body_backend} body; this model "
                            f"generates {self.body_backend} bodies")
        return start.for_samples(k)

    def _start_input(self, start: StartState, shape: torch.Tensor, prepared: ModelScene
                     ) -> Start:
        """The start as the decoder's first-frame condition: model frame, its
        representation."""
        offset = self.body.rest_joints(shape)[0, 0] - torch.as_tensor(
            prepared.T_scene_model[:3, 3], dtype=torch.float32, device=self.device)
        pelvis = torch.as_tensor(start.trans, dtype=torch.float32, device=self.device) + offset
        frame = self.model.representation.encode(pelvis[:, None],
                                                 start.rotations(self.device)[:, None])[:, 0]
        return Start(frame, torch.ones(len(frame), dtype=torch.bool, device=self.device))

    def _begin_at(self, start: StartState, trans: torch.Tensor, rotations: torch.Tensor
                  ) -> tuple[torch.Tensor, torch.Tensor]:
        """The motions with their first frame moved onto the start, exactly."""
        return blend_into_start(trans, rotations,
                                torch.as_tensor(start.trans, dtype=trans.dtype,
                                                device=self.device),
                                start.rotations(self.device))

    def _betas(self, betas: np.ndarray | None) -> torch.Tensor:
        """The body shape as a ``[1, num_betas]`` tensor (the body model's default)."""
        shape = (self.body.default_betas(1) if betas is None else
                 torch.as_tensor(np.asarray(betas, np.float32).reshape(1, -1)))
        if shape.shape[1] != self.config.model.num_betas:
            raise UserError(f"betas: the model takes {self.config.model.num_betas} shape "
                            "parameters")
        return shape.to(self.device, torch.float32)

    def _target_centre(self, scene: Scene, given_target: torch.Tensor | None,
                       region: torch.Tensor | None, condition: Condition,
                       grounding: dict[str, Any]) -> np.ndarray:
        """The target the samples were decoded for (model frame): the given centre, the
        chosen object's box centre, the region, the predicted centre, or NaN."""
        if given_target is not None:
            return given_target[0].cpu().numpy()
        if grounding:
            table = self._scenes[id(scene)][3]
            assert table is not None
            return table.centre[table.index(grounding["target_object"].id)]
        if region is not None:
            return region[0].cpu().numpy()
        if condition.target_centre is not None:
            return condition.target_centre[0].cpu().numpy()
        return np.full(3, np.nan)

    def _refine(self, scene: Scene, action: str, sample_objects: list[int] | None,
                guess: np.ndarray | None, prepared: ModelScene, trans: torch.Tensor,
                rotations: torch.Tensor, betas: torch.Tensor
                ) -> tuple[torch.Tensor, torch.Tensor, dict[str, Any]]:
        """Each sample refined against its object (``humanise.model.refine``): the one it
        was decoded for, else the object nearest the region or the predicted centre."""
        from humanise.model.refine import Obstacles, RefineTarget

        if sample_objects is None:
            nearest = None if guess is None else _nearest_object(scene, prepared, guess)
            if nearest is None:
                return trans, rotations, {}
            sample_objects = [nearest] * len(trans)
        if getattr(self, "_obstacles", (None, None))[0] != id(scene):
            self._obstacles = (id(scene), Obstacles.of(scene))
        obstacles = self._obstacles[1]
        targets = {o: RefineTarget.prepare(scene, scene.object(o), action, obstacles)
                   for o in sorted(set(sample_objects))}
        with torch.enable_grad():
            trans, rotations, terms = self._refiner().refine(
                [targets[o] for o in sample_objects], trans.detach(), rotations.detach(),
                betas.float())
        return trans, rotations, {k: round(v, 5) for k, v in terms.items()}

    def _refiner(self):
        if getattr(self, "_refiner_instance", None) is None:
            from humanise.model.refine import Refiner

            self._refiner_instance = Refiner(self.body)
        return self._refiner_instance

    def _grounding(self, scene: Scene, condition: Condition, k: int) -> dict[str, Any]:
        """The chosen object, the probabilities over objects and each sample's row."""
        table = self._scenes[id(scene)][3]
        assert table is not None and condition.object_logits is not None
        probs = condition.object_logits.softmax(-1)[0, :len(table)].cpu().numpy()
        best = int(probs.argmax())
        rows = split_samples(probs, k)
        return {"target_object": ChosenObject(int(table.ids[best]), table.labels[best],
                                              float(probs[best])),
                "object_probabilities": {int(i): float(p) for i, p in
                                         zip(table.ids, probs, strict=True)},
                "sample_objects": [int(table.ids[r]) for r in rows], "rows": rows}

    @staticmethod
    def _point_attention(scene: Scene, prepared: ModelScene, condition: Condition
                         ) -> np.ndarray | None:
        if condition.attention is None:
            return None
        from scipy.spatial import cKDTree

        tokens = condition.token_xyz[0].cpu().numpy()
        _, nearest = cKDTree(tokens).query(prepared.to_model(scene.points))
        return condition.attention[0].cpu().numpy()[nearest]


def _nearest_object(scene: Scene, prepared: ModelScene, centre_model: np.ndarray) -> int | None:
    """The groundable object whose box centre is nearest ``centre_model`` (model frame)."""
    from humanise.model.objects import groundable

    objects = [o for o in scene.objects if groundable(o)]
    if not objects:
        return None
    centre = centre_model + prepared.T_scene_model[:3, 3]
    return min(objects, key=lambda o: float(np.linalg.norm(o.center[:2] - centre[:2]))).id


def _is_utf8(text: str) -> bool:
    """False for text holding lone surrogates: how Python passes command-line bytes that are
    not UTF-8 (``surrogateescape``)."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True
