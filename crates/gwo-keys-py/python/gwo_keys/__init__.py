"""Keyframe extraction for motion capture, from Python.

The same library as the ``gwo-keys`` command, on numpy arrays: ``load`` reads
any clip the command reads (BVH, ASF/AMC, glTF), ``extract`` gives the same
report as ``gwo-keys extract --stable`` with the same defaults, and
``extract_positions`` keys a ``[frames, joints, 3]`` array of joint positions
from any source (SMPL joints from AMASS, a network's output, a retargeted
skeleton).

    >>> import gwo_keys
    >>> clip = gwo_keys.load("walk.bvh")
    >>> report = gwo_keys.extract(clip, tolerance="1cm")
    >>> report.keyframes, report.position_rmse_cm

Errors are ``gwo_keys.BadInput`` (a malformed clip or a bad argument: what
the command exits 2 on) or ``gwo_keys.Error`` (anything else), with the
command's one-line messages. The work runs with the GIL released.
"""

from __future__ import annotations

import json
import os
from typing import Any, Callable, Dict, List, Optional, Sequence, Union

import numpy as np

from . import _native
from ._native import BadInput, Clip, Error

__all__ = [
    "BadInput",
    "Clip",
    "Comparison",
    "Error",
    "Failure",
    "Report",
    "compare",
    "extract",
    "extract_many",
    "extract_positions",
    "load",
    "reconstruct",
    "score",
    "__version__",
]

__version__ = _native.version()


class Report:
    """One extraction's report: every field of the command's JSON report as
    an attribute (``report.count``, ``report.position_rmse_cm``, ...), plus
    ``keyframes`` as an int64 array and ``frame_error_cm``, the largest
    joint displacement of each frame of the rebuild, in cm."""

    __slots__ = ("_fields", "_json", "keyframes", "frame_error_cm", "over_threshold")

    def __init__(
        self,
        text: str,
        keyframes: Optional[np.ndarray] = None,
        frame_error_cm: Optional[np.ndarray] = None,
        over_threshold: Optional[str] = None,
    ) -> None:
        self._json = text
        self._fields: Dict[str, Any] = json.loads(text)
        if keyframes is None:
            keyframes = self._fields["keyframes"]
        self.keyframes = np.ascontiguousarray(keyframes, dtype=np.int64)
        self.frame_error_cm = (
            None if frame_error_cm is None else np.ascontiguousarray(frame_error_cm, dtype=np.float64)
        )
        # score(): why the keys break a threshold, in one line (None when they keep it).
        self.over_threshold = over_threshold

    def __getattr__(self, name: str) -> Any:
        try:
            return self._fields[name]
        except KeyError:
            raise AttributeError(f"the report has no field {name!r}") from None

    def __dir__(self):
        return sorted(set(self._fields) | {"keyframes", "frame_error_cm", "over_threshold", "to_dict", "to_json"})

    def to_dict(self) -> Dict[str, Any]:
        """The report as the command writes it, parsed (a fresh copy)."""
        return json.loads(self._json)

    def to_json(self) -> str:
        """The report's JSON text, byte for byte what ``gwo-keys extract --stable`` prints (without its newline)."""
        return self._json

    def __repr__(self) -> str:
        f = self._fields
        return (
            f"Report({f.get('file')!r}, method={f.get('method')!r}, count={f.get('count')}, "
            f"position_rmse_cm={f.get('position_rmse_cm')})"
        )


PathOrBytes = Union[str, "os.PathLike[str]", bytes, bytearray, memoryview]


def load(
    source: PathOrBytes,
    format: Optional[str] = None,
    *,
    skeleton: Optional[Union[str, "os.PathLike[str]"]] = None,
    fps: Optional[float] = None,
    animation: Optional[str] = None,
    units: Optional[str] = None,
) -> Clip:
    """Reads a clip from a path or from the file's bytes.

    ``format`` (``bvh``, ``amc``, ``glb``, ``gltf``) names the format where the
    bytes do not tell; ``skeleton`` is an AMC's ASF, ``fps`` an AMC's frame rate
    (120 by default) or the rate a glTF animation is sampled at, ``animation``
    a glTF animation's name or index, ``units`` the clip's unit (``auto``, the
    default, guesses it from the standing height).
    """
    if isinstance(source, (bytearray, memoryview)):
        source = bytes(source)
    if isinstance(source, os.PathLike):
        source = os.fspath(source)
    if skeleton is not None:
        skeleton = os.fspath(skeleton)
    return _native.load(source, format, skeleton=skeleton, fps=fps, animation=animation, units=units)


