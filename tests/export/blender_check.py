"""Run by Blender's Python (the ``bpy`` module): import a GLB and a BVH the way a user's
Blender does and print, as JSON, what the test compares with our own posing.

    python blender_check.py FILE.glb GLB_BONE FILE.bvh BVH_BONE FRAME
"""

import json
import sys

import bpy


def _clear() -> None:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.context.scene.render.fps = 30


def _armature():
    (armature,) = [o for o in bpy.context.scene.objects if o.type == "ARMATURE"]
    return armature


def _head(armature, bone: str, frame: int) -> list[float]:
    bpy.context.scene.frame_set(frame)
    return list(armature.matrix_world @ armature.pose.bones[bone].head)


def _action_range(armature) -> list[float]:
    action = armature.animation_data.action
    return [float(action.frame_range[0]), float(action.frame_range[1])]


def main() -> None:
    glb, glb_bone, bvh, bvh_bone, frame = sys.argv[1:6]
    frame = int(frame)
    _clear()
    bpy.ops.import_scene.gltf(filepath=glb)
    armature = _armature()
    first, last = _action_range(armature)
    meshes = [o for o in bpy.context.scene.objects if o.type == "MESH"]
    gltf = {"bones": len(armature.data.bones), "frames": [first, last],
            "meshes": len(meshes), "vertices": max(len(m.data.vertices) for m in meshes),
            "head": _head(armature, glb_bone, round(first) + frame)}
    _clear()
    bpy.ops.import_anim.bvh(filepath=bvh, global_scale=1.0, frame_start=1,
                            use_fps_scale=False, update_scene_fps=True,
                            update_scene_duration=True, rotate_mode="NATIVE")
    armature = _armature()
    first, last = _action_range(armature)
    result = {"gltf": gltf, "bvh": {"bones": len(armature.data.bones),
                                     "frames": [first, last],
                                     "head": _head(armature, bvh_bone, round(first) + frame)}}
    print("RESULT " + json.dumps(result))


main()
