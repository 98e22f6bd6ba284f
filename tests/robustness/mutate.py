"""Seeded mutations of files: bytes (truncation, bit flips), .npz fields, GLB chunks.

Every function is a pure function of its inputs and a ``numpy.random.Generator``, so a
corpus is the same on every run and a failing case can be rebuilt from its name.
"""

from __future__ import annotations

import io
import json
import struct
import zipfile
from collections.abc import Callable, Collection, Iterator
from pathlib import Path

import numpy as np

Mutant = tuple[str, bytes]  # (what was done, the file's new bytes)


# ---------------------------------------------------------------------------------------------
# bytes


def truncations(data: bytes, rng: np.random.Generator, count: int,
                keep: tuple[int, ...] = ()) -> Iterator[Mutant]:
    """``data`` cut at 0, 1, its middle, one byte short, ``keep`` and ``count`` random
    offsets."""
    offsets = {0, 1, len(data) // 2, len(data) - 1, *keep}
    offsets |= {int(o) for o in rng.integers(0, len(data), count)}
    for offset in sorted(o for o in offsets if 0 <= o < len(data)):
        yield f"truncated at {offset}", data[:offset]


def bit_flips(data: bytes, rng: np.random.Generator, count: int, *, start: int = 0,
              stop: int | None = None, max_flips: int = 8) -> Iterator[Mutant]:
    """``count`` copies of ``data`` with 1 to ``max_flips`` random bits flipped in
    ``[start, stop)``."""
    stop = len(data) if stop is None else stop
    for k in range(count):
        buffer = bytearray(data)
        flips = int(rng.integers(1, max_flips + 1))
        for position in rng.integers(start, stop, flips):
            buffer[int(position)] ^= 1 << int(rng.integers(8))
        yield f"{flips} bits flipped in [{start}, {stop}) #{k}", bytes(buffer)


def byte_damage(data: bytes, rng: np.random.Generator) -> Iterator[Mutant]:
    """Zeroed and 0xff-filled runs, a swapped block, junk appended, and an empty file."""
    n = len(data)
    start = int(rng.integers(0, max(1, n - 64)))
    yield "64 bytes zeroed", data[:start] + bytes(min(64, n - start)) + data[start + 64:]
    yield "64 bytes set to 0xff", data[:start] + b"\xff" * min(64, n - start) + data[start + 64:]
    half = n // 2
    yield "halves swapped", data[half:] + data[:half]
    yield "junk appended", data + bytes(rng.integers(0, 256, 200, dtype=np.uint8))
    yield "empty", b""
    yield "random bytes", bytes(rng.integers(0, 256, 512, dtype=np.uint8))


def all_bytes(data: bytes, rng: np.random.Generator, truncate: int = 8,
              flips: int = 8) -> Iterator[Mutant]:
    yield from truncations(data, rng, truncate)
    yield from bit_flips(data, rng, flips)
    yield from byte_damage(data, rng)


# ---------------------------------------------------------------------------------------------
# .npz archives


def npz_bytes(arrays: dict[str, np.ndarray], compressed: bool = False) -> bytes:
    buffer = io.BytesIO()
    (np.savez_compressed if compressed else np.savez)(buffer, **arrays)  # type: ignore[arg-type]
    return buffer.getvalue()


def read_arrays(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as data:
        return {key: data[key] for key in data.files}


def npz_with_raw_member(arrays: dict[str, np.ndarray], key: str, header: dict,
                        payload: bytes) -> bytes:
    """An archive of ``arrays`` whose member ``key`` has a hand-written ``.npy`` header
    (e.g. claiming a huge shape) followed by ``payload``."""
    member = io.BytesIO()
    np.lib.format.write_array_header_1_0(member, header)
    member.write(payload)
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for name, value in arrays.items():
            if name != key:
                item = io.BytesIO()
                np.lib.format.write_array(item, np.asanyarray(value), allow_pickle=False)
                archive.writestr(f"{name}.npy", item.getvalue())
        archive.writestr(f"{key}.npy", member.getvalue())
    return buffer.getvalue()


def field_variants(value: np.ndarray) -> Iterator[tuple[str, np.ndarray]]:
    """Wrong versions of one field: non-finite and huge numbers, other dtypes, other
    shapes, fewer rows, empty. Which of them a reader must refuse depends on the field."""
    if value.dtype.kind == "f" and value.size:
        for name, bad in (("NaN", np.nan), ("inf", np.inf), ("-inf", -np.inf), ("1e300", 1e300)):
            changed = value.astype(np.float64).copy()
            changed.reshape(-1)[value.size // 2] = bad
            yield f"one value {name}", changed
    if value.dtype.kind in "iu" and value.size:
        changed = value.astype(np.int64).copy()
        changed.reshape(-1)[value.size // 2] = -7
        yield "one value -7", changed
        changed = value.astype(np.int64).copy()
        changed.reshape(-1)[-1] = 2**40
        yield "one value 2**40", changed
    yield "as text", np.full(value.shape, "x")
    yield "as bool", np.ones(value.shape, bool)
    yield "as complex", np.ones(value.shape, complex)
    yield "scalar", np.array(1.5)
    yield "extra axis", value[None]
    if value.ndim >= 1:
        yield "flattened", value.reshape(-1)[:, None] if value.ndim == 1 else value.reshape(-1)
        yield "one row short", value[:-1]
        yield "empty", value[:0]
    if value.ndim == 2:
        yield "transposed", value.T.copy()


# ---------------------------------------------------------------------------------------------
# GLB


def field_mutants(arrays: dict[str, np.ndarray], optional: Collection[str],
                  must_fail: Callable[[str, str], bool]
                  ) -> Iterator[tuple[str, bytes, bool]]:
    """Each field of an ``.npz`` left out, then each of its ``field_variants``: (what,
    archive bytes, whether a reader must refuse it)."""
    for key in arrays:
        yield (f"without {key}", npz_bytes({k: v for k, v in arrays.items() if k != key}),
               key not in optional)
        for variant, value in field_variants(arrays[key]):
            yield f"{key} {variant}", npz_bytes({**arrays, key: value}), must_fail(key, variant)


def split_glb(data: bytes) -> tuple[dict, bytes]:
    """The JSON document and the binary chunk of a GLB file."""
    json_length = struct.unpack_from("<I", data, 12)[0]
    document = json.loads(data[20:20 + json_length])
    binary = b""
    if len(data) > 20 + json_length + 8:
        bin_length = struct.unpack_from("<I", data, 20 + json_length)[0]
        binary = data[28 + json_length: 28 + json_length + bin_length]
    return document, binary


def join_glb(document: dict, binary: bytes) -> bytes:
    """A GLB file of ``document`` and ``binary`` (chunks padded to 4 bytes)."""
    text = json.dumps(document).encode()
    text += b" " * (-len(text) % 4)
    binary += b"\0" * (-len(binary) % 4)
    chunks = struct.pack("<I4s", len(text), b"JSON") + text
    if binary:
        chunks += struct.pack("<I4s", len(binary), b"BIN\0") + binary
    return struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks


def binary_offset(data: bytes) -> int:
    """Where a GLB file's binary chunk data starts."""
    return 28 + struct.unpack_from("<I", data, 12)[0]
