import os
from typing import Any, Dict, List, Optional, Sequence, Union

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
    frame_error_cm: npt.NDArray[np.float64]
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
