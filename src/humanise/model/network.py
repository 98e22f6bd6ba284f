"""The scene- and language-conditioned cVAE (paper section 4), with the grounded variant.

    scene points -> scene encoder -> tokens ┐
    sentence -> frozen BERT words -> proj ──┴ fusion -> scene feature, [CLS]
    condition = FC(scene feature, [CLS], body shape (; true action; true target))
        -> target-centre and action heads
    training:  bi-GRU(motion, condition) -> mu, log-var -> z
    sampling:  z ~ N(0, I)
    decoder(time codes | [z; condition (; target centre; local geometry)]) -> motion

The grounded variant scores the fused scene tokens as the target; the decoder is also given
the target region's centre and the geometry of the scene points around it, and both the
motion encoder and the decoder see the pelvis's x, y relative to that centre. The true
target's region trains it; the predicted one (``predicted_region``) is used when sampling.

With ``grounding="objects"`` the target is one of the scene's object instances, scored by
``ObjectGrounder``; the decoder is given the chosen object's token, its box and surface
height, and the scene points around its box, and the region's centre is the object's
(x, y of its box, z of its surface). Scenes without instances fall back to the tokens
(``object_dropout`` of the training clips are decoded that way so the decoder knows it).

With ``start_state`` the decoder's memory has one more slot: the motion's first frame
(relative to the region like the motion), or a learned "no start" slot; training gives the
true first frame to all but ``start_dropout`` of the clips, validation to none (what
generation without a start does).

``ModelConfig.given`` (paper Table A3's baselines) feeds the condition FC the true action
(one-hot) and/or the true target centre (through a small MLP) as well.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import torch
from jaxtyping import Bool, Float, Int
from torch import Tensor, nn

from humanise.model.config import ModelConfig
from humanise.model.fusion import FUSIONS, mlp
from humanise.model.motion_vae import MotionDecoder, MotionEncoder
from humanise.model.object_grounder import ObjectGrounder, ObjectGrounding
from humanise.model.objects import BOX_FEATURES, ObjectBatch
from humanise.model.representation import MotionRepresentation
from humanise.model.scene_encoder import build_scene_encoder
from humanise.model.scene_points import feature_count

REGION_RADIUS = 0.75
"""Metres around the best-scored token that make up a predicted target region."""


@dataclass
class SceneInput:
    """A batch of scenes in the model frame: points (for the encoder and the grounded
    variant's local geometry) and, when cached, the frozen encoder's tokens."""

    xyz: Float[Tensor, "B N 3"]
    features: Float[Tensor, "B N C"]
    instance: Int[Tensor, "B N"]
    tokens: Float[Tensor, "B S E"] | None = None
    token_xyz: Float[Tensor, "B S 3"] | None = None
    token_index: Int[Tensor, "B S"] | None = None
    objects: ObjectBatch | None = None
    """The scene's object instances (object grounding); None: ground on tokens."""

    def repeat(self, k: int) -> SceneInput:
        """A batch of one scene as k rows (views, no copies)."""
        rows: dict[str, Any] = {f.name: _repeat(getattr(self, f.name), k)
                                for f in dataclasses.fields(self) if f.name != "objects"}
        return SceneInput(**rows,
                          objects=None if self.objects is None else self.objects.expand(k))


@dataclass
class Condition:
    vector: Float[Tensor, "B C"]
    scene_tokens: Float[Tensor, "B S W"]
    token_xyz: Float[Tensor, "B S 3"]
    token_instance: Int[Tensor, "B S"]
    attention: Float[Tensor, "B S"] | None
    target_centre: Float[Tensor, "B 3"] | None
    action_logits: Float[Tensor, "B A"] | None
    grounding_logits: Float[Tensor, "B S"] | None
    object_tokens: Float[Tensor, "B O W"] | None = None
    object_logits: Float[Tensor, "B O"] | None = None
    category_logits: Float[Tensor, "B O"] | None = None
    """Relation scorer: is each object of the target's category? (object grounding)"""
    anchor_logits: Float[Tensor, "B O"] | None = None
    """Relation scorer: is each object the sentence's anchor? (object grounding)"""

    def repeat(self, k: int) -> Condition:
        """A batch-of-one condition as k rows (views, no copies)."""
        rows: dict[str, Any] = {f.name: _repeat(getattr(self, f.name), k)
                                for f in dataclasses.fields(self)}
        return Condition(**rows)


def _repeat(value: Tensor | None, k: int) -> Tensor | None:
    return None if value is None else value.expand(k, *value.shape[1:])


@dataclass
class Output:
    motion: Float[Tensor, "B T D"]
    mu: Float[Tensor, "B Z"]
    log_var: Float[Tensor, "B Z"]
    condition: Condition
    region_centre: Float[Tensor, "B 3"] | None
    target_object: Int[Tensor, " B"] | None = None
    """The true target's row in the scene's objects (-1: not there, or decoded from the
    token region); None without object grounding."""


@dataclass
class Start:
    """First frames to decode from (``ModelConfig.start_state``), model frame."""

    frame: Float[Tensor, "B D"]
    """Each row's first frame in the model's representation."""
    given: Bool[Tensor, " B"]
    """Which rows have one (the others decode as without a start)."""


@dataclass
class Sampled:
    """What ``HumaniseCVAE.sample`` returns."""

    motion: Float[Tensor, "B T D"]
    """The decoded motions (the model's representation: ``representation.decode``)."""
    condition: Condition
    """The condition they were decoded under (grounding, action logits, attention)."""
    region: Float[Tensor, "B 3"] | None
    """The region the decoder was conditioned on (grounded variants), model frame."""


class HumaniseCVAE(nn.Module):
    def __init__(self, config: ModelConfig, text_width: int) -> None:
        super().__init__()
        self.config = config
        self.text_width = text_width
        width, cond = config.width, config.condition_width
        self.representation = MotionRepresentation(config.motion.representation)
        motion_dim = self.representation.dim
        self.scene_encoder = build_scene_encoder(config.scene)
        self.scene_proj = nn.Linear(config.scene.width, width)
        self.scene_position = mlp(3, width, width)
        self.text_proj = nn.Linear(text_width, width)
        self.fusion = FUSIONS[config.fusion](width, config.heads, config.dropout)
        # paper Table A3's baselines: the true action (one-hot) and/or target centre
        self.given_target_proj = mlp(3, width, width) if "target" in config.given else None
        given_width = ((len(config.actions) if "action" in config.given else 0)
                       + (width if "target" in config.given else 0))
        self.condition_fc = mlp(2 * width + config.num_betas + given_width, cond, cond)
        self.target_head = mlp(cond, cond, 3) if config.target_head else None
        self.action_head = (mlp(cond, cond, len(config.actions))
                            if config.action_head and len(config.actions) > 1 else None)
        self.grounding_head = mlp(2 * width, width, 1) if config.grounded else None
        self.motion_encoder = MotionEncoder(motion_dim, cond, config.gru_hidden, config.latent)
        self.latent_proj = nn.Linear(config.latent, width)
        self.condition_proj = nn.Linear(cond, width)
        if config.grounded:
            self.centre_proj = mlp(3, width, width)
            self.local_geometry = mlp(3 + feature_count(config.scene.use_color), width, width)
        self.object_grounder = None
        if self.grounds_objects:
            self.object_grounder = ObjectGrounder(
                width, config.heads, config.object_layers, text_width,
                3 + feature_count(config.scene.use_color), relations=config.relations)
            self.object_proj = nn.Linear(width, width)
            self.box_proj = mlp(BOX_FEATURES + 2, width, width)
            self.no_object = nn.Parameter(torch.zeros(2, width))
        if config.start_state:
            self.start_proj = mlp(motion_dim, width, width)
            self.no_start = nn.Parameter(torch.zeros(width))
        self.decoder = MotionDecoder(motion_dim, width, config.heads, config.decoder_layers,
                                     config.decoder_ff, config.dropout)

    @property
    def grounds_objects(self) -> bool:
        return self.config.grounded and self.config.grounding == "objects"

    # ------------------------------------------------------------------ condition
    def encode_scene(self, scene: SceneInput) -> tuple[Tensor, Tensor, Tensor]:
        """Scene tokens ``[B,S,E]``, their positions and their indices into the points."""
        if scene.tokens is not None:
            assert scene.token_xyz is not None and scene.token_index is not None
            return scene.tokens, scene.token_xyz, scene.token_index
        out = self.scene_encoder(scene.xyz, scene.features)
        return out.tokens, out.xyz, out.index

    @property
    def takes(self) -> tuple[str, ...]:
        """The true inputs the condition takes (``ModelConfig.given``)."""
        return self.config.given

    def given_features(self, batch: int, given_action: Int[Tensor, " B"] | None,
                       given_target: Float[Tensor, "B 3"] | None) -> list[Tensor]:
        """The given inputs as the condition FC sees them (action one-hot, then the
        target's projection); the ones the model does not take are ignored.
        ``ValueError`` for a missing one or an action index out of range."""
        parts: list[Tensor] = []
        if "action" in self.config.given:
            if given_action is None:
                raise ValueError("this model takes the true action as input "
                                 "(model.given): pass given_action")
            count = len(self.config.actions)
            if given_action.shape != (batch,):
                raise ValueError(f"given_action: expected shape ({batch},), got "
                                 f"{tuple(given_action.shape)}")
            if bool(((given_action < 0) | (given_action >= count)).any()):
                raise ValueError(f"given_action: indices must be in [0, {count})")
            parts.append(nn.functional.one_hot(given_action.long(), count).float())
        if self.given_target_proj is not None:
            if given_target is None:
                raise ValueError("this model takes the true target centre as input "
                                 "(model.given): pass given_target")
            if given_target.shape != (batch, 3):
                raise ValueError(f"given_target: expected shape ({batch}, 3), got "
                                 f"{tuple(given_target.shape)}")
            parts.append(self.given_target_proj(given_target))
        return parts

    def condition(self, scene: SceneInput, words: Float[Tensor, "B L H"],
                  word_mask: Bool[Tensor, "B L"], betas: Float[Tensor, "B S"],
                  given_action: Int[Tensor, " B"] | None = None,
                  given_target: Float[Tensor, "B 3"] | None = None) -> Condition:
        """The condition of a batch. ``given_action`` (indices into ``config.actions``)
        and ``given_target`` (the true target centre, model frame) enter the condition FC
        when ``config.given`` names them, and are ignored otherwise."""
        tokens, token_xyz, token_index = self.encode_scene(scene)
        token_instance = torch.gather(scene.instance, 1, token_index)
        scene_tokens = self.scene_proj(tokens) + self.scene_position(token_xyz)
        fused = self.fusion(scene_tokens, token_xyz, self.text_proj(words), word_mask)
        given = self.given_features(len(betas), given_action, given_target)
        vector = self.condition_fc(torch.cat([fused.scene, fused.language, betas, *given],
                                             -1))
        grounding = None
        if self.grounding_head is not None:
            language = fused.language[:, None].expand_as(fused.scene_tokens)
            grounding = self.grounding_head(
                torch.cat([fused.scene_tokens, language], -1))[..., 0]
        objects = self.ground_objects(scene, words, word_mask)
        return Condition(
            vector=vector, scene_tokens=fused.scene_tokens, token_xyz=token_xyz,
            token_instance=token_instance, attention=fused.attention,
            target_centre=None if self.target_head is None else self.target_head(vector),
            action_logits=None if self.action_head is None else self.action_head(vector),
            grounding_logits=grounding,
            object_tokens=None if objects is None else objects.tokens,
            object_logits=None if objects is None else objects.logits,
            category_logits=None if objects is None else objects.category_logits,
            anchor_logits=None if objects is None else objects.anchor_logits)

    def ground_objects(self, scene: SceneInput, words: Float[Tensor, "B L H"],
                       word_mask: Bool[Tensor, "B L"]) -> ObjectGrounding | None:
        """The object grounder's verdict (None without objects or an object grounder);
        in training, ``label_dropout`` of the labels are hidden first."""
        if self.object_grounder is None or not has_objects(scene):
            return None
        assert scene.objects is not None
        objects = scene.objects
        if self.training and self.config.label_dropout > 0:
            kept = torch.rand(objects.labelled.shape, device=objects.labelled.device)
            objects = dataclasses.replace(
                objects, labelled=objects.labelled & (kept >= self.config.label_dropout))
        return self.object_grounder(objects, words, word_mask)

    # ------------------------------------------------------------------ grounding
    @staticmethod
    def target_tokens(condition: Condition, target_id: Int[Tensor, " B"],
                      target_centre: Float[Tensor, "B 3"]) -> Float[Tensor, "B S"]:
        """The true target as a distribution over tokens: uniform over the tokens on the
        target object, or all on the token nearest its centre when none is on it."""
        on_target = condition.token_instance == target_id[:, None]
        nearest = (condition.token_xyz - target_centre[:, None]).norm(dim=-1).argmin(1)
        none = ~on_target.any(1)
        on_target[none, nearest[none]] = True
        weights = on_target.float()
        return weights / weights.sum(1, keepdim=True)

    @classmethod
    def true_region(cls, condition: Condition, target_id: Int[Tensor, " B"],
                    target_centre: Float[Tensor, "B 3"]) -> Float[Tensor, "B 3"]:
        """The target region's centre: the mean position of its tokens."""
        weights = cls.target_tokens(condition, target_id, target_centre)
        return (weights[..., None] * condition.token_xyz).sum(1)

    @staticmethod
    def predicted_region(condition: Condition) -> Float[Tensor, "B 3"]:
        """The centre of the tokens within ``REGION_RADIUS`` of the best-scored one,
        weighted by their scores."""
        assert condition.grounding_logits is not None
        scores = condition.grounding_logits.softmax(-1)
        best = condition.token_xyz[torch.arange(len(scores)), scores.argmax(-1)]
        near = (condition.token_xyz - best[:, None]).norm(dim=-1) <= REGION_RADIUS
        weights = scores * near
        return (weights[..., None] * condition.token_xyz).sum(1) / weights.sum(1, keepdim=True)

    @staticmethod
    def true_object(scene: SceneInput, target_id: Int[Tensor, " B"]) -> Int[Tensor, " B"]:
        """The row of each clip's target among its scene's objects (-1: not there)."""
        assert scene.objects is not None
        hit = (scene.objects.ids == target_id[:, None]) & scene.objects.mask
        return torch.where(hit.any(1), hit.float().argmax(1), -1)

    @staticmethod
    def object_region(scene: SceneInput, index: Int[Tensor, " B"]) -> Float[Tensor, "B 3"]:
        """x, y of each chosen object's box centre and z of its surface."""
        assert scene.objects is not None
        rows = scene.objects.rows(index.clamp(min=0))
        return torch.cat([rows["centre"][:, :2], rows["surface"][:, None]], -1)

    def choose_target(self, condition: Condition, scene: SceneInput
                      ) -> tuple[Float[Tensor, "B 3"], Int[Tensor, " B"] | None]:
        """The region (and object row) sampling decodes from: the best-scored object,
        or the predicted token region when the scene has no objects."""
        if condition.object_logits is None:
            return self.predicted_region(condition), None
        index = condition.object_logits.argmax(-1)
        return self.object_region(scene, index), index

    # ------------------------------------------------------------------ decoding
    def memory(self, z: Float[Tensor, "B Z"], condition: Condition, scene: SceneInput,
               region: Float[Tensor, "B 3"] | None,
               object_index: Int[Tensor, " B"] | None = None,
               start: Start | None = None) -> Float[Tensor, "B M W"]:
        parts = [self.latent_proj(z), self.condition_proj(condition.vector)]
        if self.config.grounded:
            assert region is not None
            parts += [self.centre_proj(region),
                      self._local_geometry(scene, region, object_index)]
        if self.grounds_objects:
            parts += list(self._object_parts(condition, scene, object_index, len(z)))
        if self.config.start_state:
            parts.append(self._start_slot(start, region, len(z)))
        return torch.stack(parts, dim=1)

    def _start_slot(self, start: Start | None, region: Float[Tensor, "B 3"] | None,
                    batch: int) -> Float[Tensor, "B W"]:
        """The first frame's slot (relative to the region, as the motion is decoded), or
        the learned no-start slot for rows without one."""
        none = self.no_start[None].expand(batch, -1)
        if start is None:
            return none
        frame = self.relative_to(start.frame[:, None], region)[:, 0]
        return torch.where(start.given[:, None], self.start_proj(frame), none)

    def _object_parts(self, condition: Condition, scene: SceneInput,
                      index: Int[Tensor, " B"] | None, batch: int) -> tuple[Tensor, Tensor]:
        """The chosen object's token and box (size, heights, front, yaw) as two memory
        slots; the learned no-object slots for rows decoded from a token region."""
        none = self.no_object[None].expand(batch, -1, -1)
        if index is None or condition.object_tokens is None or scene.objects is None:
            return none[:, 0], none[:, 1]
        pick = torch.arange(batch, device=index.device)
        safe = index.clamp(min=0)
        token = self.object_proj(condition.object_tokens[pick, safe])
        rows = scene.objects.rows(safe)
        c, s = rows["yaw"].cos(), rows["yaw"].sin()
        f = rows["front"]
        front = torch.stack([c * f[:, 0] - s * f[:, 1], s * f[:, 0] + c * f[:, 1]], -1)
        half = rows["size"][:, 2:3] / 2
        box = torch.cat([rows["size"], rows["centre"][:, 2:3] + half,
                         rows["centre"][:, 2:3] - half, rows["surface"][:, None], front,
                         (f.norm(dim=-1, keepdim=True) > 0.5).float(), c[:, None],
                         s[:, None]], -1)
        found = (index >= 0)[:, None]
        return (torch.where(found, token, none[:, 0]),
                torch.where(found, self.box_proj(box), none[:, 1]))

    def _local_geometry(self, scene: SceneInput, centre: Float[Tensor, "B 3"],
                        object_index: Int[Tensor, " B"] | None = None) -> Float[Tensor, "B W"]:
        """PointNet of the scene points nearest the centre, or, for a chosen object, of
        the points of other things nearest its box (its own are in its token)."""
        count = min(self.config.local_points, scene.xyz.shape[1])
        distance = (scene.xyz - centre[:, None]).norm(dim=-1)
        if object_index is not None and scene.objects is not None:
            distance = torch.where((object_index >= 0)[:, None],
                                   _outside_box(scene, object_index), distance)
        near = distance.topk(count, largest=False).indices
        xyz = torch.gather(scene.xyz, 1, near[..., None].expand(-1, -1, 3)) - centre[:, None]
        feats = torch.gather(scene.features, 1,
                             near[..., None].expand(-1, -1, scene.features.shape[-1]))
        return self.local_geometry(torch.cat([xyz, feats], -1)).max(dim=1).values

    @staticmethod
    def relative_to(motion: Float[Tensor, "B T D"], region: Float[Tensor, "B 3"] | None,
                    sign: float = -1.0) -> Float[Tensor, "B T D"]:
        """The motion with the region's x, y taken from its pelvis (``sign=+1``: added
        back); unchanged without a region. The grounded variant encodes and decodes
        motions relative to the target region, so z holds where the body is *relative to
        the target*, and a sample from the prior ends near the target, not near where
        training bodies are on average."""
        if region is None:
            return motion
        offset = torch.zeros_like(motion)
        offset[..., :2] = region[:, None, :2]
        return motion + sign * offset

    def decode(self, z: Float[Tensor, "B Z"], condition: Condition, scene: SceneInput,
               region: Float[Tensor, "B 3"] | None, frames: int,
               object_index: Int[Tensor, " B"] | None = None,
               clip_lengths: Int[Tensor, " B"] | None = None,
               start: Start | None = None) -> Float[Tensor, "B T D"]:
        """``frames`` per row; ``clip_lengths``: each padded row's own length, which a
        model with ``motion.length_codes`` decodes to (others decode the padded length);
        ``start``: first frames to continue from (a model with ``start_state``)."""
        if not self.config.motion.length_codes:
            clip_lengths = None
        memory = self.memory(z, condition, scene, region, object_index, start)
        motion = self.decoder(memory, frames, clip_lengths)
        return self.relative_to(motion, region, sign=1.0)

    def _training_target(self, condition: Condition, scene: SceneInput,
                         target_id: Tensor, target_centre: Tensor
                         ) -> tuple[Tensor | None, Tensor | None, Tensor | None]:
        """Region, decoder object row and true object row of a training batch."""
        if not self.config.grounded:
            return None, None, None
        region = self.true_region(condition, target_id, target_centre)
        if not self.grounds_objects or condition.object_logits is None:
            return region, None, None
        truth = self.true_object(scene, target_id)
        decoded = truth
        if self.training and self.config.object_dropout > 0:
            dropped = torch.rand(truth.shape, device=truth.device) < self.config.object_dropout
            decoded = torch.where(dropped, -1, truth)
        on_object = (decoded >= 0)[:, None]
        region = torch.where(on_object, self.object_region(scene, decoded), region)
        return region, decoded, truth

    def forward(self, scene: SceneInput, words: Tensor, word_mask: Tensor, betas: Tensor,
                motion: Float[Tensor, "B T D"], mask: Bool[Tensor, "B T"],
                target_id: Int[Tensor, " B"], target_centre: Float[Tensor, "B 3"],
                sample_posterior: bool = True, action: Int[Tensor, " B"] | None = None
                ) -> Output:
        """Reconstruct ``motion`` through the posterior (training and validation);
        ``action`` (the true action's index) and ``target_centre`` are the given inputs of
        a model that takes them."""
        condition = self.condition(scene, words, word_mask, betas, given_action=action,
                                   given_target=target_centre)
        region, decoded, truth = self._training_target(condition, scene, target_id,
                                                       target_centre)
        mu, log_var = self.motion_encoder(self.relative_to(motion, region), mask,
                                          condition.vector)
        z = mu + torch.randn_like(mu) * (0.5 * log_var).exp() if sample_posterior else mu
        out = self.decode(z, condition, scene, region, motion.shape[1], decoded,
                          mask.sum(1), self._training_start(motion))
        return Output(out, mu, log_var, condition, region, truth)

    def _training_start(self, motion: Float[Tensor, "B T D"]) -> Start | None:
        """The true first frames, given to all but ``start_dropout`` of the rows in
        training and to none in validation."""
        if not self.config.start_state:
            return None
        if self.training:
            given = torch.rand(len(motion), device=motion.device) >= self.config.start_dropout
        else:
            given = torch.zeros(len(motion), dtype=torch.bool, device=motion.device)
        return Start(motion[:, 0], given)

    @torch.no_grad()
    def sample(self, scene: SceneInput, words: Tensor, word_mask: Tensor, betas: Tensor,
               frames: int, generator: torch.Generator | None = None,
               region: Float[Tensor, "B 3"] | None = None,
               given_action: Int[Tensor, " B"] | None = None,
               given_target: Float[Tensor, "B 3"] | None = None) -> Sampled:
        """One motion per batch row from the prior; the grounded variant uses the
        predicted target region unless ``region`` is given (Table A3's true-target
        baseline), or the given target centre itself when the model takes one."""
        condition = self.condition(scene, words, word_mask, betas, given_action,
                                   given_target)
        if self.config.grounded and region is None and "target" in self.config.given:
            region = given_target
        return self.sample_condition(condition, scene, frames, generator, region)

    def sample_condition(self, condition: Condition, scene: SceneInput, frames: int,
                         generator: torch.Generator | None = None,
                         region: Float[Tensor, "B 3"] | None = None,
                         object_rows: Int[Tensor, " B"] | None = None,
                         start: Start | None = None) -> Sampled:
        """One motion per row of ``condition`` from the prior. A grounded model decodes
        from ``region`` when given, else from the objects ``object_rows`` (rows of the
        scene's object table) when given, else from its own best choice
        (``choose_target``); a model with ``start_state`` continues from ``start``."""
        if self.config.grounded and region is None:
            if object_rows is not None:
                region = self.object_region(scene, object_rows)
            else:
                region, object_rows = self.choose_target(condition, scene)
        vector = condition.vector
        z = torch.randn(len(vector), self.config.latent, generator=generator,
                        device=vector.device)
        return Sampled(self.decode(z, condition, scene, region, frames, object_rows,
                                   start=start), condition, region)


def has_objects(scene: SceneInput) -> bool:
    """Whether the batch's scenes list object instances to ground on."""
    return scene.objects is not None and bool(scene.objects.mask.any(1).all())


def _outside_box(scene: SceneInput, index: Int[Tensor, " B"]) -> Float[Tensor, "B N"]:
    """Each point's distance outside the chosen object's box (0 inside); the object's own
    points are put infinitely far."""
    assert scene.objects is not None
    rows = scene.objects.rows(index.clamp(min=0))
    offset = scene.xyz - rows["centre"][:, None]
    c, s = rows["yaw"].cos()[:, None], rows["yaw"].sin()[:, None]
    local = torch.stack([c * offset[..., 0] + s * offset[..., 1],
                         -s * offset[..., 0] + c * offset[..., 1], offset[..., 2]], -1)
    outside = (local.abs() - rows["size"][:, None] / 2).clamp(min=0).norm(dim=-1)
    own = scene.instance == scene.objects.ids[torch.arange(len(index)), index.clamp(min=0)][:, None]
    return outside.masked_fill(own, float("inf"))
