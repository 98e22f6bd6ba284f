"""Training the in-betweening nets (``humanise train-inbetween``) on crops of a dataset.

Each step draws ``batch`` random windows (30 to 90 frames, one length per step), encodes
the true route and poses into their latent codes (the posteriors), decodes the route from
its code and the poses from theirs *on the true route* (PoseNet learns poses for a route,
as RouteNet's output will be at test time), and minimises

- route: pelvis L1 (m) + heading L1 (rad) / 2 + pelvis velocity L1 (m per frame) x 10,
- poses: 6D rotation L1 + joint positions by forward kinematics L1 (m) x 4 + joint
  velocity L1 (m per frame) x 10,
- ``kl_weight`` x the two codes' KL divergences from N(0, I).

A run folder holds ``model.*`` (best weights by the val loss: the val split's fixed
60-frame crops with the mean codes; the last weights when the data has no val split),
``last.*`` (weights, Adam's state and the step, for ``--resume``), ``config.json`` and
``metrics.jsonl``. ``init`` starts from another run's weights: how Table 3's fine-tuning
is done (``docs/results.md``).
"""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm import tqdm

from humanise.body.kinematics import forward_kinematics
from humanise.body.skeleton import PARENTS
from humanise.data import checkpoint
from humanise.errors import UserError
from humanise.inbetween.crops import ClipBank, Truth
from humanise.inbetween.frames import rotation_z, wrap
from humanise.inbetween.network import InbetweenConfig, InbetweenNet, Request
from humanise.io_utils import write_text_atomic
from humanise.train.optimizer_state import optimizer_tensors, restore_optimizer

KIND = "inbetween"
VAL_FRAMES = 60


@dataclass(frozen=True)
class InbetweenTrainConfig:
    steps: int = 4000
    batch: int = 32
    lr: float = 1e-3
    kl_weight: float = 1e-3
    seed: int = 0
    val_every: int = 250
    init: str | None = None
    train_splits: tuple[str, ...] = ("train",)
    val_splits: tuple[str, ...] = ("val",)
    model: InbetweenConfig = field(default_factory=InbetweenConfig)

    def as_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> InbetweenTrainConfig:
        values = dict(values)
        model = InbetweenConfig.from_dict(values.pop("model", {}))
        names = {f.name for f in dataclasses.fields(cls)} - {"model"}
        kept: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v
                                for k, v in values.items() if k in names}
        return cls(**kept, model=model)


PRESETS: dict[str, InbetweenTrainConfig] = {
    # the tests' size: seconds on a CPU
    "tiny": InbetweenTrainConfig(steps=40, batch=8, val_every=20, model=InbetweenConfig(
        hidden=32, layers=1, route_latent=4, pose_latent=8, scene_width=16, local_width=8)),
    # these 2-core machines: the shipped nets (32 minutes)
    "cpu": InbetweenTrainConfig(),
    # wider and deeper, for a GPU (the main model's paper preset's scale)
    "paper": InbetweenTrainConfig(steps=20000, batch=128, val_every=1000,
                                  model=InbetweenConfig(hidden=256, layers=4, route_latent=32,
                                                        pose_latent=64, scene_width=128,
                                                        local_width=64)),
}
"""Named starting points for ``humanise train-inbetween --preset`` (as for the main model's
presets); the command's ``--steps``, ``--batch`` and ``--lr`` change them."""


def joints_of(pelvis: torch.Tensor, heading: torch.Tensor, rotations: torch.Tensor,
              rest_joints: torch.Tensor) -> torch.Tensor:
    """``[B, T, 22, 3]`` joints in the start frame of a route and its poses."""
    batch, frames = pelvis.shape[:2]
    root = rotation_z(heading) @ rotations[:, :, 0]
    local = torch.cat([root[:, :, None], rotations[:, :, 1:]], 2)
    rest = rest_joints[:, None].expand(-1, frames, -1, -1)
    _, positions = forward_kinematics(PARENTS, local.reshape(batch * frames, 22, 3, 3),
                                      pelvis.reshape(-1, 3), rest.reshape(-1, 22, 3))
    return positions.reshape(batch, frames, 22, 3)


def losses(net: InbetweenNet, request: Request, truth: Truth, kl_weight: float,
           sample: bool = True) -> dict[str, torch.Tensor]:
    """The training terms (posterior codes; their means when ``sample`` is off)."""
    condition, local = net.encode_condition(request)
    # each net's inputs once: its posterior reads the same per-frame features
    route_inputs = net.route_inputs(request, condition, local)
    pose_inputs = net.pose_inputs(request, condition, local, truth.pelvis, truth.heading)
    route_mean, route_log_var = net.route_code(route_inputs, truth.pelvis, truth.heading)
    pose_mean, pose_log_var = net.pose_code(pose_inputs, truth.rotations)
    route_z, pose_z = route_mean, pose_mean
    if sample:
        route_z = route_mean + torch.randn_like(route_mean) * (0.5 * route_log_var).exp()
        pose_z = pose_mean + torch.randn_like(pose_mean) * (0.5 * pose_log_var).exp()
    pelvis, heading = net.route(route_inputs, route_z)
    rotations = net.poses(pose_inputs, pose_z)
    joints = joints_of(truth.pelvis, truth.heading, rotations, truth.rest_joints)
    true_joints = joints_of(truth.pelvis, truth.heading, truth.rotations, truth.rest_joints)
    terms = {
        "route": (pelvis - truth.pelvis).abs().mean()
        + 0.5 * wrap(heading - truth.heading).abs().mean()
        + 10 * (_step(pelvis) - _step(truth.pelvis)).abs().mean(),
        "pose": (rotations[..., :2] - truth.rotations[..., :2]).abs().mean()
        + 4 * (joints - true_joints).abs().mean()
        + 10 * (_step(joints) - _step(true_joints)).abs().mean(),
        "kl": _kl(route_mean, route_log_var) + _kl(pose_mean, pose_log_var),
    }
    terms["loss"] = terms["route"] + terms["pose"] + kl_weight * terms["kl"]
    return terms


