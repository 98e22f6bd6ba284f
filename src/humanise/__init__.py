"""humanise: language-conditioned human motion generation in 3D scenes.

Importing the package is cheap: the public API below loads its modules (and torch, anny)
only when a name is first used.

    from humanise import Generator, load_scene

    generator = Generator.from_checkpoint()  # the shipped model; or a run folder
    result = generator.generate(load_scene("procedural:1000"), "sit on the sofa", k=10)
    result.motions, result.target_object, result.object_probabilities

- ``Generator``: a trained model (``Generator.from_checkpoint(run=None)``) that grounds a
  sentence in a scene and generates motions (``humanise.model.generator``);
- ``Inbetweener``: the motion between a start body and an end body in a scene
  (``Inbetweener.from_checkpoint(run=None).inbetween(scene, start, end, frames=, k=)``;
  ``humanise.inbetween``, docs/inbetween.md);
- ``StartState``: a body to start (or end) at, from frames of motions
  (``StartState.from_motions(motions, frame)``; ``humanise.model.continuation``);
- ``load_scene(spec)``: a scene from a path (ScanNet folder, .glb/.gltf, our .npz) or
  ``procedural:SEED`` (``humanise.scene.specs``);
- ``load_motion(path, index=0)``, ``load_motions(path)``: motions from a file of ours
  (``humanise generate`` output, a dataset's clip; ``humanise.motion.io``);
- ``import_motion(path)``: any supported motion file (BVH, AMASS npz, ours) retargeted to
  the canonical body at 30 fps (``humanise.motion.load``);
- ``save_motions(motions, path)``: write K motions of one length in our format;
- ``open_dataset(root)``: a synthesised dataset, sample by sample (``humanise.data``);
- ``Scene``, ``Motion``: the two data types everything passes around.
"""

from importlib import import_module

from humanise.version import __version__

# name -> (module, attribute): resolved on first use, so `import humanise` stays light
_PUBLIC = {
    "Generator": ("humanise.model.generator", "Generator"),
    "Inbetweener": ("humanise.inbetween.inbetweener", "Inbetweener"),
    "StartState": ("humanise.model.continuation", "StartState"),
    "load_scene": ("humanise.scene.specs", "load_scene_spec"),
    "load_motion": ("humanise.motion.io", "load_motion"),
    "load_motions": ("humanise.motion.io", "load_motions"),
    "save_motions": ("humanise.motion.io", "save_motions"),
    "import_motion": ("humanise.motion", "load"),
    "open_dataset": ("humanise.data.dataset", "open_dataset"),
    "Scene": ("humanise.scene.types", "Scene"),
    "Motion": ("humanise.motion.types", "Motion"),
}

__all__ = [*_PUBLIC, "__version__"]


def __getattr__(name: str):
    if name in _PUBLIC:
        module, attribute = _PUBLIC[name]
        value = getattr(import_module(module), attribute)
        globals()[name] = value  # later lookups skip this function
        return value
    raise AttributeError(f"module 'humanise' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_PUBLIC))
