"""The Python package against the command and against naive numpy.

Run by .ci/run in a fresh virtual environment with the package installed
from this checkout (``pip install ./crates/gwo-keys-py pytest``). The
shared clips (``../shared`` beside the repository root) are used when
present; without them those tests skip, saying so.
"""

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import gwo_keys

ROOT = Path(__file__).resolve().parents[3]
FIXTURES = ROOT / "fixtures"
SHARED = ROOT.parent / "shared"
BIN = Path(os.environ.get("GWO_KEYS_BIN", ROOT / "target" / "release" / "gwo-keys"))
VALID = [
    "piecewise_linear.bvh", "wave.bvh", "six_channels.bvh", "static.bvh", "single_frame.bvh",
    "two_frames.bvh", "crlf_tabs.bvh", "extra_row.bvh", "root_only.bvh", "repeated_axes.bvh",
]


def run_cli(*args):
    if not BIN.exists():
        pytest.fail(f"{BIN} is not built (cargo build --release)")
    return subprocess.run([str(BIN), *map(str, args)], capture_output=True, text=True)


def cli(*args):
    done = run_cli(*args)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def shared_clips():
    mocap = SHARED / "mocap"
    if not mocap.is_dir():
        return []
    return sorted(mocap.glob("*.bvh"))


# Flags of the command, and the same request in Python.
REQUESTS = [
    ([], {}),
    (["--count", "7"], {"count": 7}),
    (["--tolerance", "2cm", "--method", "optimal"], {"tolerance": "2cm", "method": "optimal"}),
    (["--per-channel", "--ratio", "0.1", "--interp", "slerp"], {"per_channel": True, "ratio": 0.1, "interp": "slerp"}),
    (["--metric", "channels", "--raw-angles", "--seed", "3"], {"metric": "channels", "raw_angles": True, "seed": 3}),
]


@pytest.mark.parametrize("name", VALID)
def test_the_report_is_the_commands_on_every_fixture(name):
    path = FIXTURES / name
    clip = gwo_keys.load(path)
    for flags, kwargs in REQUESTS:
        done = run_cli("extract", path, "--stable", *flags)
        if done.returncode == 2:
            # Refused: the same one-line message, as BadInput.
            with pytest.raises(gwo_keys.BadInput) as err:
                gwo_keys.extract(clip, **kwargs)
            assert "error: " + str(err.value) == done.stderr.strip(), (name, flags)
            continue
        assert done.returncode == 0, done.stderr
        want = done.stdout.strip()
        got = gwo_keys.extract(clip, **kwargs)
        assert got.to_json() == want, (name, flags)
        assert got.to_dict() == json.loads(want)
        assert list(got.keyframes) == json.loads(want)["keyframes"]


def test_the_report_is_the_commands_on_every_shared_clip():
    clips = shared_clips()
    if not clips:
        pytest.skip(f"{SHARED / 'mocap'} is absent: the shared clips are not checked")
    for path in clips:
        want = cli("extract", path, "--stable")
        got = gwo_keys.extract(path)
        assert got.to_json() == want, path.name
        # The largest joint displacement of any frame is the report's worst.
        assert abs(got.frame_error_cm.max() - got.position_max["distance_cm"]) < 1e-9


def test_arrays_have_the_shapes_and_types_stated():
    clip = gwo_keys.load(FIXTURES / "wave.bvh")
    n, c, j = clip.frames, len(clip.channel_names), len(clip.joints)
    for array, shape in [(clip.channels, (n, c)), (clip.positions(), (n, j, 3))]:
        assert array.shape == shape
        assert array.dtype == np.float64
        assert array.flags["C_CONTIGUOUS"]
    report = gwo_keys.extract(clip)
    assert report.keyframes.dtype == np.int64 and report.keyframes.flags["C_CONTIGUOUS"]
    assert report.frame_error_cm.shape == (n,) and report.frame_error_cm.dtype == np.float64
    # Units: the file is in inches (guessed), positions in m, cm and the file's own.
    assert clip.unit == "in"
    assert np.allclose(clip.positions("cm"), clip.positions("m") * 100)
    assert np.allclose(clip.positions("file") * clip.metres_per_unit, clip.positions("m"))
    assert len(clip.parents) == j and clip.parents[0] is None


