"""Write failures are run errors, not bad inputs: on a real small filesystem (a tmpfs, which
the tests mount as root; they skip, saying so, where they cannot), a full disk stops every
writing command with one line naming the file, the cause and what to do, leaves nothing
half-written, and a synthesis neither lists the failures as bad inputs nor marks its
manifest complete; after space is freed the same command finishes the dataset."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from humanise.cli.main import main
from tests.robustness.harness import Case, check_all
from tests.robustness.test_cli_corpus import _command, _writing_commands

NO_SPACE = "no space left on device"


@pytest.fixture
def disk(tmp_path):
    """A mounted tmpfs and a function that resizes it (MiB)."""
    mount = tmp_path / "disk"
    mount.mkdir()
    made = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=6m", "tmpfs", str(mount)],
                          capture_output=True, text=True)
    if made.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here ({made.stderr.strip() or 'not root'})")

    def resize(mib: int) -> None:
        subprocess.run(["mount", "-o", f"remount,size={mib}m", str(mount)], check=True)

    try:
        yield mount, resize
    finally:
        subprocess.run(["umount", "-l", str(mount)], check=False)


def _fill(folder: Path, leave: int = 0) -> None:
    """Fill the filesystem of ``folder`` to within ``leave`` bytes."""
    import os

    free = os.statvfs(folder).f_bavail * os.statvfs(folder).f_frsize
    with open(folder / "filler", "wb") as f:
        f.truncate(0)
        f.write(b"\0" * max(free - leave, 0))


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


def test_synthesis_on_a_full_disk_stops_and_resumes_after_space_is_freed(disk, capsys):
    mount, resize = disk
    out = mount / "ds"
    argv = ["synth", "--scenes", "procedural:4", "--motions", "procedural:2", "--seed", "1",
            "--workers", "1", "--out", str(out)]
    resize(1)
    status = main(argv)
    line = _one_line(capsys.readouterr().err)
    assert status == 2 and NO_SPACE in line and "run the same command again" in line
    manifest = out / "manifest.json"
    if manifest.exists():  # written before the space ran out: not complete, no bad inputs
        written = json.loads(manifest.read_text())
        assert written["complete"] is False and written["bad_inputs"] == []
    assert not list(mount.rglob(".*.tmp*")), "a temporary file was left behind"
    resize(200)
    assert main(argv) == 0
    capsys.readouterr()
    written = json.loads(manifest.read_text())
    assert written["complete"] is True and written["bad_inputs"] == []
    assert sum(written["accepted"].values()) > 0


def _model_commands(bases, out: Path, scratch: Path) -> list[tuple[str, list[str]]]:
    """The commands that write what a model makes (with the shipped checkpoint)."""
    from humanise.model import shipped

    if not shipped.available():
        return []
    return [
        ("generate", ["generate", "--scene", str(bases.scene), "--text", "walk to the desk",
                      "--anyway", "-k", "1", "--frames", "20", "--out", str(out / "g.npz")]),
        ("export", ["export", str(bases.motion), "--out", str(out / "m.glb")]),
        ("eval", ["eval", "--checkpoint", str(shipped.FOLDER), "--cases",
                  str(_one_case(bases, scratch)), "--scene", str(bases.scene),
                  "--samples", "1", "--apd-samples", "1", "--plausibility-samples", "1",
                  "--no-refine", "--no-progress", "--out", str(out / "e.json")]),
    ]


def _one_case(bases, folder: Path) -> Path:
    from tests.robustness.test_newer_inputs import _base_cases

    path = folder / "one_case.json"
    path.write_text(json.dumps(_base_cases(bases.scene)))
    return path


def test_every_writing_command_on_a_full_disk_is_one_line(disk, bases, capsys, tmp_path):
    mount, _ = disk
    _fill(mount)
    cases = []
    for name, _, kind in _writing_commands(bases, ""):
        target = mount / ("out" if kind == "folder" else f"out{kind}")
        cases.append(Case("full disk", name, _command(bases, name, str(target)), NO_SPACE,
                          must_reject=True, outputs=mount / "out"))
    for name, argv in _model_commands(bases, mount / "out", tmp_path):
        cases.append(Case("full disk", name, argv, NO_SPACE, must_reject=True,
                          outputs=mount / "out"))
    check_all(cases, capsys)
    assert [p.name for p in mount.rglob("*") if p.is_file()] == ["filler"]


def test_training_on_a_full_disk_keeps_the_last_checkpoint(disk, tiny_dataset, capsys):
    from humanise.data import checkpoint

    mount, _ = disk
    run = mount / "run"
    tiny = ["--preset", "tiny", "--no-progress"]
    assert main(["train", "--data", str(tiny_dataset), "--out", str(run), *tiny,
                 "--max-steps", "2"]) == 0
    capsys.readouterr()
    _fill(mount, leave=4096)
    status = main(["train", "--data", str(tiny_dataset), "--out", str(run), "--resume",
                   *tiny])
    errors = [line for line in capsys.readouterr().err.splitlines() if "error:" in line]
    assert status == 2 and len(errors) == 1 and NO_SPACE in errors[0]
    _, meta = checkpoint.load(run / "last", kind="resume")  # the last good one loads
    assert meta["state"]["step"] == 2
