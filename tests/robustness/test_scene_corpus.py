"""Malformed scene inputs through the CLI: our .npz, ScanNet folders (PLY + JSON), GLB and
glTF files, label maps. Each test builds a seeded family of mutants of an intact file and
runs them through ``scene info``, ``scene export`` and ``render`` in turn."""

from __future__ import annotations

import itertools
import json
import shutil
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from humanise.scene import load, load_scene
from tests.robustness.harness import Case, check_all
from tests.robustness.mutate import (
    all_bytes,
    binary_offset,
    bit_flips,
    field_mutants,
    join_glb,
    npz_bytes,
    npz_with_raw_member,
    read_arrays,
    split_glb,
    truncations,
)

SCENE_TEXT_FIELDS = ("object_labels", "scene_id", "source")
SCENE_OPTIONAL = ("normals", "T_normalised_original", "scene_id", "source", "meta_json")


class SceneCases:
    """Cases over scene inputs, cycling through the commands that read a scene."""

    def __init__(self, family: str, folder: Path, motion: Path) -> None:
        self.family = family
        self.folder = folder
        self.motion = motion
        self.cases: list[Case] = []
        self._commands = itertools.cycle(("info", "export npz", "export scannet", "render"))

    def add(self, mutation: str, path: Path, must_reject: bool = False,
            extra: tuple[str, ...] = ()) -> None:
        out = self.folder / f"out{len(self.cases)}"
        command = next(self._commands)
        reread = {"export npz": lambda: load_scene(out / "scene.npz"),
                  "export scannet": lambda: load(next((out / "scan").iterdir()))}.get(command)
        argv = {
            "info": ["scene", "info", str(path), "--json", *extra],
            "export npz": ["scene", "export", str(path), "--format", "npz", "--out",
                           str(out / "scene.npz")],
            "export scannet": ["scene", "export", str(path), "--format", "scannet", "--out",
                               str(out / "scan")],
            "render": ["render", "--scene", str(path), "--motion", str(self.motion), "--out",
                       str(out / "frame.png"), "--size", "32x24"],
        }[command]
        self.cases.append(Case(self.family, mutation, argv, str(path), must_reject, out, reread))

    def file(self, mutation: str, name: str, content: bytes, must_reject: bool = False,
             extra: tuple[str, ...] = ()) -> None:
        path = self.folder / f"{len(self.cases):03d}_{name}"
        path.write_bytes(content)
        self.add(mutation, path, must_reject, extra)


# ---------------------------------------------------------------------------------------------
# our .npz


def _scene_field_must_fail(key: str, variant: str) -> bool:
    if variant == "as text":
        return key not in SCENE_TEXT_FIELDS
    if variant == "transposed":
        return key != "T_normalised_original"  # a 4x4 matrix stays a 4x4 matrix
    return True


def test_scene_npz_mutants(bases, tmp_path, capsys):
    rng = np.random.default_rng(1)
    cases = SceneCases("scene npz", tmp_path, bases.motion)
    arrays = read_arrays(bases.scene)
    for what, content in itertools.chain(all_bytes(bases.scene.read_bytes(), rng),
                                         all_bytes(npz_bytes(arrays), rng)):
        cases.file(what, "bytes.npz", content, must_reject=what.startswith("truncated"))
    for what, content, reject in field_mutants(arrays, SCENE_OPTIONAL, _scene_field_must_fail):
        cases.file(what, "field.npz", content, must_reject=reject)
    for what, content in _scene_npz_specials(arrays, bases):
        cases.file(what, "special.npz", content, must_reject=True)
    cases.file("intact, uncompressed", "plain.npz", npz_bytes(arrays))
    check_all(cases.cases, capsys)


