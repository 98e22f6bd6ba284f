"""Scene and motion sources for synthesis: a folder of files, ``procedural:N`` or
``procedural:A-B`` (seeds A to B).

``prepare_inputs`` turns every source item into the dataset's own files, once (a re-run
keeps what is there): normalised scenes in ``DIR/scenes``, 30 fps motions on the body model
in ``DIR/motions`` and their posed alignment data in ``DIR/prepared``. Items that cannot be
read are listed with the reason instead of stopping the run.

``--motions procedural:N`` makes clips fitted to each scene's targets
(``humanise.synth.fitted``): each scene's plan comes back from the worker that wrote it,
and the clips it names become worker tasks as the plans arrive.
"""

from __future__ import annotations

import dataclasses
import logging
import re
from collections import Counter
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tqdm import tqdm

from humanise.data.format import motion_path, prepared_path, scene_path
from humanise.errors import UserError, WriteError
from humanise.scene import SCANNET_MESH
from humanise.scene.specs import procedural_seeds
from humanise.synth.actions import REGISTRY

if TYPE_CHECKING:
    from humanise.body.types import BodyModel
    from humanise.scene.types import Scene
    from humanise.synth.body_volume import CollisionRule

log = logging.getLogger(__name__)

SCENE_SUFFIXES = (".npz", ".glb", ".gltf", ".ply")
MOTION_SUFFIXES = (".npz", ".bvh")
_FITTED = re.compile(r"^procedural:(\d+)$")  # motions: N fitted clips per action


@dataclasses.dataclass(frozen=True)
class Item:
    id: str
    origin: str  # a path, "procedural:<seed>:<room type>" or "fitted:<action>:<bin>:..."


def _item_id(path: Path) -> str:
    stem = path.name[:-len(SCANNET_MESH)] if path.name.endswith(SCANNET_MESH) else path.stem
    return re.sub(r"[^A-Za-z0-9_.-]", "_", stem)


def _folder_items(folder: Path, suffixes: tuple[str, ...], what: str) -> list[Item]:
    """The folder's inputs, ids from their names; names that map to one id (``a b.npz``,
    ``a_b.npz``) get ``-2``, ``-3``, ... in name order, and the log says so."""
    if not folder.is_dir():
        raise UserError(f"{what} source is neither a folder nor procedural:N (or, for "
                        "scenes, procedural:A-B)", folder)
    items: list[Item] = []
    taken: set[str] = set()
    for path in sorted(folder.iterdir()):
        if path.suffix.lower() in suffixes or (what == "scene" and path.is_dir()):
            base = item_id = _item_id(path)
            copy = 1
            while item_id in taken:
                copy += 1
                item_id = f"{base}-{copy}"
            if item_id != base:
                log.warning("%s: its id %r is taken by another %s; it is %r", path, base, what,
                            item_id)
            taken.add(item_id)
            items.append(Item(item_id, str(path)))
    if not items:
        raise UserError(f"no {what} files ({', '.join(suffixes)}) in the folder", folder)
    return items


def scene_items(source: str) -> list[Item]:
    """``procedural:N``: N rooms, seeds 0, 1, ..., N - 1; ``procedural:A-B``: seeds A to B
    (rooms a model trained on ``procedural:N`` never saw, for N <= A). The room type cycles
    with the seed (so every action finds targets: beds and sofas are in bedrooms and living
    rooms)."""
    from humanise.scene import ROOM_TYPES

    seeds = procedural_seeds(source)
    if seeds is not None:
        return [Item(f"proc{seed:04d}",
                     f"procedural:{seed}:{ROOM_TYPES[seed % len(ROOM_TYPES)]}")
                for seed in seeds]
    return _folder_items(Path(source), SCENE_SUFFIXES, "scene")


def fitted_per_action(source: str) -> int | None:
    """N of ``procedural:N`` (clips fitted to each scene, ``humanise.synth.fitted``), else
    None (a folder of clips)."""
    match = _FITTED.match(source)
    return int(match.group(1)) if match else None


