"""The names at the top of the package: each resolves, has a docstring and works."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import humanise


def test_import_is_light():
    # the public API resolves lazily: importing the package loads neither torch nor anny
    code = "import sys, humanise; print('torch' in sys.modules, 'anny' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.split() == ["False", "False"]


@pytest.mark.parametrize("name", [n for n in humanise.__all__ if n != "__version__"])
def test_each_name_resolves_with_a_docstring(name):
    value = getattr(humanise, name)
    assert value.__doc__ and len(value.__doc__.strip()) > 20
    assert name in dir(humanise)


def test_unknown_name():
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        humanise.nope  # noqa: B018


def test_load_scene_and_motions_round_trip(tmp_path):
    scene = humanise.load_scene("procedural:3")
    assert isinstance(scene, humanise.Scene) and scene.num_points > 1000
    assert scene.scene_id == humanise.load_scene("procedural:3").scene_id
    from humanise.synth.actions import procedural

    clips = [procedural("walk", seed) for seed in (0, 1)]
    frames = min(c.num_frames for c in clips)
    clips = [c.slice(0, frames) for c in clips]
    path = humanise.save_motions(clips, tmp_path / "two.npz")
    back = humanise.load_motions(path)
    assert len(back) == 2
    np.testing.assert_allclose(back[1].trans, clips[1].trans, atol=1e-6)
    np.testing.assert_allclose(humanise.load_motion(path, 1).trans, clips[1].trans,
                               atol=1e-6)


def test_open_dataset(tiny_dataset):
    dataset = humanise.open_dataset(tiny_dataset)
    assert len(dataset) > 0
    record = dataset[0]
    assert isinstance(record.motion, humanise.Motion) and record.text