def _paper_form(paper: bool, metric: Optional[str], raw_angles: bool) -> "tuple[Optional[str], bool]":
    """``paper=True`` as the command's ``--paper``: the channel metric on the
    Euler angles as written; it refuses a metric or raw_angles beside it."""
    if not paper:
        return metric, raw_angles
    if metric is not None or raw_angles:
        raise BadInput("paper=True is metric='channels' with raw_angles=True; give it alone")
    return "channels", True


def extract(
    clip: Union[Clip, str, "os.PathLike[str]"],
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
) -> Report:
    """Extracts keys as ``gwo-keys extract --stable`` does, with its defaults:
    the joint-position metric, straight lines between keys, continuous angles,
    a T-pose lead-in left out, GWO with seed 0. ``count``, ``ratio`` and
    ``tolerance`` (a length such as ``"1cm"`` or ``"0.5%"``, or a number in file
    units) are the command's ``--count``, ``--ratio`` and ``--tolerance``;
    ``paper=True`` is ``--paper`` (the channel metric on the angles as written)."""
    if isinstance(clip, os.PathLike):
        clip = os.fspath(clip)
    metric, raw_angles = _paper_form(paper, metric, raw_angles)
    text, keys, errors = _native.extract(
        clip,
        method=method,
        metric=metric,
        interp=interp,
        count=count,
        ratio=ratio,
        tolerance=tolerance,
        per_channel=per_channel,
        weight=weight,
        seed=seed,
        max_gap=max_gap,
        keep_tpose=keep_tpose,
        raw_angles=raw_angles,
        units=units,
    )
    return Report(text, keys, errors)


def extract_positions(
    positions: np.ndarray,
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
) -> Report:
    """Keys for a ``[frames, joints, 3]`` array of joint positions from any
    source: the joint-position metric on the points as given (each point
    lerped between keys; no skeleton needed). ``units`` is the array's unit
    of length (the report's cm follow from it); ``parents`` only names the
    bones and does not change the keys."""
    array = np.ascontiguousarray(positions, dtype=np.float64)
    if array.ndim != 3:
        raise BadInput(f"positions must be [frames, joints, 3], got an array of shape {array.shape}")
    text, keys, errors = _native.extract_positions(
        array,
        fps=fps,
        parents=None if parents is None else list(parents),
        units=units,
        method=method,
        interp=interp,
        count=count,
        ratio=ratio,
        tolerance=tolerance,
        weight=weight,
        seed=seed,
        max_gap=max_gap,
    )
    return Report(text, keys, errors)


Keys = Union[Report, str, Sequence[int], np.ndarray]


def _keys_text(keys: Keys) -> Union[str, list]:
    if isinstance(keys, Report):
        return keys.to_json()
    if isinstance(keys, str):
        return keys
    return [int(k) for k in np.asarray(keys).ravel()]


def reconstruct(
    clip: Union[Clip, str, "os.PathLike[str]"],
    keys: Keys,
    *,
    interp: Optional[str] = None,
    raw_angles: bool = False,
) -> Clip:
    """The clip rebuilt from keys at every frame, as ``gwo-keys reconstruct``
    writes it. ``keys`` is a ``Report`` (per-channel keys too), a report's
    JSON text, or a list of frames; ``interp`` defaults to the report's own,
    else ``linear``."""
    if isinstance(clip, os.PathLike):
        clip = os.fspath(clip)
    return _native.reconstruct(clip, _keys_text(keys), interp=interp, raw_angles=raw_angles)


def score(
    clip: Union[Clip, str, "os.PathLike[str]"],
    keys: Keys,
    *,
    max_rmse: Optional[Union[str, float]] = None,
    max_error: Optional[Union[str, float]] = None,
    interp: Optional[str] = None,
    metric: Optional[str] = None,
    weight: float = 0.3,
    units: Optional[str] = None,
) -> Report:
    """Stored keys measured on a clip, as ``gwo-keys score`` does: the report,
    with ``over_threshold`` saying in one line why the keys break
    ``max_rmse`` or ``max_error`` (lengths such as ``"0.5cm"``), or ``None``."""
    if isinstance(clip, os.PathLike):
        clip = os.fspath(clip)
    text, over = _native.score(
        clip,
        _keys_text(keys),
        max_rmse=max_rmse,
        max_error=max_error,
        interp=interp,
        metric=metric,
        weight=weight,
        units=units,
    )
    return Report(text, over_threshold=over)


