import os
from typing import Any, Callable, Dict, List, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

class Error(Exception): ...
class BadInput(Error): ...

class Clip:
    @property
    def frames(self) -> int: ...
    @property
    def frame_time(self) -> float: ...
    @property
    def path(self) -> str: ...
    @property
    def joints(self) -> List[str]: ...
    @property
    def parents(self) -> List[Optional[int]]: ...
    @property
    def channel_names(self) -> List[str]: ...
    @property
    def channels(self) -> npt.NDArray[np.float64]: ...
    @property
    def metres_per_unit(self) -> float: ...
    @property
    def unit(self) -> str: ...
    def positions(self, units: str = "m") -> npt.NDArray[np.float64]: ...

class Report:
    keyframes: npt.NDArray[np.int64]
    frame_error_cm: Optional[npt.NDArray[np.float64]]
    over_threshold: Optional[str]
    def __getattr__(self, name: str) -> Any: ...
    def to_dict(self) -> Dict[str, Any]: ...
    def to_json(self) -> str: ...

PathOrBytes = Union[str, os.PathLike[str], bytes, bytearray, memoryview]

def load(
    source: PathOrBytes,
    format: Optional[str] = None,
    *,
    skeleton: Optional[Union[str, os.PathLike[str]]] = None,
    fps: Optional[float] = None,
    animation: Optional[str] = None,
    units: Optional[str] = None,
) -> Clip: ...
def extract(
    clip: Union[Clip, str, os.PathLike[str]],
    *,
    method: str = "gwo",
    metric: Optional[str] = None,
    interp: Optional[str] = None,
    count: Optional[int] = None,
    ratio: Optional[float] = None,
    tolerance: Optional[Union[str, float]] = None,
    per_channel: bool = False,
    weight: float = 0.3,
    seed: int = 0,
    max_gap: Optional[int] = None,
    keep_tpose: bool = False,
    raw_angles: bool = False,
    units: Optional[str] = None,
    paper: bool = False,
) -> Report: ...
def extract_positions(
    positions: npt.ArrayLike,
    *,
    fps: float,
    parents: Optional[Sequence[Optional[int]]] = None,
    units: str = "m",
    method: str = "gwo",
    interp: Optional[str] = None,
    count: Optional[int] = None,
    ratio: Optional[float] = None,
    tolerance: Optional[Union[str, float]] = None,
    weight: float = 0.3,
    seed: int = 0,
    max_gap: Optional[int] = None,
) -> Report: ...

Keys = Union[Report, str, Sequence[int], npt.NDArray[np.int64]]

def reconstruct(
    clip: Union[Clip, str, os.PathLike[str]],
    keys: Keys,
    *,
    interp: Optional[str] = None,
    raw_angles: bool = False,
) -> Clip: ...
def score(
    clip: Union[Clip, str, os.PathLike[str]],
    keys: Keys,
    *,
    max_rmse: Optional[Union[str, float]] = None,
    max_error: Optional[Union[str, float]] = None,
    interp: Optional[str] = None,
    metric: Optional[str] = None,
    weight: float = 0.3,
    units: Optional[str] = None,
) -> Report: ...

class Failure:
    path: str
    error: str
    bad_input: bool
    def __bool__(self) -> bool: ...

def extract_many(
    paths: Sequence[Union[str, os.PathLike[str]]],
    *,
    jobs: Optional[int] = None,
    progress: Optional[Callable[[int, int, str], Any]] = None,
    frame_errors: bool = False,
    **kwargs: Any,
) -> List[Union[Report, Failure]]: ...

class Comparison:
    rows: List[Dict[str, Any]]
    def markdown(self) -> str: ...
    def csv(self) -> str: ...
    def to_dict(self) -> Dict[str, Any]: ...
    def to_json(self) -> str: ...

def compare(
    clips: Sequence[Union[Clip, str, os.PathLike[str]]],
    *,
    methods: Optional[Sequence[str]] = None,
    seeds: int = 3,
    weight: float = 0.3,
    metric: Optional[str] = None,
    interp: Optional[str] = None,
    keep_tpose: bool = False,
    raw_angles: bool = False,
    units: Optional[str] = None,
    paper: bool = False,
) -> Comparison: ...
