"""``humanise render`` and ``humanise view`` as a user types them."""

from __future__ import annotations

import imageio.v3 as iio
import numpy as np
import pytest

from humanise.motion import save_motions
from humanise.scene import procedural, save_scene
from tests.cli.test_cli import run
from tests.viz.conftest import walking_motion


@pytest.fixture(scope="module")
def inputs(tmp_path_factory, anny_model):
    folder = tmp_path_factory.mktemp("viz_cli")
    scene = procedural(0, points_per_m2=300)
    save_scene(scene, folder / "scene.npz")
    motions = [walking_motion(anny_model, frames=24),
               walking_motion(anny_model, frames=24, offset=(0.0, 0.5))]
    save_motions(motions, folder / "two.npz")
    np.save(folder / "attention.npy", scene.points[:, 2].astype(np.float32))
    np.save(folder / "short.npy", np.zeros(7, dtype=np.float32))
    return folder


def _one_error_line(result, *words):
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    for word in words:
        assert word in lines[0], lines[0]


def test_render_gif_with_attention_and_a_sample_index(inputs, tmp_path):
    out = tmp_path / "clip.gif"
    result = run("render", "--scene", str(inputs / "scene.npz"), "--motion",
                 str(inputs / "two.npz"), "--sample-index", "1", "--out", str(out),
                 "--size", "96x72", "--attention", str(inputs / "attention.npy"))
    assert result.returncode == 0, result.stderr
    frames = iio.imread(out, index=None)
    assert frames.shape == (24, 72, 96, 3)
    assert frames.std() > 20


def test_render_strip_of_a_procedural_scene_from_the_top(tmp_path, inputs):
    out = tmp_path / "strip.png"
    result = run("render", "--scene", "procedural:1", "--motion", str(inputs / "two.npz"),
                 "--out", str(out), "--strip", "4", "--view", "top", "--size", "120x90")
    assert result.returncode == 0, result.stderr
    assert iio.imread(out).shape == (90, 120, 3)


@pytest.mark.parametrize(("case", "words"), [
    ("missing motion", ["nope.npz", "no such file"]),
    ("missing scene", ["missing_scene.npz", "not found"]),
    ("bad extension", ["clip.avi", "unknown output format"]),
    ("bad size", ["--size", "640by480"]),
    ("attention mismatch", ["short.npy", "7 weights"]),
    ("sample index", ["two.npz", "out of range"]),
])
def test_render_bad_input_is_one_line_and_writes_nothing(case, words, inputs, tmp_path):
    scene, motion = str(inputs / "scene.npz"), str(inputs / "two.npz")
    out = tmp_path / "clip.gif"
    extra: list[str] = []
    if case == "missing motion":
        motion = str(tmp_path / "nope.npz")
    elif case == "missing scene":
        scene = str(tmp_path / "missing_scene.npz")
    elif case == "bad extension":
        out = tmp_path / "clip.avi"
    elif case == "bad size":
        extra = ["--size", "640by480"]
    elif case == "attention mismatch":
        extra = ["--attention", str(inputs / "short.npy")]
    elif case == "sample index":
        extra = ["--sample-index", "5"]
    result = run("render", "--scene", scene, "--motion", motion, "--out", str(out), *extra)
    _one_error_line(result, *words)
    assert list(tmp_path.iterdir()) == []


def test_view_bad_input_is_one_line(tmp_path):
    _one_error_line(run("view", "--motion", str(tmp_path / "gone.npz")), "gone.npz",
                    "no such file")
    _one_error_line(run("view", "--data", str(tmp_path / "nodata")), "nodata", "not found")


def test_help_lists_view_and_render():
    result = run("--help")
    assert result.returncode == 0 and "view" in result.stdout and "render" in result.stdout
