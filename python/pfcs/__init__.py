"""pfcs: parameter-free segmentation of demonstrations by similarity correlation.

>>> import pfcs
>>> seg = pfcs.segment(demo, {"reach": reach, "place": place}, metric="cos", mode="gaps")  # doctest: +SKIP
"""

from ._pfcs import __version__
from . import evaluate, io, preprocess
from .batch import BatchResult, segment_many
from .online import WarpStream
from .segment import ALL_METRICS, METHODS, METRICS, MODES, WARP_MODES, Segment, Segmentation, labels, segment, similarity

__all__ = [
    "WarpStream",
    "BatchResult",
    "METHODS",
    "METRICS",
    "ALL_METRICS",
    "WARP_MODES",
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