def _step(x: torch.Tensor) -> torch.Tensor:
    return x[:, 1:] - x[:, :-1]


def _kl(mean: torch.Tensor, log_var: torch.Tensor) -> torch.Tensor:
    return 0.5 * (mean.pow(2) + log_var.exp() - 1 - log_var).sum(-1).mean()


@dataclass
class TrainSummary:
    steps: int
    best_val: float
    best_step: int
    seconds: float


def train(data: Path, out: Path, config: InbetweenTrainConfig, *, resume: bool = False,
          progress: bool = True) -> TrainSummary:
    """Train (or resume) the in-betweening nets on the crops of dataset ``data``."""
    data, out = Path(data), Path(out)
    config = _run_config(out, config, resume)
    train_bank = ClipBank.open(data, config.train_splits, progress=progress)
    try:
        val_bank: ClipBank | None = ClipBank.open(data, config.val_splits, progress=progress)
    except UserError:  # no val split: the last weights are the model
        val_bank = None
    torch.manual_seed(config.seed)
    net = InbetweenNet(config.model)
    optimizer = torch.optim.Adam(net.parameters(), lr=config.lr)
    state: dict[str, Any] = {"step": 0, "best_val": float("inf"), "best_step": -1}
    if resume:
        tensors, meta = checkpoint.load(out / "last", KIND)
        net.load_state_dict({k: v for k, v in tensors.items() if not k.startswith("optim.")})
        restore_optimizer(optimizer, tensors, meta["param_groups"])
        state = dict(meta["state"])
    elif config.init is not None:
        tensors, meta = checkpoint.load(Path(config.init) / "model", KIND)
        if InbetweenConfig.from_dict(meta["config"]["model"]) != config.model:
            raise UserError("init is a run of another model shape", Path(config.init))
        net.load_state_dict(tensors)
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "config.json", json.dumps(config.as_dict(), indent=1))
    val_crops = None if val_bank is None else val_bank.crops(
        val_bank.fixed(VAL_FRAMES, seed=0)[:256], VAL_FRAMES)
    started = time.perf_counter()
    bar = tqdm(total=config.steps, initial=state["step"], desc="train-inbetween",
               disable=not progress)
    metrics = (out / "metrics.jsonl").open("a")
    while state["step"] < config.steps:
        step = state["step"]
        rng = np.random.default_rng([config.seed, step])
        torch.manual_seed(config.seed * 1_000_003 + step)
        request, truth = train_bank.batch(rng, config.batch)
        # a quarter of the way down at the end: the last steps refine, not explore
        for group in optimizer.param_groups:
            group["lr"] = config.lr * (0.25 + 0.75 * 0.5 * (1 + np.cos(np.pi * step
                                                                       / config.steps)))
        terms = losses(net, request, truth, config.kl_weight)
        optimizer.zero_grad(set_to_none=True)
        terms["loss"].backward()
        torch.nn.utils.clip_grad_norm_(net.parameters(), 1.0)
        optimizer.step()
        state["step"] = step + 1
        bar.update(1)
        bar.set_postfix(loss=f"{terms['loss'].item():.3f}")
        done = state["step"] == config.steps
        if state["step"] % config.val_every == 0 or done:
            val = _validate(net, val_crops, config) if val_crops is not None else None
            row = {"step": state["step"], **{k: round(v.item(), 5) for k, v in terms.items()},
                   "val": val, "seconds": round(time.perf_counter() - started, 1)}
            metrics.write(json.dumps(row) + "\n")
            metrics.flush()
            if val is None or val < state["best_val"]:
                state["best_val"] = val if val is not None else float("nan")
                state["best_step"] = state["step"]
                checkpoint.save(out / "model", net.state_dict(), _meta(config, state, data))
            optim, groups = optimizer_tensors(optimizer)
            checkpoint.save(out / "last", {**net.state_dict(), **optim},
                            {**_meta(config, state, data), "param_groups": groups})
    bar.close()
    metrics.close()
    return TrainSummary(state["step"], state["best_val"], state["best_step"],
                        round(time.perf_counter() - started, 1))


@torch.no_grad()
def _validate(net: InbetweenNet, crops: tuple[Request, Truth], config: InbetweenTrainConfig
              ) -> float:
    """The val crops' loss with the mean codes, the KL left out (what a model is chosen by)."""
    net.eval()
    terms = losses(net, crops[0], crops[1], 0.0, sample=False)
    net.train()
    return round(float(terms["route"] + terms["pose"]), 5)


def _meta(config: InbetweenTrainConfig, state: dict[str, Any], data: Path) -> dict[str, Any]:
    return {"kind": KIND, "config": config.as_dict(), "state": dict(state),
            "dataset": str(data)}


def _run_config(out: Path, config: InbetweenTrainConfig, resume: bool
                ) -> InbetweenTrainConfig:
    return checkpoint.resumable_config(out, config, resume, _parse_config)


def _parse_config(values: Any) -> InbetweenTrainConfig:
    """A run's ``config.json``; a field of the wrong kind is a ``ValueError``."""
    try:
        return InbetweenTrainConfig.from_dict(values)
    except TypeError as err:
        raise ValueError(err) from None
