"""The core install's check (``make check-wheel``): run by the system Python with the path
of the wheel venv's ``humanise``. From an empty folder it generates with the shipped
checkpoint, in-betweens with the shipped nets from the generated motion's first frame to
its last, and `humanise view` stops in one line naming the 'viewer' extra."""

import os
import subprocess
import sys
import tempfile
from pathlib import Path

humanise = str(Path(sys.argv[1]).resolve())
env = {**os.environ, "HF_HUB_OFFLINE": "1"}
with tempfile.TemporaryDirectory() as folder:
    out = Path(folder) / "sit.npz"
    generate = subprocess.run([humanise, "generate", "--scene", "procedural:1007", "--text",
                               "sit on the bed", "-k", "2", "--frames", "40", "--out", str(out)],
                              cwd=folder, env=env, capture_output=True, text=True)
    assert generate.returncode == 0 and out.is_file(), generate.stderr[-3000:]
    between = Path(folder) / "between.npz"
    inbetween = subprocess.run([humanise, "inbetween", "--scene", "procedural:1007", "--start",
                                f"{out}:0", "--end", f"{out}:-1", "--frames", "40", "-k", "2",
                                # a generated sample may stand with its feet in the bed
                                "--anyway", "--out", str(between)],
                               cwd=folder, env=env, capture_output=True, text=True)
    assert inbetween.returncode == 0 and between.is_file(), inbetween.stderr[-3000:]
    view = subprocess.run([humanise, "view", "--scene", "procedural:1007"], cwd=folder,
                          env=env, capture_output=True, text=True, timeout=300)
    lines = view.stderr.strip().splitlines()
    assert view.returncode == 2 and len(lines) == 1, view.stderr[-3000:]
    assert "pip install 'humanise[viewer]'" in lines[0], lines
print("core install: generate and inbetween work, view names its extra")
