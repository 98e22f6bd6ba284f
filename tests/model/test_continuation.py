"""Continuing from a pose and multi-step instructions (``humanise.model.continuation``,
``humanise.model.steps``): the blend's closed form, a generation that begins at the given
body, steps joined at a shared frame, the CLI and its one-line errors."""

from __future__ import annotations

import json

import numpy as np
import PIL.Image
import pytest
import torch

from humanise.cli.main import main
from humanise.errors import UserError
from humanise.geometry.rotations import axis_angle_to_matrix
from humanise.model.continuation import (
    BLEND_FRAMES,
    StartState,
    blend_into_start,
    parse_start_spec,
)
from humanise.model.generator import Generator
from humanise.model.steps import generate_steps
from humanise.motion import load_motions
from humanise.motion.io import save_motions
from humanise.scene import procedural


@pytest.fixture(scope="module")
def generator(continuing_run):
    return Generator.from_checkpoint(continuing_run)


@pytest.fixture(scope="module")
def room():
    return procedural(2, points_per_m2=300)


def test_the_blend_puts_the_first_frame_on_the_start_and_leaves_the_rest():
    g = torch.Generator().manual_seed(0)
    trans = torch.randn(2, 40, 3, generator=g)
    rotations = axis_angle_to_matrix(0.5 * torch.randn(2, 40, 22, 3, generator=g))
    start_trans = torch.randn(2, 3, generator=g)
    start_rotations = axis_angle_to_matrix(0.5 * torch.randn(2, 22, 3, generator=g))
    moved, turned = blend_into_start(trans, rotations, start_trans, start_rotations)
    torch.testing.assert_close(moved[:, 0], start_trans)
    torch.testing.assert_close(turned[:, 0], start_rotations, atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(moved[:, BLEND_FRAMES:], trans[:, BLEND_FRAMES:])
    torch.testing.assert_close(turned[:, BLEND_FRAMES:], rotations[:, BLEND_FRAMES:])
    # the shift fades monotonically
    offset = (moved - trans).norm(dim=-1)[0, :BLEND_FRAMES + 1]
    assert (offset[1:] <= offset[:-1] + 1e-6).all()
    # a motion that already starts there is not moved
    same, kept = blend_into_start(trans, rotations, trans[:, 0], rotations[:, 0])
    torch.testing.assert_close(same, trans)
    torch.testing.assert_close(kept, rotations, atol=1e-5, rtol=1e-5)


@pytest.mark.parametrize(("spec", "expected"), [
    ("walk.npz", ("walk.npz", -1)), ("walk.npz:12", ("walk.npz", 12)),
    ("walk.npz:-3", ("walk.npz", -3)), ("C:/x/walk.npz", ("C:/x/walk.npz", -1)),
    ("a:b.npz:0", ("a:b.npz", 0))])
def test_start_specs(spec, expected):
    path, frame = parse_start_spec(spec)
    assert (str(path), frame) == expected


@pytest.mark.parametrize("refine", [False, True])
def test_a_generation_begins_at_the_given_body(generator, room, refine):
    walk = generator.generate(room, "walk to the door", k=2, frames=20, seed=1, refine=False)
    start = StartState.from_motions(walk.motions, -1)
    out = generator.generate(room, "sit on the stool", k=2, frames=24, seed=2, start=start,
                             refine=refine)
    for before, after in zip(walk.motions, out.motions, strict=True):
        assert np.linalg.norm(after.trans[0] - before.trans[-1]) < 0.02  # target: 2 cm
        np.testing.assert_allclose(after.trans[0], before.trans[-1], atol=1e-4)
        np.testing.assert_allclose(after.body_pose[0], before.body_pose[-1], atol=1e-3)
    assert out.meta["started_from"]
    # one start for all samples
    one = StartState.from_motions(walk.motions[:1], 5)
    both = generator.generate(room, "sit on the stool", k=2, frames=24, start=one)
    for motion in both.motions:
        np.testing.assert_allclose(motion.trans[0], walk.motions[0].trans[5], atol=1e-4)


def test_two_steps_join_at_a_shared_frame(generator, room):
    text = "walk to the door, then sit on the stool"
    joined = generate_steps(generator, room, text, k=3, frames=20, seed=4, refine=False)
    first = generator.generate(room, "walk to the door", k=3, frames=20, seed=4, refine=False)
    second = generator.generate(room, "sit on the stool", k=3, frames=20, seed=5,
                                refine=False, start=StartState.from_motions(first.motions))
    assert [s.text for s in joined.steps] == ["walk to the door", "sit on the stool"]
    assert [(s.first_frame, s.last_frame) for s in joined.steps] == [(0, 19), (19, 38)]
    assert [s.seed for s in joined.steps] == [4, 5] and joined.text == text
    for i, motion in enumerate(joined.motions):
        assert motion.num_frames == 39
        np.testing.assert_allclose(motion.trans[:20], first.motions[i].trans, atol=1e-6)
        np.testing.assert_allclose(motion.trans[19:], second.motions[i].trans, atol=1e-6)
        np.testing.assert_allclose(motion.body_pose[19:], second.motions[i].body_pose,
                                   atol=1e-6)
    # one step is a plain generation
    plain = generate_steps(generator, room, "walk to the door", k=3, frames=20, seed=4,
                           refine=False)
    assert not plain.steps
    np.testing.assert_array_equal(plain.motions[0].trans, first.motions[0].trans)


def test_it_names_the_object_the_step_before_chose(generator, room):
    joined = generate_steps(generator, room, "walk to the door and then sit on it", k=2,
                            frames=12, refine=False)
    first, second = joined.steps
    assert first.target_object is not None
    assert second.text == f"sit on the {first.target_object.label}"
    assert joined.text == "walk to the door and then sit on it"


def test_the_cli_writes_the_steps(continuing_run, tmp_path, capsys):
    out = tmp_path / "steps.npz"
    assert main(["generate", "--checkpoint", str(continuing_run), "--scene", "procedural:2",
                 "--text", "walk to the door and then turn to the window", "-k", "2",
                 "--frames", "16", "--no-refine", "--out", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert [s["frames"] for s in summary["steps"]] == [[0, 15], [15, 30]]
    steps = json.loads(str(np.load(out)["steps_json"]))
    assert [s["text"] for s in steps] == ["walk to the door", "turn to the window"]
    assert all(m.num_frames == 31 for m in load_motions(out))
    # the render lists the steps: a strip of the file differs from one of the same motion
    # without them in the label's corner only
    from humanise.viz.sources import load_steps

    assert load_steps(out) == ((0, 15, "walk to the door"), (15, 30, "turn to the window"))
    plain = tmp_path / "plain.npz"
    save_motions(load_motions(out), plain)
    assert load_steps(plain) == ()
    images = []
    for motion, png in ((out, tmp_path / "steps.png"), (plain, tmp_path / "plain.png")):
        assert main(["render", "--scene", "procedural:2", "--motion", str(motion), "--strip",
                     "3", "--size", "160x120", "--out", str(png)]) == 0
        images.append(np.asarray(PIL.Image.open(png)).astype(int))
    changed = np.argwhere(np.abs(images[0] - images[1]).sum(-1) > 0)
    assert len(changed) and changed[:, 0].max() < 20  # the label's rows at the top
    # and a continuation from that file's frame 10, one per sample
    again = tmp_path / "again.npz"
    assert main(["generate", "--checkpoint", str(continuing_run), "--scene", "procedural:2",
                 "--text", "sit on the stool", "-k", "2", "--frames", "16",
                 "--start-from", f"{out}:10", "--out", str(again)]) == 0
    for before, after in zip(load_motions(out), load_motions(again), strict=True):
        np.testing.assert_allclose(after.trans[0], before.trans[10], atol=1e-4)


def test_a_model_without_start_states_refuses_a_start(tiny_run, room):
    generator = Generator.from_checkpoint(tiny_run)
    walk = generator.generate(room, "walk to the door", k=1, frames=10)
    with pytest.raises(UserError, match="not trained to continue from a pose"):
        generator.generate(room, "sit on the stool", k=1, frames=10,
                           start=StartState.from_motions(walk.motions))


@pytest.mark.parametrize(("extra", "message"), [
    (["--text", "walk to the door, then"], "step 2 of 2 in 'walk to the door, then' is empty"),
    (["--text", "sit on the stool", "--start-from", "{file}:40"], "frame 40 is out of range: "
     "its motion has 12 frames"),
    (["--text", "sit on the stool", "--start-from", "{file}:-13"], "frame -13 is out of range"),
    (["--text", "sit on the stool", "--start-from", "{file}", "-k", "3"],
     "holds 2 motions to start from, but 3 samples are asked for"),
    (["--text", "sit on the stool", "--start-from", "{missing}"], "missing.npz"),
])
def test_bad_input_is_one_line(continuing_run, generator, room, tmp_path, capsys, extra,
                               message):
    file = tmp_path / "two.npz"
    save_motions(generator.generate(room, "walk to the door", k=2, frames=12).motions, file)
    extra = [e.format(file=file, missing=tmp_path / "missing.npz") for e in extra]
    out = tmp_path / "out.npz"
    code = main(["generate", "--checkpoint", str(continuing_run), "--scene", "procedural:2",
                 "-k", "2", *extra, "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0], err
    assert not out.exists()
