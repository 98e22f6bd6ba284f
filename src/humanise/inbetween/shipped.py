"""The in-betweening nets shipped in the package (``humanise/checkpoints/inbetween``), the
ones ``humanise inbetween`` uses without ``--checkpoint``.

``python -m humanise.inbetween.shipped RUN`` writes a ``train-inbetween`` run's best weights
there in float16 (they load as float32).
"""

from __future__ import annotations

from pathlib import Path

FOLDER = Path(__file__).resolve().parent.parent / "checkpoints" / "inbetween"


def available() -> bool:
    return (FOLDER / "model.json").is_file() and (FOLDER / "model.safetensors").is_file()


def export(run: str | Path, out: str | Path = FOLDER) -> Path:
    """Write ``RUN/model.*`` into ``out`` with floating tensors in float16 (its JSON says
    so under ``shipped``); returns ``out``."""
    from humanise.inbetween.train import KIND
    from humanise.model.shipped import copy_checkpoint

    copy_checkpoint(Path(run) / "model", Path(out) / "model", KIND)
    return Path(out)


def main() -> None:
    """``python -m humanise.inbetween.shipped RUN [--out DIR]``."""
    import argparse

    parser = argparse.ArgumentParser(description=export.__doc__)
    parser.add_argument("run", type=Path, help="run folder of humanise train-inbetween")
    parser.add_argument("--out", type=Path, default=FOLDER)
    args = parser.parse_args()
    print(export(args.run, args.out))


if __name__ == "__main__":
    main()
