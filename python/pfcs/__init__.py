"""pfcs: parameter-free segmentation of demonstrations by similarity correlation.

>>> import pfcs
>>> seg = pfcs.segment(demo, {"reach": reach, "place": place}, metric="cos", mode="gaps")  # doctest: +SKIP
"""

from ._pfcs import __version__
from . import evaluate, io, preprocess
from .batch import BatchResult, segment_many
from .segment import METHODS, METRICS, MODES, Segment, Segmentation, labels, segment, similarity

__all__ = [
    "BatchResult",
    "METHODS",
    "METRICS",
    "MODES",
    "Segment",
    "Segmentation",
    "__version__",
    "evaluate",
    "io",
    "labels",
    "preprocess",
    "segment",
    "segment_many",
    "similarity",
]
