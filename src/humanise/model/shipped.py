"""The checkpoint shipped inside the package: ``humanise/checkpoints/default/``.

It is a run folder as ``humanise train`` and ``humanise train-recognizer`` write them, cut
to the four files that generation and evaluation read: ``model.safetensors`` +
``model.json`` (the motion model) and ``recognizer.safetensors`` + ``recognizer.json``
(the evaluation's action recogniser). ``path()`` is what ``Generator.from_checkpoint``,
``Recognizer.load`` and ``humanise eval --recognizer`` take; the folder's README says how
the files were made.

Half-precision weights need no cast here: ``Generator.from_checkpoint`` and
``Recognizer.load`` build their networks in float32 and ``load_state_dict`` copies each
stored tensor into its float32 parameter (``Tensor.copy_`` converts the dtype), so a
float16 file loads as float32 (tested in ``tests/cli/test_demo.py``). The CRC-32 in each
JSON is of the stored file, whatever its dtype.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from humanise.errors import UserError
from humanise.versioned import read_versioned

FOLDER = Path(__file__).resolve().parents[1] / "checkpoints" / "default"
"""Where the shipped checkpoint lives in this install (tests point it elsewhere)."""

FILES: tuple[str, ...] = ("model.safetensors", "model.json", "recognizer.safetensors",
                          "recognizer.json")
MISSING = "no shipped checkpoint in this install: pass --checkpoint RUN"


def missing_files() -> list[str]:
    """The files of ``FILES`` that the shipped folder lacks (all of them when it is absent)."""
    return [name for name in FILES if not (FOLDER / name).is_file()]


def available() -> bool:
    """Whether this install holds the whole shipped checkpoint."""
    return not missing_files()


def path() -> Path:
    """The shipped checkpoint's folder: a run folder for ``Generator.from_checkpoint`` and
    ``Recognizer.load``. ``UserError`` when any of its files is absent."""
    if missing_files():
        raise UserError(MISSING)
    return FOLDER


def info() -> dict[str, Any]:
    """A short description of the shipped model from its ``model.json``: preset-level
    sizes, the training step, the dataset it was trained on (as recorded)."""
    from humanise.data import checkpoint

    meta = read_versioned(path() / "model.json", checkpoint.FORMAT, checkpoint.VERSION,
                          "shipped checkpoint")
    model = meta.get("config", {}).get("model", {})
    state = meta.get("state", {})
    return {"folder": str(FOLDER), "step": state.get("best_step"),
            "val_loss": state.get("best_val"), "grounded": model.get("grounded"),
            "width": model.get("width"), "latent": model.get("latent"),
            "scene_points": model.get("scene", {}).get("num_points"),
            "actions": model.get("actions")}


def export(run: str | Path, recognizer: str | Path, out: str | Path = FOLDER,
           half: bool = True) -> Path:
    """Write a run's best weights (``RUN/model.*``) and a recogniser (``DIR/recognizer.*``)
    into ``out`` as the shipped checkpoint, floating tensors cast to float16 when ``half``
    (the JSONs say so under ``shipped``); returns ``out``."""
    out = Path(out)
    copy_checkpoint(Path(run) / "model", out / "model", "model", half)
    copy_checkpoint(Path(recognizer) / "recognizer", out / "recognizer", "recognizer", half)
    return out


def copy_checkpoint(source: Path, target: Path, kind: str, half: bool = True) -> None:
    """The checkpoint ``source`` written as ``target`` to ship: floating tensors in float16
    when ``half``, its JSON saying where it came from under ``shipped``."""
    from humanise.data.checkpoint import load, save

    tensors, meta = load(source, kind=kind)
    if half:
        tensors = {k: v.half() if v.is_floating_point() else v for k, v in tensors.items()}
    meta = {k: v for k, v in meta.items() if k not in ("format", "version", "weights_crc32")}
    meta["shipped"] = {"from": str(source), "dtype": "float16" if half else "as saved"}
    save(target, tensors, meta, keep_previous=False)


def main() -> None:
    """``python -m humanise.model.shipped RUN RECOGNIZER_DIR [--out DIR] [--float32]``."""
    import argparse

    parser = argparse.ArgumentParser(description=export.__doc__)
    parser.add_argument("run", type=Path, help="run folder of humanise train")
    parser.add_argument("recognizer", type=Path, help="folder with recognizer.*")
    parser.add_argument("--out", type=Path, default=FOLDER)
    parser.add_argument("--float32", action="store_true", help="keep the stored precision")
    args = parser.parse_args()
    print(export(args.run, args.recognizer, args.out, half=not args.float32))


if __name__ == "__main__":
    main()