def motion_items(source: str) -> list[Item]:
    """The clips of a folder; none for ``procedural:N`` (they come with the scene plans)."""
    if fitted_per_action(source) is not None:
        return []
    return _folder_items(Path(source), MOTION_SUFFIXES, "motion")


def prepare_scene_file(item: Item, out: Path, points_per_m2: float) -> Scene:
    """The dataset's copy of a scene: written once, read back on a re-run."""
    from humanise.scene import load, load_scene, normalise, procedural, save_scene

    path = scene_path(out, item.id)
    if path.exists():
        return load_scene(path)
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
    return scene


def prepare_motion_file(item: Item, out: Path, model: BodyModel, rule: CollisionRule
                        ) -> str | None:
    """Write one clip's motion and prepared files (once) and give its action."""
    from humanise.motion import load, load_motion, save_motion
    from humanise.motion.types import check_body
    from humanise.synth.actions import procedural
    from humanise.synth.fitted import Fit
    from humanise.synth.prepared import prepare_motion, save_prepared

    path = motion_path(out, item.id)
    if path.exists():
        if not prepared_path(out, item.id).exists():  # killed in between
            motion = load_motion(path)
            save_prepared(prepare_motion(motion, model, rule=rule), prepared_path(out, item.id))
            return motion.action
        if item.origin.startswith("fitted:"):  # its action is in its name: no need to read
            return item.origin.split(":")[1]
        return load_motion(path).action
    if item.origin.startswith("fitted:"):
        _, action, bin_, _, seed = item.origin.split(":")
        motion = procedural(action, int(seed), model=model, **Fit(action, bin_).style())
    else:
        motion = load(item.origin, model)
        check_body(motion, model, item.origin)
    if motion.action not in REGISTRY:
        raise UserError(f"motion action {motion.action!r} is not one of {', '.join(REGISTRY)} "
                        "(label it when importing: humanise motion import --action)",
                        item.origin)
    if motion.duration < 1.0 - 1e-6:
        raise UserError(f"motion too short ({motion.duration:.2f} s; at least 1 s)",
                        item.origin)
    motion.source = {**motion.source, "motion_id": item.id}
    save_prepared(prepare_motion(motion, model, rule=rule), prepared_path(out, item.id))
    save_motion(motion, path)
    return motion.action


def _bad(kind: str, item: Item, err: Exception) -> dict:
    """A bad input's manifest entry. Readers raise ``UserError`` for what they recognise
    as malformed; anything else a file makes them do is recorded with its type, so one
    strange file does not sink a long run."""
    if isinstance(err, WriteError):  # the output's fault, not the input's: stop the run
        raise err
    reason = str(err) if isinstance(err, UserError) else f"{type(err).__name__}: {err}"
    if not isinstance(err, UserError):
        log.debug("%s %s failed", kind, item.origin, exc_info=err)
    return {"kind": kind, "id": item.id, "origin": item.origin, "reason": reason}


def scene_input(item: Item, out: Path, points_per_m2: float,
                fitted: tuple[int, int] | None, actions: tuple[str, ...] | None = None) -> dict:
    """Write one scene file (a worker task): ``{"id", "bad"}`` with the bad-input entry
    when it cannot be, else ``{"id", "plan"}`` with its fitted clips of ``actions`` (None:
    every one) when ``fitted`` is ``(seed, N)`` (``humanise.synth.fitted.plan_scene``)."""
    try:
        scene = prepare_scene_file(item, out, points_per_m2)
        if fitted is None:
            return {"id": item.id, "plan": None}
        from humanise.synth.fitted import plan_scene

        plan = plan_scene(scene, *fitted, actions=actions)
    except Exception as err:  # noqa: BLE001 (see _bad)
        return {"id": item.id, "bad": _bad("scene", item, err)}
    return {"id": item.id, "plan": {"clips": [dataclasses.asdict(c) for c in plan.clips],
                                    "usable": plan.usable, "fitted": plan.fitted}}


