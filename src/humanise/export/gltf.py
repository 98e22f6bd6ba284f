"""glTF 2.0 export: the skinned body mesh, its skeleton and one animation (GLB or .gltf).

The file holds the body model's own rig (``BodyModel.rig``: every anny bone, or every
SMPL-X joint) so that Blender, three.js and game engines pose the mesh as we do: one node
per bone, the skin's inverse bind matrices from the rig, a rotation track for each bone a
canonical joint drives and a translation track for the root, sampled at the motion's
frames (linear interpolation). glTF is y-up: a parent node ``humanise`` turns our z-up
frame into it (a quarter turn about x), so an importer that converts y-up to z-up (Blender
does) shows the motion where we have it. Optionally the scene rides along as a point
cloud with its colours.

Each vertex keeps its 4 strongest influences (renormalised): the one weight set every
engine reads. anny gives some vertices up to 9, so the exported mesh can differ from ours
by a few millimetres there (``tests/export`` measures it); the joints are exact.
"""

from __future__ import annotations

import base64
import json
import struct
from pathlib import Path
from typing import Any

import numpy as np
import torch
from scipy.spatial.transform import Rotation

from humanise.body.types import BodyModel, Rig
from humanise.io_utils import atomic_path
from humanise.motion.types import Motion
from humanise.scene.types import Scene

INFLUENCES = 4
Z_UP_TO_Y_UP_QUATERNION = (-np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5))
"""(x, y, z, w): a quarter turn about x taking z-up to y-up (the root node's rotation)."""

_FLOAT, _UINT, _USHORT, _UBYTE = 5126, 5125, 5123, 5121
_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963


def strongest_influences(indices: np.ndarray, weights: np.ndarray,
                         count: int = INFLUENCES) -> tuple[np.ndarray, np.ndarray]:
    """Each vertex's ``count`` largest weights (renormalised to sum to 1) and their bones."""
    order = np.argsort(-weights, axis=1, kind="stable")[:, :count]
    top_w = np.take_along_axis(weights, order, 1)
    top_i = np.take_along_axis(indices, order, 1)
    if top_w.shape[1] < count:  # fewer influences than slots: pad with zero weights
        pad = count - top_w.shape[1]
        top_w = np.pad(top_w, ((0, 0), (0, pad)))
        top_i = np.pad(top_i, ((0, 0), (0, pad)))
    top_w = top_w / np.maximum(top_w.sum(1, keepdims=True), 1e-12)
    return np.where(top_w > 0, top_i, 0), top_w


def rotation_tracks(motion: Motion, rig: Rig) -> dict[int, np.ndarray]:
    """``{bone: [T, 4] quaternions (x, y, z, w)}`` for every driven bone, each track kept in
    one hemisphere so that linear interpolation takes the short way."""
    local = np.concatenate([motion.global_orient[:, None], motion.body_pose], axis=1)
    tracks = {}
    for joint, bones in enumerate(rig.driven):
        quaternions = Rotation.from_rotvec(local[:, joint]).as_quat()
        flips = np.cumprod(np.where(
            np.sum(quaternions[1:] * quaternions[:-1], axis=1) < 0, -1.0, 1.0))
        quaternions[1:] *= flips[:, None]
        for bone in bones:
            tracks[bone] = quaternions
    return tracks


class _Buffer:
    """The binary buffer and the accessors into it."""

    def __init__(self) -> None:
        self.data = bytearray()
        self.views: list[dict[str, Any]] = []
        self.accessors: list[dict[str, Any]] = []

    def add(self, array: np.ndarray, kind: str, component: int, target: int | None = None,
            bounds: bool = False) -> int:
        dtype = {_FLOAT: "<f4", _UINT: "<u4", _USHORT: "<u2", _UBYTE: "u1"}[component]
        raw = np.ascontiguousarray(array, dtype=dtype).tobytes()
        view: dict[str, Any] = {"buffer": 0, "byteOffset": len(self.data),
                                "byteLength": len(raw)}
        if target is not None:
            view["target"] = target
        self.data += raw + b"\0" * (-len(raw) % 4)
        self.views.append(view)
        rows = array.reshape(len(array), -1) if array.ndim > 1 else array[:, None]
        accessor: dict[str, Any] = {"bufferView": len(self.views) - 1, "componentType": component,
                                    "count": int(len(array)), "type": kind}
        if bounds:
            accessor["min"] = [float(v) for v in rows.min(0)]
            accessor["max"] = [float(v) for v in rows.max(0)]
        self.accessors.append(accessor)
        return len(self.accessors) - 1


