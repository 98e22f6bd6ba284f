"""In-betweening (issue #21, paper section 5.4): the motion between a given start body and a
given end body in a scene, route and poses.

```python
from humanise.inbetween import Inbetweener
from humanise.model.continuation import StartState
inbetweener = Inbetweener.from_checkpoint()            # the shipped nets
result = inbetweener.inbetween(scene, start, end, frames=60, k=5, seed=0)
result.save("between.npz")                             # render / view read it
```

The first frame is the start and the last the end by construction (both nets decode
residuals that vanish at the ends: ``humanise.inbetween.network``). A start or end body
that does not stand in this scene (off its floor, or inside its furniture: taken from
another scene, say) is refused in one line.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from humanise.data import checkpoint
from humanise.errors import UserError
from humanise.geometry.rotations import matrix_to_axis_angle
from humanise.inbetween.crops import grid_centre, request_of, to_start_frame, to_world
from humanise.inbetween.network import InbetweenNet
from humanise.inbetween.scene_grid import SceneRaster
from humanise.inbetween.standing import StandingPlace
from humanise.inbetween.train import KIND, InbetweenTrainConfig
from humanise.model.continuation import StartState
from humanise.motion.types import DEFAULT_FPS, Motion
from humanise.scene.types import Scene

MIN_FRAMES, MAX_FRAMES = 2, 600


@dataclass
class Inbetweening:
    """The k motions between the two bodies and how they were made (``meta``)."""

    motions: list[Motion]
    meta: dict[str, Any] = field(default_factory=dict)

    def save(self, path: str | Path) -> Path:
        from humanise.motion.io import save_motions

        return save_motions(self.motions, path,
                            {"inbetween_json": np.array(json.dumps(self.meta, sort_keys=True))})


class Inbetweener:
    """Trained RouteNet and PoseNet: ``from_checkpoint(run=None)`` (the shipped nets, or a
    ``humanise train-inbetween`` run folder), then ``inbetween(scene, start, end, frames,
    k, seed)`` for the motions between two bodies."""

    def __init__(self, net: InbetweenNet, meta: dict[str, Any], body_backend: str = "anny",
                 device: str = "cpu") -> None:
        from humanise import body

        self.net = net.eval()
        self.meta = meta
        self.body = body.load(body_backend, device=device)
        self._scene: tuple[int, SceneRaster, StandingPlace] | None = None

    @classmethod
    def from_checkpoint(cls, run: str | Path | None = None, device: str = "cpu"
                        ) -> Inbetweener:
        """The nets of a ``train-inbetween`` run folder; without one, the shipped nets."""
        from humanise.inbetween import shipped

        run = shipped.FOLDER if run is None else Path(run)
        stem = run / "model" if run.is_dir() else run.with_suffix("")
        tensors, meta = checkpoint.load(stem, kind=KIND)
        try:
            config = InbetweenTrainConfig.from_dict(meta["config"]).model
            net = InbetweenNet(config)
        except (KeyError, TypeError, ValueError) as err:
            raise UserError(f"checkpoint config: {err}", stem.with_suffix(".json")) from None
        missing, unexpected = net.load_state_dict(
            {k: v.float() for k, v in tensors.items()}, strict=False)
        if missing or unexpected:
            raise UserError(f"weights do not fit the nets ({len(missing)} missing, "
                            f"{len(unexpected)} unexpected tensors)",
                            stem.with_suffix(".safetensors"))
        return cls(net.to(device), meta, device=device)

    def inbetween(self, scene: Scene, start: StartState, end: StartState, frames: int = 60,
                  k: int = 1, seed: int = 0, *, start_where: str | Path = "start",
                  end_where: str | Path = "end", check: bool = True, mean: bool = False,
                  avoid: bool = True) -> Inbetweening:
        """``k`` motions of ``frames`` frames from ``start`` to ``end`` (each one body, or
        one per sample), codes drawn with ``seed`` (``mean``: the mean codes, the most
        likely motion); ``avoid``: each route moved clear of the furniture before its
        poses are decoded (``humanise.inbetween.avoid``); ``*_where`` name the bodies in
        the one-line errors."""
        if not MIN_FRAMES <= frames <= MAX_FRAMES:
            raise UserError(f"frames must be {MIN_FRAMES} to {MAX_FRAMES}, got {frames}")
        if k < 1:
            raise UserError(f"k must be 1 or more, got {k}")
        start, end = start.for_samples(k, start_where), end.for_samples(k, end_where)
        if start.body_backend != end.body_backend or start.body_backend != self.body.backend:
            raise UserError(f"the start ({start.body_backend}) and the end "
                            f"({end.body_backend}) must be bodies of {self.body.backend}",
                            end_where)
        raster = self._prepared(scene)[0]
        rest = self._rest_pelvis(start.betas)
        pelvis = torch.as_tensor(np.stack([start.trans, end.trans], 1) + rest,
                                 dtype=torch.float32)
        rotations = torch.stack([start.rotations(), end.rotations()], 1)
        if check:
            for state, where in ((start, start_where), (end, end_where)):
                self.check_in_scene(scene, state, where)
        with torch.no_grad():
            ends = to_start_frame(pelvis, rotations, torch.full((k,), raster.floor_z),
                                  torch.zeros(k, 22, 3))
            centre = grid_centre(ends.pelvis[:, 0], ends.pelvis[:, -1])
            grid = raster.grids(ends.origin[:, :2].numpy(), ends.yaw.numpy(), centre.numpy())
            request = request_of(ends, grid, frames)
            codes = self.net.codes(k, None if mean else torch.Generator().manual_seed(seed))
            condition, local = self.net.encode_condition(request)
            route, heading = self.net.route(self.net.route_inputs(request, condition, local),
                                            codes[0])
        avoided: dict[str, float] = {}
        if avoid:
            route, heading, avoided = self._avoid(route, heading, raster, ends.origin, ends.yaw)
        with torch.no_grad():
            poses = self.net.poses(
                self.net.pose_inputs(request, condition, local, route, heading), codes[1])
            world_pelvis, world_rotations = to_world(route, heading, poses, ends.origin,
                                                     ends.yaw)
            rotvec = matrix_to_axis_angle(world_rotations).numpy()
        trans = world_pelvis.numpy() - rest
        meta = {"frames": frames, "k": k, "seed": seed, "mean_codes": mean,
                "avoid": avoided if avoid else False,
                "scene_id": scene.scene_id,
                "checkpoint": self.meta.get("dataset"), "kind": "inbetween"}
        motions = [Motion(fps=DEFAULT_FPS, trans=trans[i], global_orient=rotvec[i, :, 0],
                          body_pose=rotvec[i, :, 1:], betas=start.betas,
                          body_backend=start.body_backend,
                          source={"inbetween": {"seed": seed, "sample": i}})
                   for i in range(k)]
        return Inbetweening(motions, meta)

    @staticmethod
    def _avoid(route: torch.Tensor, heading: torch.Tensor, raster: SceneRaster,
               origin: torch.Tensor, yaw: torch.Tensor
               ) -> tuple[torch.Tensor, torch.Tensor, dict[str, float]]:
        """The start frame's routes moved clear of the furniture (in the world, where the
        room's distance field is), and back."""
        from humanise.inbetween.avoid import avoid
        from humanise.inbetween.frames import rotation_z

        turn = rotation_z(yaw)
        world = route @ turn.transpose(-1, -2) + origin[:, None]
        with torch.enable_grad():
            moved, heading, report = avoid(world, heading, raster)
        return (moved - origin[:, None]) @ turn, heading, report

    def check_in_scene(self, scene: Scene, state: StartState, where: str | Path) -> None:
        """``UserError`` when a body of ``state`` stands off the scene's floor or inside
        its furniture (``StandingPlace``)."""
        place = self._prepared(scene)[1]
        with torch.no_grad():
            out = self.body.forward(
                torch.as_tensor(state.trans, dtype=self.body.dtype),
                torch.as_tensor(state.global_orient, dtype=self.body.dtype),
                torch.as_tensor(state.body_pose, dtype=self.body.dtype),
                torch.as_tensor(state.betas[None], dtype=self.body.dtype), lod="markers")
        for joints in out.joints.double().numpy():
            problem = place.problem(joints)
            if problem is not None:
                raise UserError(f"{problem}: is it from another scene?", where)

    def _prepared(self, scene: Scene) -> tuple[SceneRaster, StandingPlace]:
        """The scene's height map and its ``StandingPlace`` (cached for the last scene)."""
        if self._scene is None or self._scene[0] != id(scene):
            self._scene = (id(scene), SceneRaster.of(scene), StandingPlace(scene))
        return self._scene[1], self._scene[2]

    def _rest_pelvis(self, betas: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            rest = self.body.rest_joints(torch.as_tensor(betas[None], dtype=self.body.dtype))
        return rest[0, 0].double().numpy().astype(np.float32)
