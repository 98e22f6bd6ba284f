"""Malformed motion inputs through the CLI: our .npz, BVH (synthetic and CMU), AMASS and
BABEL files. Each test builds a seeded family of mutants of an intact file and runs them
through ``motion info``, ``motion import``, ``motion babel`` and ``render`` in turn."""

from __future__ import annotations

import io
import itertools
import json
import re
import shutil
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from humanise.motion import load_motion, save_motions
from tests.robustness.harness import Case, check_all
from tests.robustness.mutate import (
    all_bytes,
    bit_flips,
    field_mutants,
    field_variants,
    npz_bytes,
    npz_with_raw_member,
    read_arrays,
    truncations,
)


class MotionCases:
    """Cases over motion inputs, cycling through ``commands`` (names of ``_argv``)."""

    def __init__(self, family: str, folder: Path, scene: Path, commands: tuple[str, ...]):
        self.family = family
        self.folder = folder
        self.scene = scene
        self.cases: list[Case] = []
        self._commands = itertools.cycle(commands)

    def add(self, mutation: str, path: Path, must_reject: bool = False,
            extra: tuple[str, ...] = ()) -> None:
        out = self.folder / f"out{len(self.cases)}"
        argv = {
            "info": ["motion", "info", str(path), "--json"],
            "import": ["motion", "import", str(path), "--out", str(out / "clip.npz")],
            "render": ["render", "--scene", str(self.scene), "--motion", str(path), "--out",
                       str(out / "frame.png"), "--size", "32x24"],
        }[next(self._commands)]
        reread = (lambda: load_motion(out / "clip.npz")) if argv[1] == "import" else None
        self.cases.append(Case(self.family, mutation, argv + list(extra), str(path),
                               must_reject, out, reread))

    def file(self, mutation: str, name: str, content: bytes, must_reject: bool = False,
             extra: tuple[str, ...] = ()) -> None:
        path = self.folder / f"{len(self.cases):03d}_{name}"
        path.write_bytes(content)
        self.add(mutation, path, must_reject, extra)


# ---------------------------------------------------------------------------------------------
# our .npz


MOTION_TEXT_FIELDS = ("action",)
MOTION_OPTIONAL = ("format", "body_backend", "action", "source_json")


def _motion_field_must_fail(key: str, variant: str) -> bool:
    if variant == "as text":
        return key not in MOTION_TEXT_FIELDS
    if key == "fps" and variant == "scalar":
        return False  # 1.5 fps is a frame rate
    return True


def test_motion_npz_mutants(bases, tmp_path, capsys):
    rng = np.random.default_rng(11)
    cases = MotionCases("motion npz", tmp_path, bases.scene, ("info", "render", "import"))
    arrays = read_arrays(bases.motion)
    for what, content in itertools.chain(all_bytes(bases.motion.read_bytes(), rng, 6, 6),
                                         all_bytes(npz_bytes(arrays), rng, 6, 6)):
        cases.file(what, "bytes.npz", content, must_reject=what.startswith("truncated"))
    for what, content, reject in field_mutants(arrays, MOTION_OPTIONAL, _motion_field_must_fail):
        cases.file(what, "field.npz", content, must_reject=reject)
    for what, content in _motion_npz_specials(arrays):
        cases.file(what, "special.npz", content, must_reject=True)
    check_all(cases.cases, capsys)


def _motion_npz_specials(arrays: dict[str, np.ndarray]) -> Iterator[tuple[str, bytes]]:
    frames = len(arrays["trans"])
    for name, fps in (("NaN", np.nan), ("inf", np.inf), ("0", 0.0), ("-30", -30.0),
                      ("1e6", 1e6), ("'30'", "30"), ("[30, 30]", [30.0, 30.0])):
        yield f"fps {name}", npz_bytes({**arrays, "fps": np.array(fps)})
    yield "trans header claims 10**12 frames", npz_with_raw_member(
        arrays, "trans", {"descr": "<f4", "fortran_order": False, "shape": (10**12, 3)},
        b"\0" * 48)
    yield "no frames", npz_bytes({**arrays, **{k: arrays[k][:0] for k in
                                               ("trans", "global_orient", "body_pose")}})
    yield "22 joints in body_pose", npz_bytes(
        {**arrays, "body_pose": np.zeros((frames, 22, 3), np.float32)})
    yield "body_backend 'nope'", npz_bytes({**arrays, "body_backend": np.array("nope")})
    yield "format_version 2", npz_bytes({**arrays, "format_version": np.array(2)})
    yield "source_json a list", npz_bytes({**arrays, "source_json": np.array("[1]")})
    yield "source_json a 5000-digit number", npz_bytes(
        {**arrays, "source_json": np.array('{"seed": ' + "1" * 5000 + "}")})
    yield "source_json nested deep", npz_bytes(
        {**arrays, "source_json": np.array("[" * 100000 + "]" * 100000)})
    yield "a .npy array", _npy_bytes(arrays["trans"])
    yield "betas one short", npz_bytes({**arrays, "betas": arrays["betas"][:-1]})
    yield "betas one extra", npz_bytes({**arrays, "betas": np.append(arrays["betas"], 0.5)})