def _scene_npz_specials(arrays: dict[str, np.ndarray], bases) -> Iterator[tuple[str, bytes]]:
    n = len(arrays["points"])
    for shape in ((10**12, 3), (n + 1000, 3), (-1, 3)):
        yield f"points header claims {shape}", npz_with_raw_member(
            arrays, "points", {"descr": "<f4", "fortran_order": False, "shape": shape},
            b"\0" * 96)
    yield "points pickled", npz_bytes({**arrays, "points": np.array([object()] * 3)})
    yield "format_version 1.5", npz_bytes({**arrays, "format_version": np.array(1.5)})
    yield "format_version '1'", npz_bytes({**arrays, "format_version": np.array("1")})
    yield "format_version 2", npz_bytes({**arrays, "format_version": np.array(2)})
    yield "object_yaws 2-D", npz_bytes({**arrays, "object_yaws": arrays["object_yaws"][:, None]})
    yield "labels shorter than the objects", npz_bytes(
        {**arrays, "object_labels": arrays["object_labels"][:2]})
    yield "object ids repeated", npz_bytes(
        {**arrays, "object_ids": np.ones_like(arrays["object_ids"])})
    fronts = arrays["object_fronts"].copy()
    fronts[np.isnan(fronts).any(axis=1)] = [np.nan, 0.0, 0.0]
    yield "front rows half NaN", npz_bytes({**arrays, "object_fronts": fronts})
    yield "meta_json a list", npz_bytes({**arrays, "meta_json": np.array("[1, 2]")})
    yield "meta_json not JSON", npz_bytes({**arrays, "meta_json": np.array("{oops")})
    yield "meta_json a 5000-digit number", npz_bytes(
        {**arrays, "meta_json": np.array('{"a": ' + "1" * 5000 + "}")})
    yield "meta_json nested deep", npz_bytes(
        {**arrays, "meta_json": np.array("[" * 100000 + "]" * 100000)})
    yield "semantic id 41", npz_bytes({**arrays, "semantic_ids": np.full(n, 41, np.int16)})
    yield "colours 0-1000", npz_bytes({**arrays, "colors": np.full((n, 3), 1000)})
    yield "a .npy array", _npy_bytes(arrays["points"])
    yield "a BVH file", bases.bvh.read_bytes()
    yield "a GLB file", bases.glb.read_bytes()
    yield "a JSON file", b'{"points": [1, 2, 3]}'
    yield "no arrays at all", npz_bytes({})


def _npy_bytes(value: np.ndarray) -> bytes:
    import io

    buffer = io.BytesIO()
    np.save(buffer, value)
    return buffer.getvalue()


def test_scene_paths_that_are_not_scene_files(bases, tmp_path, capsys):
    cases = SceneCases("scene path", tmp_path, bases.motion)
    (tmp_path / "folder.npz").mkdir()
    cases.add("a folder named .npz", tmp_path / "folder.npz", must_reject=True)
    cases.add("missing", tmp_path / "missing.npz", must_reject=True)
    cases.add("unknown suffix", bases.bvh, must_reject=True)
    cases.add("empty folder", tmp_path / "folder.npz", must_reject=True)
    check_all(cases.cases, capsys)


# ---------------------------------------------------------------------------------------------
# ScanNet folders


def _scan_copy(base: Path, folder: Path, name: str, content: bytes | None) -> Path:
    """A copy of scan folder ``base`` with its file ending in ``name`` replaced (or
    removed, for None)."""
    scan = folder / base.name
    shutil.copytree(base, scan)
    target = next(p for p in scan.iterdir() if p.name.endswith(name))
    if content is None:
        target.unlink()
    else:
        target.write_bytes(content)
    return scan


def test_scannet_mutants(bases, tmp_path, capsys):
    rng = np.random.default_rng(2)
    cases = SceneCases("scannet", tmp_path, bases.motion)

    def scan(what: str, name: str, content: bytes | None, must_reject: bool = False) -> None:
        folder = tmp_path / f"scan{len(cases.cases):03d}"
        cases.add(what, _scan_copy(bases.scannet, folder, name, content), must_reject)

    ply_path = next(bases.scannet.glob("*.ply"))
    ply = ply_path.read_bytes()
    body = ply.index(b"end_header\n") + len(b"end_header\n")
    for what, content in truncations(ply, rng, 6, keep=(body - 1, body, body + 5)):
        scan(f"PLY {what}", ".ply", content, must_reject=True)
    for what, content in bit_flips(ply, rng, 8, start=body):
        scan(f"PLY body {what}", ".ply", content)
    for what, content in bit_flips(ply, rng, 4, stop=body):
        scan(f"PLY header {what}", ".ply", content)
    for what, content, must_reject in _ply_variants(ply, body):
        scan(what, ".ply", content, must_reject)
    for what, content, must_reject in _ascii_ply_variants(bases.scene):
        scan(what, ".ply", content, must_reject)
    for what, content, must_reject in _json_variants(bases.scannet, rng):
        scan(what, what.split(" ")[0], content, must_reject)
    for name in (".ply", ".aggregation.json", ".segs.json"):
        scan(f"without {name}", name, None, must_reject=True)
    check_all(cases.cases, capsys)


