"""Scene and motion sources for synthesis: a folder of files, or ``procedural:N``.

``prepare_inputs`` turns every source item into the dataset's own files, once (a re-run
keeps what is there): normalised scenes in ``DIR/scenes``, 30 fps motions on the body model
in ``DIR/motions`` and their posed alignment data in ``DIR/prepared``. Items that cannot be
read are listed with the reason instead of stopping the run.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tqdm import tqdm

from humanise.errors import UserError
from humanise.motion.types import ACTIONS

if TYPE_CHECKING:
    from humanise.body.types import BodyModel

SCENE_SUFFIXES = (".npz", ".glb", ".gltf", ".ply")
MOTION_SUFFIXES = (".npz", ".bvh")
_PROCEDURAL = re.compile(r"^procedural:(\d+)$")


@dataclasses.dataclass(frozen=True)
class Item:
    id: str
    origin: str  # a path, "procedural:<seed>:<room type>" or "procedural:<action>:<seed>"


def _folder_items(folder: Path, suffixes: tuple[str, ...], what: str) -> list[Item]:
    if not folder.is_dir():
        raise UserError(f"{what} source is neither a folder nor procedural:N", folder)
    items = []
    for path in sorted(folder.iterdir()):
        if path.suffix.lower() in suffixes or (what == "scene" and path.is_dir()):
            items.append(Item(re.sub(r"[^A-Za-z0-9_.-]", "_", path.stem), str(path)))
    if not items:
        raise UserError(f"no {what} files ({', '.join(suffixes)}) in the folder", folder)
    return items


def scene_items(source: str) -> list[Item]:
    """``procedural:N``: N rooms, seeds 0, 1, ..., cycling through the room types (so every
    action finds targets: beds and sofas are in bedrooms and living rooms)."""
    from humanise.scene import ROOM_TYPES

    match = _PROCEDURAL.match(source)
    if match:
        count = int(match.group(1))
        return [Item(f"proc{seed:04d}",
                     f"procedural:{seed}:{ROOM_TYPES[seed % len(ROOM_TYPES)]}")
                for seed in range(count)]
    return _folder_items(Path(source), SCENE_SUFFIXES, "scene")


def motion_items(source: str) -> list[Item]:
    """``procedural:N``: N clips spread evenly over the four actions (seeds 0, 1, ...)."""
    match = _PROCEDURAL.match(source)
    if match:
        count = int(match.group(1))
        return [Item(f"{ACTIONS[k % 4]}_{k // 4:05d}", f"procedural:{ACTIONS[k % 4]}:{k // 4}")
                for k in range(count)]
    return _folder_items(Path(source), MOTION_SUFFIXES, "motion")


def prepare_scene_file(item: Item, out: Path, points_per_m2: float) -> Path:
    from humanise.scene import load, normalise, procedural, save_scene

    path = out / "scenes" / f"{item.id}.npz"
    if path.exists():
        return path
    if item.origin.startswith("procedural:"):
        _, seed, room_type = item.origin.split(":")
        scene = procedural(int(seed), room_type, points_per_m2=points_per_m2)
    else:
        scene = normalise(load(item.origin))
    scene = dataclasses.replace(scene, scene_id=item.id)
    usable = [o for o in scene.objects if o.label not in ("wall", "floor", "ceiling")]
    if not usable:
        raise UserError("no usable object in the scene", item.origin)
    save_scene(scene, path)
    return path


def prepare_motion_file(item: Item, out: Path, model: BodyModel) -> Path:
    from humanise.motion import load, load_motion, save_motion
    from humanise.motion.procedural import procedural
    from humanise.synth.prepared import prepare_motion, save_prepared
    from humanise.synth.shard import prepared_path

    path = out / "motions" / f"{item.id}.npz"
    if path.exists():
        if not prepared_path(out, item.id).exists():  # killed in between
            save_prepared(prepare_motion(load_motion(path), model), prepared_path(out, item.id))
        return path
    if item.origin.startswith("procedural:"):
        _, action, seed = item.origin.split(":")
        motion = procedural(action, int(seed), model=model)
    else:
        motion = load(item.origin, model)
    if motion.action not in ACTIONS:
        raise UserError(f"motion action {motion.action!r} is not one of {', '.join(ACTIONS)} "
                        "(label it when importing: humanise motion import --action)",
                        item.origin)
    if motion.duration < 1.0 - 1e-6:
        raise UserError(f"motion too short ({motion.duration:.2f} s; at least 1 s)",
                        item.origin)
    motion.source = {**motion.source, "motion_id": item.id}
    save_prepared(prepare_motion(motion, model), prepared_path(out, item.id))
    save_motion(motion, path)
    return path


def _bad(kind: str, item: Item, err: Exception) -> dict:
    return {"kind": kind, "id": item.id, "origin": item.origin, "reason": str(err)}


def scene_input(item: Item, out: Path, points_per_m2: float) -> dict | None:
    """Write one scene file (a worker task); the bad-input entry when it cannot be."""
    try:
        prepare_scene_file(item, out, points_per_m2)
    except (UserError, ValueError, OSError) as err:
        return _bad("scene", item, err)
    return None


def prepare_inputs(scenes: list[Item], motions: list[Item], out: Path, model: BodyModel,
                   points_per_m2: float, run: Any = None
                   ) -> tuple[list[str], list[str], list[dict]]:
    """Write the dataset's scene and motion files; return the ids that made it and the
    bad inputs (``{"kind", "id", "origin", "reason"}``). The scenes go to ``run`` (an
    executor: they need no body model) while the motions are prepared here."""
    from humanise.synth.executors import Serial

    run = run or Serial()
    scene_tasks = [run.submit(scene_input, item, out, points_per_m2) for item in scenes]
    bad: list[dict] = []
    good_motions = []
    for item in tqdm(motions, desc="motions", unit="clip", leave=False):
        try:
            prepare_motion_file(item, out, model)
            good_motions.append(item.id)
        except (UserError, ValueError, OSError) as err:
            bad.append(_bad("motion", item, err))
    failed = {}
    for entry in tqdm(run.completed(scene_tasks), total=len(scenes), desc="scenes",
                      unit="scene", leave=False):
        if entry is not None:
            failed[entry["id"]] = entry
    good_scenes = [item.id for item in scenes if item.id not in failed]
    return good_scenes, good_motions, [failed[i.id] for i in scenes if i.id in failed] + bad
