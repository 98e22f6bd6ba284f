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
    from humanise.data.checkpoint import load, save
    from humanise.inbetween.train import KIND

    out, source = Path(out), Path(run) / "model"
    tensors, meta = load(source, kind=KIND)
    tensors = {k: v.half() if v.is_floating_point() else v for k, v in tensors.items()}
    meta = {k: v for k, v in meta.items() if k not in ("format", "version", "weights_crc32")}
    meta["shipped"] = {"from": str(source), "dtype": "float16"}
    save(out / "model", tensors, meta, keep_previous=False)
    return out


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