def _npy_bytes(value: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, value)
    return buffer.getvalue()


def test_multi_sample_motion_mutants(bases, tmp_path, capsys):
    cases = MotionCases("motion npz K=2", tmp_path, bases.scene, ("info", "render"))
    motion = load_motion(bases.motion)
    arrays = read_arrays(save_motions([motion, motion], tmp_path / "two.npz"))
    cases.file("intact", "two.npz", npz_bytes(arrays))
    for what, change in (("num_samples 3", {"num_samples": np.array(3)}),
                         ("num_samples 0", {"num_samples": np.array(0)}),
                         ("num_samples -1", {"num_samples": np.array(-1)}),
                         ("num_samples 1.0", {"num_samples": np.array(1.0)}),
                         ("one action", {"action": arrays["action"][:1]}),
                         ("source_json one entry", {"source_json": np.array("[{}]")}),
                         ("source_json an object", {"source_json": np.array("{}")}),
                         ("betas of one sample", {"betas": arrays["betas"][0]}),
                         ("trans of one sample", {"trans": arrays["trans"][0]})):
        cases.file(what, "two.npz", npz_bytes({**arrays, **change}), must_reject=True)
    two = tmp_path / "two.npz"
    for index in ("2", "99"):
        cases.cases.append(Case(cases.family, f"--sample-index {index}",
                                ["motion", "info", str(two), "--sample-index", index],
                                str(two), must_reject=True))
    check_all(cases.cases, capsys)


# ---------------------------------------------------------------------------------------------
# BVH


def _replace_line(text: str, prefix: str, line: str) -> str:
    return re.sub(rf"^{re.escape(prefix)}.*$", line, text, count=1, flags=re.M)


def _bvh_variants(text: str) -> Iterator[tuple[str, str, bool]]:
    """Edits of a BVH text and whether a reader must refuse the result."""
    for value in ("nan", "inf", "-inf", "0", "-0.0166", "1e-9", "1e9", "abc", ""):
        yield (f"Frame Time: {value}", _replace_line(text, "Frame Time:", f"Frame Time: {value}"),
               True)
    frames = int(re.search(r"^Frames:\s*(\d+)", text, flags=re.M).group(1))  # type: ignore[union-attr]
    for value, must_reject in (("-5", True), ("0", True), (str(10**12), True), ("abc", True),
                               (str(frames + 1), True), (str(frames - 1), False)):
        yield f"Frames: {value}", _replace_line(text, "Frames:", f"Frames: {value}"), must_reject
    first_offset = re.search(r"OFFSET[^\n]*", text).group(0)  # type: ignore[union-attr]
    for value in ("nan nan nan", "inf 0 0", "1e300 0 0", "1 2"):
        yield f"root OFFSET {value}", text.replace(first_offset, f"OFFSET {value}", 1), True
    yield "all OFFSETs zero", re.sub(r"OFFSET[^\n]*", "OFFSET 0 0 0", text), True
    head, motion = text.split("MOTION", 1)
    rows = motion.strip().splitlines()
    first = rows[2].split()
    for value, must_reject in (("nan", True), ("inf", True), ("1e300", True), ("x", True),
                               ("1e5", False)):
        changed = rows[:2] + [" ".join([value] + first[1:])] + rows[3:]
        yield f"a value {value}", head + "MOTION\n" + "\n".join(changed) + "\n", must_reject
    yield "a row with an extra value", head + "MOTION\n" + "\n".join(
        rows[:2] + [rows[2] + " 0.0"] + rows[3:]) + "\n", True
    yield "no MOTION", text.replace("MOTION", "MOTON"), True
    yield "no HIERARCHY", text.replace("HIERARCHY", "HIERARCH"), True
    yield "a brace missing", text.replace("}", "", 1), True
    yield "a brace extra", text.replace("{", "{ } }", 1), True
    yield "CHANNELS count 7", text.replace("CHANNELS 6", "CHANNELS 7", 1), True
    yield "unknown channel", text.replace("Xposition", "Wposition", 1), True
    yield "unknown joint names", re.sub(r"Left", "Port", text), True
    yield "one joint only", head.split("JOINT")[0] + "}\n}\nMOTION" + motion, True
    yield "an unknown keyword", text.replace("OFFSET", "OFFSETS", 1), True
    for keep in (0, 1, 5, 40, len(head.splitlines()) + 1, len(head.splitlines()) + 3):
        yield f"cut after line {keep}", "\n".join(text.splitlines()[:keep]), True


