"""Generation from a trained tiny run: k, T and the seed are respected, the file is a
K-sample motion file with the extras, the true-target baseline, and bad input."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from humanise.cli.main import main
from humanise.errors import UserError
from humanise.model.generator import Generator
from humanise.motion import load_motions
from humanise.scene import procedural


@pytest.fixture(scope="module")
def generator(tiny_run):
    return Generator.from_checkpoint(tiny_run)


@pytest.fixture(scope="module")
def room():
    return procedural(2, points_per_m2=300)


def test_k_frames_and_seed(generator, room):
    a = generator.generate(room, "sit on the stool", k=3, frames=45, seed=7)
    assert len(a.motions) == 3
    assert all(m.num_frames == 45 and m.trans.shape == (45, 3) for m in a.motions)
    assert a.target_centre.shape == (3,) and np.isfinite(a.target_centre).all()
    assert a.action in ("walk", "sit", "stand_up", "lie_down")
    assert sum(a.action_probabilities.values()) == pytest.approx(1.0, abs=1e-5)
    assert a.attention.shape == (room.num_points,) and (a.attention >= 0).all()
    same = generator.generate(room, "sit on the stool", k=3, frames=45, seed=7)
    for x, y in zip(a.motions, same.motions, strict=True):
        np.testing.assert_array_equal(x.trans, y.trans)
        np.testing.assert_array_equal(x.body_pose, y.body_pose)
    other = generator.generate(room, "sit on the stool", k=3, frames=45, seed=8)
    assert not np.allclose(a.motions[0].body_pose, other.motions[0].body_pose)
    # samples of one batch differ from each other (z differs)
    assert not np.allclose(a.motions[0].trans, a.motions[1].trans)


def test_the_true_target_baseline_uses_the_given_centre(tiny_dataset, tmp_path):
    from humanise.train import presets
    from humanise.train.loop import train

    config = presets.override(presets.get("tiny"), ["model.grounded=true",
                                                    "optim.max_steps=3"])
    train(tiny_dataset, tmp_path / "g", config, progress=False)
    generator = Generator.from_checkpoint(tmp_path / "g")
    room = procedural(2, points_per_m2=300)
    given = np.array([0.3, -0.2, 0.4])
    out = generator.generate(room, "walk to the sink", k=2, frames=20, target_centre=given)
    np.testing.assert_allclose(out.target_centre, given, atol=1e-6)
    predicted = generator.generate(room, "walk to the sink", k=2, frames=20)
    assert predicted.meta["grounded"] and not predicted.meta["given_target"]


def test_cli_writes_a_k_sample_motion_file(tiny_run, tmp_path, capsys):
    out = tmp_path / "gen.npz"
    assert main(["generate", "--checkpoint", str(tiny_run), "--scene", "procedural:14",
                 "--text", "lie down on the bed", "-k", "4", "--frames", "30", "--seed", "3",
                 "--out", str(out)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["k"] == 4
    motions = load_motions(out)
    assert len(motions) == 4 and motions[0].num_frames == 30
    arrays = np.load(out)
    assert str(arrays["text"]) == "lie down on the bed"
    assert arrays["target_centre"].shape == (3,)
    assert arrays["attention"].ndim == 1
    strip = tmp_path / "gen.png"  # render shows sample 2 with the attention overlay
    assert main(["render", "--scene", "procedural:14", "--motion", str(out), "--sample-index",
                 "2", "--attention", str(out), "--strip", "2", "--size", "96x72",
                 "--out", str(strip)]) == 0
    assert strip.stat().st_size > 0


def test_long_text_is_truncated_with_a_warning(generator, room, caplog):
    text = "walk to the sink " + " ".join(["slowly"] * 60)
    out = generator.generate(room, text, k=1, frames=10)
    assert len(out.motions) == 1
    assert any("truncated" in r.message for r in caplog.records)


@pytest.mark.parametrize("kwargs, message", [
    ({"text": "  "}, "empty text"),
    ({"k": 0}, "k = 0"),
    ({"frames": 1}, "frames = 1"),
])
def test_bad_generation_requests(generator, room, kwargs, message):
    args = {"text": "sit on the stool", **kwargs}
    with pytest.raises(UserError, match=message):
        generator.generate(room, **args)


def test_a_scene_without_points_is_refused(generator, room):
    empty = room.select(np.zeros(0, dtype=np.int64))
    with pytest.raises(UserError, match="no points"):
        generator.generate(empty, "sit on the stool")


def broken_copy(run, tmp_path, damage):
    copy = tmp_path / "broken"
    shutil.copytree(run, copy)
    damage(copy)
    return copy


def edit_json(name, change):
    def damage(run):
        path = run / name
        data = json.loads(path.read_text())
        change(data)
        path.write_text(json.dumps(data))
    return damage


@pytest.mark.parametrize("damage, message", [
    (lambda run: (run / "model.safetensors").unlink(), "weights are missing"),
    (lambda run: (run / "model.json").unlink(), "no checkpoint here"),
    (edit_json("model.json", lambda d: d.update(format="other")), "not a humanise checkpoint"),
    (edit_json("model.json", lambda d: d.update(version=99)), "checkpoint version 99"),
    (edit_json("model.json", lambda d: d["config"].update(version=7)), "config version 7"),
    (lambda run: (run / "model.safetensors").write_bytes(b"x" * 64), "do not match"),
    (edit_json("model.json", lambda d: d["config"]["model"].update(width=7)),
     "model.width = 7 is not divisible by model.heads"),
    (edit_json("model.json", lambda d: d["config"]["model"].update(latent=0)),
     "model.latent = 0: expected a positive integer"),
])
def test_bad_checkpoints_get_one_line(tiny_run, tmp_path, capsys, damage, message):
    run = broken_copy(tiny_run, tmp_path, damage)
    status = main(["generate", "--checkpoint", str(run), "--scene", "procedural:1",
                   "--text", "sit on the stool", "--out", str(tmp_path / "g.npz")])
    err = capsys.readouterr().err.strip()
    assert status == 2 and message in err and len(err.splitlines()) == 1
    assert not (tmp_path / "g.npz").exists()


def test_text_that_is_not_utf8_gets_one_line(tiny_run, tmp_path, capsys):
    # Python hands non-UTF-8 command-line bytes over as lone surrogates (surrogateescape)
    not_utf8 = b"sit on the \xff stool".decode("utf-8", "surrogateescape")
    status = main(["generate", "--checkpoint", str(tiny_run), "--scene", "procedural:2",
                   "--text", not_utf8, "--out", str(tmp_path / "g.npz")])
    err = capsys.readouterr().err.strip()
    assert status == 2 and "not valid UTF-8" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "g.npz").exists()


def test_a_sentence_that_names_nothing_in_the_room_is_refused(tiny_run, tmp_path, capsys):
    out = tmp_path / "g.npz"
    status = main(["generate", "--checkpoint", str(tiny_run), "--scene", "procedural:2",
                   "--text", "sit on the piano", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert status == 2 and len(err.splitlines()) == 1
    assert "names nothing" in err and "stool" in err and not out.exists()
    assert main(["generate", "--checkpoint", str(tiny_run), "--scene", "procedural:2",
                 "--text", "sit on the piano", "--anyway", "--no-refine", "-k", "1",
                 "--frames", "10", "--out", str(out)]) == 0
    assert json.loads(capsys.readouterr().out)["refined"] is False and out.exists()
