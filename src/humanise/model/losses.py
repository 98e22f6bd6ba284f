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
              weights: LossConfig, markers: MarkersFn | None) -> dict[str, Tensor]:
    """Every term, weighted, and their sum under ``loss``."""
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
        found = out.target_object >= 0
        if bool(found.any()):
            terms["object_grounding"] = F.cross_entropy(cond.object_logits[found],
                                                        out.target_object[found])
    total = sum(getattr(weights, name) * value for name, value in terms.items())
    return {"loss": total, **terms}  # type: ignore[dict-item]