def test_bvh_mutants(bases, tmp_path, capsys):
    rng = np.random.default_rng(12)
    cases = MotionCases("bvh", tmp_path, bases.scene, ("info", "import"))
    text = bases.bvh.read_text()
    cases.file("intact", "clip.bvh", text.encode())
    for what, changed, must_reject in _bvh_variants(text):
        cases.file(what, "clip.bvh", changed.encode(), must_reject)
    for what, content in all_bytes(text.encode(), rng, 6, 6):
        cases.file(what, "clip.bvh", content)
    cases.file("UTF-16", "clip.bvh", text.encode("utf-16"), must_reject=True)
    cases.file("a motion .npz named .bvh", "clip.bvh", bases.motion.read_bytes(),
               must_reject=True)
    cases.file("latin-1 junk in a joint name", "clip.bvh",
               text.replace("Hips", "H\xefps", 1).encode("latin-1"), must_reject=True)
    check_all(cases.cases, capsys)


def test_real_cmu_bvh_mutants(realdata, bases, tmp_path, capsys):
    rng = np.random.default_rng(13)
    cases = MotionCases("cmu bvh", tmp_path, bases.scene, ("info", "import"))
    real = (realdata / "cmu" / "131_02.bvh").read_bytes()
    motion_at = real.index(b"MOTION")
    for what, content in truncations(real, rng, 3, keep=(motion_at, motion_at + 20)):
        cases.file(what, "131_02.bvh", content)
    for what, content in bit_flips(real, rng, 3, stop=motion_at):
        cases.file(f"HIERARCHY {what}", "131_02.bvh", content)
    for what, changed, must_reject in itertools.islice(_bvh_variants(real.decode()), 0, 40, 4):
        cases.file(what, "131_02.bvh", changed.encode(), must_reject)
    check_all(cases.cases, capsys)


# ---------------------------------------------------------------------------------------------
# AMASS and BABEL


BETAS_REFUSED = ("one value NaN", "one value inf", "one value -inf", "one value 1e300",
                 "as text", "as bool", "as complex")


def _amass_field_must_fail(key: str, variant: str) -> bool:
    if key == "betas":
        return variant in BETAS_REFUSED  # any shape is read as a list of betas
    return variant != "transposed" or key in ("trans", "pose_body")


def test_amass_mutants(bases, tmp_path, capsys):
    rng = np.random.default_rng(14)
    cases = MotionCases("amass", tmp_path, bases.scene, ("info", "import"))
    arrays = read_arrays(bases.amass)
    for what, content in all_bytes(bases.amass.read_bytes(), rng, 4, 3):
        cases.file(what, "clip_stageii.npz", content, must_reject=what.startswith("truncated"))
    for key in ("trans", "pose_body", "mocap_frame_rate", "betas"):
        for variant, value in field_variants(arrays[key]):
            if key == "betas" and variant not in BETAS_REFUSED + ("scalar",):
                continue  # accepted like "scalar", and each accepted clip takes 0.5 s
            if key == "mocap_frame_rate" and variant == "scalar":
                continue  # 1.5 fps is a frame rate: 40 s of clip, slow to pose
            cases.file(f"{key} {variant}", "clip_stageii.npz", npz_bytes({**arrays, key: value}),
                       must_reject=_amass_field_must_fail(key, variant))
    cases.file("a pickled extra", "clip_stageii.npz",
               npz_bytes({**arrays, "markers": np.array([{"a": 1}], dtype=object)}))
    cases.file("mocap_frame_rate 1e6", "clip_stageii.npz",
               npz_bytes({**arrays, "mocap_frame_rate": np.array(1e6)}), must_reject=True)
    cases.file("no frame rate", "clip_stageii.npz", npz_bytes(
        {k: v for k, v in arrays.items() if k != "mocap_frame_rate"}), must_reject=True)
    poses = np.concatenate([arrays["root_orient"], arrays["pose_body"]], axis=1)
    smplh = {"trans": arrays["trans"], "mocap_framerate": arrays["mocap_frame_rate"]}
    cases.file("SMPL+H poses", "clip_poses.npz", npz_bytes({**smplh, "poses": poses}))
    cases.file("SMPL+H poses too narrow", "clip_poses.npz",
               npz_bytes({**smplh, "poses": poses[:, :30]}), must_reject=True)
    cases.file("SMPL+H poses 1-D", "clip_poses.npz",
               npz_bytes({**smplh, "poses": poses[0]}), must_reject=True)
    check_all(cases.cases, capsys)


