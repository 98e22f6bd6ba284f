"""humanise: language-conditioned human motion generation in 3D scenes.

Importing the package is cheap: subpackages load their heavy dependencies (torch, anny)
only when they are used.

    from humanise import Generator
    from humanise.scene import procedural

    generator = Generator.from_checkpoint()  # the shipped model; or a run folder
    result = generator.generate(procedural(1000), "sit on the sofa", k=10, frames=60)
    result.motions, result.target_object, result.object_probabilities
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("humanise")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"

__all__ = ["Generator", "__version__"]


def __getattr__(name: str):
    # the public API loads torch only when asked for
    if name == "Generator":
        from humanise.model.generator import Generator

        return Generator
    raise AttributeError(f"module 'humanise' has no attribute {name!r}")
