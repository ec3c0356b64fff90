"""Type stubs of the compiled core (crates/pfcs-python)."""

from typing import Optional

import numpy as np
import numpy.typing as npt

__version__: str
METRICS: list[str]
MODES: list[str]
METHODS: list[str]
OCCURRENCES: list[str]

def similarity(
    demo: npt.NDArray[np.float64],
    subtask: npt.NDArray[np.float64],
    metric: str,
    method: str,
    memory_limit: Optional[int] = None,
) -> npt.NDArray[np.float64]: ...
def segment(
    demo: npt.NDArray[np.float64],
    subtasks: list[npt.NDArray[np.float64]],
    names: Optional[list[str]],
    metric: str,
    mode: str,
    method: str,
    memory_limit: Optional[int] = None,
) -> tuple[
    npt.NDArray[np.int64],
    list[npt.NDArray[np.float64]],
    list[tuple[int, int, int, float]],
]: ...
def side_by_side(parts: list[npt.NDArray[np.float64]]) -> npt.NDArray[np.float64]: ...
def score_matrix(curves: list[npt.NDArray[np.float64]], demo_len: int) -> npt.NDArray[np.float64]: ...
def plan(demo_len: int, subtask_lens: list[int], d: int, metric: str, method: str) -> dict[str, str | int | float]: ...
def labels(
    demo: npt.NDArray[np.float64],
    subtasks: list[npt.NDArray[np.float64]],
    names: Optional[list[str]],
    metric: str,
    mode: str,
    method: str,
    memory_limit: Optional[int] = None,
) -> npt.NDArray[np.int64]: ...
def warp(
    demo: npt.NDArray[np.float64],
    templates: list[npt.NDArray[np.float64]],
    classes: list[int],
    names: Optional[list[str]],
    occurrence: str,
    stride: int,
    order: Optional[list[int]] = None,
    exact_classes: Optional[int] = None,
    runner_up: bool = True,
    features: str = "raw",
    channels: Optional[list[tuple[int, int]]] = None,
    fixed_resolution: bool = False,
    memory_limit: Optional[int] = None,
    costs: bool = True,
    max_advance: Optional[int] = None,
) -> tuple[list[tuple[int, int, int, int, float, float]], float]: ...
class WarpStream:
    def __init__(
        self,
        templates: list[npt.NDArray[np.float64]],
        classes: list[int],
        names: Optional[list[str]] = None,
        occurrence: str = "subset",
        stride: int = 0,
        order: Optional[list[int]] = None,
        max_advance: Optional[int] = None,
        features: str = "auto",
        channels: Optional[list[tuple[int, int]]] = None,
        max_delay: Optional[int] = None,
        memory_limit: Optional[int] = None,
    ) -> None: ...
    def push(self, samples: npt.NDArray[np.float64]) -> list[tuple[int, int, int, int, float]]: ...
    def finish(self) -> list[tuple[int, int, int, int, float]]: ...
    @property
    def dims(self) -> int: ...
    @property
    def stride(self) -> int: ...
    @property
    def samples_seen(self) -> int: ...
