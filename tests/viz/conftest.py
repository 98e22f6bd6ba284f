"""Small scenes and motions for the viewer and render tests (low density, short clips)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from humanise.motion import Motion
from humanise.scene import procedural

FRAMES = 40


def sole_height(model) -> float:
    """Height that puts the rest pose's soles on the floor (z = 0)."""
    zeros = torch.zeros(1, 3, dtype=model.dtype)
    with torch.no_grad():
        out = model.forward(zeros, zeros, torch.zeros(1, 21, 3, dtype=model.dtype), lod="proxy")
    return -float(out.vertices[0, :, 2].min())


def walking_motion(model, frames: int = FRAMES, offset=(0.0, 0.0)) -> Motion:
    """The rest pose gliding 1 m along +x over ``frames`` frames, feet on the floor."""
    trans = np.zeros((frames, 3))
    trans[:, 0] = np.linspace(-0.5, 0.5, frames) + offset[0]
    trans[:, 1] = offset[1]
    trans[:, 2] = sole_height(model)
    return Motion(fps=30, trans=trans, global_orient=np.zeros((frames, 3)),
                  body_pose=np.zeros((frames, 21, 3)),
                  betas=model.default_betas(1)[0].numpy(), action="walk")


@pytest.fixture(scope="session")
def small_scene():
    return procedural(0, points_per_m2=300)


@pytest.fixture(scope="session")
def walk(anny_model) -> Motion:
    return walking_motion(anny_model)


@pytest.fixture(scope="module")
def generator(tiny_run):
    """The tiny trained run's generator (the Generate panel's tests)."""
    from humanise.viz.generate_panel import load_generator

    return load_generator(tiny_run)


@pytest.fixture(scope="module")
def room(tiny_dataset):
    """The tiny dataset's first room."""
    from humanise.scene import load

    return load(sorted((tiny_dataset / "scenes").glob("*.npz"))[0])
