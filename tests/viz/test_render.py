"""Offline renders: frame counts, visible bodies, strips, attention colours, bad input."""

from __future__ import annotations

import dataclasses

import imageio.v3 as iio
import numpy as np
import pytest

from humanise.errors import UserError
from humanise.scene.specs import load_scene_spec
from humanise.synth.actions import anchor_frame
from humanise.viz.render import (
    MotionRenderer,
    RenderOptions,
    check_output,
    parse_size,
    render_to_file,
)
from humanise.viz.sources import load_weights

SMALL = RenderOptions(width=160, height=120, lod="proxy")


@pytest.fixture(scope="module")
def renderer(small_scene, walk, anny_model):
    return MotionRenderer(small_scene, walk, anny_model, SMALL)


def _changed(a: np.ndarray, b: np.ndarray) -> int:
    return int((np.abs(a.astype(int) - b.astype(int)).sum(-1) > 30).sum())


def test_the_body_is_visible_and_moves(renderer):
    with_body = renderer.frame(0)
    without = renderer.frame(0, with_body=False)
    assert with_body.shape == (120, 160, 3) and with_body.dtype == np.uint8
    assert with_body.std() > 20  # a scene, not a blank image
    assert _changed(with_body, without) > 200  # the body covers a few hundred pixels
    # The body glides 1 m: the last frame differs from the first where the body is.
    assert _changed(renderer.frame(renderer.num_frames - 1), with_body) > 200


def test_the_body_stands_in_the_middle_of_the_side_view(renderer):
    body_pixels = np.argwhere(np.abs(renderer.frame(20).astype(int)
                                     - renderer.frame(20, with_body=False).astype(int))
                              .sum(-1) > 30)
    rows, cols = body_pixels[:, 0], body_pixels[:, 1]
    assert 40 < cols.mean() < 120  # near the centre of a 160-px-wide image
    assert rows.max() - rows.min() > 40  # standing: tall in the picture


def test_gif_has_one_frame_per_motion_frame(tmp_path, small_scene, walk, anny_model):
    out = render_to_file(small_scene, walk, anny_model, tmp_path / "walk.gif", SMALL)
    frames = iio.imread(out, index=None)
    assert frames.shape[:3] == (walk.num_frames, 120, 160)
    assert frames.std() > 20
    assert [p.name for p in tmp_path.iterdir()] == ["walk.gif"]  # no temporary left


def test_mp4_at_a_lower_fps_resamples_the_motion(tmp_path, small_scene, walk, anny_model):
    out = render_to_file(small_scene, walk, anny_model, tmp_path / "walk.mp4", SMALL, fps=15)
    frames = iio.imread(out, index=None, plugin="FFMPEG")
    # 40 frames at 30 fps last 1.3 s: at 15 fps that is frames 0..19.
    assert len(frames) == 20
    assert frames.shape[1:3] == (120, 160)
    meta = iio.immeta(out, plugin="FFMPEG")
    assert meta["fps"] == pytest.approx(15.0)


def test_strip_png_has_the_size_and_several_poses(tmp_path, small_scene, walk, anny_model,
                                                  renderer):
    out = render_to_file(small_scene, walk, anny_model, tmp_path / "strip.png", SMALL, strip=5)
    strip = iio.imread(out)
    assert strip.shape == (120, 160, 3)
    background = renderer.frame(0, with_body=False)
    one_pose = _changed(renderer.frame(0), background)
    # Five poses spread over 1 m cover much more of the picture than one.
    assert _changed(strip, background) > 2.5 * one_pose


def test_single_png_shows_the_anchor_frame(tmp_path, small_scene, walk, anny_model, renderer):
    out = render_to_file(small_scene, walk, anny_model, tmp_path / "still.png",
                         dataclasses.replace(SMALL, time_label=False))
    still = iio.imread(out)
    renderer_no_label = MotionRenderer(small_scene, walk, anny_model,
                                       dataclasses.replace(SMALL, time_label=False))
    assert np.array_equal(still, renderer_no_label.frame(anchor_frame(walk)))


