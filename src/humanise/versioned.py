"""Versioned JSON documents: every file the tools write carries ``format`` (what it is)
and ``version`` (its layout), and every reader checks both the same way, in one line
naming the file (``UserError``).

    doc = read_versioned(path, "humanise.eval_cases", 1, "cases file")
    check_versioned(header, FORMAT, VERSION, "prepared motion", path)  # already parsed
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from humanise.errors import UserError


def read_versioned(path: str | Path, format: str, version: int, what: str, *,
                   hint: str = "") -> dict[str, Any]:
    """The JSON object in ``path``, checked to be a ``format`` document of ``version``;
    ``what`` names it in the messages, ``hint`` says what to do about another version."""
    path = Path(path)
    if not path.is_file():
        raise UserError(f"no {what} here (missing file)", path)
    try:
        doc = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise UserError(f"unreadable {what} ({err})", path) from None
    return check_versioned(doc, format, version, what, path, hint=hint)


def check_versioned(doc: Any, format: str, version: int, what: str,
                    path: str | Path | None = None, *, hint: str = "") -> dict[str, Any]:
    """``doc`` itself when it is a dict whose ``format`` and ``version`` are these."""
    if not isinstance(doc, dict) or doc.get("format") != format:
        raise UserError(f"not a {what} (format is not {format!r})", path)
    if doc.get("version") != version:
        raise UserError(f"{what} version {doc.get('version')!r}; this humanise reads "
                        f"version {version}{': ' + hint if hint else ''}", path)
    return doc


def versioned(format: str, version: int, body: dict[str, Any]) -> dict[str, Any]:
    """``body`` with its ``format`` and ``version`` first."""
    return {"format": format, "version": version, **body}
