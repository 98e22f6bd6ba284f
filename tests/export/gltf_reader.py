"""A small glTF reader for the tests: the accessors of a GLB, and the skinned mesh posed at
one frame by the glTF rules (node world matrices from the animation, skin matrices, linear
blend skinning), written from the specification, not from the exporter."""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

_DTYPES = {5126: "<f4", 5125: "<u4", 5123: "<u2", 5121: "u1"}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def read_glb(path: Path) -> tuple[dict, bytes]:
    data = Path(path).read_bytes()
    magic, version, total = struct.unpack_from("<III", data, 0)
    assert magic == 0x46546C67 and version == 2 and total == len(data)
    json_length, json_type = struct.unpack_from("<II", data, 12)
    assert json_type == 0x4E4F534A
    document = json.loads(data[20:20 + json_length])
    bin_length, bin_type = struct.unpack_from("<II", data, 20 + json_length)
    assert bin_type == 0x004E4942
    start = 28 + json_length
    return document, data[start:start + bin_length]


def accessor(document: dict, binary: bytes, index: int) -> np.ndarray:
    acc = document["accessors"][index]
    view = document["bufferViews"][acc["bufferView"]]
    width = _WIDTH[acc["type"]]
    values = np.frombuffer(binary, dtype=_DTYPES[acc["componentType"]],
                           count=acc["count"] * width,
                           offset=view["byteOffset"] + acc.get("byteOffset", 0))
    return values.reshape(acc["count"], width) if width > 1 else values


def _matrix(translation, quaternion) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = Rotation.from_quat(quaternion).as_matrix()
    m[:3, 3] = translation
    return m


def posed_at(document: dict, binary: bytes, frame: int) -> tuple[np.ndarray, np.ndarray]:
    """World matrices of every node and the skinned body vertices at animation key
    ``frame``, in the file's (y-up) frame."""
    nodes = document["nodes"]
    local = {i: (np.array(n.get("translation", [0, 0, 0]), float),
                 np.array(n.get("rotation", [0, 0, 0, 1]), float)) for i, n in enumerate(nodes)}
    animation = document["animations"][0]
    for channel in animation["channels"]:
        sampler = animation["samplers"][channel["sampler"]]
        value = accessor(document, binary, sampler["output"])[frame].astype(float)
        t, q = local[channel["target"]["node"]]
        local[channel["target"]["node"]] = ((value, q) if channel["target"]["path"] ==
                                            "translation" else (t, value))
    world = {}

    def visit(i: int, parent: np.ndarray) -> None:
        world[i] = parent @ _matrix(*local[i])
        for child in nodes[i].get("children", []):
            visit(child, world[i])

    for root in document["scenes"][document["scene"]]["nodes"]:
        visit(root, np.eye(4))
    skin = document["skins"][0]
    ibm = accessor(document, binary, skin["inverseBindMatrices"]).reshape(-1, 4, 4)
    ibm = np.transpose(ibm, (0, 2, 1)).astype(float)  # column-major
    skinning = np.stack([world[j] @ m for j, m in zip(skin["joints"], ibm, strict=True)])
    body = document["meshes"][0]["primitives"][0]["attributes"]
    positions = accessor(document, binary, body["POSITION"]).astype(float)
    joints = accessor(document, binary, body["JOINTS_0"]).astype(int)
    weights = accessor(document, binary, body["WEIGHTS_0"]).astype(float)
    blended = np.einsum("vk,vkij->vij", weights, skinning[joints])
    vertices = (blended[:, :3, :3] @ positions[..., None])[..., 0] + blended[:, :3, 3]
    matrices = np.stack([world[i] for i in range(len(nodes))])
    return matrices, vertices
