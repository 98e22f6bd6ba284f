from __future__ import annotations

import numpy as np
import pytest
import torch

from humanise.body.smplx_backend import SmplxBody
from humanise.motion import Motion
from tests.body.smpl_fixture import write_smplx_fixture


@pytest.fixture(scope="session")
def smplx_fixture_model(tmp_path_factory):
    path = write_smplx_fixture(tmp_path_factory.mktemp("smplx") / "SMPLX_NEUTRAL.npz")
    return SmplxBody(model_path=path, dtype=torch.float64)


def random_motion(rng: np.random.Generator, frames: int = 40, fps: float = 30.0,
                  action: str | None = "walk") -> Motion:
    return Motion(fps=fps, trans=rng.normal(size=(frames, 3)),
                  global_orient=rng.normal(scale=0.5, size=(frames, 3)),
                  body_pose=rng.normal(scale=0.3, size=(frames, 21, 3)),
                  betas=rng.uniform(size=6), action=action, source={"seed": 1})