def _ply_variants(ply: bytes, body: int) -> Iterator[tuple[str, bytes, bool]]:
    header, data = ply[:body], ply[body:]
    vertex_count = int(header.split(b"element vertex ")[1].split(b"\n")[0])
    yield "PLY declared big endian", header.replace(b"little", b"big"), True
    yield ("PLY declared big endian, body swapped",
           header.replace(b"little", b"big") + data, False)
    rows = np.frombuffer(data[: vertex_count * 28], np.dtype([("xyz", "<f4", 3), ("n", "<f4", 3),
                                                              ("rgba", "u1", 4)])).copy()
    for name, value in (("NaN", np.nan), ("inf", np.inf), ("1e30", 1e30)):
        bad = rows.copy()
        bad["xyz"][7, 1] = value
        yield f"PLY one coordinate {name}", header + bad.tobytes() + data[len(bad) * 28:], True
        bad = rows.copy()
        bad["n"][3, 0] = value
        yield (f"PLY one normal {name}", header + bad.tobytes() + data[len(bad) * 28:],
               name != "1e30")
    swapped = rows.copy()
    swapped["xyz"] = swapped["xyz"].byteswap()
    yield "PLY coordinates byte-swapped", header + swapped.tobytes() + data[len(rows) * 28:], \
        False
    for count, must_reject in ((vertex_count + 1, True), (vertex_count - 1, True),
                               (10**12, True), (0, True)):
        yield (f"PLY vertex count {count}",
               header.replace(f"vertex {vertex_count}".encode(), f"vertex {count}".encode())
               + data, must_reject)
    yield "PLY x as double", header.replace(b"float x", b"double x") + data, True
    yield "PLY without z", header.replace(b"property float z\n", b"") + data, True
    yield "PLY red as float", header.replace(b"uchar red", b"float red") + data, True
    yield "PLY format ascii, binary body", header.replace(b"binary_little_endian",
                                                          b"ascii") + data, True
    yield "PLY format unknown", header.replace(b"binary_little_endian", b"binary_middle") + data, \
        True
    yield "PLY element with no properties", header.replace(
        b"element vertex", b"element junk 5\nelement vertex") + data, False
    yield "PLY without end_header", header.replace(b"end_header", b"end_hexder") + data, True
    yield "PLY not ASCII header", header.replace(b"comment", b"comm\xffnt") + data, True


def _ascii_ply_variants(scene_path: Path) -> Iterator[tuple[str, bytes, bool]]:
    """An ASCII PLY of the scene's points with faces, and broken versions of it."""
    with np.load(scene_path) as data:
        points = data["points"].astype(np.float64)
    n = len(points)
    faces = np.stack([np.arange(0, n - 2), np.arange(1, n - 1), np.arange(2, n)], axis=1)
    lines = ["ply", "format ascii 1.0", f"element vertex {n}", "property float x",
             "property float y", "property float z", f"element face {len(faces)}",
             "property list uchar int vertex_indices", "end_header"]
    rows = [f"{x:.4f} {y:.4f} {z:.4f}" for x, y, z in points]
    face_rows = [f"3 {a} {b} {c}" for a, b, c in faces]

    def text(rows: list[str], face_rows: list[str], header: list[str] = lines) -> bytes:
        return "\n".join(header + rows + face_rows).encode() + b"\n"

    yield "ASCII PLY with faces", text(rows, face_rows), False
    yield "ASCII PLY a 'nan' coordinate", text(["nan 0 0"] + rows[1:], face_rows), True
    yield "ASCII PLY a word for a number", text(["abc 0 0"] + rows[1:], face_rows), True
    yield "ASCII PLY a huge number", text(["1e999 0 0"] + rows[1:], face_rows), True
    yield "ASCII PLY rows missing", text(rows[:-5], []), True
    yield "ASCII PLY face index out of range", text(rows, [f"3 0 1 {n + 7}"] + face_rows[1:]), \
        True
    yield "ASCII PLY negative face index", text(rows, ["3 0 1 -2"] + face_rows[1:]), True
    yield "ASCII PLY two-corner face", text(rows, ["2 0 1"] + face_rows[1:]), True
    yield "ASCII PLY quad face", text(rows, ["4 0 1 2 3"] + face_rows[1:]), False
    yield "ASCII PLY negative list count", text(rows, ["-3 0 1 2"] + face_rows[1:]), True
    yield "ASCII PLY float face indices", text(rows, face_rows, [
        line.replace("uchar int", "uchar float") for line in lines]), True


