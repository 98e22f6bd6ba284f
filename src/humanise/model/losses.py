"""The training loss (paper section 4.3): L1 of translation, orientation, pose and body
markers, KL, and the auxiliary heads; each term's weight is in ``LossConfig``.

Reconstruction terms are means over valid frames and channels (padded frames count for
nothing); KL is the mean over latent dimensions and clips.
"""

from __future__ import annotations

from collections.abc import Callable

import torch
from jaxtyping import Bool, Float, Int
from torch import Tensor
from torch.nn import functional as F

from humanise.model.config import LossConfig
from humanise.model.network import HumaniseCVAE, Output
from humanise.model.objects import ObjectBatch

MarkersFn = Callable[[Tensor, Tensor, Tensor], Tensor]
"""(betas [B,S], trans [B,T,3], rotations [B,T,22,3,3]) -> markers [B,T,M,3]."""


def masked_l1(a: Float[Tensor, "B T ..."], b: Float[Tensor, "B T ..."],
              mask: Bool[Tensor, "B T"]) -> Tensor:
    per_frame = (a - b).abs().flatten(2).mean(-1)
    return (per_frame * mask).sum() / mask.sum().clamp(min=1)


def kl_divergence(mu: Float[Tensor, "B Z"], log_var: Float[Tensor, "B Z"]) -> Tensor:
    """KL(N(mu, exp(log_var)) || N(0, I)), averaged over dimensions and clips."""
    return (-0.5 * (1 + log_var - mu.square() - log_var.exp())).mean()


def cvae_loss(model: HumaniseCVAE, out: Output, *, motion: Float[Tensor, "B T D"],
              mask: Bool[Tensor, "B T"], betas: Float[Tensor, "B S"],
              rest_pelvis: Float[Tensor, "B 3"], target_id: Int[Tensor, " B"],
              target_centre: Float[Tensor, "B 3"], action: Int[Tensor, " B"],
              weights: LossConfig, markers: MarkersFn | None,
              objects: ObjectBatch | None = None, anchor_ids: Int[Tensor, "B A"] | None = None
              ) -> dict[str, Tensor]:
    """Every term, weighted, and their sum under ``loss``; ``objects`` and ``anchor_ids``
    (the scene's objects, the sentences' anchors) feed the relation scorer's terms."""
    rep = model.representation
    s = rep.slices
    pred = out.motion
    terms: dict[str, Tensor] = {
        "translation": masked_l1(pred[..., s.pelvis], motion[..., s.pelvis], mask),
        "orientation": masked_l1(pred[..., s.orientation], motion[..., s.orientation], mask),
        "pose": masked_l1(pred[..., s.pose], motion[..., s.pose], mask),
        "kl": kl_divergence(out.mu, out.log_var),
    }
    if markers is not None and weights.markers > 0:
        pelvis, rotations = rep.decode(pred)
        with torch.no_grad():
            true_pelvis, true_rotations = rep.decode(motion)
            true_markers = markers(betas, true_pelvis - rest_pelvis[:, None], true_rotations)
        terms["markers"] = masked_l1(markers(betas, pelvis - rest_pelvis[:, None], rotations),
                                     true_markers, mask)
    cond = out.condition
    if cond.target_centre is not None:
        terms["target"] = F.mse_loss(cond.target_centre, target_centre)
    if cond.action_logits is not None:
        terms["action"] = F.cross_entropy(cond.action_logits, action)
    if cond.grounding_logits is not None:
        labels = model.target_tokens(cond, target_id, target_centre)
        terms["grounding"] = -(labels * cond.grounding_logits.log_softmax(-1)).sum(-1).mean()
    if cond.object_logits is not None and out.target_object is not None:
        terms.update(object_terms(cond.object_logits, cond.category_logits,
                                  cond.anchor_logits, out.target_object, objects, anchor_ids))
    total = sum(getattr(weights, name) * value for name, value in terms.items())
    return {"loss": total, **terms}  # type: ignore[dict-item]


def object_terms(logits: Float[Tensor, "B O"], category_logits: Tensor | None,
                 anchor_logits: Tensor | None, target_object: Int[Tensor, " B"],
                 objects: ObjectBatch | None, anchor_ids: Int[Tensor, "B A"] | None
                 ) -> dict[str, Tensor]:
    """The object grounder's terms (unweighted; ``ObjectGrounding``'s logits): cross-entropy
    of the target over the objects (rows whose target is among them), and with a relation
    scorer (its category and anchor logits not None) the binary
    cross-entropy of its category head (is each object of the target's label? padded rows
    out) and the cross-entropy of its anchor head (the anchors share the target; rows
    without anchors out)."""
    terms: dict[str, Tensor] = {}
    found = target_object >= 0
    if not bool(found.any()):
        return terms
    terms["object_grounding"] = F.cross_entropy(logits[found], target_object[found])
    if objects is None:
        return terms
    if category_logits is not None:
        features = objects.label_features[found]
        target = features[torch.arange(len(features)), target_object[found]]
        same = (features == target[:, None]).all(-1)
        real = objects.mask[found]
        terms["object_category"] = F.binary_cross_entropy_with_logits(
            category_logits[found][real], same[real].float())
    if anchor_logits is not None and anchor_ids is not None:
        named = (objects.ids[:, :, None] == anchor_ids[:, None, :]) & (anchor_ids[:, None] >= 0)
        is_anchor = named.any(-1) & objects.mask
        rows = is_anchor.any(1)
        if bool(rows.any()):
            share = is_anchor[rows].float()
            share = share / share.sum(1, keepdim=True)
            log_p = anchor_logits[rows].log_softmax(-1)
            log_p = log_p.masked_fill(~objects.mask[rows], 0.0)
            terms["object_anchor"] = -(share * log_p).sum(-1).mean()
    return terms
