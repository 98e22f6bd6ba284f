"""The evaluation's journal: each case's figures, written as soon as they are computed, so
a killed ``humanise eval`` re-run with the same command continues where it stopped.

``OUT.journal/`` beside the report holds ``command.json`` (what identifies the command:
the runs and their weights' checksums, the cases' source, the options that change a
figure) and one ``ROW/<hash of the case id>.npz`` per computed case: its figures as JSON
and, when the recogniser scored it, its features. A case's figures depend on the case and
the seed alone, so a resumed evaluation writes the figures of an uninterrupted one. A
journal of another command is cleared, saying so; the journal is removed once the report
is written.
"""

from __future__ import annotations

import hashlib
import json
import logging
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from humanise.errors import UserError
from humanise.io_utils import read_npz, write_npz, write_text_atomic

log = logging.getLogger(__name__)

COMMAND_FILE = "command.json"


class Journal:
    """Per-row, per-case results of one evaluation command, in ``folder``."""

    def __init__(self, folder: Path, command: dict[str, Any]) -> None:
        self.folder = Path(folder)
        self.command = json.loads(json.dumps(command))  # as it reads back
        written = self.folder / COMMAND_FILE
        if written.is_file():
            try:
                same = json.loads(written.read_text()) == self.command
            except (OSError, ValueError, UnicodeDecodeError):
                same = False
            if not same:
                log.warning("%s: written by another command; starting afresh", self.folder)
                shutil.rmtree(self.folder)
        elif self.folder.exists():
            shutil.rmtree(self.folder)
        if not self.folder.exists():
            try:
                write_text_atomic(written, json.dumps(self.command, indent=1, sort_keys=True))
            except UserError:  # a full disk, say: leave no empty journal behind
                shutil.rmtree(self.folder, ignore_errors=True)
                raise

    def _path(self, row: str, case_id: str) -> Path:
        return self.folder / row / f"{hashlib.sha1(case_id.encode()).hexdigest()[:20]}.npz"

    def load(self, row: str) -> tuple[dict[str, dict[str, float]], dict[str, np.ndarray]]:
        """The figures and features of the cases of ``row`` computed so far (an unreadable
        entry, cut short by a kill, is computed again)."""
        figures: dict[str, dict[str, float]] = {}
        features: dict[str, np.ndarray] = {}
        for path in sorted((self.folder / row).glob("*.npz")):
            try:
                arrays = read_npz(path, "journal entry")
                case_id = str(arrays["case_id"])
                figures[case_id] = json.loads(str(arrays["figures_json"]))
            except Exception:  # noqa: BLE001 (a damaged entry is recomputed)
                log.debug("%s: unreadable journal entry, computing it again", path)
                continue
            if "features" in arrays:
                features[case_id] = arrays["features"]
        if figures:
            log.info("%s: %d cases of %s already evaluated", self.folder, len(figures), row)
        return figures, features

    def add(self, row: str, figures: dict[str, dict[str, float]],
            features: dict[str, np.ndarray]) -> None:
        for case_id, values in figures.items():
            arrays = {"case_id": np.array(case_id),
                      "figures_json": np.array(json.dumps(values, default=float))}
            if case_id in features:
                arrays["features"] = features[case_id]
            write_npz(self._path(row, case_id), arrays)

    def close(self) -> None:
        """Remove the journal (the report is written)."""
        shutil.rmtree(self.folder, ignore_errors=True)
