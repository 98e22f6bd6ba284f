"""``humanise motion``: make, library, import, info and their errors, as a user runs them."""

from __future__ import annotations

import json

import numpy as np

from humanise.motion import load_motion
from tests.cli.test_cli import run


def test_make_then_info(tmp_path):
    out = tmp_path / "sit.npz"
    result = run("motion", "make", "--action", "sit", "--seed", "4", "--style",
                 "seat_height_m=0.5", "--out", str(out))
    assert result.returncode == 0, result.stderr
    motion = load_motion(out)
    assert motion.action == "sit" and motion.source["style"]["seat_height_m"] == 0.5
    info = run("motion", "info", str(out), "--json")
    assert info.returncode == 0, info.stderr
    stats = json.loads(info.stdout)
    assert set(stats) >= {"fps", "frames", "duration_s", "action", "pelvis_height_m",
                          "displacement_m", "foot_skating_m", "min_foot_height_m"}
    assert stats["frames"] == motion.num_frames and stats["action"] == "sit"
    assert stats["duration_s"] == round((motion.num_frames - 1) / 30.0, 4)


def test_library_writes_every_action_and_resumes(tmp_path):
    folder = tmp_path / "library"
    result = run("motion", "make", "--library", "2", "--out", str(folder))
    assert result.returncode == 0, result.stderr
    from humanise.synth.actions import names

    written = sorted(p.name for p in folder.glob("*.npz"))
    assert written == sorted(f"{a}_{s:05d}.npz" for a in names() for s in (0, 1))
    before = (folder / "walk_00001.npz").stat().st_mtime_ns
    (folder / "sit_00000.npz").unlink()
    again = run("motion", "make", "--library", "2", "--out", str(folder))
    assert "wrote 1 clips" in again.stdout
    assert f"{2 * len(names()) - 1} already there" in again.stdout
    assert (folder / "walk_00001.npz").stat().st_mtime_ns == before
    # the rewritten clip is the same clip: seeds make the library reproducible
    rewritten = load_motion(folder / "sit_00000.npz")
    from humanise.synth.actions import procedural

    np.testing.assert_allclose(rewritten.trans, procedural("sit", 0).trans, atol=1e-6)


def test_import_real_bvh(tmp_path, realdata):
    out = tmp_path / "cmu.npz"
    result = run("motion", "import", str(realdata / "cmu" / "131_02.bvh"), "--action", "walk",
                 "--out", str(out))
    assert result.returncode == 0, result.stderr
    stats = json.loads(run("motion", "info", str(out), "--json").stdout)
    assert stats["fps"] == 30.0 and stats["action"] == "walk"
    assert 0.8 <= stats["pelvis_height_m"] <= 1.1


def test_bad_input_is_one_line_exit_2_nothing_written(tmp_path):
    truncated = tmp_path / "bad.bvh"
    truncated.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n")
    cases = [
        (("motion", "import", str(truncated), "--out", str(tmp_path / "a.npz")), "bad.bvh"),
        (("motion", "import", str(tmp_path / "none.bvh"), "--out", str(tmp_path / "b.npz")),
         "no such file"),
        (("motion", "make", "--action", "sit", "--style", "colour=3", "--out",
          str(tmp_path / "c.npz")), "unknown style parameters: colour"),
        (("motion", "make", "--out", str(tmp_path / "d.npz")), "needs --action"),
        (("motion", "info", str(tmp_path / "none.npz")), "no such file"),
    ]
    for args, message in cases:
        result = run(*args)
        assert result.returncode == 2, (args, result.stderr)
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and message in lines[0] and "Traceback" not in result.stderr
    assert not list(tmp_path.glob("*.npz"))
