"""Motions out to animation tools: BVH (``export.bvh``), glTF/GLB with the skinned body
(``export.gltf``) and the AMASS npz layout for SMPL-X (``export.smplx``).

    from humanise.export import export_motion
    export_motion(motion, body_model, "walk.glb", "gltf", scene=None)
"""

from __future__ import annotations

from pathlib import Path

from humanise.body.types import BodyModel
from humanise.errors import UserError
from humanise.motion.types import Motion
from humanise.scene.types import Scene

SUFFIXES: dict[str, tuple[str, ...]] = {"bvh": (".bvh",), "gltf": (".glb", ".gltf"),
                                        "smplx": (".npz",)}
"""Each format and the output file endings it takes."""


def format_of(path: str | Path) -> str:
    """The format a file ending names (``UserError`` for an ending no format writes)."""
    suffix = Path(path).suffix.lower()
    for name, suffixes in SUFFIXES.items():
        if suffix in suffixes:
            return name
    raise UserError(f"cannot tell the format from the ending {suffix!r}: pass --format "
                    "bvh, gltf or smplx", path)


def check_exportable(motion: Motion, format: str, path: str | Path | None = None) -> None:
    """``UserError`` (one line) for a motion that ``format`` cannot hold: SMPL-X parameters
    exist only for motions posed on the smplx backend."""
    if format == "smplx" and motion.body_backend != "smplx":
        raise UserError("--format smplx needs a motion posed on the smplx body backend; "
                        f"this one is on {motion.body_backend!r} (export it as bvh or gltf)",
                        path)


def export_motion(motion: Motion, model: BodyModel, path: str | Path, format: str,
                  scene: Scene | None = None) -> Path:
    """Write ``motion`` (posed on ``model``, its own backend) as ``format`` at ``path``;
    ``scene`` rides along in a glTF as a point cloud."""
    path = Path(path)
    if format not in SUFFIXES:
        raise UserError(f"unknown export format {format!r}: choose bvh, gltf or smplx")
    if path.suffix.lower() not in SUFFIXES[format]:
        raise UserError(f"a {format} file ends in {' or '.join(SUFFIXES[format])}", path)
    check_exportable(motion, format)
    if scene is not None and format != "gltf":
        raise UserError(f"--scene goes into a gltf export only, not {format}")
    if format == "bvh":
        from humanise.export.bvh import write_bvh

        return write_bvh(motion, model, path)
    if format == "gltf":
        from humanise.export.gltf import write_gltf

        return write_gltf(motion, model, path, scene)
    from humanise.export.smplx import write_amass

    return write_amass(motion, model, path)