@dataclasses.dataclass
class Inputs:
    scenes: list[str]  # usable scene ids, in source order
    motions: list[str]  # usable motion ids
    bad: list[dict]  # {"kind", "id", "origin", "reason"}
    pairs: dict[str, dict[str, list[int] | None]]  # scene -> motion -> its targets (None: any)
    usable: dict[str, int]  # fitted clips: usable (target, action) pairs per action
    fitted: dict[str, int]  # ... of them with a fitted clip


def motion_input(item: Item, out: Path, backend: str, rule: CollisionRule) -> dict:
    """Make one clip's files (a worker task): ``{"id", "action"}``, or ``{"id", "bad"}``
    when it cannot be.
    The body model is loaded once per process (``body.load`` keeps it) and poses on one
    torch thread, so the floats are the same whichever worker, or how many, made the clip."""
    import torch

    from humanise import body

    torch.set_num_threads(1)  # every time: a caller's process may have changed it since
    try:
        action = prepare_motion_file(item, out, body.load(backend), rule)
    except Exception as err:  # noqa: BLE001 (see _bad)
        return {"id": item.id, "bad": _bad("motion", item, err)}
    return {"id": item.id, "action": action}


def prepare_inputs(scenes: list[Item], motions: list[Item], out: Path, backend: str,
                   points_per_m2: float, rule: CollisionRule, run: Any = None,
                   fitted: tuple[int, int] | None = None, progress: bool = True,
                   actions: tuple[str, ...] | None = None) -> Inputs:
    """Write the dataset's scene and motion files and say which pairs to align, all as
    tasks of ``run`` (an executor): a folder's clips and the scenes first, then the clips
    the scene plans name, as the plans arrive. ``actions``: align clips of these only
    (None: every action)."""
    from humanise.synth.executors import Serial

    run = run or Serial()
    clip_tasks = [run.submit(motion_input, item, out, backend, rule) for item in motions]
    scene_tasks = [run.submit(scene_input, item, out, points_per_m2, fitted, actions)
                   for item in scenes]
    results: dict[str, dict] = {}
    planned: set[str] = set()
    bar = tqdm(total=len(scenes), desc="scenes", unit="scene", leave=False,
               disable=not progress)
    for entry in run.completed(scene_tasks):
        results[entry["id"]] = entry
        for clip in (entry.get("plan") or {}).get("clips", []):
            if clip["motion_id"] not in planned:
                planned.add(clip["motion_id"])
                clip_tasks.append(run.submit(motion_input, Item(clip["motion_id"],
                                                                clip["origin"]),
                                             out, backend, rule))
        bar.update(1)
        bar.set_postfix_str(f"{len(planned)} fitted clips")
    bar.close()
    made: dict[str, bool] = {}
    bad: list[dict] = []
    for entry in tqdm(run.completed(clip_tasks), total=len(clip_tasks), desc="clips",
                      unit="clip", leave=False, disable=not progress):
        made[entry["id"]] = "bad" not in entry
        if "bad" in entry:
            bad.append(entry["bad"])
        elif actions is not None and entry["action"] not in actions:
            made[entry["id"]] = False  # a folder's clip of another action: not aligned
    good_motions = [i.id for i in motions if made[i.id]]
    bad.sort(key=lambda b: b["id"])  # finish order is no order
    good_scenes = [i.id for i in scenes if "bad" not in results[i.id]]
    pairs: dict[str, dict[str, list[int] | None]] = {}
    usable: Counter[str] = Counter()
    fitted_pairs: Counter[str] = Counter()
    for scene_id in good_scenes:
        plan = results[scene_id]["plan"]
        if plan is None:
            pairs[scene_id] = {m: None for m in good_motions}
            continue
        pairs[scene_id] = {c["motion_id"]: list(c["targets"]) for c in plan["clips"]
                           if made[c["motion_id"]]}
        usable.update(plan["usable"])
        fitted_pairs.update(plan["fitted"])
    motion_ids = sorted(m for m, ok in made.items() if ok) if fitted else good_motions
    return Inputs(good_scenes, motion_ids,
                  [results[i.id]["bad"] for i in scenes if "bad" in results[i.id]] + bad,
                  pairs, dict(usable), dict(fitted_pairs))
