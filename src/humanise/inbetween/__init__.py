"""In-betweening (paper section 5.4, issue #21): RouteNet + PoseNet generate the motion
between a given start body and end body in a scene (docs/inbetween.md).

``Inbetweener.from_checkpoint(run=None)`` loads the shipped nets (or a ``humanise
train-inbetween`` run); ``.inbetween(scene, start, end, frames=60, k=1, seed=0)`` returns
the motions.
"""

from humanise.inbetween.inbetweener import Inbetweener, Inbetweening

__all__ = ["Inbetweener", "Inbetweening"]
