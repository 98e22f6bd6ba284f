"""``humanise synth`` and ``humanise data report`` as a user runs them."""

from __future__ import annotations

import json

from humanise.data import open_dataset
from tests.cli.test_cli import run


def test_synth_then_report(tmp_path):
    out = tmp_path / "demo"
    result = run("synth", "--scenes", "procedural:2", "--motions", "procedural:1",
                 "--points-per-m2", "400", "--per-pair", "2", "--out", str(out))
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout.strip().splitlines()[-1])
    dataset = open_dataset(out)
    pairs = dataset.manifest["pairs"]
    assert summary["pairs"] == sum(len(clips) for clips in pairs.values()) > 10
    assert len(dataset) == sum(summary["accepted"].values()) > 0
    per_target: dict[tuple[str, str, int], int] = {}
    for record in dataset.metadata():
        # a fitted clip is aligned with the targets it was made for, up to 2 samples each
        assert record.target_object_id in pairs[record.scene_id][record.source_motion_id]
        key = (record.scene_id, record.source_motion_id, record.target_object_id)
        per_target[key] = per_target.get(key, 0) + 1
    assert max(per_target.values()) <= 2
    report = run("data", "report", str(out), "--json")
    assert report.returncode == 0, report.stderr
    stats = json.loads(report.stdout)
    assert stats["samples"] == len(dataset) and (out / "report" / "counts.png").exists()
    again = run("synth", "--scenes", "procedural:2", "--motions", "procedural:1",
                "--points-per-m2", "400", "--per-pair", "2", "--out", str(out))
    assert again.returncode == 0 and json.loads(again.stdout.strip().splitlines()[-1]) == summary


def test_bad_sources_are_one_line(tmp_path):
    for args, message in [
        (("synth", "--scenes", str(tmp_path / "none"), "--motions", "procedural:4", "--out",
          str(tmp_path / "x")), "neither a folder nor procedural:N"),
        (("synth", "--scenes", "procedural:1", "--motions", "procedural:4", "--per-pair", "0",
          "--out", str(tmp_path / "y")), "from 1 to 1000"),
        (("data", "report", str(tmp_path)), "no manifest.json"),
    ]:
        result = run(*args)
        assert result.returncode == 2, result.stderr
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and message in lines[0]