def _json_variants(scan: Path, rng: np.random.Generator) -> Iterator[tuple[str, bytes, bool]]:
    segs = json.loads(next(scan.glob("*.segs.json")).read_text())
    agg = json.loads(next(scan.glob("*.aggregation.json")).read_text())
    seg_indices = segs["segIndices"]

    def dump(value: object) -> bytes:
        return json.dumps(value).encode()

    for what, content in truncations(dump(segs), rng, 3):
        yield f".segs.json {what}", content, True
    for what, value in (("one short", seg_indices[:-1]), ("a float", [1.5] + seg_indices[1:]),
                        ("10**30", [10**30] + seg_indices[1:]), ("-1", [-1] + seg_indices[1:]),
                        ("a string", ["0"] + seg_indices[1:]), ("not a list", 5)):
        yield f".segs.json segIndices {what}", dump({**segs, "segIndices": value}), True
    yield ".segs.json a list", dump(seg_indices), True
    yield ".segs.json nested 100000 deep", b"[" * 100000 + b"]" * 100000, True
    yield ".segs.json a 5000-digit index", b'{"segIndices": [' + b"1" * 5000 + b"]}", True
    groups = agg["segGroups"]
    for what, content in truncations(dump(agg), rng, 3):
        yield f".aggregation.json {what}", content, True
    for what, group in (("objectId a string", {"objectId": "a"}),
                        ("objectId 10**30", {"objectId": 10**30}),
                        ("objectId -1", {"objectId": -1}),
                        ("label a number", {"label": 5}),
                        ("unknown segment", {"segments": [99999]}),
                        ("segments not a list", {"segments": 3})):
        changed = [{**groups[0], **group}] + groups[1:]
        yield f".aggregation.json {what}", dump({**agg, "segGroups": changed}), True
    yield ".aggregation.json objectId twice", dump({**agg, "segGroups": [groups[0]] * 2}), True
    yield ".aggregation.json group not an object", dump({**agg, "segGroups": [3]}), True
    yield ".aggregation.json no segGroups", dump({"sceneId": "x"}), True
    yield ".aggregation.json no groups", dump({**agg, "segGroups": []}), False
    yield ".aggregation.json binary junk", bytes(range(256)), True


# ---------------------------------------------------------------------------------------------
# GLB and glTF


def _glb_edits(document: dict) -> Iterator[tuple[str, dict, bool]]:
    """JSON edits of a GLB document: extreme transforms, broken references."""

    def edited(change) -> dict:
        copy = json.loads(json.dumps(document))
        change(copy)
        return copy

    def on_node(key: str, value: object):
        return lambda d: d["nodes"][0].__setitem__(key, value)

    def on_accessor(key: str, value: object, index: int = 0):
        return lambda d: d["accessors"][index].__setitem__(key, value)

    yield "node scale 1e30", edited(on_node("scale", [1e30] * 3)), True
    yield "node scale 1e3", edited(on_node("scale", [1e3] * 3)), True
    yield "node scale 0", edited(on_node("scale", [0.0] * 3)), False
    yield "node translation 1e30", edited(on_node("translation", [1e30, 0, 0])), True
    yield "node matrix zeros", edited(on_node("matrix", [0.0] * 16)), False
    yield "node matrix of 3 values", edited(on_node("matrix", [1.0, 2.0, 3.0])), True
    # trimesh drops a node whose mesh does not exist and loads the others
    yield "node mesh 99", edited(on_node("mesh", 99)), False
    yield "node mesh -1", edited(on_node("mesh", -1)), False
    yield "node name a number", edited(on_node("name", 5)), False
    for index in range(min(3, len(document["accessors"]))):
        yield (f"accessor {index} count 10**9",
               edited(on_accessor("count", 10**9, index)), True)
        yield (f"accessor {index} count +1",
               edited(on_accessor("count", document["accessors"][index]["count"] + 1, index)),
               True)
        yield (f"accessor {index} componentType 9999",
               edited(on_accessor("componentType", 9999, index)), True)
        yield f"accessor {index} type MAT9", edited(on_accessor("type", "MAT9", index)), True
        yield (f"accessor {index} byteOffset 10**9",
               edited(on_accessor("byteOffset", 10**9, index)), True)
    yield "bufferView offset 10**9", edited(
        lambda d: d["bufferViews"][0].__setitem__("byteOffset", 10**9)), True
    yield "bufferView length 10**9", edited(
        lambda d: d["bufferViews"][0].__setitem__("byteLength", 10**9)), True
    yield "bufferView buffer 5", edited(
        lambda d: d["bufferViews"][0].__setitem__("buffer", 5)), True
    yield "no buffers", edited(lambda d: d.__setitem__("buffers", [])), False  # BIN is used
    yield "no meshes", edited(lambda d: d.pop("meshes")), True
    yield "no nodes", edited(lambda d: d.__setitem__("nodes", [])), True
    yield "scene -> node 99", edited(lambda d: d["scenes"][0].__setitem__("nodes", [99])), True
    yield "an empty document", {}, True
    yield "nodes a string", edited(lambda d: d.__setitem__("nodes", "x")), True


