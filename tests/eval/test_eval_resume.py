"""``humanise eval`` resumes: a real evaluation process killed (SIGKILL) part-way, run again
with the same command, writes the figures of an uninterrupted run; another command clears
the journal and says so."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

from humanise.cli.main import main

OPTIONS = ["--samples", "2", "--apd-samples", "2", "--plausibility-samples", "1",
           "--no-progress", "--split", "val", "--limit", "4", "--no-refine"]


def _without_timings(value):
    if isinstance(value, dict):
        return {k: _without_timings(v) for k, v in value.items()
                if k not in ("seconds", "workers")}
    if isinstance(value, list):
        return [_without_timings(v) for v in value]
    return value


def _argv(run, data, out, *extra: str) -> list[str]:
    return ["eval", "--checkpoint", str(run), "--data", str(data), *OPTIONS, *extra,
            "--out", str(out)]


def test_a_killed_evaluation_resumes_to_the_same_figures(scored_run, tiny_dataset, tmp_path,
                                                         capsys):
    straight = tmp_path / "straight.json"
    assert main(_argv(scored_run, tiny_dataset, straight)) == 0
    resumed = tmp_path / "resumed.json"
    journal = resumed.with_suffix(".journal")
    process = subprocess.Popen([sys.executable, "-m", "humanise.cli.main",
                                *_argv(scored_run, tiny_dataset, resumed)],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 300
    while not list(journal.glob("model0/*.npz")):
        assert process.poll() is None and time.monotonic() < deadline, "no case journalled"
        time.sleep(0.05)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    assert not resumed.exists()
    assert main(_argv(scored_run, tiny_dataset, resumed)) == 0
    assert _without_timings(json.loads(resumed.read_text())) == _without_timings(
        {**json.loads(straight.read_text())})
    assert not journal.exists()  # gone once the report is written


def test_another_command_starts_afresh_and_says_so(scored_run, tiny_dataset, tmp_path,
                                                   capsys):
    from humanise.eval.journal import Journal

    out = tmp_path / "e.json"
    Journal(out.with_suffix(".journal"), {"another": "command"}).add(
        "model0", {"bogus case": {"goal_distance_m": 99.0}}, {})
    assert main(_argv(scored_run, tiny_dataset, out)) == 0
    assert "written by another command; starting afresh" in capsys.readouterr().err
    report = json.loads(out.read_text())
    assert "bogus case" not in report["models"][0]["per_case"]