def test_attention_weights_colour_the_points(small_scene, walk, anny_model, renderer):
    weights = small_scene.points[:, 0] - small_scene.points[:, 0].min()  # a ramp along x
    attended = MotionRenderer(small_scene, walk, anny_model, SMALL, weights=weights)
    image, plain = attended.frame(0, with_body=False), renderer.frame(0, with_body=False)
    assert _changed(image, plain) > 0.3 * image.shape[0] * image.shape[1]
    # The ramp runs from viridis purple (low x) to yellow (high x) in the top view.
    top = MotionRenderer(small_scene, walk, anny_model,
                         dataclasses.replace(SMALL, view="top", time_label=False),
                         weights=weights).frame(0, with_body=False).astype(int)
    row = top[60]
    left, right = row[row.sum(-1) < 700][:5].mean(0), row[row.sum(-1) < 700][-5:].mean(0)
    assert left[2] > left[1] and right[1] > right[2]  # purple-blue vs yellow-green


def test_top_view_sees_the_whole_room(small_scene, walk, anny_model):
    top = MotionRenderer(small_scene, walk, anny_model, dataclasses.replace(SMALL, view="top"))
    proj = top.camera.project(small_scene.points)
    assert (proj.uv >= 0).all() and (proj.uv[:, 0] <= 160).all() and (proj.uv[:, 1] <= 120).all()


def test_weights_file_errors_name_the_file(tmp_path):
    short = tmp_path / "short.npy"
    np.save(short, np.zeros(10))
    with pytest.raises(UserError, match="short.npy: 10 weights for a scene of 20 points"):
        load_weights(short, 20)
    with pytest.raises(UserError, match="no such file"):
        load_weights(tmp_path / "missing.npy", 20)
    with pytest.raises(UserError, match=r"must be a \.npy"):
        load_weights(tmp_path / "w.txt", 20)
    bad = tmp_path / "nan.npy"
    np.save(bad, np.full(20, np.nan))
    with pytest.raises(UserError, match="non-finite"):
        load_weights(bad, 20)
    assert load_weights(short, 10).shape == (10,)


def test_output_and_size_checks(tmp_path):
    assert parse_size("320x240") == (320, 240)
    for bad in ("320", "axb", "10x10", "320x240x2"):
        with pytest.raises(UserError, match="--size"):
            parse_size(bad)
    with pytest.raises(UserError, match="unknown output format"):
        check_output(tmp_path / "out.avi", None, 320, 240)
    with pytest.raises(UserError, match="give a .png"):
        check_output(tmp_path / "out.gif", 4, 320, 240)
    with pytest.raises(UserError, match="even width"):
        check_output(tmp_path / "out.mp4", None, 321, 240)
    assert check_output(tmp_path / "out.gif", None, 321, 240) == "video"
    assert check_output(tmp_path / "out.png", 3, 320, 240) == "image"


def test_scene_specs():
    scene = load_scene_spec("procedural:3", points_per_m2=100)
    assert scene.source == "procedural:3" and scene.num_points > 0
    for bad in ("procedural:x", "procedural:-1", "procedural:"):
        with pytest.raises(UserError, match="procedural:SEED"):
            load_scene_spec(bad)
    with pytest.raises(UserError, match="not found"):
        load_scene_spec("/nonexistent/scene.npz")


def test_render_errors_write_nothing(tmp_path, small_scene, walk, anny_model):
    with pytest.raises(UserError, match="out of range"):
        render_to_file(small_scene, walk, anny_model, tmp_path / "x.png", SMALL, frame=99)
    with pytest.raises(UserError, match="unknown output format"):
        render_to_file(small_scene, walk, anny_model, tmp_path / "x.jpg", SMALL)
    assert list(tmp_path.iterdir()) == []