def _glb_cases(cases: SceneCases, glb: bytes, rng: np.random.Generator, name: str,
               flips: int) -> None:
    document, binary = split_glb(glb)
    start = binary_offset(glb)
    for what, content in truncations(glb, rng, 4, keep=(12, 20, start)):
        cases.file(what, name, content, must_reject=True)
    for what, content in bit_flips(glb, rng, flips, start=20, stop=start):
        cases.file(f"JSON chunk {what}", name, content)
    for what, content in bit_flips(glb, rng, flips, start=start):
        cases.file(f"BIN chunk {what}", name, content)
    for what, changed, must_reject in _glb_edits(document):
        cases.file(what, name, join_glb(changed, binary), must_reject)
    cases.file("NaN translation", name, join_glb(document, binary).replace(
        b'"nodes": [{', b'"nodes": [{"translation": [NaN, 0, 0], ', 1), must_reject=True)
    cases.file("magic wrong", name, b"gLTF" + glb[4:], must_reject=True)
    cases.file("version 3", name, glb[:4] + b"\x03" + glb[5:], must_reject=True)
    cases.file("length field 10**9", name, glb[:8] + (10**9).to_bytes(4, "little") + glb[12:],
               must_reject=False)
    cases.file("JSON chunk not JSON", name, join_glb({}, binary).replace(b"{}", b"{ "),
               must_reject=True)


def test_glb_mutants(bases, tmp_path, capsys):
    rng = np.random.default_rng(3)
    cases = SceneCases("glb", tmp_path, bases.motion)
    _glb_cases(cases, bases.glb.read_bytes(), rng, "boxes.glb", flips=8)
    cases.file("a GLB named .gltf", "boxes.gltf", bases.glb.read_bytes())
    cases.file("a scene .npz named .glb", "scene.glb", bases.scene.read_bytes(),
               must_reject=True)
    check_all(cases.cases, capsys)


def test_real_living_room_glb_mutants(realdata, bases, tmp_path, capsys):
    rng = np.random.default_rng(4)
    cases = SceneCases("living room glb", tmp_path, bases.motion)
    glb = (realdata / "living_room" / "living_room.glb").read_bytes()
    document, binary = split_glb(glb)
    for what, content in truncations(glb, rng, 3, keep=(binary_offset(glb),)):
        cases.file(what, "living_room.glb", content, must_reject=True)
    start = binary_offset(glb)
    for what, content in bit_flips(glb, rng, 3, start=start, stop=start + 4096):
        cases.file(f"BIN chunk (geometry) {what}", "living_room.glb", content)
    for what, content in bit_flips(glb, rng, 3, start=20, stop=start):
        cases.file(f"JSON chunk {what}", "living_room.glb", content)
    for what, changed, must_reject in itertools.islice(_glb_edits(document), 6):
        cases.file(what, "living_room.glb", join_glb(changed, binary), must_reject)
    check_all(cases.cases, capsys)