def test_bytes_load_as_the_file_does():
    path = FIXTURES / "wave.bvh"
    a, b = gwo_keys.load(path), gwo_keys.load(path.read_bytes())
    assert np.array_equal(a.channels, b.channels)
    assert a.joints == b.joints and a.frame_time == b.frame_time
    assert b.path == "<bytes>"


def test_bad_input_raises_the_documented_exception():
    cases = [
        lambda: gwo_keys.load(FIXTURES / "no_such_clip.bvh"),
        lambda: gwo_keys.load(b"HIERARCHY\nROOT hips {\n"),
        lambda: gwo_keys.load(FIXTURES / "bad" / "nan_value.bvh"),
        lambda: gwo_keys.load(FIXTURES / "wave.bvh", format="fbx"),
        lambda: gwo_keys.extract(FIXTURES / "wave.bvh", method="simulated-annealing"),
        lambda: gwo_keys.extract(FIXTURES / "wave.bvh", count=3, ratio=0.1),
        lambda: gwo_keys.extract(FIXTURES / "wave.bvh", weight=2.0),
        lambda: gwo_keys.extract(FIXTURES / "wave.bvh", tolerance="1 furlong"),
        lambda: gwo_keys.extract_positions(np.zeros((10, 3)), fps=30),
        lambda: gwo_keys.extract_positions(np.full((10, 2, 3), np.nan), fps=30),
        lambda: gwo_keys.extract_positions(np.zeros((10, 2, 3)), fps=0),
        lambda: gwo_keys.extract_positions(np.zeros((10, 2, 3)), fps=30, units="furlong"),
    ]
    for case in cases:
        with pytest.raises(gwo_keys.BadInput) as err:
            case()
        message = str(err.value)
        assert message and "\n" not in message
        assert isinstance(err.value, gwo_keys.Error)


def naive_optimum(points, weight=0.3):
    """The least f = l E/Emax + (1-l) keys/N over key sets, by a shortest
    path over frames: each point lerped between keys, E the mean over
    frames of the summed squared displacement (eqs. 9-12)."""
    n = len(points)

    def cost(i, j):
        if j - i < 2:
            return 0.0
        s = (np.arange(i + 1, j) - i) / (j - i)
        lerp = points[i][None] + s[:, None, None] * (points[j] - points[i])[None]
        return float(((lerp - points[i + 1:j]) ** 2).sum())

    emax = cost(0, n - 1) / n
    best = np.full(n, np.inf)
    back = np.zeros(n, dtype=int)
    best[0] = (1 - weight) / n
    for j in range(1, n):
        for i in range(j):
            v = best[i] + weight * cost(i, j) / n / emax + (1 - weight) / n
            if v < best[j]:
                best[j], back[j] = v, i
    keys = [n - 1]
    while keys[-1] != 0:
        keys.append(back[keys[-1]])
    return best[n - 1], keys[::-1]


def test_extract_positions_optimal_is_the_naive_shortest_path():
    clips = [FIXTURES / "wave.bvh"] + [c for c in shared_clips() if c.name == "cmu_02_01_walk.bvh"]
    if len(clips) == 1:
        print(f"{SHARED} is absent: only the fixture is checked")
    for path in clips:
        clip = gwo_keys.load(path)
        points = clip.positions("m")[:150]
        report = gwo_keys.extract_positions(points, fps=1 / clip.frame_time, method="optimal")
        fitness, keys = naive_optimum(points)
        assert abs(report.fitness - fitness) < 1e-9, path.name
        assert list(report.keyframes) == keys, path.name
        # The positions were metres: the report's cm are the points' own.
        assert report.units == "m" and report.metres_per_unit == 1.0


def test_extract_positions_takes_a_count_a_tolerance_and_parents():
    t = np.linspace(0, 2 * np.pi, 200)
    points = np.stack([np.stack([np.cos(t + k), np.sin(t + k), 0.1 * k * t], axis=1) for k in range(4)], axis=1)
    r = gwo_keys.extract_positions(points, fps=60, method="optimal", count=12)
    assert r.count == 12 and len(r.keyframes) == 12
    r = gwo_keys.extract_positions(points, fps=60, method="optimal", tolerance="1cm", parents=[None, 0, 1, 2])
    assert r.position_max["distance_cm"] <= 1.0 + 1e-9
    assert r.frame_error_cm.max() <= 1.0 + 1e-9
    cm = gwo_keys.extract_positions(points * 100, fps=60, units="cm", method="optimal", tolerance="1cm")
    assert cm.count == r.count