def test_babel_mutants(bases, tmp_path, capsys):
    rng = np.random.default_rng(15)
    labels = json.loads(bases.babel.read_text())
    sequence = labels["7"]
    frame_label = sequence["frame_ann"]["labels"][0]
    cases: list[Case] = []

    def babel(what: str, content: bytes, must_reject: bool = False,
              amass: Path = bases.amass_root) -> None:
        path = tmp_path / f"{len(cases):03d}_train.json"
        path.write_bytes(content)
        out = tmp_path / f"out{len(cases)}"
        cases.append(Case("babel", what, ["motion", "babel", "--labels", str(path), "--amass",
                                          str(amass), "--action", "walk", "--out", str(out)],
                          str(path if amass == bases.amass_root else amass), must_reject,
                          out))

    def edited(**change: object) -> bytes:
        return json.dumps({"7": {**sequence, **change}}).encode()

    def label(**change: object) -> bytes:
        return edited(frame_ann={"labels": [{**frame_label, **change}]})

    babel("intact", bases.babel.read_bytes())
    for what, content in truncations(bases.babel.read_bytes(), rng, 3):
        babel(what, content, must_reject=True)
    for what, content in (("dur a string", edited(dur="2")), ("dur NaN", edited(dur=float("nan"))),
                          ("feat_p missing", edited(feat_p=None)),
                          ("feat_p a number", edited(feat_p=5)),
                          ("frame_ann a list", edited(frame_ann=[1])),
                          ("labels an object", edited(frame_ann={"labels": {"a": 1}})),
                          ("start_t a string", label(start_t="0")),
                          ("end_t missing", label(end_t=None)),
                          ("act_cat a string", label(act_cat="walk")),
                          ("a label a list", edited(frame_ann={"labels": [[1]]})),
                          ("a sequence a list", json.dumps({"7": [1]}).encode()),
                          ("a list of sequences", json.dumps([sequence]).encode())):
        babel(what, content, must_reject=True)
    babel("act_cat numbers", label(act_cat=[1, 2]))
    babel("dur a 5000-digit number", edited(dur=0).replace(b'"dur": 0', b'"dur": ' + b"1" * 5000),
          must_reject=True)
    babel("feat_p outside the root", edited(feat_p="../../../../etc/passwd_poses.npz"))
    escape = {"../../escape": {**sequence}}
    babel("a sequence id with slashes", json.dumps(escape).encode())
    babel("AMASS root missing", bases.babel.read_bytes(), must_reject=True,
          amass=tmp_path / "no_amass")
    check_all(cases, capsys)
    assert not list(tmp_path.parent.glob("escape*")), "a sequence id wrote outside --out"


def test_amass_root_with_a_damaged_clip_is_skipped(bases, tmp_path, capsys):
    """A BABEL segment whose AMASS clip is damaged is counted as skipped, not fatal."""
    root = tmp_path / "amass"
    shutil.copytree(bases.amass_root, root)
    clip = next(root.rglob("*.npz"))
    clip.write_bytes(clip.read_bytes()[:100])
    out = tmp_path / "out"
    cases = [Case("babel", "damaged AMASS clip",
                  ["motion", "babel", "--labels", str(bases.babel), "--amass", str(root),
                   "--out", str(out)], str(bases.babel), outputs=out)]
    check_all(cases, capsys)