def test_real_gltf_asset_mutants(realdata, bases, tmp_path, capsys):
    rng = np.random.default_rng(5)
    cases = SceneCases("gltf + bin", tmp_path, bases.motion)
    assets = realdata / "living_room" / "assets"
    gltf, binary = (assets / "wooden_table_02_1k.gltf"), (assets / "wooden_table_02.bin")
    document = json.loads(gltf.read_text())

    def asset(what: str, text: bytes, bin_content: bytes | None,
              must_reject: bool = False) -> None:
        folder = tmp_path / f"asset{len(cases.cases):03d}"
        folder.mkdir()
        if bin_content is not None:
            (folder / binary.name).write_bytes(bin_content)
        (folder / gltf.name).write_bytes(text)
        cases.add(what, folder / gltf.name, must_reject)

    intact_bin = binary.read_bytes()
    asset("intact (textures absent)", gltf.read_bytes(), intact_bin)
    asset("without its .bin", gltf.read_bytes(), None, must_reject=True)
    for what, content in truncations(intact_bin, rng, 3):
        asset(f".bin {what}", gltf.read_bytes(), content, must_reject=True)
    for what, content in bit_flips(intact_bin, rng, 4):
        asset(f".bin {what}", gltf.read_bytes(), content)
    for what, content in truncations(gltf.read_bytes(), rng, 3):
        asset(f".gltf {what}", content, intact_bin, must_reject=True)
    for what, content in bit_flips(gltf.read_bytes(), rng, 4):
        asset(f".gltf {what}", content, intact_bin)
    for what, uri in (("missing file", "nope.bin"), ("bad data URI",
                                                     "data:application/octet-stream;base64,!!"),
                      ("a folder", ".")):
        changed = {**document, "buffers": [{**document["buffers"][0], "uri": uri}]}
        asset(f"buffer uri: {what}", json.dumps(changed).encode(), intact_bin, must_reject=True)
    check_all(cases.cases, capsys)


# ---------------------------------------------------------------------------------------------
# label maps


def test_label_map_mutants(realdata, bases, tmp_path, capsys):
    rng = np.random.default_rng(6)
    cases = SceneCases("label map", tmp_path, bases.motion)
    cases._commands = itertools.cycle(("info",))  # only scene info takes --label-map
    scene = bases.scene

    def label_map(what: str, name: str, content: bytes, must_reject: bool) -> None:
        path = tmp_path / f"{len(cases.cases):03d}_{name}"
        path.write_bytes(content)
        cases.cases.append(Case("label map", what, ["scene", "info", str(scene), "--label-map",
                                                    str(path)], str(path), must_reject))

    for real in sorted((realdata / "labels").glob("*.json")):
        label_map(f"real {real.name}", real.name, real.read_bytes(), False)
        for what, content in truncations(real.read_bytes(), rng, 3):
            label_map(f"{real.name} {what}", real.name, content, must_reject=True)
        for what, content in bit_flips(real.read_bytes(), rng, 3):
            label_map(f"{real.name} {what}", real.name, content, must_reject=False)
    for what, value in (("a list", ["chair"]), ("unknown class", {"sofa": "spaceship"}),
                        ("class null", {"sofa": None}), ("class a list", {"sofa": ["chair"]}),
                        ("class id 99", {"sofa": 99}), ("class id true", {"sofa": True}),
                        ("a number", 5)):
        label_map(f"JSON {what}", "map.json", json.dumps(value).encode(), must_reject=True)
    label_map("JSON class id 5", "map.json", b'{"sofa": 5}', must_reject=False)
    label_map("JSON nested deep", "map.json", b"[" * 100000 + b"]" * 100000, must_reject=True)
    label_map("binary junk", "map.json", bytes(range(256)), must_reject=True)
    label_map("TSV good", "map.tsv", b"raw_category\tnyu40class\nsofa\tsofa\n", False)
    label_map("TSV no columns", "map.tsv", b"a\tb\nsofa\tsofa\n", must_reject=True)
    label_map("TSV short row", "map.tsv", b"raw_category\tnyu40class\nsofa\n", must_reject=True)
    label_map("TSV binary junk", "map.tsv", bytes(range(256)), must_reject=True)
    cases.cases.append(Case("label map", "missing", ["scene", "info", str(scene), "--label-map",
                                                     str(tmp_path / "none.json")],
                            "none.json", must_reject=True))
    check_all(cases.cases, capsys)