class Failure:
    """A clip ``extract_many`` could not extract: its path, the one-line
    message, and whether it was bad input (what the command exits 2 on)."""

    __slots__ = ("path", "error", "bad_input")

    def __init__(self, path: str, error: str, bad_input: bool) -> None:
        self.path, self.error, self.bad_input = path, error, bad_input

    def __bool__(self) -> bool:
        return False

    def __repr__(self) -> str:
        return f"Failure({self.path!r}, {self.error!r})"


def extract_many(
    paths: Sequence[Union[str, "os.PathLike[str]"]],
    *,
    jobs: Optional[int] = None,
    progress: Optional[Callable[[int, int, str], Any]] = None,
    frame_errors: bool = False,
    **kwargs: Any,
) -> List[Union[Report, Failure]]:
    """Extracts many clips in parallel in Rust (``jobs`` threads, every core
    by default), in input order: a ``Report`` per clip, or a ``Failure`` (a
    value, not an exception). ``progress(done, total, path)`` is called as
    each clip finishes; ``kwargs`` are ``extract``'s keywords. Reports carry
    ``frame_error_cm`` only with ``frame_errors=True`` (it costs a tenth of
    the run). Ctrl-C stops the run."""
    if kwargs.pop("paper", False):
        kwargs["metric"], kwargs["raw_angles"] = _paper_form(
            True, kwargs.get("metric"), kwargs.get("raw_angles", False)
        )
    results = _native.extract_many(
        [os.fspath(p) for p in paths], jobs=jobs, progress=progress, frame_errors=frame_errors, **kwargs
    )
    out: List[Union[Report, Failure]] = []
    for path, outcome, failure in results:
        if outcome is not None:
            text, keys, errors = outcome
            out.append(Report(text, np.asarray(keys), np.asarray(errors) if frame_errors else None))
        else:
            out.append(Failure(path, failure[0], failure[1]))
    return out


class Comparison:
    """Every method on clips, as ``gwo-keys compare --stable`` gives it:
    ``rows`` (one dict per clip and method, the CSV's columns, numbers as
    numbers), ``markdown()`` (the paper's tables), ``to_dict()`` and
    ``to_json()`` (the command's ``--format json``)."""

    __slots__ = ("_json", "_csv", "_markdown", "rows")

    def __init__(self, text: str, csv_text: str, markdown: str) -> None:
        import csv
        import io

        self._json, self._csv, self._markdown = text, csv_text, markdown

        def number(v: str) -> Any:
            for kind in (int, float):
                try:
                    return kind(v)
                except ValueError:
                    pass
            return v

        self.rows: List[Dict[str, Any]] = [
            {k: number(v) for k, v in row.items()} for row in csv.DictReader(io.StringIO(csv_text))
        ]

    def markdown(self) -> str:
        return self._markdown

    def csv(self) -> str:
        return self._csv

    def to_dict(self) -> Dict[str, Any]:
        return json.loads(self._json)

    def to_json(self) -> str:
        return self._json


def compare(
    clips: Sequence[Union[Clip, str, "os.PathLike[str]"]],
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
) -> Comparison:
    """Runs every method (or ``methods``) on the clips, as ``gwo-keys compare
    --stable`` does with the same defaults as ``extract`` (the joint-position
    metric, continuous angles; 3 seeds); ``paper=True`` is ``--paper``."""
    metric, raw_angles = _paper_form(paper, metric, raw_angles)
    items = [os.fspath(c) if isinstance(c, os.PathLike) else c for c in clips]
    text, csv_text, markdown = _native.compare(
        items,
        methods=None if methods is None else list(methods),
        seeds=seeds,
        weight=weight,
        metric=metric,
        interp=interp,
        keep_tpose=keep_tpose,
        raw_angles=raw_angles,
        units=units,
    )
    return Comparison(text, csv_text, markdown)