def gltf_document(motion: Motion, model: BodyModel, scene: Scene | None = None
                  ) -> tuple[dict[str, Any], bytes]:
    """The glTF JSON (without its buffer's location) and the binary buffer."""
    betas = torch.as_tensor(motion.betas, dtype=model.dtype, device=model.device)[None]
    rig = model.rig(betas)
    buf = _Buffer()
    bones = len(rig.bone_names)
    first_bone = 1  # node 0 is the z-up -> y-up turn
    nodes: list[dict[str, Any]] = [{"name": "humanise", "rotation": list(
        Z_UP_TO_Y_UP_QUATERNION), "children": [first_bone]}]
    for b, name in enumerate(rig.bone_names):
        parent = rig.parents[b]
        offset = (rig.reference_positions[b] + motion.trans[0] if parent < 0 else
                  rig.reference_positions[b] - rig.reference_positions[parent])
        node: dict[str, Any] = {"name": name, "translation": [float(v) for v in offset]}
        children = [first_bone + c for c, p in enumerate(rig.parents) if p == b]
        if children:
            node["children"] = children
        nodes.append(node)

    joints, weights = strongest_influences(rig.joint_indices, rig.joint_weights)
    attributes = {
        "POSITION": buf.add(rig.vertices.astype(np.float32), "VEC3", _FLOAT, _ARRAY_BUFFER,
                            bounds=True),
        "JOINTS_0": buf.add(joints.astype(np.uint16), "VEC4", _USHORT, _ARRAY_BUFFER),
        "WEIGHTS_0": buf.add(weights.astype(np.float32), "VEC4", _FLOAT, _ARRAY_BUFFER),
    }
    indices = buf.add(rig.faces.reshape(-1).astype(np.uint32), "SCALAR", _UINT,
                      _ELEMENT_ARRAY_BUFFER)
    meshes: list[dict[str, Any]] = [{"name": "body", "primitives": [
        {"attributes": attributes, "indices": indices, "material": 0}]}]
    materials: list[dict[str, Any]] = [{"name": "body", "pbrMetallicRoughness": {
        "baseColorFactor": [0.85, 0.62, 0.45, 1.0], "metallicFactor": 0.0,
        "roughnessFactor": 0.8}}]
    # column-major 4x4 matrices, as glTF stores them
    inverse_bind = buf.add(np.transpose(rig.inverse_bind, (0, 2, 1)).reshape(bones, 16)
                           .astype(np.float32), "MAT4", _FLOAT)
    nodes.append({"name": "body", "mesh": 0, "skin": 0})
    nodes[0]["children"].append(len(nodes) - 1)
    skins = [{"name": "body", "joints": list(range(first_bone, first_bone + bones)),
              "inverseBindMatrices": inverse_bind, "skeleton": first_bone}]

    times = buf.add((np.arange(motion.num_frames) / motion.fps).astype(np.float32),
                    "SCALAR", _FLOAT, bounds=True)
    samplers, channels = [], []
    root_path = rig.reference_positions[0] + motion.trans
    samplers.append({"input": times, "output": buf.add(root_path.astype(np.float32),
                                                       "VEC3", _FLOAT),
                     "interpolation": "LINEAR"})
    channels.append({"sampler": 0, "target": {"node": first_bone, "path": "translation"}})
    for bone, track in sorted(rotation_tracks(motion, rig).items()):
        samplers.append({"input": times, "output": buf.add(track.astype(np.float32),
                                                           "VEC4", _FLOAT),
                         "interpolation": "LINEAR"})
        channels.append({"sampler": len(samplers) - 1,
                         "target": {"node": first_bone + bone, "path": "rotation"}})

    if scene is not None and scene.num_points:
        colors = np.concatenate([scene.colors.astype(np.float32) / 255.0,
                                 np.ones((scene.num_points, 1), np.float32)], axis=1)
        points = {"POSITION": buf.add(scene.points.astype(np.float32), "VEC3", _FLOAT,
                                      _ARRAY_BUFFER, bounds=True),
                  "COLOR_0": buf.add(colors, "VEC4", _FLOAT, _ARRAY_BUFFER)}
        meshes.append({"name": scene.scene_id, "primitives": [
            {"attributes": points, "mode": 0, "material": 1}]})
        materials.append({"name": "scene points", "pbrMetallicRoughness": {
            "baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0}})
        nodes.append({"name": f"scene {scene.scene_id}", "mesh": len(meshes) - 1})
        nodes[0]["children"].append(len(nodes) - 1)

    document = {
        "asset": {"version": "2.0", "generator": "humanise export"},
        "scene": 0, "scenes": [{"nodes": [0]}], "nodes": nodes, "meshes": meshes,
        "materials": materials, "skins": skins,
        "animations": [{"name": str(motion.action or "motion"), "samplers": samplers,
                        "channels": channels}],
        "buffers": [{"byteLength": len(buf.data)}], "bufferViews": buf.views,
        "accessors": buf.accessors,
    }
    return document, bytes(buf.data)


def glb_bytes(document: dict[str, Any], binary: bytes) -> bytes:
    """A GLB container: the 12-byte header, the JSON chunk and the binary chunk."""
    text = json.dumps(document, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    binary += b"\0" * (-len(binary) % 4)
    total = 12 + 8 + len(text) + 8 + len(binary)
    return (struct.pack("<III", 0x46546C67, 2, total)
            + struct.pack("<II", len(text), 0x4E4F534A) + text
            + struct.pack("<II", len(binary), 0x004E4942) + binary)


def write_gltf(motion: Motion, model: BodyModel, path: str | Path,
               scene: Scene | None = None) -> Path:
    """Write ``motion`` as ``path``: binary GLB for ``.glb``, else a ``.gltf`` JSON with its
    buffer embedded (base64); atomically. Returns the path."""
    path = Path(path)
    document, binary = gltf_document(motion, model, scene)
    if path.suffix.lower() == ".glb":
        content = glb_bytes(document, binary)
    else:
        document["buffers"][0]["uri"] = ("data:application/octet-stream;base64,"
                                         + base64.b64encode(binary).decode())
        content = json.dumps(document).encode()
    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(content)
    return path
